"""Mitsuba's tensor exchange format (TensorFile, src/core/tensor.cpp; the RGL ``.bsdf`` files):
read_tensor_file and write_tensor_file.

Layout (little endian), as Mitsuba 3's TensorFile reads it and mitsuba.tensor_io writes it:

==============  ===========================================================================
bytes           content
==============  ===========================================================================
0-11            ASCII ``tensor_file`` and a NUL byte
12-13           format version, two uint8: 1, 0
14-17           number of fields, uint32
18-             per field: name length (uint16), name (UTF-8), ndim (uint16), dtype (uint8,
                Struct::Type: 1 uint8, 2 int8, 3 uint16, 4 int16, 5 uint32, 6 int32,
                7 uint64, 8 int64, 9 float16, 10 float32, 11 float64), offset of the data
                from the start of the file (uint64), ndim extents (uint64 each)
offset-         the field's values, C order (last index fastest)
==============  ===========================================================================

Mitsuba maps the file and trusts it; here a header that runs past the end of the file,
field data that does not fit in the file, an unknown dtype, a repeated name and a version
other than 1.0 are errors, each naming the file.
"""
from __future__ import annotations

import os
import struct

import numpy as np

from ..errors import SceneError
from .files import atomic_output, scene_error

MAGIC = b"tensor_file\0"
VERSION = (1, 0)
DTYPES = {1: np.uint8, 2: np.int8, 3: np.uint16, 4: np.int16, 5: np.uint32, 6: np.int32,
          7: np.uint64, 8: np.int64, 9: np.float16, 10: np.float32, 11: np.float64}
DTYPE_CODES = {np.dtype(t): code for code, t in DTYPES.items()}


class _Reader:
    """Sequential little-endian reads from the header, SceneError past its end."""

    def __init__(self, raw: bytes, where: str):
        self.raw, self.where, self.pos = raw, where, 0

    def read(self, fmt: str, what: str):
        size = struct.calcsize(fmt)
        if self.pos + size > len(self.raw):
            raise scene_error(self.where, f"truncated tensor file: {what} at byte {self.pos} "
                                          f"needs {size} bytes, the file has {len(self.raw)}")
        values = struct.unpack_from(fmt, self.raw, self.pos)
        self.pos += size
        return values if len(values) > 1 else values[0]


def read_tensor_file(path) -> dict[str, np.ndarray]:
    """The fields of the tensor file ``path``, by name, as numpy arrays of their stored dtype
    and shape; SceneError naming the file for anything malformed."""
    where = os.fspath(path)
    with open(path, "rb") as f:
        raw = f.read()
    if raw[:len(MAGIC)] != MAGIC and not (len(raw) < len(MAGIC) and MAGIC.startswith(raw)):
        raise scene_error(where, f"not a tensor file: starts with {raw[:len(MAGIC)]!r}, expected {MAGIC!r}")
    r = _Reader(raw, where)
    r.read("<12s", "the header")
    version = r.read("<BB", "the version")
    if tuple(version) != VERSION:
        raise scene_error(where, f"tensor file version {version[0]}.{version[1]} is not supported "
                                 f"(only {VERSION[0]}.{VERSION[1]})")
    count = r.read("<I", "the field count")
    fields: dict[str, np.ndarray] = {}
    for k in range(count):
        name, array = _read_field(r, raw, k)
        if name in fields:
            raise scene_error(where, f"tensor file field '{name}' appears twice")
        fields[name] = array
    return fields


def _read_field(r: _Reader, raw: bytes, k: int) -> tuple[str, np.ndarray]:
    """Field k's header, and its data viewed from ``raw``."""
    length = r.read("<H", f"field {k}'s name length")
    name_bytes = r.read(f"<{length}s", f"field {k}'s name")
    try:
        name = name_bytes.decode("utf-8")
    except UnicodeDecodeError:
        raise scene_error(r.where, f"tensor file field {k}'s name {name_bytes!r} is not UTF-8") from None
    ndim = r.read("<H", f"field '{name}''s rank")
    code = r.read("<B", f"field '{name}''s dtype")
    offset = r.read("<Q", f"field '{name}''s offset")
    shape = tuple(int(s) for s in np.atleast_1d(r.read(f"<{ndim}Q", f"field '{name}''s shape"))) if ndim else ()
    if code not in DTYPES:
        raise scene_error(r.where, f"tensor file field '{name}' has unknown dtype code {code} "
                                   f"(expected 1 to 11)")
    dtype = np.dtype(DTYPES[code]).newbyteorder("<")
    nbytes = int(np.prod(shape, dtype=np.float64)) * dtype.itemsize
    if offset + nbytes > len(raw):
        raise scene_error(r.where, f"truncated tensor file: field '{name}' ({dtype.name}, shape "
                                   f"{list(shape)}) needs bytes {offset} to {offset + nbytes}, "
                                   f"the file has {len(raw)}")
    array = np.frombuffer(raw, dtype=dtype, count=nbytes // dtype.itemsize, offset=offset)
    return name, array.astype(dtype.newbyteorder("="), copy=False).reshape(shape)


def write_tensor_file(path, fields: dict, align: int = 8) -> None:
    """Write ``fields`` (name -> array, or str stored as uint8) as mitsuba.tensor_io.write does:
    the headers, then each field's data at an offset aligned to ``align`` bytes."""
    arrays = {}
    for name, v in fields.items():
        a = np.frombuffer(v.encode("utf-8"), np.uint8) if isinstance(v, str) else np.ascontiguousarray(v)
        if a.dtype not in DTYPE_CODES:
            raise ValueError(f"write_tensor_file: field '{name}' has unsupported dtype {a.dtype}")
        arrays[name] = a
    header_size = len(MAGIC) + 2 + 4 + sum(2 + len(n.encode()) + 2 + 1 + 8 + 8 * a.ndim
                                           for n, a in arrays.items())
    offsets, pos = {}, header_size
    for name, a in arrays.items():
        pos += -pos % align
        offsets[name] = pos
        pos += a.nbytes
    out = bytearray(MAGIC + struct.pack("<BBI", *VERSION, len(arrays)))
    for name, a in arrays.items():
        label = name.encode("utf-8")
        out += struct.pack("<H", len(label)) + label
        out += struct.pack("<HBQ", a.ndim, DTYPE_CODES[a.dtype], offsets[name])
        out += struct.pack(f"<{a.ndim}Q", *a.shape)
    for name, a in arrays.items():
        out += bytes(offsets[name] - len(out))
        out += a.astype(a.dtype.newbyteorder("<"), copy=False).tobytes()
    with atomic_output(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(bytes(out))


def typed_field(fields: dict, name: str, specs: dict, what: str, where) -> np.ndarray:
    """fields[name], of the dtype and rank that specs[name] = (dtype, rank) gives; SceneError
    (at ``where``) saying what the file (``what``, e.g. "pBRDF file") lacks or has wrong."""
    if name not in fields:
        raise SceneError(f"{what} has no field '{name}' (needs {', '.join(specs)})", where)
    dtype, rank = specs[name]
    a = fields[name]
    if a.dtype != np.dtype(dtype) or a.ndim != rank:
        raise SceneError(f"field '{name}' is {a.dtype} of shape {list(a.shape)}, expected {dtype} "
                         f"with {rank} dimension(s)", where)
    return a

