"""Colour constants and CIE tables: linear Rec.709/sRGB ↔ CIE XYZ, luminance, the CIE 1931
colour matching functions, D65, the CIE 1924 photopic curve and Planck's law.

The matrices are Mitsuba's (``srgb_to_xyz``/``xyz_to_srgb`` in include/mitsuba/core/color.h,
ITU-R BT.709 primaries, D65 white). The tables ship with pbr as data (pbr/data/*.csv, written
by tools/make_cie_tables.py from colour-science), so that loading and rendering a scene never
imports colour-science.
"""
from __future__ import annotations

import functools
import math
from pathlib import Path

import drjit as dr
import numpy as np

#: Linear Rec.709 RGB -> CIE XYZ.
RGB_TO_XYZ = ((0.412453, 0.357580, 0.180423),
              (0.212671, 0.715160, 0.072169),
              (0.019334, 0.119193, 0.950227))

#: CIE XYZ -> linear Rec.709 RGB (float32 literals, as in Mitsuba).
XYZ_TO_RGB = ((3.240479, -1.537150, -0.498535),
              (-0.969256, 1.875991, 0.041556),
              (0.055648, -0.204043, 1.057311))

#: Y of linear Rec.709 RGB: the middle row of RGB_TO_XYZ (Mitsuba's luminance()).
LUMINANCE = RGB_TO_XYZ[1]

#: Maximum luminous efficacy of radiation, lm/W (photopic, at 555 nm).
K_M = 683.0

#: Planck's law constants as colour-science's planck_law uses them: c1 = 2πhc² (W·m²),
#: c2 = hc/k (m·K).
PLANCK_C1 = 3.741771e-16
PLANCK_C2 = 1.4388e-2

_DATA = Path(__file__).resolve().parent / "data"


def luminance(rgb) -> np.ndarray:
    """Y of linear RGB values (..., 3)."""
    return np.asarray(rgb, dtype=np.float64) @ np.asarray(LUMINANCE)


@functools.lru_cache(maxsize=1)
def cie_5nm() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(wavelengths 360, 365, ..., 830 nm; x̄ȳz̄ as (95, 3); D65 as (95,))."""
    t = np.loadtxt(_DATA / "cie_5nm.csv", delimiter=",", skiprows=1)
    return t[:, 0], t[:, 1:4], t[:, 4]


@functools.lru_cache(maxsize=1)
def photopic_1nm() -> tuple[np.ndarray, np.ndarray]:
    """(wavelengths 360, 361, ..., 830 nm; V(λ), the CIE 1924 photopic curve)."""
    t = np.loadtxt(_DATA / "cie_photopic_1nm.csv", delimiter=",", skiprows=1)
    return t[:, 0], t[:, 1]


def photopic_efficiency(wavelengths) -> np.ndarray:
    """V(λ) at the given wavelengths in nm, linearly interpolated; 0 outside 360–830 nm."""
    wl, v = photopic_1nm()
    return np.interp(np.asarray(wavelengths, dtype=np.float64), wl, v, left=0.0, right=0.0)


def planck_radiance(wavelengths, temperature: float) -> np.ndarray:
    """Spectral radiance of a blackbody, B(λ, T) = c1 / (π λ⁵ (exp(c2 / (λ T)) − 1)), in
    W/(m²·sr·nm) at wavelengths in nm (colour-science's planck_law, per nm)."""
    lam = np.asarray(wavelengths, dtype=np.float64) * 1e-9
    with np.errstate(over="ignore"):                  # exp overflows at low T: B → 0
        b = PLANCK_C1 / (math.pi * lam ** 5) / np.expm1(PLANCK_C2 / (lam * temperature))
    return b * 1e-9


def luminance_jit(c):
    """Y of a Dr.Jit RGB value (Array3f or any indexable triple)."""
    return dr.fma(c[0], LUMINANCE[0], dr.fma(c[1], LUMINANCE[1], c[2] * LUMINANCE[2]))


def to_srgb(linear) -> np.ndarray:
    """sRGB encoding (IEC 61966-2-1): 12.92 L for L <= 0.0031308, else 1.055 L^(1/2.4) - 0.055."""
    x = np.asarray(linear, dtype=np.float64)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.abs(x) ** (1 / 2.4) - 0.055)


def from_srgb(encoded) -> np.ndarray:
    """sRGB decoding, the inverse of to_srgb: V / 12.92 for V <= 0.04045, else ((V + 0.055) / 1.055)^2.4."""
    v = np.asarray(encoded, dtype=np.float64)
    return np.where(v <= 0.04045, v / 12.92, ((np.abs(v) + 0.055) / 1.055) ** 2.4)
