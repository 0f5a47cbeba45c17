"""``mitsuba.load_dict``-style scene dicts → SceneNode trees (see properties.py).

As in Mitsuba (src/core/python/parser.cpp): a key's value is a parameter, or a plugin
dict ``{'type': ..., ...}`` whose id is its ``'id'`` or else its key; every object is also
reachable by its key path ('box.bsdf') for ``{'type': 'ref', 'id': ...}``.
``{'type': 'rgb' | 'spectrum', ...}`` are parameters of the enclosing object, and
``{'type': 'resources', 'path': ...}`` at the top adds a folder for file lookups.
"""
from __future__ import annotations

import numbers
import os
import re
import warnings

import drjit as dr
import numpy as np

from .. import registry
from ..errors import SceneError
from .spectrum import Spectrum, from_pairs, read_spd
from .spectrum import to_srgb as spectrum_to_srgb
from .spectrum import uniform as uniform_spectrum
from .properties import MAX_DEPTH, Document, Entry, SceneNode, resolve_references
from .transform import Transform


def read_dict(d: dict) -> SceneNode:
    """The root SceneNode of a scene dict, all references resolved."""
    if not isinstance(d, dict):
        raise SceneError(f"a scene dict must be a dict, got {type(d).__name__}", "dict")
    doc = Document(source="dict", root_dir=os.getcwd())
    if isinstance(d.get("type"), str) and d["type"] in ("rgb", "spectrum"):
        root = _colour_node(d, doc)
    else:
        root = _node(d, doc, key_path="dict", id_path="", parent=None)
    root.is_root = True
    resolve_references(doc)
    return root


def _colour_node(d: dict, doc: Document) -> SceneNode:
    """A top-level ``{'type': 'rgb' | 'spectrum', ...}``, which Mitsuba's load_dict builds
    into a texture as its RGB variants do: a constant spectrum into ``uniform``, any other
    colour into ``srgb`` (a reflectance: an rgb outside [0, 1] is an error, a spectrum out
    of gamut is clamped with a warning)."""
    where = "dict"
    if len(d) != 2:
        raise SceneError(f"a top-level '{d['type']}' dict needs exactly the keys 'type' and 'value' "
                         f"(or 'filename'), got {sorted(map(repr, d))}", where)
    holder = SceneNode(category="scene", plugin_type="scene", cls=None, element="dict",
                       location=where, document=doc)
    _child_dict(holder, "value", d, doc, where, "", ())
    entry = holder.entries["value"]
    plugin_type, name = "srgb", "color"
    if entry.kind == "spectrum":
        if entry.value.is_uniform:
            plugin_type, name = "uniform", "value"
            entry = Entry("float", float(entry.value.values[0]), where)
        else:
            rgb, clamped = spectrum_to_srgb(entry.value, emissive=False)
            if clamped:
                warnings.warn(f"{where}: spectrum is out of gamut; clamped to {rgb.tolist()} "
                              f"(as Mitsuba does)", stacklevel=3)
            entry = Entry("rgb", rgb, where)
    category, cls = registry.lookup(plugin_type)
    node = SceneNode(category=category, plugin_type=plugin_type, cls=cls,
                     element=f"{category} '{plugin_type}'", location=f"{where} ({d['type']})",
                     document=doc, scene_dir=doc.root_dir)
    node.add(name, entry)
    doc.nodes.append(node)
    return node


def _where(key_path: str, key: str) -> str:
    return f"{key_path}[{key!r}]"


def _node(d: dict, doc: Document, key_path: str, id_path: str, parent: SceneNode | None,
          enclosing: tuple[int, ...] = ()) -> SceneNode:
    """``enclosing``: ids of the dicts this one is nested in (a dict may contain itself)."""
    if id(d) in enclosing:
        raise SceneError("the dict contains itself", key_path)
    if len(enclosing) >= MAX_DEPTH:
        raise SceneError(f"plugin dicts nested more than {MAX_DEPTH} levels deep", key_path)
    enclosing += (id(d),)
    plugin_type = d.get("type", "scene" if parent is None else None)
    if not isinstance(plugin_type, str):
        raise SceneError(f"a plugin dict needs a 'type' string, got {plugin_type!r}", key_path)
    found = registry.lookup(plugin_type)
    if found is None:
        import difflib  # lazy: only messages use it
        close = difflib.get_close_matches(plugin_type, registry.names(), n=3, cutoff=0.5)
        hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
        raise SceneError(f"unknown plugin type '{plugin_type}'{hint}", key_path)
    category, cls = found
    explicit_id = d.get("id")
    if explicit_id is not None and not isinstance(explicit_id, str):
        raise SceneError(f"'id' must be a string, got {explicit_id!r}", key_path)
    element = f"{category} '{plugin_type}'"
    node = SceneNode(category=category, plugin_type=plugin_type, cls=cls, element=element,
                     location=f"{key_path} ({element})", document=doc,
                     id=explicit_id if explicit_id is not None else (id_path.rsplit(".", 1)[-1] or None),
                     scene_dir=doc.root_dir)
    for name in filter(None, (explicit_id, id_path)):
        other = doc.ids.setdefault(name, node)
        if other is not node:
            raise SceneError(f"duplicate id '{name}' (first at {other.location})", key_path)
    doc.nodes.append(node)

    for key, value in d.items():
        if key in ("type", "id"):
            continue
        where = _where(key_path, key)
        if not isinstance(key, str):
            raise SceneError(f"dict keys must be strings, got {key!r}", where)
        if "." in key:
            raise SceneError(f"key '{key}' contains '.', which separates the parts of object paths; "
                             f"use '_'", where)
        child_path = f"{id_path}.{key}" if id_path else key
        if isinstance(value, dict):
            _child_dict(node, key, value, doc, where, child_path, enclosing)
        else:
            node.add(key, _value(key, value, doc, where))
    return node


