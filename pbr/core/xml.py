"""Mitsuba 3 XML scene files → SceneNode trees (see properties.py).

Follows Mitsuba's parser (src/core/parser.cpp): ``$name`` substitution in every
attribute, from the caller's parameters or earlier ``<default>``s; ``<include>`` of
files whose ``<scene>`` children join the including element; ``<path>`` resource
folders; ``id`` / ``<ref>`` (forward references allowed); ``<transform>`` blocks whose
operations compose in document order, each applied after the ones before. Each file's
``version`` is read as Mitsuba reads it, and objects declared in a file older than 2.0.0
get Mitsuba's upgrade of their parameter names (version.py).
"""
from __future__ import annotations

import os
import re
from xml.parsers import expat

import numpy as np

from .. import registry
from ..errors import SceneError
from .spectrum import Spectrum, read_spd
from .spectrum import parse as parse_spectrum
from .properties import MAX_DEPTH, Document, Entry, SceneNode, resolve_references, same_category
from .transform import Transform
from .version import V2, Version, parse_version, upgrade_from_v1

MAX_INCLUDE_DEPTH = 15           # as Mitsuba's ParserConfig
MAX_NESTING = 2 * MAX_DEPTH      # XML elements: objects, and the properties inside them
_PROPERTY_TAGS = ("float", "integer", "boolean", "string", "point", "vector", "rgb", "spectrum",
                  "transform")
_OTHER_TAGS = ("ref", "include", "default", "path", "alias")
_TRANSFORM_OPS = ("translate", "rotate", "scale", "matrix", "lookat")
_PARAM = re.compile(r"\\\$|\$([A-Za-z0-9_]*)")


class Element:
    """An XML element with where it starts: line, column (of the tag name, 1-based, as
    Mitsuba counts), and the chain of <include>s that brought its file in ('main.xml:2:3'
    of the <include>, itself with its own chain)."""
    __slots__ = ("tag", "attrs", "line", "file", "children", "col", "chain")

    def __init__(self, tag: str, attrs: dict[str, str], line: int, file: str,
                 children: list["Element"] | None = None, col: int = 0, chain: str = ""):
        self.tag, self.attrs, self.line, self.file = tag, attrs, line, file
        self.children = [] if children is None else children
        self.col, self.chain = col, chain

    def __repr__(self) -> str:
        return f"Element({self.describe()} at {self.where})"

    @property
    def where(self) -> str:
        return _where(self.file, self.line, self.col, self.chain)

    def describe(self) -> str:
        """'<float name="radius" value="-1">' (long values shortened)."""
        parts = [self.tag]
        for k, v in self.attrs.items():
            v = v if len(v) <= 60 else v[:57] + "..."
            parts.append(f'{k}="{v}"')
        return "<" + " ".join(parts) + ">"

    @property
    def location(self) -> str:
        return f"{self.where}: {self.describe()}"


def parse_xml(path: str, chain: str = "") -> Element:
    """The element tree of an XML file (see parse_bytes); ``chain``: where it is included."""
    if not os.path.isfile(path):
        raise SceneError("scene file not found", path)
    with open(path, "rb") as f:
        return parse_bytes(f.read(), path, chain)


class _StrayText(Exception):
    """Text before the root element, at byte ``start``; ``error``: the SceneError to
    raise if it is not text after all."""

    def __init__(self, start: int, error: SceneError):
        super().__init__(start)
        self.start, self.error = start, error


def parse_bytes(data: bytes, name: str, chain: str = "") -> Element:
    """The element tree of an XML document; malformed XML raises SceneError with its line.

    Lenient where Mitsuba's pugixml is: text before the root element is ignored (blanked
    out, keeping the line numbers, and parsed again), and so is everything after the root
    element's end, a second root included. Entity declarations are refused (pugixml
    ignores the DTD, so a scene cannot use them; refusing them also rules out entity
    expansion bombs and external entities), and so are elements nested deeper than
    MAX_NESTING.
    """
    while True:
        try:
            return _expat_parse(data, name, chain)
        except _StrayText as stray:
            blanked = _blank(data, stray.start)
            if blanked == data:
                raise stray.error from None
            data = blanked


