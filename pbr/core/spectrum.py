"""Mitsuba spectra in a scene, turned into the linear sRGB values Mitsuba's RGB variants use.

Mitsuba (src/core/properties.cpp ``get_texture_impl``, src/core/spectrum.cpp
``spectrum_list_to_srgb``) pre-integrates a sampled spectrum s(λ) against the CIE 1931
2° colour matching functions (x̄, ȳ, z̄), tabulated every 5 nm on [360, 830] nm and
interpolated linearly:

    XYZ = Σᵢ (x̄, ȳ, z̄)(λᵢ) s(λᵢ) w(λᵢ) · (830 − 360) / (N · ∫ȳ),   N = 1000 samples
    λᵢ  = 360 + i/(N − 1) · 470,  terms with λᵢ outside the spectrum's range skipped

then RGB = M_XYZ→sRGB · XYZ. A reflectance is weighted by the normalised D65 illuminant
w = D65 / ∫D65 ȳ (so s ≡ 1 gives white) and clamped to [0, 1]; an emission spectrum has
w = 1 and only negative components clamped. A constant spectrum is its value for a
reflectance, but ``value · M_XYZ→sRGB (1, 1, 1)`` (a purple-ish grey) for an emitter, as
a flat emission spectrum is not white under sRGB's D65 white point.

The CIE tables are pbr's data (pbr/color.py); Mitsuba stores them as float32, and so do we.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from .. import color

CIE_MIN, CIE_MAX = 360.0, 830.0
#: A plugin class's ``modes`` when it renders in every colour mode (pbr.spectral.mode; the
#: loader refuses a plugin in a mode its class does not list, default ("rgb",)).
ALL_MODES = ("rgb", "spectral", "mono")
CIE_SAMPLES = 95                                  # every 5 nm
# Mitsuba's normalisations: 1/∫ȳ dλ and 1/∫D65 ȳ dλ (MI_CIE_Y_NORMALIZATION,
# MI_CIE_D65_NORMALIZATION in include/mitsuba/core/spectrum.h).
CIE_Y_NORMALIZATION = 1.0 / 106.7502593994140625
CIE_D65_NORMALIZATION = 1.0 / 98.99741751876255
INTEGRATION_STEPS = 1000

# ITU-R BT.709 primaries, D65 white (float32 literals, as in Mitsuba's xyz_to_srgb).
XYZ_TO_SRGB = np.array(color.XYZ_TO_RGB, dtype=np.float32).astype(np.float64)

_AS_PROPERTY = ("; give the samples as a property, <spectrum name=\"...\" value=\"λ1:v1, "
                "λ2:v2, ...\"/>, which is integrated against the CIE curves into an RGB colour")

#: Spectrum plugins that Mitsuba's RGB variants load but cannot evaluate: rendering with one
#: fails there (their eval() throws), and so it does in pbr (textures.base.SpectralOnlyTexture).
SPECTRAL_ONLY = {
    "blackbody": "Mitsuba's RGB variants cannot evaluate a blackbody spectrum "
                 "('Not implemented for non-spectral modes'); pbr renders RGB only",
    "regular": "Mitsuba's RGB variants cannot evaluate a regular spectrum plugin "
               "('RegularSpectrum::eval(): not implemented!'); pbr renders RGB only" + _AS_PROPERTY,
    "irregular": "Mitsuba's RGB variants cannot evaluate an irregular spectrum plugin "
                 "('IrregularSpectrum::eval(): not implemented!'); pbr renders RGB only" + _AS_PROPERTY,
}


@dataclass(frozen=True)
class Spectrum:
    """A ``<spectrum>`` value: constant (``wavelengths is None``, one value) or sampled
    at increasing wavelengths (nm), linear in between and zero outside."""
    wavelengths: np.ndarray | None
    values: np.ndarray

    @property
    def is_uniform(self) -> bool:
        return self.wavelengths is None

    def __eq__(self, other) -> bool:
        if not isinstance(other, Spectrum) or self.is_uniform != other.is_uniform:
            return False
        return (np.array_equal(self.values, other.values) and
                (self.is_uniform or np.array_equal(self.wavelengths, other.wavelengths)))

    __hash__ = None


def uniform(value: float) -> Spectrum:
    return Spectrum(None, np.array([float(value)]))


def sampled(wavelengths, values) -> Spectrum:
    """A sampled spectrum; at least two samples, wavelengths strictly increasing."""
    w = np.asarray(wavelengths, dtype=np.float64).reshape(-1)
    v = np.asarray(values, dtype=np.float64).reshape(-1)
    if w.size != v.size:
        raise ValueError(f"{w.size} wavelengths but {v.size} values")
    if w.size < 2:
        raise ValueError(f"a sampled spectrum needs at least two wavelength:value pairs, got {w.size}")
    if not (np.all(np.isfinite(w)) and np.all(np.isfinite(v))):
        raise ValueError("spectrum has non-finite wavelengths or values")
    if np.any(np.diff(w) <= 0):
        raise ValueError(f"wavelengths {w.tolist()} are not strictly increasing")
    return Spectrum(w, v)


def from_pairs(pairs) -> Spectrum:
    """From a sequence of (wavelength, value) pairs (the dict form)."""
    rows = []
    for p in pairs:
        p = tuple(p)
        if len(p) != 2:
            raise ValueError(f"spectrum entry {p!r} is not a (wavelength, value) pair")
        rows.append((float(p[0]), float(p[1])))
    return sampled([r[0] for r in rows], [r[1] for r in rows])


def parse(text: str) -> Spectrum:
    """XML ``value``: ``"0.5"`` (constant) or ``"400:0.1, 500:0.3, ..."``."""
    tokens = text.replace(",", " ").split()
    if len(tokens) == 1 and ":" not in tokens[0]:
        try:
            return uniform(float(tokens[0]))
        except ValueError:
            raise ValueError(f"could not parse spectrum value {text!r}") from None
    wl, vals = [], []
    for tok in tokens:
        parts = tok.split(":")
        try:
            if len(parts) != 2:
                raise ValueError
            wl.append(float(parts[0]))
            vals.append(float(parts[1]))
        except ValueError:
            raise ValueError(f"spectrum entry {tok!r} in {text!r} is not a wavelength:value pair") from None
    return sampled(wl, vals)


def read_spd(path: str) -> Spectrum:
    """A ``.spd`` file: lines "wavelength value"; '#' starts a comment line."""
    wl, vals = [], []
    with open(path, encoding="utf-8") as f:
        for lineno, line in enumerate(f, 1):
            if line.startswith("#") or not line.strip():
                continue
            cols = line.split()
            try:
                wl.append(float(cols[0]))
                vals.append(float(cols[1]))
            except (ValueError, IndexError):
                raise ValueError(f"{path}:{lineno}: expected 'wavelength value', got {line.strip()!r}") from None
    try:
        return sampled(wl, vals)
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None


# -- CIE tables ----------------------------------------------------------------------------

@functools.lru_cache(maxsize=1)
def cie_tables() -> tuple[np.ndarray, np.ndarray]:
    """(x̄ȳz̄ as 95×3, D65 as 95) at 360, 365, ..., 830 nm, float32 values as float64."""
    _, xyz, d65 = color.cie_5nm()
    return xyz.astype(np.float32).astype(np.float64), d65.astype(np.float32).astype(np.float64)


def _lerp_table(table: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Linear interpolation in a 5 nm table; zero outside [360, 830]."""
    t = (w - CIE_MIN) * ((CIE_SAMPLES - 1) / (CIE_MAX - CIE_MIN))
    i0 = np.clip(t.astype(np.int64), 0, CIE_SAMPLES - 2)
    f = t - i0
    if table.ndim == 2:
        f = f[:, None]
    v = (1.0 - f) * table[i0] + f * table[i0 + 1]
    inside = (w >= CIE_MIN) & (w <= CIE_MAX)
    return np.where(inside[:, None] if table.ndim == 2 else inside, v, 0.0)


