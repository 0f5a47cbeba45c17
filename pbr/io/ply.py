"""Stanford PLY meshes: read_ply (ascii, binary little/big endian) and write_ply.

Semantics follow Mitsuba's `ply` shape: vertex properties x y z, optional nx ny nz
(normalized on load; zero or non-finite ones are kept as (0, 0, 0), for which the shape
uses the face normal, with one warning naming the file and the count) and texture coordinates named u v, texture_u texture_v or s t
(in that order of preference, not flipped). Faces come from the `vertex_index` or
`vertex_indices` list of the `face` element; unlike Mitsuba, polygons of any size are
accepted and fan-triangulated. Other elements and list properties are read past and ignored.

Other scalar properties become mesh attributes (MeshData.attributes) by Mitsuba's rules
(its ply.h `find_other_fields`), `vertex_...` from the vertex element and `face_...`
from the face element (a polygon's value goes to each of its triangles):
- r, g, b [, a] or red, green, blue [, alpha] -> `<element>_color` (3 or 4 components);
- consecutive properties `<prefix>_<c>` whose one-character suffixes run through
  x y z w, r g b a, 0 1 2 3 or 1 2 3 4 from the start -> `<element>_<prefix>`, with
  `_color` appended for the r g b a scheme; only groups of 1 or 3 are kept. Other
  properties (no `_`, longer suffixes, broken sequences, a prefix seen before) are
  ignored, as Mitsuba ignores them (with a warning).
Values are float32: float properties as they are; integer properties as Mitsuba 3.9.1
converts them, v / max(type) followed by sRGB decoding, except `uchar`, which Mitsuba
passes through unscaled (its normalisation test `type >= Int8` excludes UInt8, whose
enum value is smaller). A uchar colour in 0..255 therefore needs a texture `scale` of
1/255 in both renderers.

Bodies are decoded with numpy in bulk: a binary element whose lists all have the same
length (the usual triangle mesh) is one structured-dtype view of the file.
"""
from __future__ import annotations

import os
import struct
from dataclasses import dataclass

import numpy as np

from .files import atomic_output, scene_error
from ..color import from_srgb
from .meshdata import MeshData, fan_triangulate, unit_normals, warn_zero_normals

# PLY scalar type names (old and new spellings) -> numpy type codes
_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
          "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
          "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
          "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}

_UV_NAMES = (("u", "v"), ("texture_u", "texture_v"), ("s", "t"))
_VERTEX_ATTRIBUTES = {"x", "y", "z", "nx", "ny", "nz"} | {n for uv in _UV_NAMES for n in uv}
_FORMATS = {"ascii": None, "binary_little_endian": "<", "binary_big_endian": ">"}
_COLOR_NAMES = (("r", "g", "b", "a"), ("red", "green", "blue", "alpha"))
_SUFFIXES = ("xyzw", "rgba", "0123", "1234")      # component suffixes of a group, by scheme


@dataclass
class _Property:
    name: str
    type: str                  # numpy type code of the value(s)
    count_type: str | None     # numpy type code of the list length; None for a scalar


@dataclass
class _Element:
    name: str
    count: int
    properties: list[_Property]


@dataclass
class _List:
    """A list property of all records: their lists back to back in `values`, lengths in `sizes`."""
    sizes: np.ndarray
    values: np.ndarray


def _read(path):
    """(file name, header elements, {element: {property: values}}) of a PLY file."""
    name = os.fspath(path)
    try:
        with open(name, "rb") as f:
            data = f.read()
    except OSError as e:
        raise scene_error(name, f"cannot read PLY file: {e.strerror}") from None
    order, elements, body_start = _parse_header(name, data)
    if order is None:
        return name, elements, _read_ascii(name, data, body_start, elements)
    return name, elements, _read_binary(name, data, body_start, elements, order)


def read_ply(path) -> MeshData:
    """Load a PLY file as a triangle mesh (see the module docstring for the conventions)."""
    name, _, records = _read(path)
    return _to_mesh(name, records)


