"""RGB → smooth reflectance spectrum: Jakob & Hanika's sigmoid-polynomial model (2019), as
Mitsuba 3.9's spectral variants use it (include/mitsuba/render/srgb.h, src/render/srgb.cpp and
ext/rgb2spec/rgb2spec.c, whose ``rgb2spec_fetch`` Mitsuba's ``srgb_model_fetch`` calls).

A colour becomes the spectrum, λ in nm,

    s(λ) = S(c₀ λ² + c₁ λ + c₂),   S(x) = ½ + x / (2 √(1 + x²)),

with coefficients c = (c₀, c₁, c₂) looked up in a table that Mitsuba ships as
``data/srgb.coeff``. pbr reads it from the installed ``mitsuba`` wheel (never copies it), in
rgb2spec's format, little-endian: the bytes ``SPEC``; uint32 res (64); float32 scale[res], the
table's z slices (increasing from 0 to 1); float32 data[3][res][res][res][3], coefficients
indexed by the largest channel i, then z, y, x; uint32 nfine and float32[4·nfine + 12], a
forward model that only ``rgb2spec_fetch_opt`` uses (Mitsuba refuses a table without it).

``srgb_model_fetch`` (in float32, as the C code):

* each channel is clamped to [0, 1] with C's ``(a < b ? a : b)`` macros, so NaN becomes 1;
* a grey r = g = b = v has the closed form c = (0, 0, (v − ½) / √(v (1 − v))), black and white
  c₂ = ∓8192 (s ≡ 0 and 1 in float32);
* otherwise, with i the largest channel (the last of equal ones), z = cᵢ and
  x = cᵢ₊₁ (res − 1)/z, y = cᵢ₊₂ (res − 1)/z (indices mod 3), c is trilinear in the table:
  x, y on the unit grid (cells clamped to res − 2), z between slices scale[k] ≤ z < scale[k+1].

``srgb_model_eval``: S as above, clamped to ≥ 0 (float32 cancellation where x ≪ 0), and
s = ½ (1 + sign c₂) where c₂ is infinite. ``srgb_model_mean``: the mean of s at 16 wavelengths
spaced evenly on [360, 830] nm.
"""
from __future__ import annotations

import functools
import os
import struct
from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt
from ..core.properties import mitsuba_package_dir
from ..errors import SceneError

#: Coefficients per table entry (rgb2spec's RGB2SPEC_N_COEFFS).
COEFFS = 3
#: c₂ of black and white (rgb2spec_fetch_mono): S(∓8192) is 0 and 1 in float32.
GREY_LIMIT = np.float32(8192.0)
#: Wavelengths of srgb_model_mean: dr::linspace<Array<Float, 16>>(MI_CIE_MIN, MI_CIE_MAX).
MEAN_WAVELENGTHS = np.linspace(360.0, 830.0, 16, dtype=np.float32)


@dataclass(frozen=True)
class RGB2SpecTable:
    """An rgb2spec coefficient table: ``scale`` (res,) the z slices, ``data`` (3, res, res,
    res, 3) indexed [largest channel, z slice, y, x, coefficient], both float32."""
    scale: np.ndarray
    data: np.ndarray

    @property
    def resolution(self) -> int:
        return int(self.scale.size)


def read_table(path: str) -> RGB2SpecTable:
    """The table of an rgb2spec ``.coeff`` file (the format in the module docstring)."""
    with open(path, "rb") as f:
        blob = f.read()
    if len(blob) < 8 or blob[:4] != b"SPEC":
        raise SceneError(f"'{path}' is not an rgb2spec coefficient table (no 'SPEC' header)")
    (res,) = struct.unpack_from("<I", blob, 4)
    count = 3 * res ** 3 * COEFFS
    end = 8 + 4 * (res + count)
    if res < 2 or len(blob) < end + 4:
        raise SceneError(f"'{path}': truncated rgb2spec table ({len(blob)} bytes, resolution {res} "
                         f"needs {end + 4} and a forward model)")
    (nfine,) = struct.unpack_from("<I", blob, end)
    if nfine == 0 or len(blob) < end + 4 + 4 * (4 * nfine + 12):
        raise SceneError(f"'{path}': the rgb2spec table's forward model (nfine = {nfine}) is "
                         f"missing or truncated; Mitsuba's rgb2spec_load refuses such a file")
    scale = np.frombuffer(blob, "<f4", res, 8).astype(np.float32)
    data = np.frombuffer(blob, "<f4", count, 8 + 4 * res).astype(np.float32)
    return RGB2SpecTable(scale, data.reshape(3, res, res, res, COEFFS))