def _child_dict(node: SceneNode, key: str, value: dict, doc: Document, where: str, child_path: str,
                enclosing: tuple[int, ...]) -> None:
    kind = value.get("type")
    kind = kind if isinstance(kind, str) else None      # _node rejects a missing or odd type
    if kind == "ref":
        _only_keys(value, ("type", "id"), where)
        if not isinstance(value.get("id"), str):
            raise SceneError(f"a ref needs an 'id' string, got {value.get('id')!r}", where)
        node.add(key, Entry("ref", value["id"], where))
    elif kind == "rgb":
        _only_keys(value, ("type", "value"), where, required=("value",))
        rgb = _number_array(value["value"], where, "rgb value")
        if rgb.size not in (1, 3):
            raise SceneError(f"an rgb value needs 1 or 3 numbers, got {value['value']!r}", where)
        node.add(key, Entry("rgb", np.repeat(rgb, 3) if rgb.size == 1 else rgb, where))
    elif kind == "spectrum":
        node.add(key, Entry("spectrum", _spectrum(value, doc, where), where))
    elif kind == "resources":
        if node is not doc.nodes[0]:
            raise SceneError("'resources' can only be declared at the top of the scene dict", where)
        _only_keys(value, ("type", "path"), where, required=("path",))
        folder = os.path.abspath(os.fspath(value["path"]))
        if not os.path.isdir(folder):
            raise SceneError(f"folder '{value['path']}' not found", where)
        doc.add_search_path(folder)
    else:
        child = _node(value, doc, where, child_path, node, enclosing)
        node.add(key, Entry("object", child, where))


def _value(key: str, value, doc: Document, where: str) -> Entry:
    """A plain dict value as a parameter entry. Besides Python and NumPy values, the scalar
    types of Mitsuba and Dr.Jit are read as Mitsuba's load_dict reads them (duck-typed, so
    that pbr need not import Mitsuba): a colour (``mi.ScalarColor3f``) is an rgb, any other
    3-array (``mi.ScalarPoint3f``, ``dr.scalar.Array3f``, a 3-element tensor) a vector, a
    transform (``mi.ScalarTransform4f``: its ``.matrix``) or a 4×4 matrix a transform; any
    other Dr.Jit tensor (``mi.TensorXf``, any variant) or NumPy array a tensor."""
    if isinstance(value, (bool, np.bool_)):
        return Entry("boolean", bool(value), where)
    if isinstance(value, numbers.Integral):
        return Entry("integer", int(value), where)
    if isinstance(value, numbers.Real):
        return Entry("float", float(value), where)
    if isinstance(value, (str, os.PathLike)):
        return Entry("string", os.fspath(value), where)
    if isinstance(getattr(type(value), "plugin_category", None), str):   # a built pbr plugin object
        node = SceneNode(category=value.plugin_category, plugin_type=value.plugin_name, cls=None,
                         element=f"{value.plugin_category} '{value.plugin_name}'",
                         location=f"{where} (a {type(value).__name__} object)", document=doc,
                         id=key, instance=value)
        return Entry("object", node, where)
    if isinstance(value, Transform):
        return Entry("transform", _transform(value, where), where)
    if _is_tensor(value):
        return Entry("tensor", _tensor(value, where), where)
    if _is_jit(value):
        raise SceneError(f"a value of type {type(value).__name__} from a JIT variant cannot be a scene "
                         f"parameter; give a scalar value (e.g. mi.ScalarColor3f, mi.ScalarPoint3f, "
                         f"mi.ScalarTransform4f), as Mitsuba's load_dict requires", where)
    if _is_transform(value):
        return Entry("transform", _transform(value, where), where)
    if _is_color(value):
        rgb = _number_array(value, where, "color")
        if rgb.size != 3:
            raise SceneError(f"a color needs 3 components, got {value!r}", where)
        return Entry("rgb", rgb, where)
    if type(value).__module__.partition(".")[0] == "mitsuba" and not dr.is_array_v(value):
        raise SceneError(f"a Mitsuba {type(value).__name__} object cannot be part of a pbr scene: "
                         f"give its dict ({{'type': ...}}) instead", where)
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise SceneError(f"cannot use a {type(value).__name__} ({value!r}) as a scene parameter", where) from None
    if a.shape == (4, 4):
        return Entry("transform", _transform(a, where), where)
    if a.shape == (3,):
        return Entry("vector", a, where)
    raise SceneError(f"cannot use a value of shape {a.shape} as a scene parameter "
                     f"(expected 3 numbers or a 4×4 matrix): {value!r}", where)


