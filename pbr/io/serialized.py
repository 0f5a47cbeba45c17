"""Mitsuba's serialized meshes: read_serialized and write_serialized (format versions 3 and 4).

Semantics follow Mitsuba 3.9.1's `serialized` shape (src/shapes/serialized.cpp). A file is
one or more meshes back to back, then an end-of-file dictionary; everything little endian:

    mesh     uint16 0x041C (format id), uint16 version (3 or 4), then one zlib stream:
               uint32 flags
               name, a NUL-terminated UTF-8 string             (version 4 only)
               uint64 V, uint64 F
               positions  V x 3                                 float32, or float64 if 0x2000
               normals    V x 3   if flags & 0x0001             (same precision)
               uvs        V x 2   if flags & 0x0002
               colors     V x 3   if flags & 0x0008
               triangles  F x 3   uint32
    dict     offset of each mesh's header (uint64 in version 4, uint32 in version 3;
             the first is 0), then uint32 count

Flags: 0x0001 normals, 0x0002 texture coordinates, 0x0008 vertex colors, 0x0010 "face
normals", 0x1000 single, 0x2000 double precision (0x2000 wins; neither means single).
Like Mitsuba 3.9.1 the reader
- takes the version from the file's first header and reads mesh 0 from offset 4 without
  looking at the dictionary (a one-mesh file need not have one); mesh i > 0 starts at the
  dictionary's offset i, whose 4-byte header is skipped;
- reads past the vertex colors (Mitsuba's loader discards them: no `vertex_color`
  attribute), and ignores the 0x0010 flag (only the `face_normals` parameter counts);
- reads triangle indices as uint32 always, and texture coordinates unflipped;
- normalizes file normals (here before to_world, Mitsuba after; the direction after the
  inverse-transpose transform and renormalization is the same). Zero or non-finite normals
  (which Mitsuba turns into NaN) load as (0, 0, 0), the shape's cue to use the face normal,
  with one warning naming the mesh and the count (meshdata.unit_normals).
Unlike Mitsuba (which reads garbage or crashes) it rejects what does not fit: a bad id or
version, a shape_index outside 0..count-1 (Mitsuba's check lets count through), a
dictionary or offset outside the file, corrupt or truncated zlib data (each stream is
inflated to its end, so that zlib checks its Adler-32 checksum, which Mitsuba never reads),
and vertex and triangle counts that the compressed bytes cannot hold: deflate expands at
most ~1032:1, so counts needing more than 1100 bytes per compressed byte left are refused
before anything is allocated; below that, arrays grow only as the data decompresses.
Non-finite positions or uvs and out-of-range indices (MeshData.validate) are errors too.
"""
from __future__ import annotations

import mmap
import os
import struct
import zlib
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .files import atomic_output, scene_error
from .meshdata import MeshData, unit_normals, warn_zero_normals

MAGIC = 0x041C
VERSIONS = (3, 4)

HAS_NORMALS = 0x0001
HAS_TEXCOORDS = 0x0002
HAS_COLORS = 0x0008
FACE_NORMALS = 0x0010
SINGLE_PRECISION = 0x1000
DOUBLE_PRECISION = 0x2000

# zlib's deflate cannot expand one input byte into more than ~1032 output bytes
# (258-byte matches coded in ~2 bits); 1100 leaves room for headers.
_MAX_INFLATE_RATIO = 1100
_MAX_NAME = 1 << 16        # longest mesh name read (bytes)
_CHUNK = 1 << 16           # compressed bytes fed to zlib per step


@dataclass
class _Layout:
    """What one mesh stream holds, from its flags word."""
    normals: bool
    texcoords: bool
    colors: bool
    double: bool

    @classmethod
    def from_flags(cls, flags: int) -> _Layout:
        return cls(bool(flags & HAS_NORMALS), bool(flags & HAS_TEXCOORDS), bool(flags & HAS_COLORS),
                   bool(flags & DOUBLE_PRECISION))

    def payload_bytes(self, vertices: int, faces: int) -> int:
        floats = 3 + 3 * self.normals + 2 * self.texcoords + 3 * self.colors
        return vertices * floats * (8 if self.double else 4) + faces * 12


