"""What a frozen render pass depends on: the key and inputs of pbr.renderer's dr.freeze.

Dr.Jit's frozen functions (``dr.freeze``) see only the arrays passed to them: a kernel that
reads an array held by a plain Python object (a mesh's vertices, a BVH's nodes, a texture)
fails to record. ``state`` lists, depth first, every Dr.Jit array and every Python value
reachable from the objects of a pass through their attributes (slots too), containers,
closures and bound methods (Dr.Jit's own objects, textures say, Dr.Jit traverses itself).
Given as the frozen function's ``state_fn``, the arrays become its inputs (their contents
may change between replays) and the Python values part of its key (a changed one,
an attribute added or an object replaced, records the pass again), so an edited scene or
another integrator never replays a stale recording.

An object's attributes named in its class's ``FREEZE_SKIP`` are bookkeeping that no kernel
reads (pbr.scene.Scene's pass sizes, its frozen function) and are left out.
"""
from __future__ import annotations

import functools
import hashlib
import types
from typing import NamedTuple

import drjit as dr
import numpy as np

_VALUES = (int, float, bool, str, bytes, complex, type(None))
_OPAQUE = (types.BuiltinFunctionType, types.ModuleType, type)


class HostArray(NamedTuple):
    """A numpy array's entry in the state."""
    shape: tuple
    dtype: str
    nbytes: int
    digest: bytes


def host_bytes(entries: list) -> int:
    """The bytes of the numpy arrays that ``state`` digested (its cost beyond the entries)."""
    return sum(e.nbytes for e in entries if isinstance(e, HostArray))


def state(roots) -> list:
    """The Dr.Jit arrays and Python values reachable from ``roots`` (see above), in a fixed
    order; an object met twice is listed once (then by the order it was first met in), so
    cycles end."""
    out, seen, stack = [], {}, list(reversed(roots))
    while stack:
        o = stack.pop()
        if dr.is_array_v(o) and dr.width(o) == 0:    # no memory, no kernel reads it (index 0:
            out.append(("empty", type(o).__qualname__))  # dr.freeze cannot take it as input)
        elif isinstance(o, _VALUES) or dr.is_array_v(o) or type(o).__module__.startswith("drjit"):
            out.append(o)
        elif id(o) in seen:
            out.append(("seen", seen[id(o)]))
        else:
            seen[id(o)] = len(seen)
            out.extend(_node(o, stack))
    return out


def _node(o, stack: list) -> list:
    """The key entries of container or object ``o``; pushes its children on ``stack``."""
    if isinstance(o, np.ndarray) and o.dtype.hasobject:
        o = o.ravel().tolist()
    elif isinstance(o, np.ndarray):   # read on the host while tracing: a digest of its bytes is the key
        digest = hashlib.blake2b(np.ascontiguousarray(o).view(np.uint8).data, digest_size=16).digest()
        return [HostArray(o.shape, o.dtype.str, o.nbytes, digest)]
    slots = [n for c in type(o).__mro__ for n in _slots(c) if hasattr(o, n)]
    if isinstance(o, _OPAQUE) or not (hasattr(o, "__dict__") or slots
                                      or isinstance(o, (dict, list, tuple, set, frozenset))):
        return [(type(o).__qualname__, _hashable(o))]
    if isinstance(o, types.FunctionType):   # a closure's cells and defaults are its state
        cells = tuple(c.cell_contents for c in o.__closure__ or () if _filled(c))
        items = list(enumerate((o.__code__, cells, o.__defaults__, o.__kwdefaults__)))
    elif isinstance(o, types.MethodType):
        items = [("self", o.__self__), ("func", o.__func__)]
    elif isinstance(o, functools.partial):
        items = [("func", o.func), ("args", o.args), ("keywords", o.keywords)]
    elif isinstance(o, dict):
        items = list(o.items())
    elif isinstance(o, (list, tuple)):
        items = list(enumerate(o))
    elif isinstance(o, (set, frozenset)):
        items = list(enumerate(sorted(o, key=repr)))
    else:
        skip = getattr(type(o), "FREEZE_SKIP", ())
        fields = list(getattr(o, "__dict__", {}).items()) + [(n, getattr(o, n)) for n in slots]
        items = [(k, v) for k, v in fields if k not in skip]
    stack.extend(v for _, v in reversed(items))
    return [(type(o).__qualname__, tuple(_hashable(k) for k, _ in items))]


def _slots(cls) -> tuple:
    names = getattr(cls, "__slots__", ())
    return (names,) if isinstance(names, str) else tuple(names)


def _filled(cell) -> bool:
    try:
        cell.cell_contents
        return True
    except ValueError:
        return False


def _hashable(o):
    try:
        hash(o)
        return o
    except TypeError:
        return id(o)
