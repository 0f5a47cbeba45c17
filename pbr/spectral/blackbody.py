"""Spectral radiance of a blackbody, as Mitsuba 3.9's ``blackbody`` spectrum evaluates it
(src/spectra/blackbody.cpp, ``eval_impl``): Planck's law in W·m⁻²·sr⁻¹·nm⁻¹, unnormalised,

    B(λ, T) = 10⁻⁹ c₀ / (λ⁵ (exp(c₁ / (λ T)) − 1)),   λ in m (= 10⁻⁹ × the wavelength in nm),
    c₀ = 2 h c²,   c₁ = h c / k,

0 outside the plugin's range [wavelength_min, wavelength_max] (default [360, 830] nm); the
factor 10⁻⁹ turns the density per metre into one per nanometre. Mitsuba's constants (CODATA
2014) and its float32 arithmetic: c = 2.99792458·10⁸ m/s, h = 6.62607004·10⁻³⁴ J·s,
k = 1.38064852·10⁻²³ J/K, c₀ and c₁ rounded to float32 operation by operation as its
``constexpr static ScalarFloat`` members are.

pbr.color.planck_radiance is the same law with colour-science's constants (c₂ = 1.4388·10⁻²
m·K against Mitsuba's h c / k = 1.438777·10⁻² m·K): it is smaller than this by
1.58·10⁻⁵ x / (1 − e⁻ˣ) relative, x = c₁ / (λ T) (6·10⁻⁴ at 1000 K and 360 nm, 10⁻⁴ at 6500 K).
Mitsuba's spectral variants are matched here, not there.
"""
from __future__ import annotations

import drjit as dr
import numpy as np

from .wavelengths import CIE_MAX, CIE_MIN

#: Mitsuba's natural constants (BlackBodySpectrum::c, h, k): m/s, J·s, J/K.
SPEED_OF_LIGHT = 2.99792458e+8
PLANCK = 6.62607004e-34
BOLTZMANN = 1.38064852e-23


def radiation_constants() -> tuple[np.float32, np.float32]:
    """(c₀, c₁) = (2 h c², h c / k) in float32, rounded after each operation as Mitsuba does."""
    c, h, k = np.float32(SPEED_OF_LIGHT), np.float32(PLANCK), np.float32(BOLTZMANN)
    return np.float32(np.float32(2) * h * c * c), np.float32(h * c / k)


def blackbody_radiance(wavelengths, temperature: float, wavelength_range=(CIE_MIN, CIE_MAX)) -> np.ndarray:
    """B(λ, T) in float32 at wavelengths in nm (numpy), 0 outside ``wavelength_range``."""
    c0, c1 = radiation_constants()
    nm = np.asarray(wavelengths, dtype=np.float32)
    lam = nm * np.float32(1e-9)
    lam2 = lam * lam
    lam5 = lam2 * lam2 * lam
    with np.errstate(over="ignore"):               # exp overflows where λT is small: B → 0
        b = np.float32(1e-9) * c0 / (lam5 * (np.exp(c1 / (lam * np.float32(temperature))) - np.float32(1)))
    inside = (nm >= np.float32(wavelength_range[0])) & (nm <= np.float32(wavelength_range[1]))
    return np.where(inside, b, np.float32(0)).astype(np.float32)


def blackbody_radiance_jit(wavelengths, temperature: float, wavelength_range=(CIE_MIN, CIE_MAX)):
    """B(λ, T) in Dr.Jit at wavelengths in nm (``jt.Float`` or ``jt.Array4f``), 0 outside
    ``wavelength_range``."""
    c0, c1 = radiation_constants()
    scale = float(np.float32(1e-9) * c0)            # 1e-9f · c₀, one float32 rounding
    lam = wavelengths * 1e-9
    lam2 = dr.square(lam)
    lam5 = dr.square(lam2) * lam
    b = scale / (lam5 * (dr.exp(float(c1) / (lam * temperature)) - 1.0))
    inside = (wavelengths >= wavelength_range[0]) & (wavelengths <= wavelength_range[1])
    return dr.select(inside, b, 0.0)