def read_ply_elements(path) -> list[tuple[str, list[tuple[str, str]], dict]]:
    """A PLY file's elements as stored, in file order: (element name, [(property name, numpy
    type code)] in header order, {property name: values}); list properties' values are
    ``_List``s. For formats that are not meshes (e.g. ellipsoids, pbr.shapes.ellipsoid_data)."""
    _, elements, records = _read(path)
    return [(el.name, [(p.name, p.type) for p in el.properties], records.get(el.name, {}))
            for el in elements]


def _parse_header(name: str, data: bytes):
    """Returns (byte order '<'/'>', or None for ascii; elements; offset of the body)."""
    if not data.startswith((b"ply\n", b"ply\r\n")):
        raise scene_error(name, "not a PLY file (it does not start with 'ply')")
    end = data.find(b"\nend_header") + 1
    if end == 0:
        raise scene_error(name, "PLY header has no 'end_header' line (truncated?)")
    body_start = data.index(b"\n", end) + 1 if b"\n" in data[end:] else len(data)
    fmt, elements = "", []
    for lineno, line in enumerate(data[:end].decode("latin-1").splitlines()[1:], 2):
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        where = f"{name}: header line {lineno} {line.strip()!r}"
        if words[0] == "format":
            if len(words) != 3 or words[1] not in _FORMATS:
                raise scene_error(where, f"unknown format, expected one of {', '.join(_FORMATS)}")
            fmt = words[1]
        elif words[0] == "element":
            if len(words) != 3 or not words[2].isdigit():
                raise scene_error(where, "expected 'element <name> <count>'")
            elements.append(_Element(words[1], int(words[2]), []))
        elif words[0] == "property":
            if not elements:
                raise scene_error(where, "property before any element")
            if len(words) == 3 and words[1] in _TYPES:
                prop = _Property(words[2], _TYPES[words[1]], None)
            elif len(words) == 5 and words[1] == "list" and words[2] in _TYPES and words[3] in _TYPES:
                if _TYPES[words[2]][0] == "f":
                    raise scene_error(where, "a list length must have an integer type")
                prop = _Property(words[4], _TYPES[words[3]], _TYPES[words[2]])
            else:
                raise scene_error(where, "expected 'property <type> <name>' or 'property list <count type> "
                                         f"<type> <name>', types: {', '.join(_TYPES)}")
            if any(q.name == prop.name for q in elements[-1].properties):
                raise scene_error(where, f"element {elements[-1].name!r} already has a property {prop.name!r}")
            elements[-1].properties.append(prop)
        else:
            raise scene_error(where, f"unknown header keyword {words[0]!r}")
    if not fmt:
        raise scene_error(name, "PLY header has no 'format' line")
    return _FORMATS[fmt], elements, body_start


# ---------------------------------------------------------------------------- binary

def _read_binary(name: str, data: bytes, offset: int, elements: list[_Element], order: str):
    """Decode every element: {element: {property: array or _List}}."""
    records = {}
    for el in elements:
        records[el.name], offset = _read_binary_element(name, data, offset, el, order)
    if offset != len(data):
        raise scene_error(name, f"{len(data) - offset} bytes of trailing content after the last element")
    return records


