"""Plugin kinds: kernels dispatch by code path, never by instance.

Instances of a plugin family (BSDFs, emitters, media) that run the same code are one
*kind*, and a kernel traces each kind's methods once (``dr.switch`` over kinds, not
objects). Two instances are of one kind when their plugin trees are structurally equal
(``kind_key``): the same class, equal attributes, nested plugins of one kind; only the
*leaf parameters* may differ.
Those live in Dr.Jit arrays of the kind (``KindTable``), one entry per instance, and the
traced method reads them through a proxy of the instance (``KindTable.bind``) whose
parameters are gathered at the lane's index within the kind (a parameter with one value in
all instances stays a literal):

* every constant texture (a plain float, ``<rgb>``, ``<spectrum>``): its value and its mean;
* the attributes a class names in ``kind_params``: Python numbers, (3,) numpy vectors, None
  (the same in all instances), tuples of these (element by element: a tuple of gathered
  and literal values), and 1-D Dr.Jit arrays of any length, which are concatenated
  into one atlas array and read through an ``AtlasView`` (``gather`` adds the offset). An
  instance may hold such an array as a ``HostArray`` (its host values): the atlas is made from
  them, and the instance makes its own Dr.Jit arrays only to run outside a kind (``realize``).

A gathered parameter gives the same float32 operands as the literal, and so the same result,
except where the JIT compiles an operation on a literal differently: x / a becomes x·(1/a)
and rsqrt(a) is exact for a literal a, a last-bit difference from the gathered a.

Attributes named in ``kind_max`` are Python ints that bound an unrolled loop (a binary
search's steps): they do not split kinds, and the kind runs its largest member's count, which
a loop that has converged repeats without change.

Attributes named in ``kind_ignore`` (names, places in host tables, what only the host reads)
take no part. Any other attribute is compared by value (numbers, strings, tuples, numpy
arrays) or, for other objects (bitmaps, Dr.Jit arrays, media), by identity: a bitmap texture
keeps a code path of its own. Classes that derive from ``Batchable`` are compared
structurally (BSDF, Emitter, Shape: an area light's sampling, DiscreteDistribution,
HomogeneousMedium, PhaseFunction, ConstVolume); all others by identity. A bool parameter
is structural (it decides code), as is a parameter's type and shape.
"""
from __future__ import annotations

import copy
import functools
from dataclasses import dataclass
from typing import ClassVar

import drjit as dr
import numpy as np

from . import jit as jt
from .textures.base import Texture
from .textures.constant import ConstantTexture


class Batchable:
    """A plugin whose instances can share one code path (see the module docstring)."""
    #: attributes that are leaf parameters, gathered per lane
    kind_params: ClassVar[tuple[str, ...]] = ()
    #: attributes that do not affect the traced code
    kind_ignore: ClassVar[tuple[str, ...]] = ("id",)
    #: int attributes that bound an unrolled loop: the kind takes its members' largest
    kind_max: ClassVar[tuple[str, ...]] = ()

    def prepare_kind(self) -> None:
        """Called before the instance's parameters are read into a kind's table."""


@dataclass(eq=False)
class HostArray:
    """A Dr.Jit array parameter not yet made: its values on the host, as ``make`` (a pbr.jit
    constructor: jt.floats, jt.vec3...) takes them, and the type it gives. A kind of several
    instances concatenates the host values into its atlas (no per-instance array); an
    instance that runs outside kind dispatch makes its own arrays first (``realize``)."""
    make: object
    dtype: type
    host: np.ndarray

    def device(self):
        return self.make(self.host)


def realize(obj) -> None:
    """Replace the HostArray parameters in obj's plugin tree by the Dr.Jit arrays they stand
    for (before obj's own methods run outside a kind's proxy, which reads atlases instead)."""
    if isinstance(obj, Batchable):            # the attributes kind_key reads
        for name, v in _attributes(obj).items():
            if isinstance(v, HostArray):
                setattr(obj, name, v.device())
            elif isinstance(v, (Batchable, list, tuple, dict)):
                realize(v)
    elif isinstance(obj, (list, tuple)):
        for v in obj:
            realize(v)
    elif isinstance(obj, dict):
        for v in obj.values():
            realize(v)


@dataclass
class AtlasView:
    """One instance's part of a kind's atlas array: entries offset .. offset + n - 1."""
    array: object
    offset: object     # jt.UInt32 per lane


