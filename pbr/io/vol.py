"""Mitsuba's binary grid volume format (.vol): read_vol and write_vol.

Layout (little endian), as Mitsuba 3's VolumeGrid reads and writes it:

=========  =====================================================================
bytes      content
=========  =====================================================================
0-2        ASCII 'V', 'O', 'L'
3          format version, uint8: 3
4-7        encoding, int32: 1 (float32)
8-19       cells along x, y, z (int32 each, > 0)
20-23      channels, int32: 1, 3 or 6
24-47      bounding box, 6 float32: xmin, ymin, zmin, xmax, ymax, zmax
48-        xres * yres * zres * channels float32 values, x fastest:
           data[((z * yres + y) * xres + x) * channels + c]
=========  =====================================================================

Values are cell averages: cell (x, y, z) is centred at ((x + 0.5) / xres, ...) of the
unit cube that the gridvolume maps the grid onto.

Unlike Mitsuba (which reads what it needs and ignores the rest), a file of the wrong
size, a bounding box that is empty or not finite, and NaN or infinite values are
errors; each names the file.
"""
from __future__ import annotations

import os
import struct
from dataclasses import dataclass

import numpy as np

from .files import atomic_output, scene_error

MAGIC = b"VOL"
VERSION = 3
ENCODING_FLOAT32 = 1
CHANNEL_COUNTS = (1, 3, 6)
HEADER = struct.Struct("<3sBiiiii6f")   # 48 bytes


@dataclass
class VolumeGrid:
    """A grid read from (or to be written to) a .vol file."""
    data: np.ndarray        # float32 (zres, yres, xres, channels)
    bbox_min: np.ndarray    # (3,) float32
    bbox_max: np.ndarray    # (3,) float32

    @property
    def size(self) -> tuple[int, int, int]:
        """(xres, yres, zres)."""
        z, y, x, _ = self.data.shape
        return x, y, z

    @property
    def channel_count(self) -> int:
        return int(self.data.shape[3])

    def max(self) -> float:
        return float(self.data.max())

    def max_per_channel(self) -> np.ndarray:
        return self.data.reshape(-1, self.channel_count).max(axis=0)

    def min_per_channel(self) -> np.ndarray:
        return self.data.reshape(-1, self.channel_count).min(axis=0)

    def bbox_matrix(self) -> np.ndarray:
        """4x4 map of the grid's bounding box onto the unit cube: scale(1 / extents)
        translate(-min), Mitsuba's VolumeGrid::bbox_transform (float32, as Mitsuba)."""
        lo = self.bbox_min.astype(np.float32)
        inv_extent = (np.float32(1) / (self.bbox_max.astype(np.float32) - lo)).astype(np.float32)
        m = np.eye(4)
        m[:3, :3] = np.diag(inv_extent)
        m[:3, 3] = (inv_extent * -lo).astype(np.float32)
        return m


def read_vol(path) -> VolumeGrid:
    """The grid stored in ``path``; SceneError naming the file for a bad header or size."""
    where = os.fspath(path)
    with open(path, "rb") as f:
        raw = f.read()
    if len(raw) < HEADER.size:
        if raw[:3] != MAGIC[:len(raw[:3])]:
            raise scene_error(where, f"not a .vol file: starts with {raw[:3]!r}, expected b'VOL'")
        raise scene_error(where, f"truncated .vol header: {len(raw)} bytes, expected {HEADER.size}")
    magic, version, encoding, xres, yres, zres, channels, *bbox = HEADER.unpack_from(raw)
    if magic != MAGIC:
        raise scene_error(where, f"not a .vol file: starts with {magic!r}, expected b'VOL'")
    if version != VERSION:
        raise scene_error(where, f".vol version {version} is not supported (only version {VERSION})")
    if encoding != ENCODING_FLOAT32:
        raise scene_error(where, f".vol encoding {encoding} is not supported "
                                 f"(only {ENCODING_FLOAT32} = float32)")
    if min(xres, yres, zres) < 1:
        raise scene_error(where, f".vol resolution {xres} x {yres} x {zres} must be positive")
    if channels not in CHANNEL_COUNTS:
        raise scene_error(where, f".vol channel count {channels} is not supported "
                                 f"(expected one of {', '.join(map(str, CHANNEL_COUNTS))})")
    bbox = np.array(bbox, dtype=np.float32)
    if not np.all(np.isfinite(bbox)) or not np.all(bbox[3:] > bbox[:3]):
        raise scene_error(where, f".vol bounding box min {bbox[:3].tolist()}, max {bbox[3:].tolist()} "
                                 f"must be finite with max > min on every axis")
    count = xres * yres * zres * channels
    expected = HEADER.size + 4 * count
    if len(raw) != expected:
        raise scene_error(where, f".vol size mismatch: {xres} x {yres} x {zres} cells of {channels} "
                                 f"channel(s) need {expected} bytes, the file has {len(raw)}")
    data = np.frombuffer(raw, dtype="<f4", count=count, offset=HEADER.size)
    data = data.astype(np.float32).reshape(zres, yres, xres, channels)
    bad = ~np.isfinite(data)
    if bad.any():
        z, y, x, c = (int(i[0]) for i in np.nonzero(bad))
        raise scene_error(where, f"{int(bad.sum())} .vol values are NaN or infinite "
                                 f"(e.g. {data[z, y, x, c]} at cell x={x}, y={y}, z={z}, channel {c})")
    return VolumeGrid(data, bbox[:3].copy(), bbox[3:].copy())


def write_vol(path, data, bbox_min=(0.0, 0.0, 0.0), bbox_max=(1.0, 1.0, 1.0)) -> None:
    """Write ``data`` of shape (zres, yres, xres) or (zres, yres, xres, channels) as a .vol file."""
    a = np.asarray(data, dtype=np.float32)
    if a.ndim == 3:
        a = a[..., None]
    if a.ndim != 4 or a.shape[3] not in CHANNEL_COUNTS or min(a.shape[:3]) < 1:
        raise ValueError(f"write_vol: data must have shape (z, y, x) or (z, y, x, 1|3|6), got {a.shape}")
    zres, yres, xres, channels = a.shape
    header = HEADER.pack(MAGIC, VERSION, ENCODING_FLOAT32, xres, yres, zres, channels,
                         *np.asarray(bbox_min, dtype=np.float32), *np.asarray(bbox_max, dtype=np.float32))
    with atomic_output(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(header)
            f.write(np.ascontiguousarray(a, dtype="<f4").tobytes())
