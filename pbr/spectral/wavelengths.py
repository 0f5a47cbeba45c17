"""The wavelengths a spectral path carries: Mitsuba 3.9's visible-range importance sampling
(``sample_rgb_spectrum``, ``pdf_rgb_spectrum`` in include/mitsuba/core/spectrum.h, after
Radziszewski, Boryczko and Alda, "An Improved Technique for Full Spectral Rendering") and the
4 wavelengths a sensor draws from one sample (``Sensor::sample_wavelengths`` in
src/render/sensor.cpp, ``sample_wavelength`` and ``math::sample_shifted``).

The density, on [360, 830] nm and 0 outside it (λ in nm),

    p(λ) = 0.003939804229326285 / cosh²(0.0072 (λ − 538)),

has the cdf P(λ) = (tanh(0.0072 (λ − 538)) + 0.8569106254698279) / 1.8275019724092267, and
sampling inverts it:

    λ(u) = 538 − atanh(0.8569106254698279 − 1.8275019724092267 u) / 0.0072,
    w(u) = 1 / p(λ) = 253.82 cosh²(0.0072 (λ − 538)),

all in float32 with Mitsuba's literals (1/0.0072 written 138.88888888888889). The weight is
returned without the range test that p(λ) has.

A sensor without a spectral response function turns its one sample u into 4 correlated,
stratified samples u_k = u + k/4 (k = 0…3; u_k − 1 where u_k > 1) and each into a wavelength
and weight as above: the 4 lanes of a ``jt.Array4f``.
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt

#: Mitsuba's CIE range, nm (MI_CIE_MIN, MI_CIE_MAX).
CIE_MIN, CIE_MAX = 360.0, 830.0
#: Wavelengths per path (Mitsuba's Spectrum<Float, 4>).
WAVELENGTH_COUNT = 4


def sample_rgb_spectrum(sample):
    """(λ, 1/p(λ)) for uniform samples in [0, 1] (``jt.Float`` or ``jt.Array4f``)."""
    wavelengths = 538.0 - dr.atanh(0.8569106254698279 - 1.8275019724092267 * sample) * 138.88888888888889
    tmp = dr.cosh(0.0072 * (wavelengths - 538.0))
    return wavelengths, 253.82 * tmp * tmp


def pdf_rgb_spectrum(wavelengths):
    """p(λ) per wavelength (``jt.Float`` or ``jt.Array4f``), 0 outside [360, 830] nm."""
    tmp = dr.rcp(dr.cosh(0.0072 * (wavelengths - 538.0)))
    inside = (wavelengths >= CIE_MIN) & (wavelengths <= CIE_MAX)
    return dr.select(inside, 0.003939804229326285 * tmp * tmp, 0.0)


def sample_shifted(sample: jt.Float) -> jt.Array4f:
    """u_k = u + k/4, k = 0…3, minus 1 where above 1 (math::sample_shifted)."""
    value = jt.Array4f(*[sample + k / WAVELENGTH_COUNT for k in range(WAVELENGTH_COUNT)])
    return dr.select(value > 1.0, value - 1.0, value)


def sample_wavelengths(sample: jt.Float):
    """The 4 wavelengths (``jt.Array4f``, nm) and their weights 1/p(λ) that a sensor without a
    spectral response function draws from one uniform sample per path."""
    return sample_rgb_spectrum(sample_shifted(sample))


def terminate_secondary(beta, terminate, terminated=None):
    """(β, terminated) after a vertex whose lobes disperse (``terminate``, jt.Bool): pbrt-v4's
    ``SampledWavelengths::TerminateSecondary`` on a path's throughput. From there on only the
    primary wavelength λ₀ is followed; as its pdf becomes p(λ₀)/4 and the others' 0, β₀ is
    multiplied by 4 and β₁…β₃ by 0. λ₀ alone has density p, so the film's
    (1/4) Σₖ w(λₖ) L(λₖ) stays an unbiased estimate. Once per path: lanes already
    ``terminated`` (jt.Bool, None: none) are left alone."""
    now = terminate if terminated is None else terminate & ~terminated
    factor = jt.Array4f(float(WAVELENGTH_COUNT), 0.0, 0.0, 0.0)
    beta = dr.select(now, beta * factor, beta)
    return beta, now if terminated is None else terminated | now