@functools.lru_cache(maxsize=1)
def srgb_table() -> RGB2SpecTable:
    """Mitsuba's sRGB table, ``data/srgb.coeff`` of the installed ``mitsuba`` package."""
    folder = mitsuba_package_dir()
    if folder is None:
        raise SceneError("the spectral upsampling model is read from the 'mitsuba' package's "
                         "data/srgb.coeff, and 'mitsuba' is not installed")
    path = os.path.join(folder, "data", "srgb.coeff")
    if not os.path.isfile(path):
        raise SceneError(f"the spectral upsampling model '{path}' is missing from the 'mitsuba' package")
    return read_table(path)


def clamp_unit(x: np.ndarray) -> np.ndarray:
    """rgb2spec_max(rgb2spec_min(x, 1), 0), macros (a < b ? a : b) and (a < b ? b : a): NaN → 1."""
    x = np.where(x < 1, x, np.float32(1))
    return np.where(x < 0, np.float32(0), x).astype(np.float32)


def grey_coefficients(v: np.ndarray) -> np.ndarray:
    """rgb2spec_fetch_mono: (0, 0, (v − ½)/√(v (1 − v))), ∓8192 for black and white."""
    v = v.astype(np.float32)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (v - np.float32(0.5)) / np.sqrt(v * (np.float32(1) - v))
    r = np.where(v <= 0, -GREY_LIMIT, np.where(v >= 1, GREY_LIMIT, r)).astype(np.float32)
    zero = np.zeros_like(r)
    return np.stack([zero, zero, r], axis=-1)


def largest_channel(c: np.ndarray) -> np.ndarray:
    """Index of the largest of (r, g, b), the last of equal ones (rgb2spec_fetch's ``>=``)."""
    i = np.zeros(c.shape[0], dtype=np.int64)
    rows = np.arange(c.shape[0])
    for j in (1, 2):
        i = np.where(c[:, j] >= c[rows, i], j, i)
    return i


def trilinear_coefficients(table: RGB2SpecTable, c: np.ndarray) -> np.ndarray:
    """rgb2spec_fetch's trilinear lookup for clamped colours (n, 3) whose largest channel is > 0."""
    res = table.resolution
    rows = np.arange(c.shape[0])
    i = largest_channel(c)
    z = c[rows, i]
    scale = np.float32(res - 1) / z
    x = c[rows, (i + 1) % 3] * scale
    y = c[rows, (i + 2) % 3] * scale
    xi = np.minimum(x.astype(np.uint32), res - 2).astype(np.int64)
    yi = np.minimum(y.astype(np.uint32), res - 2).astype(np.int64)
    zi = np.clip(np.searchsorted(table.scale, z, side="right") - 1, 0, res - 2)
    x1 = (x - xi.astype(np.float32))[:, None]
    y1 = (y - yi.astype(np.float32))[:, None]
    z1 = ((z - table.scale[zi]) / (table.scale[zi + 1] - table.scale[zi]))[:, None]
    x0, y0, z0 = np.float32(1) - x1, np.float32(1) - y1, np.float32(1) - z1

    def d(dz, dy, dx):
        return table.data[i, zi + dz, yi + dy, xi + dx]

    return (((d(0, 0, 0) * x0 + d(0, 0, 1) * x1) * y0 +
             (d(0, 1, 0) * x0 + d(0, 1, 1) * x1) * y1) * z0 +
            ((d(1, 0, 0) * x0 + d(1, 0, 1) * x1) * y0 +
             (d(1, 1, 0) * x0 + d(1, 1, 1) * x1) * y1) * z1).astype(np.float32)


