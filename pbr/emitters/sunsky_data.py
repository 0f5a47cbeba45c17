"""The sun and sky model's data tables, read from the installed ``mitsuba`` wheel at load time.

Mitsuba 3.9 ships the Hosek–Wilkie fits as two Mitsuba tensor files in ``mitsuba/data/sunsky``
(they are never copied into pbr):

* ``sunsky_datasets.bin``: ``sky_params_rgb`` (turbidity 10, albedo 2, control point 6,
  channel 3, parameter 9), ``sky_rad_rgb`` (10, 2, 6, 3), ``sun_rad_rgb`` (10, segment 45,
  channel 3, polynomial degree 4, limb darkening 6), and their spectral counterparts;
* ``sampling_data.bin``: ``weights`` (elevation 30, turbidity 10, 5 mixture parameters) and
  ``sky_irradiance``, ``sun_irradiance`` (turbidity 10, elevation 30, wavelength 11).

A tensor file (Mitsuba's ``TensorFile``) is the 12-byte header ``tensor_file\\0``, a 2-byte
version, a uint32 field count, then per field: uint16 name length, name, uint16 ndim, uint8
dtype, uint64 offset, ndim × uint64 shape; the data lie little-endian at the offsets.
"""
from __future__ import annotations

import functools
import importlib.util
import os
import struct
import sys

import numpy as np

from ..errors import SceneError

#: Mitsuba's struct_jit type codes of the dtypes a tensor file may hold
DTYPES = {1: np.uint8, 2: np.int8, 3: np.uint16, 4: np.int16, 5: np.uint32, 6: np.int32,
          7: np.uint64, 8: np.int64, 9: np.float16, 10: np.float32, 11: np.float64}


def data_folder() -> str:
    """``mitsuba/data/sunsky`` of the installed wheel (found without importing mitsuba)."""
    module = sys.modules.get("mitsuba")
    origin = getattr(module, "__file__", None)
    if origin is None:
        spec = importlib.util.find_spec("mitsuba")
        origin = spec.origin if spec is not None else None
    if origin is None:
        raise SceneError("the sunsky emitter reads its data tables from the 'mitsuba' package's "
                         "data/sunsky folder, and 'mitsuba' is not installed")
    return os.path.join(os.path.dirname(origin), "data", "sunsky")


def read_tensor_file(path: str) -> dict[str, np.ndarray]:
    """Every field of a Mitsuba tensor file, as numpy arrays of their stored dtype and shape."""
    with open(path, "rb") as f:
        data = f.read()
    if len(data) < 18 or data[:12] != b"tensor_file\0":
        raise SceneError(f"'{path}' is not a Mitsuba tensor file")
    (count,) = struct.unpack_from("<I", data, 14)
    pos, fields = 18, {}
    for _ in range(count):
        (name_length,) = struct.unpack_from("<H", data, pos)
        name = data[pos + 2:pos + 2 + name_length].decode()
        pos += 2 + name_length
        ndim, dtype, offset = struct.unpack_from("<HBQ", data, pos)
        pos += 11
        shape = struct.unpack_from(f"<{ndim}Q", data, pos)
        pos += 8 * ndim
        if dtype not in DTYPES:
            raise SceneError(f"'{path}': field '{name}' has unknown type code {dtype}")
        fields[name] = np.frombuffer(data, DTYPES[dtype], int(np.prod(shape)), offset).reshape(shape)
    return fields


@functools.lru_cache(maxsize=1)
def rgb_tables() -> dict[str, np.ndarray]:
    """The RGB model's tables, in float32 as Mitsuba's RGB variants hold them."""
    folder = data_folder()
    datasets = read_tensor_file(os.path.join(folder, "sunsky_datasets.bin"))
    sampling = read_tensor_file(os.path.join(folder, "sampling_data.bin"))
    tables = {name: datasets[f"{name}_rgb"] for name in ("sky_params", "sky_rad", "sun_rad")}
    tables.update(mpdf_weights=sampling["weights"], sky_irradiance=sampling["sky_irradiance"],
                  sun_irradiance=sampling["sun_irradiance"])
    return {k: np.ascontiguousarray(v, dtype=np.float32) for k, v in tables.items()}


@functools.lru_cache(maxsize=1)
def spectral_tables() -> dict[str, np.ndarray]:
    """The spectral model's tables (11 channels at 320, 360, …, 720 nm), float32 as Mitsuba's
    spectral variants hold them: ``sky_params`` (10, 2, 6, 11, 9), ``sky_rad`` (10, 2, 6, 11),
    ``sun_rad`` (10, 45, 11, 4: no limb darkening) and ``sun_ld`` (11, 6), with the sampling
    tables of rgb_tables."""
    folder = data_folder()
    datasets = read_tensor_file(os.path.join(folder, "sunsky_datasets.bin"))
    tables = {name: datasets[f"{name}_spec"] for name in ("sky_params", "sky_rad", "sun_rad", "sun_ld")}
    rgb = rgb_tables()
    tables.update({k: rgb[k] for k in ("mpdf_weights", "sky_irradiance", "sun_irradiance")})
    return {k: np.ascontiguousarray(v, dtype=np.float32) for k, v in tables.items()}
