"""The parsed scene tree (SceneNode, Entry) and Properties, the view of one node that a
plugin's constructor reads its parameters through.

The XML and dict readers build the same tree: one SceneNode per plugin object, holding
its parameters as named Entries. A child object is an Entry of kind "object" whose value
is the child's node; objects are instantiated lazily, on the first query, once per node.
"""
from __future__ import annotations

import functools
import importlib.util
import math
import os
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import registry
from ..errors import SceneError
from .spectrum import to_srgb as spectrum_to_srgb
from .transform import Transform


class _Required:
    def __repr__(self):
        return "REQUIRED"


#: Default meaning "the scene must give this parameter".
REQUIRED = _Required()

#: Human-readable entry kinds, for type errors.
KIND_NAMES = {"float": "float", "integer": "integer", "boolean": "boolean", "string": "string",
              "vector": "point/vector", "rgb": "rgb", "spectrum": "spectrum",
              "transform": "transform", "object": "object", "ref": "reference", "tensor": "tensor"}

#: Mitsuba's spectrum plugins are textures: either category satisfies the other.
_TEXTURE_LIKE = ("texture", "spectrum")


def same_category(a: str, b: str) -> bool:
    return a == b or (a in _TEXTURE_LIKE and b in _TEXTURE_LIKE)


@functools.lru_cache(maxsize=None)
def _category_set(categories: tuple[str, ...]) -> frozenset[str]:
    """The categories c for which same_category(c, one of ``categories``) holds."""
    for c in categories:
        if c not in registry.CATEGORIES:
            raise ValueError(f"unknown plugin category {c!r}")
    return frozenset(c for c in registry.CATEGORIES if any(same_category(c, w) for w in categories))


class Entry:
    """One parameter of a node, as written in the scene.

    ``location`` says where it is written: "f.xml:13: <float name=...>" or "dict['a']['x']".
    A reader may give instead an object whose own ``location`` is that text (the XML
    element): it is formatted when a message first needs it, not for every parameter of
    every object of a large scene.
    """
    __slots__ = ("kind", "value", "_location", "named", "queried")

    def __init__(self, kind: str, value: Any, location, named: bool = True, queried: bool = False):
        self.kind = kind            # a key of KIND_NAMES
        self.value = value          # float | int | bool | str | (3,) array | Spectrum | Transform | SceneNode | ref id | tensor (float32 ndarray)
        self._location = location
        self.named = named          # False for an XML child object or <ref> given without name=
        self.queried = queried

    @property
    def location(self) -> str:
        if not isinstance(self._location, str):
            self._location = self._location.location
        return self._location

    def __repr__(self) -> str:
        return (f"Entry(kind={self.kind!r}, value={self.value!r}, location={self.location!r}, "
                f"named={self.named!r}, queried={self.queried!r})")


@dataclass(eq=False)
class Document:
    """What the nodes of one load share: ids, resource folders, the top-level folder."""
    source: str                                # the scene file, or "dict"
    root_dir: str                              # its folder (cwd for dicts)
    ids: dict[str, "SceneNode"] = field(default_factory=dict)
    search_paths: list[str] = field(default_factory=list)   # <path> folders, newest first
    nodes: list["SceneNode"] = field(default_factory=list)  # every node, in document order
    # Load options (the loader's accel= and bvh_width=): what the scene's rays are traced with.
    accel: str = "auto"                        # "auto", "bvh" or "embree" (pbr.accel.KINDS)
    bvh_width: int = 2                         # children per node of pbr's BVHs: 2 or 4
    mode: Any = None                           # pbr.spectral.mode.SpectralMode (None: rgb)

    def add_search_path(self, folder: str) -> None:
        self.search_paths.insert(0, folder)

    def resolve(self, filename: str, base_dir: str, *, base_first: bool = False) -> str | None:
        """Existing file ``filename`` names, or None. Relative names are looked up as
        Mitsuba's FileResolver does: in the <path> folders (newest first), the folder of
        the file that names it, the scene's folder, and Mitsuba's package folder (which
        holds data/ior/*.spd). An <include> looks in its own folder first."""
        filename = os.path.expanduser(filename)
        if os.path.isabs(filename):
            return filename if os.path.exists(filename) else None
        folders = [*self.search_paths, base_dir, self.root_dir]
        if base_first:
            folders.insert(0, base_dir)
        mitsuba_dir = mitsuba_package_dir()
        if mitsuba_dir:
            folders.append(mitsuba_dir)
        for folder in folders:
            candidate = os.path.join(folder, filename)
            if os.path.exists(candidate):
                return os.path.normpath(candidate)
        return None

    def search_list(self, base_dir: str) -> str:
        return ", ".join(dict.fromkeys([*self.search_paths, base_dir, self.root_dir]))