def _blank(data: bytes, start: int) -> bytes:
    """``data`` with the stray run at ``start`` (text up to the next '<', or a misplaced
    '<?xml ...?>') replaced by spaces; newlines kept."""
    if data.startswith(b"<?xml", start):
        end = data.find(b"?>", start)
        end = len(data) if end < 0 else end + 2
    else:
        end = data.find(b"<", start + 1)
        end = len(data) if end < 0 else end
    run = re.sub(rb"[^\n]", b" ", data[start:end])
    return data[:start] + run + data[end:]


def _expat_parse(data: bytes, name: str, chain: str) -> Element:
    root: list[Element] = []
    stack: list[Element] = []
    p = expat.ParserCreate()

    def here() -> str:
        return _where(name, p.CurrentLineNumber, p.CurrentColumnNumber + 1, chain)

    def start(tag, attrs):
        if len(stack) >= MAX_NESTING:
            raise SceneError(f"elements nested more than {MAX_NESTING} levels deep", here())
        # expat's column is the 0-based one of '<'; Mitsuba gives the tag name's, 1-based
        el = Element(tag, attrs, p.CurrentLineNumber, name, col=p.CurrentColumnNumber + 2,
                     chain=chain)
        (stack[-1].children if stack else root).append(el)
        stack.append(el)

    def entity(entity_name, is_parameter_entity, *_):
        raise SceneError(f"entity declarations are not supported (<!ENTITY {'% ' * is_parameter_entity}"
                         f"{entity_name} ...>)", here())

    p.StartElementHandler = start
    p.EntityDeclHandler = entity
    p.EndElementHandler = lambda tag: stack.pop()
    try:
        p.Parse(data, True)
    except expat.ExpatError as e:
        if root and not stack:                 # after the root element: ignored, as pugixml
            return root[0]
        error = SceneError(f"malformed XML: {expat.errors.messages[e.code]}",
                           _where(name, e.lineno, e.offset + 1, chain))
        at = p.ErrorByteIndex
        if not root and 0 <= at < len(data) and (data[at:at + 1] != b"<" or data.startswith(b"<?xml", at)):
            raise _StrayText(at, error) from None
        raise error from None
    except (LookupError, UnicodeError) as e:    # an encoding="..." Python has no codec for
        raise SceneError(f"malformed XML: {e}", here()) from None
    return root[0]


def _where(file: str, line: int, col: int, chain: str) -> str:
    """'inc.xml:4:3 (included from main.xml:2:3)'."""
    where = f"{file}:{line}:{col}"
    return f"{where} (included from {chain})" if chain else where


#: The name a scene given as a string goes by in messages; its folder is the working one.
STRING_SOURCE = "<string>"


def read_file(path: str, params: dict[str, str] | None = None) -> SceneNode:
    """The root SceneNode of a scene file, all references resolved."""
    reader = _Reader(path, params or {})
    return _finish(reader, reader.read_root(reader.open_file(path)))


def read_string(text: str, params: dict[str, str] | None = None) -> SceneNode:
    """The root SceneNode of a scene given as XML text (Mitsuba's ``load_string``);
    relative file names are looked up from the working folder."""
    reader = _Reader(STRING_SOURCE, params or {})
    return _finish(reader, reader.read_root(reader.open_bytes(text.encode("utf-8"), STRING_SOURCE)))


def _finish(reader: "_Reader", root: SceneNode) -> SceneNode:
    for node, version in reader.node_versions:
        if version < V2:
            upgrade_from_v1(node)
    unused = [k for k in reader.caller_params if k not in reader.used_params]
    if unused:
        raise SceneError(f"parameter(s) {', '.join(unused)} given but never used as $name", reader.doc.source)
    resolve_references(reader.doc)
    return root


def _tokens(text: str) -> list[str]:
    """Mitsuba's tokenizer: split at spaces and commas."""
    return text.replace(",", " ").split()