def srgb_model_fetch(rgb, table: RGB2SpecTable | None = None) -> np.ndarray:
    """Model coefficients (..., 3) float32 of sRGB colours (..., 3), as Mitsuba's
    srgb_model_fetch (channels clamped to [0, 1]); ``table`` defaults to Mitsuba's srgb.coeff."""
    table = srgb_table() if table is None else table
    rgb = np.asarray(rgb, dtype=np.float32)
    if rgb.shape[-1:] != (3,):
        raise ValueError(f"srgb_model_fetch: expected colours of shape (..., 3), got {rgb.shape}")
    c = clamp_unit(rgb.reshape(-1, 3))
    out = np.empty_like(c)
    grey = (c[:, 0] == c[:, 1]) & (c[:, 1] == c[:, 2])
    out[grey] = grey_coefficients(c[grey, 0])
    # not grey and clamped: the largest channel is > 0 (rgb2spec_fetch's z <= 0 branch is dead)
    out[~grey] = trilinear_coefficients(table, c[~grey])
    return out.reshape(rgb.shape)


def _fma32(a, b, c):
    """fma in float32 of float32 values: a·b is exact in float64, the sum is rounded to float32
    (through float64: a rare double rounding, 1 ulp)."""
    return (np.asarray(a, np.float64) * np.asarray(b, np.float64) + np.asarray(c, np.float64)).astype(np.float32)


def srgb_model_eval(coeffs, wavelengths) -> np.ndarray:
    """s(λ) in float32: coefficients (..., 3) at wavelengths (..., k) in nm, giving (..., k)."""
    c = np.asarray(coeffs, dtype=np.float32)[..., None, :]
    w = np.asarray(wavelengths, dtype=np.float32)
    with np.errstate(invalid="ignore", over="ignore"):
        v = _fma32(_fma32(c[..., 0], w, c[..., 1]), w, c[..., 2])
        rsqrt = (1.0 / np.sqrt(_fma32(v, v, np.float32(1)).astype(np.float64))).astype(np.float32)
        s = np.maximum(np.float32(0), _fma32(np.float32(0.5) * v, rsqrt, np.float32(0.5)))
    limit = _fma32(np.sign(c[..., 2]), np.float32(0.5), np.float32(0.5))
    return np.where(np.isinf(c[..., 2]), limit, s).astype(np.float32)


def srgb_model_eval_jit(coeffs: jt.Array3f, wavelengths):
    """s(λ) in Dr.Jit: coefficients ``jt.Array3f`` at wavelengths ``jt.Float`` or ``jt.Array4f``
    (nm), an array of the wavelengths' type."""
    v = dr.fma(dr.fma(coeffs.x, wavelengths, coeffs.y), wavelengths, coeffs.z)
    s = dr.fma(0.5 * v, dr.rsqrt(dr.fma(v, v, 1.0)), 0.5)
    # max(0, s) as a select: LLVM cannot select llvm.maximum here ("Cannot select: fmaximum",
    # as in pbr.bsdfs.layerlobes)
    s = dr.select(s > 0.0, s, 0.0)
    limit = dr.fma(dr.sign(coeffs.z), 0.5, 0.5)
    return dr.select(dr.isinf(coeffs.z), type(s)(limit), s)


def srgb_model_mean(coeffs) -> np.ndarray:
    """Mean of s over 16 wavelengths spaced evenly on [360, 830] nm (srgb_model_mean), (...,)."""
    s = srgb_model_eval(coeffs, np.broadcast_to(MEAN_WAVELENGTHS, np.shape(coeffs)[:-1] + (16,)))
    return s.mean(axis=-1, dtype=np.float32)
