"""The Hosek–Wilkie sky (2012) and sun (2013) radiance models, in RGB, as Mitsuba 3.9 fits them.

Per emitter, the tables (pbr.emitters.sunsky_data) are collapsed once, in float32:

* turbidity T ∈ [1, 10] and ground albedo a ∈ [0, 1] (per channel) interpolate the sky tables
  linearly (index T − 1, then a);
* the sun elevation η = π/2 − θ_sun picks the sky's coefficients on a quintic Bézier curve in
  x = (2η/π)^(1/3): c(x) = Σₖ C(5, k) xᵏ (1 − x)⁵⁻ᵏ cₖ;
* the 9 coefficients A…I and the mean radiance R of each channel give, for a view direction at
  zenith angle θ and angle γ from the sun,

      L_sky = (1 + A exp(B / (cos θ + 0.01)))
              · (C + D exp(E γ) + F cos²γ + G χ(I, γ) + H √cos θ) · R,
      χ(I, γ) = (1 + cos²γ) / (1 + I² − 2 I cos γ)^(3/2).

The sun is a disk of half-aperture α (0.2679° by default) with constant radiance: the tabulated
spectral irradiance of the 11 model wavelengths (320…720 nm, every 40 nm), projected onto
Rec.709 by the CIE tables, divided by the disk's solid angle 2π(1 − cos α₀) of the real sun.
``complex_sun`` instead evaluates the fitted polynomial in the view elevation with limb
darkening baked in: a piecewise cubic over 45 segments in (2 elevation/π)^(1/3), times a
quintic in cos ψ = √(1 − sin²γ / sin²α).

Everything is finally multiplied by Mitsuba's CIE Y normalisation 1/106.75 (and the sun by
SPEC_TO_RGB_SUN_CONV = 467.07), as Mitsuba's RGB variants do.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt
from ..color import XYZ_TO_RGB, cie_5nm
from .sunsky_sampling import safe_sqrt

f32 = np.float32

WAVELENGTHS = np.arange(320, 721, 40, dtype=np.float32)   # the model's 11 wavelengths, nm
TURBIDITY_LEVELS = 10
SKY_CONTROL_POINTS = 6
SUN_SEGMENTS = 45
SUN_CONTROL_POINTS = 4
SUN_LD_PARAMS = 6
MPDF_ELEVATIONS = 30

#: half-aperture of the real sun, radians (Mitsuba: π · (0.5 · 0.5358) / 180 in double)
SUN_HALF_APERTURE = math.pi * (0.5 * 0.5358) / 180
SPEC_TO_RGB_SUN_CONV = f32(467.069280386)
CIE_Y_NORMALIZATION = f32(1.0 / 106.7502593994140625)
MIN_SAMPLING_ETA = f32(2.0 * math.pi / 180)
MAX_SAMPLING_ETA = f32(88.0 * math.pi / 180)
ONE_MINUS_EPS = 1.0 - 2.0 ** -24


def take_interp(table: np.ndarray, pos) -> np.ndarray:
    """Linear interpolation along axis 0 at the fractional index ``pos`` (a scalar, or an array
    broadcast against the remaining axes), as Dr.Jit's take_interp: index i = clip(⌊pos⌋, 0,
    n − 2), weight pos − i (so pos beyond the ends extrapolates from the end segment)."""
    pos = np.asarray(pos, dtype=np.float32)
    i = np.clip(np.trunc(pos).astype(np.int64), 0, table.shape[0] - 2)
    w1 = (pos - i.astype(np.float32)).astype(np.float32)
    w0 = f32(1) - w1
    if pos.ndim:
        rest = table.shape[1:]
        flat = table.reshape(table.shape[0], -1)
        i, w0, w1 = (np.broadcast_to(np.asarray(a), rest).reshape(-1) for a in (i, w0, w1))
        cols = np.arange(flat.shape[1])
        return (flat[i, cols] * w0 + flat[i + 1, cols] * w1).astype(np.float32).reshape(rest)
    return (table[i] * w0 + table[i + 1] * w1).astype(np.float32)


def bezier(table: np.ndarray, eta: float) -> np.ndarray:
    """Σₖ C(5, k) xᵏ (1 − x)⁵⁻ᵏ table[k], x = min((2η/π)^(1/3), 1 − ε) (Mitsuba's bezier_interp)."""
    x = min(np.cbrt(f32(2 / math.pi) * f32(eta)), f32(1) - f32(2.0 ** -24))
    coefs = (1, 5, 10, 10, 5, 1)
    x_pow, x_pow_inv, inv_scale = f32(1), f32(1 - x) ** f32(5), f32(1) / f32(1 - x)
    out = np.zeros(table.shape[1:], np.float32)
    for k in range(SKY_CONTROL_POINTS):
        out = out + f32(coefs[k]) * x_pow * x_pow_inv * table[k]
        x_pow, x_pow_inv = f32(x_pow * x), f32(x_pow_inv * inv_scale)
    return out.astype(np.float32)


def sky_control_points(tables, turbidity: float, albedo: np.ndarray):
    """-> (coefficients (6, C, 9), mean radiance (6, C)): the sky's Bézier control points in η
    at the turbidity and the per-channel albedo (C = 3 channels, or 11 wavelengths)."""
    def collapse(table):
        t = take_interp(table, f32(turbidity) - f32(1))                  # (2, 6, 3, ...)
        channel_albedo = albedo.astype(np.float32).reshape((1, albedo.size) + (1,) * (t.ndim - 3))
        a = np.broadcast_to(channel_albedo, t.shape[1:])
        return take_interp(t, a)
    return collapse(tables["sky_params"]), collapse(tables["sky_rad"])


def sky_coefficients(tables, turbidity: float, albedo: np.ndarray, eta: float):
    """-> (9 coefficients per channel (3, 9), mean radiance per channel (3,)) for sun elevation η."""
    params, radiance = sky_control_points(tables, turbidity, albedo)
    return bezier(params, eta), bezier(radiance, eta)


def bezier_lanes(points: np.ndarray, eta) -> np.ndarray:
    """bezier() per lane: η a jt.Float; -> an object array of points.shape[1:] jt.Floats."""
    x = dr.cbrt((2 / math.pi) * eta)
    x = dr.select(x < ONE_MINUS_EPS, x, ONE_MINUS_EPS)      # a select: see sunsky_base.atan2
    coefs = (1, 5, 10, 10, 5, 1)
    x_pow, x_pow_inv, inv_scale = jt.Float(1.0), dr.power(1.0 - x, 5), dr.rcp(1.0 - x)
    basis = []
    for k in range(SKY_CONTROL_POINTS):
        basis.append(coefs[k] * x_pow * x_pow_inv)
        x_pow, x_pow_inv = x_pow * x, x_pow_inv * inv_scale
    flat = points.reshape(SKY_CONTROL_POINTS, -1)
    out = np.empty(flat.shape[1], dtype=object)
    for j in range(flat.shape[1]):
        out[j] = sum((basis[k] * float(flat[k, j]) for k in range(1, SKY_CONTROL_POINTS)),
                     basis[0] * float(flat[0, j]))
    return out.reshape(points.shape[1:])


def mixture_weights(tables, turbidity: float, eta: float) -> np.ndarray:
    """The 5 parameters of the sky's sampling mixture for elevation η (Mitsuba's extract_mpdf_params)."""
    e = f32(MPDF_ELEVATIONS - 1) * np.clip((f32(eta) - MIN_SAMPLING_ETA)
                                           / (MAX_SAMPLING_ETA - MIN_SAMPLING_ETA), f32(0), f32(1))
    t = np.clip(f32(turbidity) - f32(1), f32(0), f32(TURBIDITY_LEVELS - 1))
    return take_interp(take_interp(tables["mpdf_weights"], e), t)


def irradiance_spectra(tables, turbidity: float, eta: float) -> tuple[np.ndarray, np.ndarray]:
    """(sky, sun) spectral irradiance at the 11 wavelengths for elevation η (3° steps from 2°)."""
    angle = np.clip((f32(eta) * f32(180 / math.pi) - f32(2)) / f32(3), f32(0),
                    f32(MPDF_ELEVATIONS) - f32(1 - 2.0 ** -24))
    def at(table):
        return take_interp(take_interp(table, f32(turbidity) - f32(1)), angle)
    return at(tables["sky_irradiance"]), at(tables["sun_irradiance"])


def _cie_at_wavelengths() -> tuple[np.ndarray, np.ndarray]:
    """(ȳ, Rec.709 matching functions (11, 3)) at the model's wavelengths; 0 below 360 nm."""
    wl, xyz, _ = cie_5nm()
    xyz = xyz.astype(np.float32)
    rgb = (xyz @ np.asarray(XYZ_TO_RGB, dtype=np.float32).T).astype(np.float32)
    y, m = np.zeros(len(WAVELENGTHS), np.float32), np.zeros((len(WAVELENGTHS), 3), np.float32)
    for k, w in enumerate(WAVELENGTHS):
        if wl[0] <= w <= wl[-1]:
            j = int(np.argmin(np.abs(wl - w)))
            y[k], m[k] = xyz[j, 1], rgb[j]
    return y, m


def spectral_luminance(spectrum: np.ndarray) -> float:
    """Mitsuba's luminance(spectrum, wavelengths) of the 11 samples: mean of ȳ(λ) · s(λ)."""
    y, _ = _cie_at_wavelengths()
    return float(np.mean(y * spectrum, dtype=np.float32))


def spectrum_to_rgb_unnormalised(spectrum: np.ndarray) -> np.ndarray:
    """Mean of the Rec.709 matching functions times the 11 samples (Mitsuba's spectrum_to_srgb
    without its CIE Y normalisation, which the sun's radiance applies later)."""
    _, m = _cie_at_wavelengths()
    return np.mean(m * spectrum[:, None], axis=0, dtype=np.float32)


def area_ratio(half_aperture: float) -> float:
    """(1 − cos α₀) / (1 − cos α): keeps the sun's irradiance fixed as its aperture changes."""
    return float((f32(1) - np.cos(f32(SUN_HALF_APERTURE))) / (f32(1) - np.cos(f32(half_aperture))))


# ------------------------------------------------------------------ per-direction radiance

def eval_sky(cos_theta, gamma, params, radiance):
    """L_sky per channel (see the module docstring); params: 3 × 9 coefficients, radiance: 3
    (floats, or jt.Floats per lane)."""
    cos_gamma = dr.cos(gamma)
    cos_gamma2 = dr.square(cos_gamma)
    sqrt_cos_theta = safe_sqrt(cos_theta)
    out = []
    for c in range(3):
        A, B, C, D, E, F, G, H, I = params[c]
        c1 = 1.0 + A * dr.exp(B / (cos_theta + 0.01))
        chi = (1.0 + cos_gamma2) / dr.power(1.0 + I * I - 2.0 * I * cos_gamma, 1.5)
        c2 = C + D * dr.exp(E * gamma) + F * cos_gamma2 + G * chi + H * sqrt_cos_theta
        out.append(c1 * c2 * radiance[c])
    return jt.Spectrum(*out)


def sun_cos_psi(gamma, half_aperture: float):
    """cos ψ = √(1 − sin²γ / sin²α): the cosine of the angle on the solar disk (limb darkening)."""
    sin_a = math.sin(half_aperture)
    return safe_sqrt(1.0 - dr.square(dr.sin(gamma)) / (sin_a * sin_a))


def eval_complex_sun(sun_table, cos_theta, gamma, half_aperture: float, active):
    """The fitted sun radiance with limb darkening, per channel (Mitsuba's RGB eval_sun):
    Σ_{k,j} x^k cos^j ψ · table[segment, c, k, j], x = elevation − (π/2)(segment/45)³;
    ``sun_table``: the (45, 3, 4, 6) table at the turbidity, flattened into a jt.Float."""
    elevation = 0.5 * math.pi - dr.acos(cos_theta)
    pos = jt.UInt32(dr.floor(dr.cbrt(2.0 * elevation / math.pi) * SUN_SEGMENTS))
    pos = dr.minimum(pos, SUN_SEGMENTS - 1)
    x = elevation - 0.5 * math.pi * dr.power(jt.Float(pos) / SUN_SEGMENTS, 3.0)
    cos_psi = sun_cos_psi(gamma, half_aperture)
    base = pos * (3 * SUN_CONTROL_POINTS * SUN_LD_PARAMS)
    out = []
    for c in range(3):
        acc = dr.zeros(jt.Float, dr.width(cos_theta))
        x_k = jt.Float(1.0)
        for k in range(SUN_CONTROL_POINTS):
            psi_j = jt.Float(1.0)
            for j in range(SUN_LD_PARAMS):
                idx = base + (c * SUN_CONTROL_POINTS + k) * SUN_LD_PARAMS + j
                acc += x_k * psi_j * dr.gather(jt.Float, sun_table, idx, active)
                psi_j = psi_j * cos_psi
            x_k = x_k * x
        out.append(dr.select(active, acc, 0.0))
    return jt.Spectrum(*out)


# ------------------------------------------------------------------ per-elevation tables
@dataclass(frozen=True)
class LaneTable:
    """Rows of a (n, c) table in a Dr.Jit array, made once: an array made from numpy while a
    kernel is traced maps the numpy buffer, and freeing it there stops a dr.freeze recording."""
    data: object    # jt.Float, n·c values, row after row
    n: int
    c: int

    @staticmethod
    def of(values: np.ndarray) -> "LaneTable":
        n, c = values.shape
        return LaneTable(jt.floats(np.asarray(values, dtype=np.float32).reshape(-1)), n, c)


def texture_linear_lanes(values: LaneTable, u, active=True) -> list:
    """A 1D Dr.Jit texture of the rows of ``values`` (n, c) with linear filtering and clamped
    wrapping, at u ∈ [0, 1] per lane (a jt.Float): texel i's centre at (i + ½)/n, so x = u·n
    − ½, rows ⌊x⌋ and ⌊x⌋ + 1 (clamped to 0…n − 1) weighted 1 − (x − ⌊x⌋) and x − ⌊x⌋
    (Mitsuba's timed_sunsky tables). -> one jt.Float per column, 0 in inactive lanes (Dr.Jit's
    masked lookup)."""
    table, n, c = values.data, values.n, values.c
    x = u * n - 0.5
    i = jt.Int32(dr.floor(x))
    w1 = x - jt.Float(i)
    w0 = 1.0 - w1
    clamp = lambda k: jt.UInt32(dr.select(k < 0, 0, dr.select(k > n - 1, n - 1, k)))
    i0, i1 = clamp(i) * c, clamp(i + 1) * c
    return [dr.fma(w0, dr.gather(jt.Float, table, i0 + j, active), w1 * dr.gather(jt.Float, table, i1 + j, active))
            for j in range(c)]


def elevation_tables(tables, turbidity: float, sky_scale: float, sun_scale: float):
    """(probability of sampling the sky (30,), the sun's RGB irradiance (30, 3), the sky
    mixture's weights (30, 5)) at the 30 tabulated sun elevations 2°, 5°, …, 89°, as
    Mitsuba's timed_sunsky tabulates them: w_sky = Y_sky s_sky / (Y_sky s_sky + Y_sun s_sun)
    (0 where not finite; no aperture ratio on the sun, unlike sunsky)."""
    t = f32(turbidity) - f32(1)
    sky_irr = take_interp(tables["sky_irradiance"], t)
    sun_irr = take_interp(tables["sun_irradiance"], t)
    sky_w = np.zeros(MPDF_ELEVATIONS, np.float32)
    with np.errstate(divide="ignore", invalid="ignore"):
        for i in range(MPDF_ELEVATIONS):
            sky_lum = f32(sky_scale) * f32(spectral_luminance(sky_irr[i]))
            sun_lum = f32(sun_scale) * f32(spectral_luminance(sun_irr[i]))
            w = sky_lum / (sky_lum + sun_lum)
            sky_w[i] = w if np.isfinite(w) else 0.0
    sun_rgb = np.stack([spectrum_to_rgb_unnormalised(sun_irr[i]) for i in range(MPDF_ELEVATIONS)])
    turb = np.clip(t, f32(0), f32(TURBIDITY_LEVELS - 1))
    mpdf = np.stack([take_interp(tables["mpdf_weights"][i], turb) for i in range(MPDF_ELEVATIONS)])
    return sky_w, sun_rgb.astype(np.float32), mpdf.astype(np.float32)