class _Reader:
    def __init__(self, path: str, params: dict[str, str]):
        self.caller_params = dict(params)
        self.defaults: dict[str, str] = {}
        self.used_params: set[str] = set()
        self.depths: dict[str, int] = {}       # include depth of each file read
        self.versions: dict[str, Version] = {}  # scene-format version of each file read
        self.node_versions: list[tuple[SceneNode, Version]] = []
        self.folders: dict[str, str] = {}       # file -> its absolute folder
        self.doc = Document(source=path, root_dir=os.path.dirname(os.path.abspath(path)))

    # -- files -----------------------------------------------------------------------------

    def read_root(self, el: Element) -> SceneNode:
        node = self._object(el, parent=None, file_root=True)
        node.is_root = True
        return node

    def open_file(self, path: str, depth: int = 0, chain: str = "") -> Element:
        if depth >= MAX_INCLUDE_DEPTH:
            raise SceneError(f"includes nested deeper than {MAX_INCLUDE_DEPTH} levels (including '{path}')",
                             chain or path)
        return self._opened(parse_xml(path, chain))

    def open_bytes(self, data: bytes, name: str) -> Element:
        return self._opened(parse_bytes(data, name))

    def _opened(self, el: Element) -> Element:
        self.versions[el.file] = _file_version(el)    # read before $name substitution, as Mitsuba
        self._substitute(el)
        return el

    def _folder_of(self, file: str) -> str:
        """The absolute folder of a file read (once per file: os.path.abspath asks the
        system for the working folder)."""
        folder = self.folders.get(file)
        if folder is None:
            folder = self.folders[file] = os.path.dirname(os.path.abspath(file))
        return folder

    # -- parameters --------------------------------------------------------------------------

    def _substitute(self, el: Element) -> None:
        """Replace $name in every attribute ('\\$' is a literal '$')."""
        for key, value in el.attrs.items():
            if "$" in value:
                el.attrs[key] = _PARAM.sub(lambda m: self._param(m, el), value)

    def _param(self, m: re.Match, el: Element) -> str:
        if m.group(0) == "\\$":
            return "$"
        word = m.group(1)
        # Mitsuba replaces the longest known name at '$', whatever follows it.
        for name in sorted((*self.caller_params, *self.defaults), key=len, reverse=True):
            if word.startswith(name) and name:
                self.used_params.add(name)
                value = self.caller_params.get(name, self.defaults.get(name))
                return value + word[len(name):]
        raise SceneError(f"undefined parameter ${word}: give it to load_file or declare "
                         f"<default name=\"{word}\" value=\"...\"/>", el.location)

    # -- elements ------------------------------------------------------------------------------

    def _element(self, el: Element, parent: SceneNode, top: bool, counter: list[int]) -> None:
        """One child of ``parent``; ``top``: a child of a file's root element."""
        self._substitute(el)
        tag = el.tag
        if tag in registry.CATEGORIES and (tag != "spectrum" or "type" in el.attrs):
            self._object(el, parent, counter=counter)
        elif tag in _PROPERTY_TAGS:
            self._property(el, parent)
        elif tag == "ref":
            _check_attrs(el, required=("id",), optional=("name",))
            name = el.attrs.get("name") or _arg_name(counter)
            parent.add(name, Entry("ref", el.attrs["id"], el, named="name" in el.attrs))
            _no_children(el)
        elif tag == "include":
            self._include(el, parent, counter)
        elif tag == "default":
            _check_attrs(el, required=("name", "value"))
            name = el.attrs["name"]
            if not name:
                raise SceneError("<default> needs a non-empty name", el.location)
            self.defaults.setdefault(name, el.attrs["value"])
            _no_children(el)
        elif tag == "path":
            _check_attrs(el, required=("value",))
            if not top:
                raise SceneError("<path> must be a direct child of the scene", el.location)
            self.doc.add_search_path(self._folder(el))
        elif tag == "alias":
            _check_attrs(el, required=("id", "as"))
            src, dst = el.attrs["id"], el.attrs["as"]
            if dst in self.doc.ids:
                raise SceneError(f"alias id '{dst}' already exists", el.location)
            if src not in self.doc.ids:
                raise SceneError(f"alias source id '{src}' not found", el.location)
            self.doc.ids[dst] = self.doc.ids[src]
        elif tag in _TRANSFORM_OPS:
            raise SceneError(f"<{tag}> can only appear inside a <transform>", el.location)
        else:
            known = [*registry.CATEGORIES, *_PROPERTY_TAGS, *_OTHER_TAGS]
            import difflib  # lazy: only messages use it
            close = difflib.get_close_matches(tag, known, n=3)
            hint = f"; did you mean {', '.join(f'<{c}>' for c in close)}?" if close else ""
            raise SceneError(f"unknown element <{tag}>{hint}", el.location)

    def _object(self, el: Element, parent: SceneNode | None, *, file_root: bool = False,
                counter: list[int] | None = None, name: str | None = None) -> SceneNode:
        tag = el.tag
        optional = ["id", "name"] + (["version"] if file_root else [])
        if tag == "scene":
            optional.append("type")
            _check_attrs(el, optional=optional)
        else:
            _check_attrs(el, required=("type",), optional=optional)
        plugin_type = el.attrs.get("type", "scene")
        category, cls = _lookup_plugin(plugin_type, tag, el.location)
        short = _short(el)
        node = SceneNode(category=category, plugin_type=plugin_type, cls=cls,
                         element=short, location=f"{el.where}: {short}",
                         document=self.doc, id=el.attrs.get("id"), scene_dir=self._folder_of(el.file))
        if node.id is not None:
            if node.id in self.doc.ids:
                raise SceneError(f"duplicate id '{node.id}' (first at {self.doc.ids[node.id].location})",
                                 el.location)
            self.doc.ids[node.id] = node
        self.doc.nodes.append(node)
        self.node_versions.append((node, self.versions[el.file]))
        if parent is not None:
            name = name or el.attrs.get("name")
            parent.add(name or _arg_name(counter), Entry("object", node, node.location, named=bool(name)))
        child_counter = [0]
        for child in el.children:
            self._element(child, node, top=file_root, counter=child_counter)
        return node

    def _folder(self, el: Element) -> str:
        """The folder a <path> names: as Mitsuba, relative to its file's folder, else
        looked up on the search path (the <path>s before it, the scene's folder)."""
        value = el.attrs["value"]
        here = os.path.dirname(el.file)
        folder = os.path.join(here, os.path.expanduser(value))
        if not os.path.isdir(folder):
            folder = self.doc.resolve(value, here)
        if folder is None or not os.path.isdir(folder):
            raise SceneError(f"folder '{value}' not found (searched {self.doc.search_list(here)})",
                             el.location)
        return os.path.normpath(folder)

    def _include(self, el: Element, parent: SceneNode, counter: list[int]) -> None:
        _check_attrs(el, required=("filename",), optional=("name",))
        _no_children(el)
        path = self.doc.resolve(el.attrs["filename"], os.path.dirname(el.file), base_first=True)
        if path is None or not os.path.isfile(path):
            raise SceneError(f"included file '{el.attrs['filename']}' not found", el.location)
        depth = self.depths.get(el.file, 0) + 1
        root = self.open_file(path, depth, chain=el.where)
        self.depths[path] = depth
        # As Mitsuba's parser, which gives an included file a copy of the file resolver: its
        # <path>s serve the lookups made while it is read (includes, spectrum files), and
        # are gone afterwards.
        search_paths = list(self.doc.search_paths)
        if root.tag == "scene":                # its children join the including element
            _check_attrs(root, optional=("version",))
            for child in root.children:
                self._element(child, parent, top=True, counter=counter)
        else:
            self._object(root, parent, file_root=True, counter=counter, name=el.attrs.get("name"))
        self.doc.search_paths[:] = search_paths

    # -- properties ------------------------------------------------------------------------------

    def _property(self, el: Element, parent: SceneNode) -> None:
        tag, a = el.tag, el.attrs
        if tag == "transform":
            _check_attrs(el, required=("name",))
            kind, value = "transform", self._transform(el)
        else:
            _no_children(el)
            if tag in ("float", "integer", "boolean", "string"):
                _check_attrs(el, required=("name", "value"))
            if tag == "float":
                kind, value = "float", _float(a["value"], el)
            elif tag == "integer":
                kind, value = "integer", _int(a["value"], el)
            elif tag == "boolean":
                if a["value"].lower() not in ("true", "false"):
                    raise SceneError(f"boolean value must be \"true\" or \"false\", got \"{a['value']}\"",
                                     el.location)
                kind, value = "boolean", a["value"].lower() == "true"
            elif tag == "string":
                kind, value = "string", a["value"]
            elif tag in ("point", "vector"):
                _check_attrs(el, required=("name",), optional=("value", "x", "y", "z"))
                if "value" not in a and not all(k in a for k in "xyz"):
                    raise SceneError(f"<{tag}> needs value=\"x y z\" or all of x, y, z", el.location)
                kind, value = "vector", _xyz(el, 0.0)
            elif tag == "rgb":
                _check_attrs(el, required=("name", "value"))
                kind, value = "rgb", _floats(a["value"], el, (1, 3))
                value = np.repeat(value, 3) if value.size == 1 else value
            else:  # spectrum
                _check_attrs(el, required=("name",), optional=("value", "filename"))
                kind, value = "spectrum", self._spectrum(el)
        parent.add(a["name"], Entry(kind, value, el))

    def _spectrum(self, el: Element) -> Spectrum:
        a = el.attrs
        if ("value" in a) == ("filename" in a):
            raise SceneError("<spectrum> needs either value= or filename= (not both)", el.location)
        folder = os.path.dirname(el.file)
        path = None
        if "filename" in a:
            path = self.doc.resolve(a["filename"], folder)
            if path is None or not os.path.isfile(path):
                raise SceneError(f"spectrum file '{a['filename']}' not found (searched "
                                 f"{self.doc.search_list(folder)} and Mitsuba's package folder)", el.location)
        try:
            return read_spd(path) if path else parse_spectrum(a["value"])
        except (ValueError, OSError) as e:
            raise SceneError(str(e), el.location) from None

    def _transform(self, el: Element) -> Transform:
        t = Transform()
        for op in el.children:
            self._substitute(op)
            _no_children(op)
            try:
                t = self._transform_op(op) @ t     # later operations apply after earlier ones
            except SceneError:
                raise
            except ValueError as e:
                raise SceneError(str(e), op.location) from None
        return t

    @staticmethod
    def _transform_op(op: Element) -> Transform:
        a = op.attrs
        if op.tag == "translate":
            _check_attrs(op, optional=("value", "x", "y", "z"))
            return Transform.translate(_xyz(op, 0.0))
        if op.tag == "scale":
            _check_attrs(op, optional=("value", "x", "y", "z"))
            return Transform.scale(_xyz(op, 1.0))
        if op.tag == "rotate":
            _check_attrs(op, required=("angle",), optional=("value", "x", "y", "z"))
            return Transform.rotate(_xyz(op, 0.0), _float(a["angle"], op))
        if op.tag == "matrix":
            _check_attrs(op, required=("value",))
            v = _floats(a["value"], op, (16, 9))
            m = np.eye(4)
            if v.size == 16:
                m[:] = v.reshape(4, 4)
            else:
                m[:3, :3] = v.reshape(3, 3)
            return Transform.from_matrix(m)
        if op.tag == "lookat":
            _check_attrs(op, required=("origin", "target"), optional=("up",))
            up = _floats(a["up"], op, (3,)) if a.get("up", "").strip() else None
            return Transform.lookat(_floats(a["origin"], op, (3,)), _floats(a["target"], op, (3,)), up)
        raise SceneError(f"<{op.tag}> cannot appear inside <transform> (expected one of "
                         f"{', '.join(f'<{t}>' for t in _TRANSFORM_OPS)})", op.location)


