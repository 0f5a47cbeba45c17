"""The CIE 1931 colour matching functions at sampled wavelengths, and the estimators that turn a
path's 4 spectral samples into XYZ, linear sRGB and luminance, as Mitsuba 3.9 computes them in
its spectral variants (include/mitsuba/core/spectrum.h: ``cie1931_xyz``, ``cie1931_y``,
``linear_rgb_rec``, ``spectrum_to_xyz``, ``spectrum_to_srgb``, ``luminance``), in Dr.Jit.

Mitsuba tabulates x̄, ȳ, z̄ every 5 nm on [360, 830] nm (95 float32 values each, from CIE's
1 nm table) and interpolates linearly, in float32:

    t = (λ − 360) · 94/470,   i = clamp(⌊t⌋, 0, 93),   f(λ) = (1 − (t − i)) fᵢ + (t − i) fᵢ₊₁,

0 outside [360, 830]. The tables are pbr's (pbr/color.py's cie_5nm, as pbr.core.spectrum reads
them): they equal Mitsuba's (src/core/spectrum.cpp ``cie1931_tbl``) in float32 but for z̄(650 nm),
2.1·10⁻²² in colour-science's table and 0 in Mitsuba's (neighbours ~10⁻⁵). The sRGB matching
functions are M_XYZ→sRGB applied to the tables (Mitsuba's ``CIE1932Tables::srgb``), then
interpolated the same way.

With λ_k drawn with density p (pbr.spectral.wavelengths) and values v_k = L(λ_k)/p(λ_k) (the
radiance times the sensor's wavelength weight, as Mitsuba's integrators pass it),

    XYZ ≈ (1/4) Σ_k (x̄, ȳ, z̄)(λ_k) v_k / Ȳ,   Ȳ = 106.7502593994140625

(``spectrum_to_xyz``; ``spectrum_to_srgb`` the same with the sRGB matching functions, which is
what Mitsuba's film receives). Ȳ (MI_CIE_Y_NORMALIZATION) is the 1000-point Riemann sum of ȳ
that ``spectrum_list_to_srgb`` integrates with (pbr.core.spectrum), not the integral of the
interpolated ȳ, 106.857: the expected Y of a unit spectrum is 106.857/106.750 = 1.0010.
``luminance`` is (1/4) Σ_k ȳ(λ_k) v_k, without 1/Ȳ, as in Mitsuba.
"""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import color
from .. import jit as jt
from ..core.spectrum import CIE_MAX, CIE_MIN, CIE_SAMPLES, CIE_Y_NORMALIZATION


def cie_table() -> np.ndarray:
    """x̄, ȳ, z̄ at 360, 365, …, 830 nm: (95, 3) float32."""
    return color.cie_5nm()[1].astype(np.float32)


def srgb_table() -> np.ndarray:
    """The linear sRGB matching functions at the table's wavelengths, M_XYZ→sRGB x̄ȳz̄ in
    float32: (95, 3)."""
    m = np.array(color.XYZ_TO_RGB, dtype=np.float32)
    return (cie_table() @ m.T).astype(np.float32)


def device_columns(table: np.ndarray) -> tuple:
    """The columns of a (95, k) table as jt.Float arrays, for lerp_table. Made once and kept
    (SpectralMode.curves): an array made from numpy while a kernel is traced maps the numpy
    buffer, and freeing it there stops a dr.freeze recording."""
    return tuple(jt.floats(table[:, j]) for j in range(table.shape[1]))


def lerp_table(column, wavelengths, active=True):
    """One table column (numpy, or jt.Float from device_columns) at wavelengths (``jt.Float``
    or ``jt.Array4f``, nm), linear between the 5 nm samples, 0 outside [360, 830] (and where
    not ``active``)."""
    table = column if isinstance(column, jt.Float) else jt.floats(column)
    if dr.depth_v(wavelengths) > 1:
        return type(wavelengths)(*[_lerp(table, wavelengths[k], active) for k in range(len(wavelengths))])
    return _lerp(table, wavelengths, active)


def _lerp(table: jt.Float, wavelengths: jt.Float, active) -> jt.Float:
    t = (wavelengths - CIE_MIN) * ((CIE_SAMPLES - 1) / (CIE_MAX - CIE_MIN))
    active = active & (wavelengths >= CIE_MIN) & (wavelengths <= CIE_MAX)
    i0 = jt.UInt32(dr.clip(jt.Int32(t), 0, CIE_SAMPLES - 2))
    v0 = dr.gather(jt.Float, table, i0, active)
    v1 = dr.gather(jt.Float, table, i0 + 1, active)
    w1 = t - jt.Float(i0)
    return dr.select(active, dr.fma(1.0 - w1, v0, w1 * v1), 0.0)


def cie1931_xyz(wavelengths, active=True) -> tuple:
    """(x̄, ȳ, z̄)(λ), each of the wavelengths' type (``jt.Float`` or ``jt.Array4f``)."""
    table = cie_table()
    return tuple(lerp_table(table[:, j], wavelengths, active) for j in range(3))


def cie1931_y(wavelengths, active=True):
    """ȳ(λ), of the wavelengths' type."""
    return lerp_table(cie_table()[:, 1], wavelengths, active)


def linear_rgb_rec(wavelengths, active=True, columns=None) -> tuple:
    """The linear sRGB (Rec. 709) matching functions (r̄, ḡ, b̄)(λ), each of the wavelengths' type
    (``columns``: device_columns(srgb_table()), else made here)."""
    columns = device_columns(srgb_table()) if columns is None else columns
    return tuple(lerp_table(c, wavelengths, active) for c in columns)


def mean4(a: jt.Array4f) -> jt.Float:
    """((a₀ + a₁) + (a₂ + a₃)) / 4, summed in the order of Mitsuba's dr::mean of a Spectrum."""
    return ((a[0] + a[1]) + (a[2] + a[3])) * 0.25


def _estimate(curves: tuple, values: jt.Array4f) -> jt.Array3f:
    """(1/4) Σ_k curve_j(λ_k) v_k / Ȳ for the three curves."""
    return jt.Array3f(*[mean4(c * values) * CIE_Y_NORMALIZATION for c in curves])


def spectrum_to_xyz(values: jt.Array4f, wavelengths: jt.Array4f, active=True) -> jt.Array3f:
    """CIE XYZ of a path's 4 spectral samples (values already divided by the wavelengths' pdf)."""
    return _estimate(cie1931_xyz(wavelengths, active), values)


def spectrum_to_srgb(values: jt.Array4f, wavelengths: jt.Array4f, active=True,
                     columns=None) -> jt.Array3f:
    """Linear sRGB of a path's 4 spectral samples (Mitsuba's integrators give the film this);
    ``columns`` as linear_rgb_rec's."""
    return _estimate(linear_rgb_rec(wavelengths, active, columns), values)


def luminance(values: jt.Array4f, wavelengths: jt.Array4f, active=True) -> jt.Float:
    """(1/4) Σ_k ȳ(λ_k) v_k, without 1/Ȳ (Mitsuba's luminance of a spectrum)."""
    return mean4(cie1931_y(wavelengths, active) * values)