class _Inflater:
    """Reads exact byte counts from the zlib stream in data[start:end], naming the field on failure."""

    def __init__(self, name: str, where: str, data: bytes, start: int, end: int):
        self.name, self.where = name, where
        self._z = zlib.decompressobj()
        self._in = memoryview(data)[start:end]
        self._pos = 0              # next unread byte of self._in
        self._pending = b""        # input zlib returned unconsumed (its output limit was reached)
        self._buf = bytearray()    # inflated bytes not yet handed out
        self.delivered = 0         # bytes handed out so far

    @property
    def compressed_left(self) -> int:
        return len(self._in) - self._pos + len(self._pending)

    def _inflate(self, limit: int, what: str) -> bytes:
        """Up to `limit` (> 0) more inflated bytes; b'' at the stream's end or the input's."""
        while True:
            if self._z.eof:
                return b""
            if self._pending:
                chunk, self._pending = self._pending, b""
            else:
                chunk = self._in[self._pos:self._pos + _CHUNK]
                self._pos += len(chunk)
            try:
                out = self._z.decompress(chunk, limit)
            except zlib.error as e:
                if "incorrect data check" in str(e):
                    what = "end of the stream: its Adler-32 checksum does not match the data"
                raise scene_error(self.name, f"{self.where}: corrupt compressed data at the {what} "
                                             f"(zlib: {e})") from None
            self._pending = self._z.unconsumed_tail
            if out or (not chunk and not self._pending):
                return out         # (b'' once the input is used up and zlib holds nothing back)

    def read(self, n: int, what: str) -> bytes:
        chunks = [bytes(self._buf[:n])]
        del self._buf[:n]
        have = len(chunks[0])
        while have < n:
            out = self._inflate(n - have, what)
            if not out:
                self._truncated(n, what, have)
            chunks.append(out)
            have += len(out)
        self.delivered += n
        return b"".join(chunks)

    def finish(self):
        """Inflate to the stream's end, so that zlib checks its Adler-32 checksum.

        Data after the last field (Mitsuba's writer leaves none) is read past, up to 16 MiB.
        """
        extra = len(self._buf)
        while not self._z.eof and extra < 1 << 24:
            out = self._inflate(1 << 16, "end of the compressed stream (its checksum)")
            if not out and not self._z.eof:
                self._truncated(extra + 1, "end of the compressed stream (its checksum)", extra)
            extra += len(out)

    def read_cstring(self, what: str) -> bytes:
        while (end := self._buf.find(0)) < 0:
            if len(self._buf) > _MAX_NAME:
                raise scene_error(self.name, f"{self.where}: the {what} has no terminating NUL within "
                                             f"{_MAX_NAME} bytes")
            out = self._inflate(256, what)
            if not out:
                self._truncated(len(self._buf) + 1, what, len(self._buf))
            self._buf += out
        text = bytes(self._buf[:end])
        del self._buf[:end + 1]
        self.delivered += end + 1
        return text

    def _truncated(self, n: int, what: str, have: int = 0):
        got = self.delivered + have
        how = "the compressed stream ends" if self._z.eof else "the file ends inside the compressed stream"
        raise scene_error(self.name, f"{self.where}: {how} after {got} bytes, while reading the {what} "
                                     f"(needs {self.delivered + n}; truncated file?)")


def read_serialized(path, shape_index: int = 0) -> MeshData:
    """Mesh `shape_index` of a Mitsuba .serialized file (see the module docstring)."""
    name = os.fspath(path)
    try:   # mapped, not read: scenes often load many meshes of one large file, by shape_index
        with open(name, "rb") as f:
            size = os.fstat(f.fileno()).st_size
            data = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) if size else b""
    except OSError as e:
        raise scene_error(name, f"cannot read serialized mesh file: {e.strerror}") from None
    if isinstance(shape_index, bool) or not isinstance(shape_index, (int, np.integer)) or shape_index < 0:
        raise scene_error(name, f"shape_index must be a nonnegative integer, got {shape_index!r}")
    shape_index = int(shape_index)
    if len(data) < 4:
        raise scene_error(name, f"file of {len(data)} bytes is too short for a serialized mesh header")
    magic, version = struct.unpack_from("<HH", data)
    if magic != MAGIC:
        raise scene_error(name, f"not a serialized mesh file: format id 0x{magic:04X}, expected 0x{MAGIC:04X}")
    if version not in VERSIONS:
        raise scene_error(name, f"unsupported serialized format version {version} (Mitsuba reads 3 and 4)")

    start, end = 4, len(data)
    if shape_index != 0:
        start, end = _locate(name, data, version, shape_index)
    where = f"mesh {shape_index}"
    z = _Inflater(name, where, data, start, end)

    flags, = struct.unpack("<I", z.read(4, "flags"))
    layout = _Layout.from_flags(flags)
    mesh_name = ""
    if version == 4:
        raw = z.read_cstring("mesh name")
        mesh_name = raw.decode("utf-8", errors="replace")
        where = f"mesh {shape_index} {mesh_name!r}"
        z.where = where
    vertices, faces = struct.unpack("<QQ", z.read(16, "vertex and triangle counts"))
    if vertices > 0xFFFFFFFF or faces > 0xFFFFFFFF:
        raise scene_error(name, f"{where}: {vertices} vertices and {faces} triangles exceed the 32-bit "
                                f"counts Mitsuba's meshes hold")
    need = layout.payload_bytes(vertices, faces)
    if need > _MAX_INFLATE_RATIO * z.compressed_left + 1024:
        raise scene_error(name, f"{where}: {vertices} vertices and {faces} triangles need {need} bytes, more "
                                f"than the {z.compressed_left} compressed bytes left can hold (corrupt counts?)")

    def floats(dim: int, what: str, as_stored: bool = False) -> np.ndarray:
        dtype = "<f8" if layout.double else "<f4"
        raw = z.read(vertices * dim * np.dtype(dtype).itemsize, what)
        a = np.frombuffer(raw, dtype).reshape(vertices, dim)
        return a if as_stored else a.astype(np.float32)

    label = f"{name}: {where}"
    positions = floats(3, "vertex positions")
    normals = floats(3, "vertex normals", as_stored=True) if layout.normals else None   # (normalized below)
    uvs = floats(2, "texture coordinates") if layout.texcoords else None
    if layout.colors:
        floats(3, "vertex colors")                   # read past, as Mitsuba does
    tris = np.frombuffer(z.read(faces * 12, "triangle indices"), "<u4").reshape(faces, 3).astype(np.uint32)
    z.finish()
    if normals is not None:
        normals, bad = unit_normals(normals)
        if bad.any():
            warn_zero_normals(label, int(bad.sum()), f" (the first: vertex {np.argmax(bad)})")
    return MeshData(positions=positions, faces=tris, normals=normals, uvs=uvs, name=label).validate()