def _read_binary_element(name, data, offset, el: _Element, order):
    # Every record takes at least its scalars and list lengths: a count the rest of the
    # file cannot hold is refused before anything is allocated for it.
    smallest = sum(np.dtype(p.count_type or p.type).itemsize for p in el.properties)
    if smallest == 0:                      # no properties: records of zero bytes
        return {}, offset
    if el.count > (len(data) - offset) // smallest:
        raise scene_error(name, f"file ends inside {el.name} {(len(data) - offset) // smallest} "
                                f"of {el.count} (truncated, or a wrong count in the header?)")
    # Fast path: lists as long as in the first record, everywhere. One structured view.
    sizes = _first_record_list_sizes(data, offset, el, order)
    if sizes is not None:
        fields = []
        for p in el.properties:
            if p.count_type is None:
                fields.append((p.name, order + p.type))
            else:
                fields.append((p.name + ".count", order + p.count_type))
                fields.append((p.name, order + p.type, (sizes[p.name],)))
        dtype = np.dtype(fields)
        if not sizes and offset + el.count * dtype.itemsize > len(data):
            raise scene_error(name, f"file ends inside {el.name} {(len(data) - offset) // dtype.itemsize} "
                                    f"of {el.count} (truncated?)")
        if offset + el.count * dtype.itemsize <= len(data):
            rec = np.frombuffer(data, dtype=dtype, count=el.count, offset=offset)
            lists = [p for p in el.properties if p.count_type is not None]
            if all((rec[p.name + ".count"] == sizes[p.name]).all() for p in lists):
                out = {p.name: rec[p.name] if p.count_type is None else
                       _List(np.full(el.count, sizes[p.name], np.int64), rec[p.name].reshape(-1))
                       for p in el.properties}
                return out, offset + el.count * dtype.itemsize
    # General path: lists of varying length, walked record by record.
    return _read_binary_records(name, data, offset, el, order)


def _first_record_list_sizes(data, offset, el, order) -> dict[str, int] | None:
    """Lengths of the first record's lists (empty dict without lists); None if unreadable."""
    sizes = {}
    if el.count == 0:
        return {p.name: 0 for p in el.properties if p.count_type is not None}
    for p in el.properties:
        if p.count_type is not None:
            ct = np.dtype(order + p.count_type)
            if offset + ct.itemsize > len(data):
                return None
            sizes[p.name] = int(np.frombuffer(data, ct, 1, offset)[0])
            offset += ct.itemsize + sizes[p.name] * np.dtype(p.type).itemsize
        else:
            offset += np.dtype(p.type).itemsize
        if sizes.get(p.name, 0) < 0 or offset > len(data):   # a negative or too long first list
            return None
    return sizes


def _read_binary_records(name, data, offset, el: _Element, order):
    codes = {"i1": "b", "u1": "B", "i2": "h", "u2": "H", "i4": "i", "u4": "I", "f4": "f", "f8": "d"}
    values = {p.name: [] for p in el.properties}
    sizes = {p.name: np.empty(el.count, np.int64) for p in el.properties if p.count_type is not None}
    i = 0
    try:
        for i in range(el.count):
            for p in el.properties:
                if p.count_type is None:
                    fmt = order + codes[p.type]
                    values[p.name].append(struct.unpack_from(fmt, data, offset)[0])
                else:
                    fmt = order + codes[p.count_type]
                    n = struct.unpack_from(fmt, data, offset)[0]
                    if n < 0:
                        raise scene_error(name, f"{el.name} {i} has a list {p.name!r} of length {n}")
                    offset += struct.calcsize(fmt)
                    fmt = f"{order}{n}{codes[p.type]}"
                    values[p.name].extend(struct.unpack_from(fmt, data, offset))
                    sizes[p.name][i] = n
                offset += struct.calcsize(fmt)
    except struct.error:
        raise scene_error(name, f"file ends inside {el.name} {i} of {el.count} (truncated?)") from None
    out = {}
    for p in el.properties:
        v = np.array(values[p.name], dtype=p.type)
        out[p.name] = v if p.count_type is None else _List(sizes[p.name], v)
    return out, offset


# ----------------------------------------------------------------------------- ascii

def _read_ascii(name: str, data: bytes, offset: int, elements: list[_Element]):
    """Decode every element, one record per line: {element: {property: array or _List}}."""
    header_lines = data[:offset].count(b"\n")
    lines = data[offset:].decode("latin-1").splitlines()
    records, pos = {}, 0
    for el in elements:
        block = lines[pos:pos + el.count]
        if len(block) < el.count:
            raise scene_error(name, f"file ends at {el.name} {len(block)} of {el.count} (truncated?)")
        records[el.name] = _read_ascii_element(name, block, el, header_lines + pos + 1)
        pos += el.count
    for i, line in enumerate(lines[pos:], header_lines + pos + 1):
        if line.strip():
            raise scene_error(f"{name}:{i}", f"trailing content after the last element: {line.strip()[:40]!r}")
    return records