def _is_tensor(value) -> bool:
    """A Dr.Jit tensor (of any variant: Mitsuba's load_dict takes ``mi.TensorXf``) or a NumPy
    array, other than the 3-vectors and 4×4 matrices that are read as such."""
    if value is None or not (isinstance(value, np.ndarray) or dr.is_tensor_v(value)):
        return False
    return tuple(value.shape) not in ((3,), (4, 4))


def _tensor(value, where: str) -> np.ndarray:
    try:
        a = np.asarray(value.numpy() if dr.is_tensor_v(value) else value, dtype=np.float32)
    except (TypeError, ValueError):
        raise SceneError(f"a tensor of {type(value).__name__} cannot be read as float32 values", where) from None
    return np.array(a, dtype=np.float32, copy=True)


def _is_jit(value) -> bool:
    """A Dr.Jit array (or a Mitsuba transform holding one) of a JIT backend: Mitsuba's
    load_dict stores it untyped, and every plugin refuses it."""
    if value is None:                         # Dr.Jit's type traits take any object but None
        return False
    return dr.is_jit_v(value) or (_is_transform(value) and dr.is_jit_v(value.matrix))


def _is_transform(value) -> bool:
    """mi.(Scalar)Transform4f / AffineTransform4f: a Transform class with a ``.matrix``."""
    return "Transform" in type(value).__name__ and hasattr(type(value), "matrix")


def _is_color(value) -> bool:
    """mi.(Scalar)Color3f / Color3d (named Color3f in scalar variants)."""
    return (value is not None and dr.is_array_v(value)
            and re.fullmatch(r"(Scalar)?Color3[fd]", type(value).__name__) is not None)


def _transform(value, where: str) -> Transform:
    try:
        return Transform.from_matrix(value)
    except ValueError as e:
        raise SceneError(str(e), where) from None


def _number_array(value, where: str, what: str) -> np.ndarray:
    """A number or a flat sequence of numbers (nested ones, e.g. shape (1, 3), are refused,
    as by Mitsuba), as a 1-D array."""
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        a = None
    if a is None or a.ndim > 1:
        raise SceneError(f"{what} {value!r} is not a number or a sequence of numbers", where)
    return a.reshape(-1)


def _spectrum(value: dict, doc: Document, where: str) -> Spectrum:
    keys = set(value) - {"type"}
    if len(keys) != 1 or not keys <= {"value", "filename"}:
        raise SceneError(f"a spectrum dict needs exactly one of 'value' or 'filename', got {sorted(keys, key=repr)}", where)
    try:
        if "filename" in value:
            path = doc.resolve(os.fspath(value["filename"]), doc.root_dir)
            if path is None or not os.path.isfile(path):
                raise SceneError(f"spectrum file '{value['filename']}' not found (searched "
                                 f"{doc.search_list(doc.root_dir)} and Mitsuba's package folder)", where)
            return read_spd(path)
        v = value["value"]
        if isinstance(v, numbers.Real) and not isinstance(v, bool):
            return uniform_spectrum(float(v))
        return from_pairs(v)
    except SceneError:
        raise
    except (TypeError, ValueError, OSError) as e:
        raise SceneError(f"bad spectrum {value.get('value', value.get('filename'))!r}: {e}", where) from None


def _only_keys(value: dict, allowed: tuple[str, ...], where: str, required: tuple[str, ...] = ()) -> None:
    for k in value:
        if k not in allowed:
            raise SceneError(f"unexpected key '{k}' in a '{value.get('type')}' dict "
                             f"(allowed: {', '.join(allowed)})", where)
    for k in required:
        if k not in value:
            raise SceneError(f"a '{value.get('type')}' dict needs the key '{k}'", where)