# -- helpers ------------------------------------------------------------------------------------

def _file_version(root: Element) -> Version:
    """The version attribute of a file's root element (see version.py)."""
    text = root.attrs.get("version")
    if text is None:
        raise SceneError(f"missing version attribute in root element <{root.tag}> (write "
                         f"version=\"3.0.0\")", root.location)
    try:
        return parse_version(text)
    except ValueError as e:
        raise SceneError(f"invalid version number \"{text}\": {e} (e.g. version=\"3.0.0\")",
                         root.location) from None


def _lookup_plugin(plugin_type: str, tag: str, location: str) -> tuple[str, type]:
    found = registry.lookup(plugin_type)
    if found is None:
        pool = registry.names(tag) + (registry.names("texture") if tag == "spectrum" else [])
        import difflib  # lazy: only messages use it
        close = difflib.get_close_matches(plugin_type, pool or registry.names(), n=3, cutoff=0.5)
        hint = (f"; did you mean {', '.join(repr(c) for c in close)}?" if close else
                f"; known {tag} plugins: {', '.join(pool) or 'none'}")
        raise SceneError(f"unknown {tag} plugin type '{plugin_type}'{hint}", location)
    category, cls = found
    if not same_category(category, tag):
        raise SceneError(f"'{plugin_type}' is a {category} plugin, not a {tag}", location)
    return category, cls