def _read_ascii_element(name, block: list[str], el: _Element, first_line: int):
    """Parse `block` (one line per record); `first_line` is the file line number of block[0]."""
    if el.count == 0:
        return {p.name: np.zeros(0, p.type) if p.count_type is None else
                _List(np.zeros(0, np.int64), np.zeros(0, p.type)) for p in el.properties}
    # Fast path: every line laid out like the first. One parse of all numbers.
    layout, width = _ascii_layout(block[0].split(), el)
    if layout is not None:
        try:
            numbers = np.fromstring(" ".join(block), dtype=np.float64, sep=" ")
        except ValueError:
            numbers = None
        if numbers is not None and len(numbers) == width * el.count:
            table = numbers.reshape(el.count, width)
            if all((table[:, start - 1] == stop - start).all() for p, start, stop in layout if p.count_type):
                return {p.name: _cast(name, table[:, start], p, el, first_line) if p.count_type is None else
                        _List(np.full(el.count, stop - start, np.int64),
                              _cast(name, table[:, start:stop].reshape(-1), p, el, first_line))
                        for p, start, stop in layout}
    # General path: line by line, with the line number in any error.
    values = {p.name: [] for p in el.properties}
    sizes = {p.name: np.empty(el.count, np.int64) for p in el.properties if p.count_type is not None}
    for i, line in enumerate(block):
        words = line.split()
        layout, width = _ascii_layout(words, el)
        if layout is None or width != len(words):
            expected = ", ".join(p.name for p in el.properties)
            raise scene_error(f"{name}:{first_line + i}",
                              f"{el.name} {i} does not match the header's properties ({expected}): {line.strip()!r}")
        try:
            numbers = np.array(words, dtype=np.float64)
        except ValueError:
            raise scene_error(f"{name}:{first_line + i}",
                              f"{el.name} {i} is not all numbers: {line.strip()!r}") from None
        for p, start, stop in layout:
            values[p.name].append(numbers[start:stop])
            if p.count_type is not None:
                sizes[p.name][i] = stop - start
    return {p.name: _cast(name, np.concatenate(values[p.name]), p, el, first_line) if p.count_type is None else
            _List(sizes[p.name], _cast(name, np.concatenate(values[p.name]), p, el, first_line))
            for p in el.properties}


def _ascii_layout(words: list[str], el: _Element):
    """([(property, first column, end column)], columns used) for a line of `words`;
    (None, 0) if the line is too short for its list lengths."""
    layout, col = [], 0
    for p in el.properties:
        if p.count_type is None:
            layout.append((p, col, col + 1))
            col += 1
        else:
            if col >= len(words) or not words[col].isdigit():
                return None, 0
            n = int(words[col])
            layout.append((p, col + 1, col + 1 + n))
            col += 1 + n
    return (layout, col) if col <= len(words) else (None, 0)


def _cast(name, values: np.ndarray, p: _Property, el: _Element, first_line: int) -> np.ndarray:
    """Numbers parsed as float64 -> the property's type; integers must be whole and in range."""
    if p.type[0] == "f":
        return values.astype(p.type)
    info = np.iinfo(p.type)
    bad = (values != np.round(values)) | (values < info.min) | (values > info.max)
    if bad.any():
        raise scene_error(name, f"{el.name} property {p.name!r} has value {values[np.argmax(bad)]!r}, "
                                f"not a valid {p.type} (ascii body from line {first_line})")
    return values.astype(p.type)


# ------------------------------------------------------------------- records -> mesh