def mitsuba_package_dir() -> str | None:
    """Folder of the installed ``mitsuba`` package, found without importing it."""
    spec = importlib.util.find_spec("mitsuba")
    # the package's __init__.py, or (once imported) its alias extension: both in its folder
    if spec is None or not spec.origin:
        return None
    return os.path.dirname(spec.origin)


@dataclass(eq=False)
class SceneNode:
    """One plugin object of the scene, not yet (or already) instantiated."""
    category: str              # registry category: 'bsdf', 'shape', ...
    plugin_type: str           # plugin name: 'diffuse', ...
    cls: type | None           # the registered class (None: ``instance`` given directly)
    element: str               # short description: '<bsdf type="diffuse" id="red">' / "bsdf 'diffuse'"
    location: str              # file:line and element, or dict key path
    document: Document
    id: str | None = None
    scene_dir: str = "."
    is_root: bool = False
    entries: dict[str, Entry] = field(default_factory=dict)
    instance: Any = None
    building: bool = False     # set while its constructor runs (catches cycles)

    def add(self, name: str, entry: Entry) -> None:
        if name in self.entries:
            raise SceneError(f"parameter '{name}' given twice (first at {self.entries[name].location})",
                             entry.location)
        self.entries[name] = entry

    def children(self) -> list["SceneNode"]:
        return [e.value for e in self.entries.values() if e.kind == "object"]


#: Objects nested or referenced deeper than this are refused. (Mitsuba has no limit; pbr
#: builds an object's children recursively, a few Python frames per level.)
MAX_DEPTH = 64


def resolve_references(document: Document) -> None:
    """Replace every ref entry by the node it names; reject unknown ids, cycles and
    object graphs deeper than MAX_DEPTH."""
    for node in document.nodes:
        for entry in node.entries.values():
            if entry.kind != "ref":
                continue
            target = document.ids.get(entry.value)
            if target is None:
                import difflib  # lazy: only messages use it
                close = difflib.get_close_matches(entry.value, list(document.ids), n=3)
                hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
                raise SceneError(f"reference to unknown id '{entry.value}'{hint}", entry.location)
            entry.kind, entry.value = "object", target
    _check_graph(document)


def _check_graph(document: Document) -> None:
    """Depth-first over the object graph with an explicit stack (a chain of refs may be
    long): a node met again while on the stack closes a cycle; a node's height is one
    more than its children's."""
    state: dict[int, int] = {}                 # id(node) -> 1 on the stack, 2 done
    height: dict[int, int] = {}
    for start in document.nodes:
        if id(start) in state:
            continue
        state[id(start)] = 1
        stack = [(start, iter(start.children()))]
        while stack:
            node, children = stack[-1]
            child = next(children, None)
            if child is None:
                stack.pop()
                state[id(node)] = 2
                height[id(node)] = 1 + max((height[id(c)] for c in node.children()), default=0)
                if height[id(node)] > MAX_DEPTH:
                    raise SceneError(f"objects nested or referenced more than {MAX_DEPTH} levels deep",
                                     node.location)
                continue
            mark = state.get(id(child))
            if mark == 1:
                path = [n for n, _ in stack]
                cycle = path[path.index(child):] + [child]
                raise SceneError("circular reference: " + " -> ".join(n.id or n.element for n in cycle),
                                 child.location)
            if mark is None:
                state[id(child)] = 1
                stack.append((child, iter(child.children())))