def _short(el: Element) -> str:
    """'<bsdf type="diffuse" id="red">': the attributes that identify an object."""
    parts = [el.tag] + [f'{k}="{el.attrs[k]}"' for k in ("type", "id", "name") if k in el.attrs]
    return "<" + " ".join(parts) + ">"


def _arg_name(counter: list[int]) -> str:
    """Name of an unnamed child, as Mitsuba's parser makes them ('_arg_0', ...)."""
    name = f"_arg_{counter[0]}"
    counter[0] += 1
    return name


def _check_attrs(el: Element, required=(), optional=()) -> None:
    for k in el.attrs:
        if k not in required and k not in optional:
            allowed = ", ".join([*required, *optional]) or "none"
            raise SceneError(f"unexpected attribute '{k}' in <{el.tag}> (allowed: {allowed})", el.location)
    for k in required:
        if k not in el.attrs:
            raise SceneError(f"<{el.tag}> needs the attribute '{k}'", el.location)


def _no_children(el: Element) -> None:
    if el.children:
        raise SceneError(f"<{el.children[0].tag}> cannot appear inside <{el.tag}>",
                         el.children[0].location)


def _float(text: str, el: Element) -> float:
    try:
        if "_" in text:
            raise ValueError
        return float(text)
    except ValueError:
        raise SceneError(f"could not parse floating point value \"{text}\"", el.location) from None


def _int(text: str, el: Element) -> int:
    try:
        if "_" in text:
            raise ValueError
        return int(text.strip())
    except ValueError:
        raise SceneError(f"could not parse integer value \"{text}\"", el.location) from None


def _floats(text: str, el: Element, sizes: tuple[int, ...]) -> np.ndarray:
    tokens = _tokens(text)
    if len(tokens) not in sizes:
        raise SceneError(f"expected {' or '.join(map(str, sizes))} numbers, got {len(tokens)} in \"{text}\"",
                         el.location)
    return np.array([_float(t, el) for t in tokens])


def _xyz(el: Element, fill: float) -> np.ndarray:
    """x/y/z attributes (missing ones = ``fill``), or value="v" / value="x y z"."""
    a = el.attrs
    if "value" in a:
        if any(k in a for k in "xyz"):
            raise SceneError("cannot mix value= with x/y/z attributes", el.location)
        v = _floats(a["value"], el, (1, 3))
        return np.repeat(v, 3) if v.size == 1 else v
    return np.array([_float(a[k], el) if k in a else fill for k in "xyz"])