def _to_mesh(name: str, records: dict) -> MeshData:
    vertex = records.get("vertex")
    if vertex is None:
        raise scene_error(name, "PLY file has no 'vertex' element")
    missing = [c for c in "xyz" if c not in vertex]
    if missing:
        raise scene_error(name, f"vertex element lacks properties {', '.join(missing)}")
    lists = [k for k, v in vertex.items() if isinstance(v, _List) and k in _VERTEX_ATTRIBUTES]
    if lists:
        raise scene_error(name, f"vertex property {lists[0]!r} is a list, expected a scalar")
    positions = np.stack([vertex[c] for c in "xyz"], axis=1).astype(np.float32)
    count = len(positions)

    normals = None
    if all(c in vertex for c in ("nx", "ny", "nz")):
        normals, bad = unit_normals(np.stack([vertex[c] for c in ("nx", "ny", "nz")], axis=1))
        if bad.any():
            warn_zero_normals(name, int(bad.sum()), f" (the first: vertex {np.argmax(bad)})")
    uvs = None
    for u, v in _UV_NAMES:
        if u in vertex and v in vertex:
            uvs = np.stack([vertex[u], vertex[v]], axis=1).astype(np.float32)
            break

    face = records.get("face")
    if face is None:
        raise scene_error(name, "PLY file has no 'face' element (not a mesh)")
    key = next((k for k in ("vertex_index", "vertex_indices") if k in face), None)
    if key is None or not isinstance(face[key], _List):
        raise scene_error(name, "face element has no 'vertex_index'/'vertex_indices' list property")
    polygons: _List = face[key]
    small = polygons.sizes < 3
    if small.any():
        f = int(np.argmax(small))
        raise scene_error(name, f"face {f} has {polygons.sizes[f]} vertices, at least 3 are needed")
    indices = polygons.values
    if indices.size and (indices.min() < 0 or indices.max() >= count):
        indices = indices.astype(np.int64)
        bad = (indices < 0) | (indices >= count)
        c = int(np.argmax(bad))
        f = int(np.searchsorted(np.cumsum(polygons.sizes), c, side="right"))
        raise scene_error(name, f"face {f} refers to vertex {indices[c]}, but the file has {count} vertices")
    faces = fan_triangulate(indices, polygons.sizes)
    attributes = _attributes(name, "vertex_", vertex, _VERTEX_ATTRIBUTES)
    for key, values in _attributes(name, "face_", face, {key}).items():
        if key in attributes:
            raise scene_error(name, f"attribute {key!r} defined twice")
        attributes[key] = np.repeat(values, polygons.sizes - 2, axis=0)   # one row per fan triangle
    return MeshData(positions=positions, faces=faces, normals=normals, uvs=uvs, name=name,
                    attributes=attributes).validate()


def _attributes(name: str, kind: str, element: dict, reserved: set[str]) -> dict[str, np.ndarray]:
    """Mesh attributes `kind` + name of an element's other scalar properties (module docstring)."""
    scalars = {k: v for k, v in element.items() if not isinstance(v, _List)}
    groups: list[tuple[str, list[str]]] = []       # (attribute name, properties in component order)
    for names in _COLOR_NAMES:
        if all(c in scalars for c in names[:3]):
            groups.append(("color", [c for c in names if c in scalars]))
            break
    reserved = set(reserved) | {c for names in _COLOR_NAMES for c in names}

    seen: set[str] = set()        # prefixes of the groups kept
    current: list | None = None   # [prefix, scheme, properties] of the group being read
    skip = None                   # a rejected prefix: Mitsuba skips the properties starting with it

    def flush():
        nonlocal current
        if current is not None and len(current[2]) in (1, 3):
            prefix, scheme, props = current
            groups.append((prefix + ("_color" if scheme == 1 else ""), props))
            seen.add(prefix)
        current = None

    for prop in scalars:
        if prop in reserved:
            continue
        if skip is not None and prop.startswith(skip):
            continue
        skip = None
        prefix, sep, suffix = prop.rpartition("_")
        if not sep or len(suffix) != 1:
            flush()
            continue
        if current is not None and prefix != current[0]:
            flush()
        if current is None:
            if prefix in seen:
                skip = prefix
            elif any(suffix == s[0] for s in _SUFFIXES):
                current = [prefix, next(i for i, s in enumerate(_SUFFIXES) if s[0] == suffix), [prop]]
            continue
        level = len(current[2])
        if level < 4 and suffix == _SUFFIXES[current[1]][level]:
            current[2].append(prop)
        else:                     # a broken sequence: the whole group is dropped
            current, skip = None, prefix
    flush()

    out = {}
    for attr, props in groups:
        key = kind + attr
        if key in out:
            raise scene_error(name, f"attribute {key!r} defined twice (properties {', '.join(props)})")
        out[key] = np.stack([_attribute_values(scalars[p]) for p in props], axis=1)
    return out