def cie1931_xyz(w) -> np.ndarray:
    return _lerp_table(cie_tables()[0], np.atleast_1d(np.asarray(w, np.float64)))


def cie_d65(w) -> np.ndarray:
    """D65 normalised to unit luminance."""
    return _lerp_table(cie_tables()[1], np.atleast_1d(np.asarray(w, np.float64))) * CIE_D65_NORMALIZATION


# -- conversion ------------------------------------------------------------------------------

def spectrum_list_to_srgb(wavelengths, values, *, bounded: bool, d65: bool) -> tuple[np.ndarray, bool]:
    """Linear sRGB of a sampled spectrum (the sum in the module docstring), and whether
    it was clamped (to [0, 1] if ``bounded``, else to ≥ 0)."""
    wl = np.asarray(wavelengths, np.float64)
    vals = np.asarray(values, np.float64)
    w = CIE_MIN + np.arange(INTEGRATION_STEPS) / (INTEGRATION_STEPS - 1) * (CIE_MAX - CIE_MIN)
    w = w[(w >= wl[0]) & (w <= wl[-1])]
    s = np.interp(w, wl, vals)
    weight = cie_d65(w) if d65 else 1.0
    xyz = (cie1931_xyz(w) * (s * weight)[:, None]).sum(axis=0)
    xyz *= (CIE_MAX - CIE_MIN) * CIE_Y_NORMALIZATION / INTEGRATION_STEPS
    rgb = XYZ_TO_SRGB @ xyz
    clipped = np.clip(rgb, 0.0, 1.0) if bounded else np.maximum(rgb, 0.0)
    return clipped, bool(np.any(clipped != rgb))


def to_srgb(spectrum: Spectrum, *, emissive: bool, unbounded: bool = False) -> tuple[np.ndarray, bool]:
    """RGB of a ``<spectrum>`` as Mitsuba's RGB variants build it, and whether it was
    clamped out of gamut. ``emissive``: the value of an emitter's radiance/intensity;
    ``unbounded``: a quantity not limited to [0, 1] (e.g. an index of refraction)."""
    if spectrum.is_uniform:
        v = float(spectrum.values[0])
        if emissive:
            return v * (XYZ_TO_SRGB @ np.ones(3)), False
        return np.full(3, v), False
    return spectrum_list_to_srgb(spectrum.wavelengths, spectrum.values,
                                 bounded=not (emissive or unbounded), d65=not emissive)