def gather(dtype, source, index, active=True):
    """dr.gather from a Dr.Jit array, or from an instance's part of an atlas."""
    if isinstance(source, AtlasView):
        return dr.gather(dtype, source.array, source.offset + index, active)
    return dr.gather(dtype, source, index, active)


def components(v) -> list:
    """The components of a vector parameter: Python floats of a numpy vector (literals in
    a kernel, as ``float(v[k])`` gave), jt.Floats of one gathered in a kind's proxy."""
    if dr.is_array_v(v):
        return [v[k] for k in range(len(v))]
    return [float(c) for c in v]


def scalar(v):
    """A number parameter as a kernel operand: a Python float of a number, the array itself
    of a jt.Float (gathered in a kind's proxy, or opaque under pbr.traverse)."""
    return v if dr.is_array_v(v) else float(v)


def atlas_offset(source):
    """(array, offset of the instance's part): offset 0 for a plain array."""
    if isinstance(source, AtlasView):
        return source.array, source.offset
    return source, 0


class GatheredTexture(Texture):
    """A constant texture of a kind, its value gathered per lane."""
    is_constant = True

    def __init__(self, value, mean):
        self._value, self._mean = value, mean

    def eval(self, si=None, active=True):
        return jt.Spectrum(self._value)

    def eval_1(self, si=None, active=True):
        return jt.Float(self._mean)


def _is_plain_constant(v) -> bool:
    return (isinstance(v, ConstantTexture) and type(v).eval is ConstantTexture.eval
            and type(v).eval_1 is ConstantTexture.eval_1)


def _attributes(obj: Batchable):
    attrs = vars(obj)
    return {k: attrs[k] for k in _compared_names(obj.kind_ignore, tuple(attrs))}


@functools.lru_cache(maxsize=None)
def _compared_names(ignore: tuple, names: tuple) -> tuple:
    """The names not in ``ignore``, sorted: instances of a class share their attribute names,
    and sorting and filtering ~30 names for each of a thousand instances was a load's cost."""
    ignored = frozenset(ignore)
    return tuple(k for k in sorted(names) if k not in ignored)


def kind_key(obj) -> object:
    """A hashable value, equal for two plugin trees exactly when they run the same code."""
    if _is_plain_constant(obj):
        return ("constant",)
    if isinstance(obj, Batchable):
        obj.prepare_kind()
        attrs = _attributes(obj)
        return (type(obj),) + tuple(
            (k, _param_key(v) if k in obj.kind_params else kind_key(v))
            for k, v in attrs.items() if k not in obj.kind_max)
    if isinstance(obj, (list, tuple)):
        return (type(obj),) + tuple(kind_key(v) for v in obj)
    if isinstance(obj, dict):
        return (dict,) + tuple((k, kind_key(v)) for k, v in obj.items())
    if obj is None or isinstance(obj, (bool, int, float, str, bytes)):
        return (type(obj), obj)
    if isinstance(obj, np.ndarray):
        import hashlib  # lazy: OpenSSL's start-up is ~3 ms of a first load that has no array
        return (np.ndarray, obj.shape, obj.dtype.str, hashlib.blake2b(obj.tobytes()).digest())
    if isinstance(obj, np.generic):
        return (type(obj), obj.item())
    return ("identity", id(obj))


def _param_key(v) -> object:
    """The structural part of a parameter: its type and shape, not its value."""
    if v is None:
        return None
    if isinstance(v, np.ndarray):
        return (np.ndarray, v.shape)
    if isinstance(v, bool):
        return (bool, v)        # a flag decides code: never gathered
    if isinstance(v, (int, float)):
        return type(v)
    if isinstance(v, tuple):
        return (tuple,) + tuple(_param_key(x) for x in v)
    if dr.is_array_v(v):
        return ("atlas", type(v))
    if isinstance(v, HostArray):
        return ("atlas", v.dtype)
    raise TypeError(f"kind parameter of unsupported type {type(v).__name__}")


class KindTable:
    """The instances of one kind, their parameters stacked into Dr.Jit arrays."""

    def __init__(self, instances: list, opaque: bool = False, ad: dict | None = None):
        self.instances = instances
        self.prototype = instances[0]
        ad = ad or {}
        if len(instances) == 1:
            realize(self.prototype)      # its own arrays: the kernel calls it as it is
        self._binder = _binder(instances, opaque, ad) if len(instances) > 1 or opaque or ad else None

    def bind(self, local):
        """The instance seen by the lanes whose index within the kind is ``local``."""
        if self._binder is None:
            return self.prototype
        return self._binder(local)

    def method(self, name: str, *bound):
        """A dispatch target: (local, *args) -> bind(local).name(*bound, *args)."""
        def call(local, *args):
            return getattr(self.bind(local), name)(*bound, *args)
        return call

    def apply(self, fn):
        """A dispatch target: (local, *args) -> fn(bind(local), *args)."""
        def call(local, *args):
            return fn(self.bind(local), *args)
        return call


