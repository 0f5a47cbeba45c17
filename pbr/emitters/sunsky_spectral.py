"""The sun and sky model in spectral mode, as Mitsuba's spectral variants evaluate it
(include/mitsuba/render/sunsky.h, ``eval`` with ``is_spectral_v``): the model's 11 channels
at λᵢ = 320 + 40 i nm (sunsky_data.spectral_tables), interpolated linearly at each of the
path's wavelengths λ:

    n = (λ − 320)/40,  valid where 0 ≤ n ≤ 10,  i = ⌊n⌋,  t = n − i,
    L(λ) = s_sky · lerp(L_sky,i, L_sky,i+1, t)
         + s_sun · lerp(L_sun,i, L_sun,i+1, t) · LD(λ) · (1 − cos α₀)/(1 − cos α)    (on the sun)

with L_sky,c the Hosek–Wilkie sky of channel c (sunsky_model.eval_sky's formula with channel
c's 9 coefficients and mean radiance, gathered per lane), L_sun,c the sun's irradiance E_c over
the real sun's solid angle 2π(1 − cos α₀), or with ``complex_sun`` the fitted polynomial
Σₖ xᵏ P[seg, c, k] in the elevation offset x of its segment, and LD(λ) = Σⱼ cosʲψ lerp(ld_i,
ld_i+1, t)[j] the limb darkening (1 without complex_sun). No CIE normalisation: the values
are radiances per nm. Channel i + 1 = 11 at n = 10 is read with weight 0 (as a masked gather).
"""
from __future__ import annotations

import math

import drjit as dr
import numpy as np

from .. import jit as jt
from . import sunsky_model as model
from .sunsky_sampling import safe_sqrt

#: the model's channels: 320, 360, …, 720 nm
FIRST_WAVELENGTH, WAVELENGTH_STEP, CHANNELS = 320.0, 40.0, 11
SKY_PARAMS, SUN_SEGMENTS, SUN_CONTROL_POINTS, SUN_LD_PARAMS = 9, 45, 4, 6


def channel_wavelengths() -> np.ndarray:
    return (FIRST_WAVELENGTH + WAVELENGTH_STEP * np.arange(CHANNELS)).astype(np.float32)


def _sky_channel(sky_params, sky_radiance, index, cos_theta, gamma, active):
    """L_sky of the channel ``index`` (jt.UInt32 per lane)."""
    p = [dr.gather(jt.Float, sky_params, index * SKY_PARAMS + j, active) for j in range(SKY_PARAMS)]
    r = dr.gather(jt.Float, sky_radiance, index, active)
    A, B, C, D, E, F, G, H, I = p
    cos_gamma = dr.cos(gamma)
    cos_gamma2 = dr.square(cos_gamma)
    c1 = 1.0 + A * dr.exp(B / (cos_theta + 0.01))
    chi = (1.0 + cos_gamma2) / dr.power(1.0 + dr.square(I) - 2.0 * I * cos_gamma, 1.5)
    c2 = C + D * dr.exp(E * gamma) + F * cos_gamma2 + G * chi + H * safe_sqrt(cos_theta)
    return c1 * c2 * r


def _sun_channel(emitter, sun_radiance, index, cos_theta, active):
    """L_sun of the channel ``index``: E_c / (2π(1 − cos α₀)), or the complex sun's polynomial."""
    if not emitter.complex_sun:
        return dr.gather(jt.Float, sun_radiance, index, active)
    elevation = 0.5 * math.pi - dr.acos(cos_theta)
    pos = jt.UInt32(dr.floor(dr.cbrt(2.0 * elevation / math.pi) * SUN_SEGMENTS))
    pos = dr.minimum(pos, SUN_SEGMENTS - 1)
    x = elevation - 0.5 * math.pi * dr.power(jt.Float(pos) / SUN_SEGMENTS, 3.0)
    base = pos * (CHANNELS * SUN_CONTROL_POINTS) + index * SUN_CONTROL_POINTS
    out = dr.zeros(jt.Float, dr.width(cos_theta))
    for k in range(SUN_CONTROL_POINTS):
        out = out + dr.power(x, float(k)) * dr.gather(jt.Float, emitter.sun_table, base + k, active)
    return dr.select(active, out, 0.0)


def _limb_darkening(emitter, low, high, t, gamma, active):
    cos_psi = model.sun_cos_psi(gamma, emitter.half_aperture)
    out = dr.zeros(jt.Float, dr.width(gamma))
    for j in range(SUN_LD_PARAMS):
        c = dr.lerp(dr.gather(jt.Float, emitter.sun_ld, low * SUN_LD_PARAMS + j, active),
                    dr.gather(jt.Float, emitter.sun_ld, high * SUN_LD_PARAMS + j, active), t)
        out = out + dr.power(cos_psi, float(j)) * c
    return dr.select(active, out, 0.0)


def radiance(emitter, sun, cos_theta, gamma, hit_sun, wavelengths, active):
    """L(λₖ) (jt.Array4f) of the sky and sun of ``emitter`` (a SunskyBase in spectral mode)
    from the direction at (cos θ, γ); ``sun``: its SunState, whose sky_params, sky_radiance
    and sun_radiance are the channel tables (jt.Float)."""
    out = []
    for k in range(len(wavelengths)):
        n = (wavelengths[k] - FIRST_WAVELENGTH) / WAVELENGTH_STEP
        valid = active & (n >= 0.0) & (n <= CHANNELS - 1)
        low = jt.UInt32(dr.floor(dr.select(valid, n, 0.0)))
        high = low + 1
        t = n - jt.Float(low)
        value = dr.zeros(jt.Float, dr.width(cos_theta))
        if emitter.sky_scale > 0:
            # channel 11 does not exist: at n = 10 its weight is 0, as Mitsuba's masked gather reads 0
            value = emitter.sky_scale * dr.lerp(
                _sky_channel(sun.sky_params, sun.sky_radiance, low, cos_theta, gamma, valid),
                _sky_channel(sun.sky_params, sun.sky_radiance, high, cos_theta, gamma, valid & (high < CHANNELS)), t)
        if emitter.sun_scale > 0:
            on_sun = hit_sun & valid
            sun_value = dr.lerp(_sun_channel(emitter, sun.sun_radiance, low, cos_theta, on_sun),
                                _sun_channel(emitter, sun.sun_radiance, high, cos_theta, on_sun & (high < CHANNELS)), t)
            if emitter.complex_sun:
                sun_value = sun_value * _limb_darkening(emitter, low, dr.minimum(high, CHANNELS - 1), t, gamma, on_sun)
            value = value + dr.select(on_sun, emitter.sun_factor * sun_value, 0.0)
        out.append(dr.select(valid, value, 0.0))
    return jt.Array4f(*out)