def _locate(name: str, data: bytes, version: int, shape_index: int) -> tuple[int, int]:
    """(start, end) of mesh `shape_index`'s zlib stream, from the end-of-file dictionary."""
    if len(data) < 8:
        raise scene_error(name, f"file of {len(data)} bytes has no end-of-file dictionary, "
                                f"so mesh {shape_index} cannot be found")
    count, = struct.unpack_from("<I", data, len(data) - 4)
    if shape_index >= count:
        raise scene_error(name, f"shape_index {shape_index} is out of range: the dictionary lists "
                                f"{count} mesh(es) (0..{count - 1})")
    size = 8 if version == 4 else 4
    dict_start = len(data) - 4 - size * count
    if dict_start < 4:
        raise scene_error(name, f"the end-of-file dictionary of {count} meshes ({size * count + 4} bytes) "
                                f"does not fit in the file of {len(data)} bytes")
    offsets = np.frombuffer(data, "<u8" if size == 8 else "<u4", count, dict_start)
    offset = int(offsets[shape_index])
    if offset + 4 > dict_start:
        raise scene_error(name, f"mesh {shape_index}: dictionary offset {offset} lies outside the mesh data "
                                f"(bytes 0..{dict_start})")
    magic, = struct.unpack_from("<H", data, offset)
    if magic != MAGIC:
        raise scene_error(name, f"mesh {shape_index}: no mesh header at dictionary offset {offset} "
                                f"(format id 0x{magic:04X}, expected 0x{MAGIC:04X})")
    return offset + 4, dict_start


def write_serialized(path, meshes: MeshData | Sequence[MeshData], version: int = 4, *,
                     double_precision: bool = False, face_normals_flag: bool = False,
                     dictionary: bool = True, level: int = 6) -> None:
    """Write meshes as a .serialized file that Mitsuba's loader reads.

    Each mesh's positions, normals and uvs (when present) are stored in single or double
    precision; a 3-component ``vertex_color`` attribute is stored as the vertex colors
    (which readers discard). `face_normals_flag` sets the 0x0010 flag; `dictionary=False`
    leaves out the end-of-file dictionary (so only mesh 0 can be read). Version 3 has
    no mesh names and a uint32 dictionary.
    """
    if version not in VERSIONS:
        raise ValueError(f"version must be 3 or 4, got {version}")
    meshes = [meshes] if isinstance(meshes, MeshData) else list(meshes)
    dtype = "<f8" if double_precision else "<f4"
    blobs = []
    for mesh in meshes:
        mesh.validate()
        colors = mesh.attributes.get("vertex_color")
        if colors is not None and colors.shape[1] != 3:
            raise ValueError(f"{mesh.name}: vertex_color must have 3 components to be stored, "
                             f"got {colors.shape[1]}")
        flags = (DOUBLE_PRECISION if double_precision else SINGLE_PRECISION)
        flags |= (HAS_NORMALS * (mesh.normals is not None) | HAS_TEXCOORDS * (mesh.uvs is not None)
                  | HAS_COLORS * (colors is not None) | FACE_NORMALS * face_normals_flag)
        body = [struct.pack("<I", flags)]
        if version == 4:
            body.append(mesh.name.encode("utf-8") + b"\0")
        body.append(struct.pack("<QQ", mesh.vertex_count, mesh.face_count))
        for a in (mesh.positions, mesh.normals, mesh.uvs, colors):
            if a is not None:
                body.append(np.ascontiguousarray(a, dtype).tobytes())
        body.append(np.ascontiguousarray(mesh.faces, "<u4").tobytes())
        blobs.append(struct.pack("<HH", MAGIC, version) + zlib.compress(b"".join(body), level))
    offsets = np.cumsum([0] + [len(b) for b in blobs[:-1]])
    tail = b""
    if dictionary:
        tail = offsets.astype("<u8" if version == 4 else "<u4").tobytes() + struct.pack("<I", len(blobs))
    with atomic_output(path) as tmp, open(tmp, "wb") as f:
        f.write(b"".join(blobs) + tail)