def _as_array(value, n: int) -> np.ndarray | None:
    """``value`` as n floats (a single one broadcast to 3), or None if it has another size."""
    a = np.asarray(value, dtype=np.float64).reshape(-1)
    if a.size == 1 and n == 3:
        a = np.repeat(a, 3)
    return a if a.size == n else None


class Properties:
    """The parameters of one scene object, as its plugin's constructor sees them.

    Every getter takes the parameter name and a default (``REQUIRED``: the scene must
    give it); a value of the wrong type, out of range or not finite raises SceneError
    naming the file/line (or dict key), the element and the value. After the
    constructor returns, the loader rejects every parameter it never queried.
    """

    def __init__(self, node: SceneNode):
        self._node = node

    # -- identity -------------------------------------------------------------------------

    @property
    def plugin_type(self) -> str:
        return self._node.plugin_type

    @property
    def category(self) -> str:
        return self._node.category

    @property
    def id(self) -> str | None:
        return self._node.id

    @property
    def accel_kind(self) -> str:
        """The accelerator kind the load asked for (pbr.accel.KINDS)."""
        return self._node.document.accel

    @property
    def bvh_width(self) -> int:
        """Children per node of the BVHs the load asked for (2 or 4)."""
        return self._node.document.bvh_width

    @property
    def mode(self):
        """The colour mode of the load (pbr.spectral.mode.SpectralMode)."""
        return self._node.document.mode or registry.wrapper("mode")("rgb")

    @property
    def location(self) -> str:
        return self._node.location

    @property
    def scene_dir(self) -> str:
        return self._node.scene_dir

    def has(self, name: str) -> bool:
        return name in self._node.entries

    def kind(self, name: str) -> str | None:
        """The kind of the named entry as written (a key of KIND_NAMES), None if absent:
        for plugins whose parameter may have one of several types (Mitsuba's
        ``props.type(name)``)."""
        e = self._node.entries.get(name)
        return None if e is None else e.kind

    def error(self, msg: str):
        raise SceneError(msg, self.location)

    def names(self) -> list[str]:
        """The parameter and child names, as written (for plugins that take a family of
        names, e.g. the blender shape's ``vertex_*`` arrays; reading a value still marks it
        used)."""
        return list(self._node.entries)

    def unused(self) -> list[str]:
        """Parameters and child objects the plugin never queried. Objects at the top of
        a scene are never unused: like Mitsuba's scene, the root takes any object (most
        are declarations for refs); the loader still builds and checks each one."""
        return [name for name, e in self._node.entries.items()
                if not e.queried and not (self._node.is_root and e.kind == "object")]

    # -- scalars ------------------------------------------------------------------------

    def get_float(self, name: str, default=REQUIRED, *, min: float | None = None,
                  max: float | None = None, min_exclusive: bool = False) -> float:
        e = self._entry(name, ("float", "integer"), default)
        if e is None:
            return float(default)
        v = float(e.value)
        if not math.isfinite(v):
            self._fail(e, f"'{name}' must be a finite number, got {v}")
        if min is not None and (v <= min if min_exclusive else v < min):
            self._fail(e, f"'{name}' must be {'>' if min_exclusive else '>='} {min}, got {v}")
        if max is not None and v > max:
            self._fail(e, f"'{name}' must be <= {max}, got {v}")
        return self._use(e, v)

    def get_int(self, name: str, default=REQUIRED, *, min: int | None = None,
                max: int | None = None) -> int:
        e = self._entry(name, ("integer",), default)
        if e is None:
            return int(default)
        v = int(e.value)
        if min is not None and v < min:
            self._fail(e, f"'{name}' must be >= {min}, got {v}")
        if max is not None and v > max:
            self._fail(e, f"'{name}' must be <= {max}, got {v}")
        return self._use(e, v)

    def get_bool(self, name: str, default=REQUIRED) -> bool:
        e = self._entry(name, ("boolean",), default)
        return bool(default) if e is None else self._use(e, bool(e.value))

    def get_string(self, name: str, default=REQUIRED, *, choices=None) -> str:
        e = self._entry(name, ("string",), default)
        if e is None:
            return default
        if choices is not None and e.value not in choices:
            import difflib  # lazy: only messages use it
            close = difflib.get_close_matches(e.value, list(choices), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            self._fail(e, f"'{name}' must be one of {', '.join(map(repr, choices))}, "
                          f"got '{e.value}'{hint}")
        return self._use(e, e.value)

    # -- geometry ---------------------------------------------------------------------------

    def get_point(self, name: str, default=REQUIRED) -> np.ndarray:
        return self._get_vec3(name, default)

    def get_vector(self, name: str, default=REQUIRED) -> np.ndarray:
        return self._get_vec3(name, default)

    def get_transform(self, name: str, default: Transform | None = None) -> Transform:
        """The named transform; identity when absent (and no default is given)."""
        e = self._entry(name, ("transform",), None)
        if e is None:
            return Transform() if default is None else Transform.from_matrix(default)
        return self._use(e, Transform.from_matrix(e.value))

    def get_tensor(self, name: str, default=REQUIRED) -> np.ndarray:
        """A tensor (a dict's Dr.Jit tensor or NumPy array) as a float32 array of its shape;
        ``default`` where absent (None allowed)."""
        e = self._entry(name, ("tensor",), default)
        if e is None:
            return default
        return self._use(e, e.value)

    # -- colours and textures -------------------------------------------------------------

    def get_color(self, name: str, default=REQUIRED, *, emissive: bool | None = None,
                  unbounded: bool = False) -> np.ndarray:
        """(3,) linear sRGB from an rgb, a spectrum (converted as Mitsuba's RGB variants
        do) or a float (broadcast). ``emissive`` (default: this is an emitter) selects
        the illuminant conversion of spectra; a non-emissive, bounded colour (a
        reflectance) must lie in [0, 1], as Mitsuba requires. Pass ``unbounded=True``
        for quantities such as an index of refraction."""
        e = self._entry(name, ("rgb", "float", "integer", "spectrum"), default)
        if e is None:
            return self._default_color(name, default)
        if emissive is None:
            emissive = self.category == "emitter"
        if e.kind == "spectrum":
            rgb, clamped = spectrum_to_srgb(e.value, emissive=emissive, unbounded=unbounded)
            if clamped:
                warnings.warn(f"{e.location}: spectrum of '{name}' is out of gamut; "
                              f"clamped to {rgb.tolist()} (as Mitsuba does)", stacklevel=2)
        else:
            rgb = _as_array(e.value, 3)
        if not np.all(np.isfinite(rgb)):
            self._fail(e, f"'{name}' must be finite, got {rgb.tolist()}")
        if e.kind == "rgb" and not (emissive or unbounded) and np.any((rgb < 0) | (rgb > 1)):
            self._fail(e, f"reflectance '{name}' = {rgb.tolist()} must lie in [0, 1]")
        return self._use(e, rgb)

    def get_texture(self, name: str, default=REQUIRED, *, emissive: bool | None = None,
                    unbounded: bool = False):
        """A texture plugin given as a child or ref, or a ConstantTexture made from an
        rgb / spectrum / float (see get_color). ``default``: a float, a 3-sequence, a
        texture, or None."""
        ConstantTexture = registry.wrapper("texture")
        e = self._node.entries.get(name)
        if e is not None and e.kind == "object":
            return self._use(e, self._instance(e, ("texture",)))
        if e is None:
            if default is REQUIRED:
                self.error(f"missing required parameter '{name}' (texture, rgb, spectrum or float)")
            if default is None or not isinstance(default, (int, float, list, tuple, np.ndarray)):
                return default
            if not self.mode.is_rgb:
                return self._modal_texture(name, None, default, emissive, unbounded)
            texture = ConstantTexture(self._default_color(name, default))
            texture.uniform = isinstance(default, (int, float))
            return texture
        if not self.mode.is_rgb:
            return self._modal_texture(name, e, default, emissive, unbounded)
        texture = ConstantTexture(self.get_color(name, REQUIRED, emissive=emissive, unbounded=unbounded))
        texture.uniform = e.kind in ("float", "integer")     # Mitsuba's uniform spectrum
        return texture

    def _modal_texture(self, name: str, e: Entry | None, default, emissive, unbounded):
        """A constant of a mode other than RGB, as pbr.textures.modal.constant builds it (an
        rgb checked by get_color first)."""
        constant = registry.wrapper("modal_texture")
        if emissive is None:
            emissive = self.category == "emitter"
        options = dict(emissive=emissive, unbounded=unbounded)
        if e is None:
            return constant(self.mode, "default", self._default_color(name, default)
                            if not isinstance(default, (int, float)) else default,
                            location=f"default of '{name}' in {self._node.element}", **options)
        if e.kind == "spectrum":
            return self._use(e, constant(self.mode, "spectrum", e.value,
                                         location=f"{e.location} in {self._node.element}", **options))
        rgb = self.get_color(name, REQUIRED, **options)
        kind = "rgb" if e.kind == "rgb" else "float"
        return constant(self.mode, kind, rgb, location=f"{e.location} in {self._node.element}", **options)

    def get_volume(self, name: str, default=REQUIRED, *, unbounded: bool = True):
        """A volume plugin given as a child or ref, as Mitsuba's Properties::get_volume:
        a texture child, an rgb / spectrum / float (see get_texture) or the default (a
        float or 3-sequence) is wrapped in a constvolume."""
        ConstVolume = registry.wrapper("volume")
        e = self._node.entries.get(name)
        if e is not None and e.kind == "object":
            obj = self._use(e, self._instance(e, ("volume", "texture")))
            if e.value.category == "volume":
                return obj
            return ConstVolume.of(obj, e.location)
        if e is None and default is REQUIRED:
            self.error(f"missing required parameter '{name}' (volume, texture, rgb, spectrum or float)")
        location = e.location if e is not None else f"default of '{name}' in {self._node.element}"
        if not self.mode.is_rgb and e is not None:
            # Mitsuba's get_volume: get_texture_impl(emitter=false, unbounded=false), so an rgb
            # is a bounded srgb (spectral; > 1 refused) or its luminance (mono, unchecked)
            unbounded = self.mode.is_mono and e.kind == "rgb"
        return ConstVolume.of(self.get_texture(name, default, unbounded=unbounded), location)

    # -- child objects ----------------------------------------------------------------------

    def get_object(self, name: str, category: str | None = None, default=REQUIRED):
        """The plugin object given as the named child (XML name=, dict key)."""
        e = self._entry(name, ("object",), default)
        if e is None:
            return default
        return self._use(e, self._instance(e, (category,) if category else None))

    def get_objects(self, category: str, *more: str) -> list:
        """Every child object of ``category`` (or of any of ``more``), named or not, in
        document order (XML: nested objects and <ref>s; dict: values that are plugin dicts
        or refs). An object with ``expand()`` (a ``merge``) is replaced by what that
        returns, as Mitsuba's parser replaces it."""
        wanted = _category_set((category, *more))
        out = []
        for e in self._node.entries.values():
            if e.kind == "object" and e.value.category in wanted:
                obj = self._use(e, self._instance(e, None))
                out.extend(obj.expand() if hasattr(obj, "expand") else [obj])
        return out

    # -- files ------------------------------------------------------------------------------

    def get_path(self, name: str) -> str:
        """The existing file a string parameter names (see Document.resolve)."""
        e = self._entry(name, ("string",), REQUIRED)
        path = self._node.document.resolve(e.value, self._node.scene_dir)
        if path is None:
            self._fail(e, f"file '{e.value}' not found (searched {self._node.document.search_list(self._node.scene_dir)})")
        if not os.path.isfile(path):
            self._fail(e, f"'{e.value}' is {path}, a folder, not a file")
        return self._use(e, path)

    # -- helpers ------------------------------------------------------------------------------

    def _entry(self, name: str, kinds: tuple[str, ...], default) -> Entry | None:
        e = self._node.entries.get(name)
        if e is None:
            if default is REQUIRED:
                self.error(f"missing required parameter '{name}' ({_wanted(kinds)})")
            return None
        if e.kind not in kinds:
            wanted = _wanted(kinds)
            got = KIND_NAMES[e.kind]
            if e.kind == "object":
                got = f"{e.value.category} '{e.value.plugin_type}'"
            self._fail(e, f"'{name}' has the wrong type: expected {wanted}, got {got}")
        return e

    def _get_vec3(self, name: str, default) -> np.ndarray:
        e = self._entry(name, ("vector",), default)
        if e is None:
            v = _as_array(default, 3)
            if v is None:
                raise ValueError(f"default of '{name}' must have 3 components, got {default!r}")
            return v
        v = np.array(e.value, dtype=np.float64)
        if not np.all(np.isfinite(v)):
            self._fail(e, f"'{name}' must be finite, got {v.tolist()}")
        return self._use(e, v)

    def _default_color(self, name: str, default) -> np.ndarray:
        v = _as_array(default, 3)
        if v is None:
            raise ValueError(f"default of '{name}' must be a float or 3 values, got {default!r}")
        return v

    def _instance(self, e: Entry, categories: tuple[str, ...] | None):
        node: SceneNode = e.value
        if categories and not any(same_category(node.category, c) for c in categories):
            self._fail(e, f"expected a {' or '.join(categories)}, got {node.category} '{node.plugin_type}'")
        return instantiate(node)

    def _fail(self, e: Entry, msg: str):
        raise SceneError(msg, f"{e.location} in {self._node.element}")

    @staticmethod
    def _use(e: Entry, value):
        e.queried = True
        return value

    def __repr__(self) -> str:
        return f"Properties({self.location}, {sorted(self._node.entries)})"


def _wanted(kinds: tuple[str, ...]) -> str:
    """The kinds a getter takes, as its messages name them."""
    return "rgb, spectrum or float" if "rgb" in kinds else " or ".join(KIND_NAMES[k] for k in kinds)


def instantiate(node: SceneNode):
    """The plugin object of ``node`` (built once). Unknown parameters are an error."""
    if node.instance is not None:
        return node.instance
    if node.building:
        raise SceneError("circular reference: the object needs itself", node.location)
    _check_mode(node)
    props = Properties(node)
    node.building = True
    try:
        obj = node.cls(props)
    except SceneError:
        raise
    except (ValueError, OSError, ArithmeticError) as e:   # bad input a plugin did not phrase itself
        raise SceneError(f"{type(e).__name__}: {e}", node.location) from e
    finally:
        node.building = False
    unused = props.unused()
    if unused:
        raise SceneError("; ".join(_describe_unused(node, name) for name in unused), node.location)
    node.instance = obj
    return obj


def _check_mode(node: SceneNode) -> None:
    """Refuse a plugin in a colour mode it does not declare (its class's ``modes``, default
    RGB only: pbr.core.spectrum.ALL_MODES where it supports every mode)."""
    mode = node.document.mode
    if mode is None or mode.is_rgb or node.cls is None:
        return
    if mode.name not in getattr(node.cls, "modes", ("rgb",)):
        raise SceneError(f"plugin '{node.plugin_type}' is not yet supported in "
                         f"{mode.name} mode (see docs/spectral.md for what the mode covers); "
                         f"load the scene with mode='rgb'", node.location)


def _describe_unused(node: SceneNode, name: str) -> str:
    e = node.entries[name]
    if e.kind == "object" and not e.named:
        return f"unused child {e.value.category} at {e.value.location}"
    return f"unknown parameter '{name}' (given at {e.location})"