def _binder(objs: list, opaque: bool = False, ad: dict | None = None):
    """local -> the value of objs as the lanes of index local see it; None where all are one
    (and not ``opaque``: see the module docstring). ``ad``: the places (id(obj), attribute)
    a differentiable render differentiates, whose columns it makes AD leaves (``ad.attach``,
    pbr.differentiable.AttachedValues)."""
    ad = ad if ad is not None else {}
    first = objs[0]
    if _is_plain_constant(first):
        attached = _attached(objs, "value", ad)
        if not opaque and not attached and all(np.array_equal(o.value, first.value) for o in objs):
            return None          # the same in every instance: stays a literal
        value = jt.vec3(np.stack([o.value for o in objs]))
        mean = jt.floats([np.float32(o.value.mean()) for o in objs])
        dr.make_opaque(value, mean)
        if attached:
            value, mean = ad.attach(value, attached, "value"), ad.attach(mean, attached, "mean")
        # opaque: a kernel input of its own, nothing to gather; an AD leaf is gathered even
        # so: an operation on the width-1 leaf alone would run outside the traced loop
        if len(objs) == 1 and not attached:
            return lambda local: GatheredTexture(value, mean)
        return lambda local: GatheredTexture(dr.gather(jt.Array3f, value, local),
                                             dr.gather(jt.Float, mean, local))
    if isinstance(first, Batchable):
        return _plugin_binder(objs, opaque, ad)
    if isinstance(first, (list, tuple)):
        parts = [_binder([o[i] for o in objs], opaque, ad) for i in range(len(first))]
        if all(p is None for p in parts):
            return None
        return lambda local: type(first)(v if p is None else p(local) for v, p in zip(first, parts))
    if isinstance(first, dict):
        parts = {k: _binder([o[k] for o in objs], opaque, ad) for k in first}
        if all(p is None for p in parts.values()):
            return None
        return lambda local: {k: v if parts[k] is None else parts[k](local) for k, v in first.items()}
    return None


def _plugin_binder(objs: list, opaque: bool = False, ad: dict | None = None):
    first = objs[0]
    parts = {}
    for name in _attributes(first):
        values = [getattr(o, name) for o in objs]
        if name in first.kind_max:
            largest = max(values)
            if largest != values[0]:
                parts[name] = lambda local, largest=largest: largest
            continue
        if name in first.kind_params:
            attached = _attached(objs, name, ad)
            part = _attached_binder(values, attached, ad) if attached else _param_binder(values, opaque)
        else:
            part = _binder(values, opaque, ad)
        if part is not None:
            parts[name] = part
    if not parts:
        return None

    def bind(local):
        proxy = copy.copy(first)
        for name, part in parts.items():
            setattr(proxy, name, part(local))
        return proxy
    return bind


def _param_binder(values: list, opaque: bool = False):
    first = values[0]
    if first is None or isinstance(first, bool):
        return None
    if isinstance(first, tuple):
        parts = [_param_binder([v[i] for v in values], opaque) for i in range(len(first))]
        if all(p is None for p in parts):
            return None
        return lambda local: tuple(x if p is None else p(local) for x, p in zip(first, parts))
    if opaque and isinstance(first, (float, np.ndarray)):
        return _opaque_binder(values)
    if isinstance(first, HostArray) or dr.is_array_v(first):
        # (opaque, one instance) the instance's own array (KindTable realized it): an input
        return None if len(values) == 1 else _atlas_binder(values)
    if all(np.array_equal(v, first) for v in values):
        return None              # the same in every instance: stays a literal
    if isinstance(first, (int, float)):
        column = (jt.floats if isinstance(first, float) else jt.uints)(values)
        dr.make_opaque(column)
        dtype = type(column)
        return lambda local: dr.gather(dtype, column, local)
    if isinstance(first, np.ndarray):
        if first.shape != (3,):
            raise TypeError(f"kind parameter of shape {first.shape}: only (3,) vectors are gathered")
        column = jt.vec3(np.stack(values))
        dr.make_opaque(column)
        return lambda local: dr.gather(jt.Array3f, column, local)
    raise TypeError(f"kind parameter of unsupported type {type(first).__name__}")