def _attribute_values(values: np.ndarray) -> np.ndarray:
    """float32 values as Mitsuba's PLY loader converts a property (module docstring)."""
    if values.dtype.kind == "f" or values.dtype == np.uint8:
        return values.astype(np.float32)
    return from_srgb(values.astype(np.float64) / np.iinfo(values.dtype).max).astype(np.float32)


# --------------------------------------------------------------------------- writing

def write_ply(path, mesh: MeshData) -> None:
    """Write `mesh` as binary little-endian PLY (float32 attributes, uint32 indices).

    Mesh attributes are written as properties that read_ply (and Mitsuba) group back into
    the same attributes: `<element>_color` as r, g, b [, a]; `<element>_<p>_color` as
    p_r, p_g, p_b; any other `<element>_<p>` as p_x [, p_y, p_z].
    """
    mesh.validate()
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if mesh.normals is not None:
        fields += [("nx", "<f4"), ("ny", "<f4"), ("nz", "<f4")]
    if mesh.uvs is not None:
        fields += [("u", "<f4"), ("v", "<f4")]
    columns = {"vertex": [], "face": []}           # (property, values) per element
    for key, values in mesh.attributes.items():
        element = "vertex" if key.startswith("vertex_") else "face"
        for prop, k in zip(_attribute_properties(mesh.name, key, values.shape[1]), range(values.shape[1])):
            columns[element].append((prop, values[:, k]))
    fields += [(prop, "<f4") for prop, _ in columns["vertex"]]
    vertex = np.empty(mesh.vertex_count, dtype=np.dtype(fields))
    for k, c in enumerate("xyz"):
        vertex[c] = mesh.positions[:, k]
    if mesh.normals is not None:
        for k, c in enumerate(("nx", "ny", "nz")):
            vertex[c] = mesh.normals[:, k]
    if mesh.uvs is not None:
        vertex["u"], vertex["v"] = mesh.uvs[:, 0], mesh.uvs[:, 1]
    for prop, values in columns["vertex"]:
        vertex[prop] = values
    face = np.empty(mesh.face_count, dtype=np.dtype([("n", "u1"), ("i", "<u4", (3,))] +
                                                    [(prop, "<f4") for prop, _ in columns["face"]]))
    face["n"], face["i"] = 3, mesh.faces
    for prop, values in columns["face"]:
        face[prop] = values

    header = ["ply", "format binary_little_endian 1.0", "comment written by pbr",
              f"element vertex {mesh.vertex_count}"]
    header += [f"property float {c}" for c, _ in fields]
    header += [f"element face {mesh.face_count}", "property list uchar uint vertex_indices"]
    header += [f"property float {prop}" for prop, _ in columns["face"]]
    header += ["end_header\n"]
    with atomic_output(path) as tmp, open(tmp, "wb") as f:
        f.write("\n".join(header).encode("ascii"))
        f.write(vertex.tobytes())
        f.write(face.tobytes())


def _attribute_properties(name: str, key: str, dim: int) -> list[str]:
    """PLY property names that read_ply groups into attribute `key` with `dim` components."""
    attr = key.split("_", 1)[1]
    if attr == "color" and dim in (3, 4):
        return list("rgba"[:dim])
    prefix, suffixes = (attr[:-len("_color")], "rgb") if attr.endswith("_color") else (attr, "xyz")
    if dim not in (1, 3) or not prefix or any(c.isspace() for c in prefix):
        raise scene_error(name, f"attribute {key!r} with {dim} components has no PLY property names "
                                f"that Mitsuba's loader groups back into it")
    return [f"{prefix}_{c}" for c in suffixes[:dim]]