def _attached(objs: list, name: str, ad) -> dict:
    """{index in objs: place} of the objs whose attribute ``name`` ``ad`` differentiates."""
    return {i: (id(o), name) for i, o in enumerate(objs) if (id(o), name) in ad} if ad else {}


def _attached_binder(values: list, attached: dict, ad):
    """A float or (3,) parameter some of whose instances are differentiated: the column of
    _opaque_binder as an AD leaf of ``ad`` (pbr.differentiable.AttachedValues.attach)."""
    first = values[0]
    column = jt.vec3(np.stack(values)) if isinstance(first, np.ndarray) else jt.floats(values)
    column = ad.attach(column, attached, "param")
    dtype = type(column)
    return lambda local: dr.gather(dtype, column, local)


def _opaque_binder(values: list):
    """A float or (3,) parameter as a kernel input: width-1 opaque for one instance, else a
    column gathered by the lane's index (equal values too: the kernel must not depend on them)."""
    first = values[0]
    if isinstance(first, np.ndarray) and first.shape != (3,):
        raise TypeError(f"kind parameter of shape {first.shape}: only (3,) vectors are gathered")
    column = jt.vec3(np.stack(values)) if isinstance(first, np.ndarray) else jt.floats(values)
    dr.make_opaque(column)
    if len(values) == 1:
        return lambda local: column
    dtype = type(column)
    return lambda local: dr.gather(dtype, column, local)


def _atlas_binder(arrays: list):
    """Dr.Jit arrays (or HostArrays) of any lengths, concatenated; each instance's part found
    by its offset. HostArrays give their host values; Dr.Jit arrays are read back."""
    first = arrays[0]
    dtype = first.dtype if isinstance(first, HostArray) else type(first)
    if all(isinstance(a, HostArray) for a in arrays):
        sizes = [a.host.size for a in arrays]
        atlas = first.make(np.concatenate([a.host for a in arrays]))
        return _atlas_view(atlas, np.array(sizes) // max(dr.size_v(dtype), 1))
    # some made already (sampled outside the kind): all read back, as Dr.Jit arrays
    parts = [_host_components(a.device() if isinstance(a, HostArray) else a) for a in arrays]
    if dr.size_v(dtype) > 0:
        component = dr.value_t(dtype)
        atlas = dtype(*[component(np.concatenate([p[k] for p in parts]))
                        for k in range(dr.size_v(dtype))])
    else:
        atlas = dtype(np.concatenate([p[0] for p in parts]))
    return _atlas_view(atlas, [len(p[0]) for p in parts])


def _atlas_view(atlas, sizes):
    """local -> the AtlasView of instance local, whose part of ``atlas`` has sizes[local]
    entries."""
    offsets = jt.uints(np.concatenate([[0], np.cumsum(sizes[:-1])]).astype(np.uint32))
    dr.make_opaque(atlas, offsets)
    return lambda local: AtlasView(atlas, dr.gather(jt.UInt32, offsets, local))


def _host_components(a) -> list[np.ndarray]:
    """The values of each component of a Dr.Jit array, on the host."""
    if dr.size_v(type(a)) > 0:
        # component by component: a nested array's numpy() interleaves them in a kernel
        return [np.asarray(a[k].numpy()) for k in range(dr.size_v(type(a)))]
    return [np.asarray(a.numpy()).reshape(-1)]


def dispatch(index, targets, *args):
    """targets[index](*args) per lane; a direct call when there is only one target."""
    if len(targets) == 1:
        return targets[0](*args)
    return dr.switch(index, targets, *args)


def group_by_kind(objs: list, opaque: bool = False,
                  ad: dict | None = None) -> tuple[list[KindTable], list[int], list[int]]:
    """(one table per kind in order of first appearance, kind of each obj, index within it);
    ``opaque``: parameters as kernel inputs (module docstring); ``ad``: AD-attached values
    (_binder)."""
    number: dict = {}             # kind key -> kind number
    members: list[list] = []
    kind_of, local_of = [], []
    for o in objs:
        k = number.setdefault(kind_key(o), len(number))
        if k == len(members):
            members.append([])
        kind_of.append(k)
        local_of.append(len(members[k]))
        members[k].append(o)
    return [KindTable(m, opaque, ad) for m in members], kind_of, local_of
