"""pbr.spectral.wavelengths against Mitsuba 3.9.1's scalar_spectral variant
(sample_rgb_spectrum, pdf_rgb_spectrum, a perspective sensor's sample_wavelengths), the pdf's
normalisation on [360, 830] nm, the weights as 1/pdf, the stratification of the 4 wavelengths,
and χ² tests of the sampling (one wavelength, and each of the 4 lanes)."""
import math

import numpy as np
import pytest

from pbr import jit as jt
from pbr.chi2 import chi2_sf, chi2_statistic
from pbr.spectral import wavelengths as wv
from spectral_mitsuba import lanes, scalar_spectral

#: λ tolerance, nm: 4 float32 ulps at 830 nm (atanh near ±1 amplifies its argument's rounding)
WAVELENGTH_ATOL = 2.5e-4
#: weight tolerance, relative: cosh² turns a λ error δ into a relative 2·0.0072·tanh·δ < 4·10⁻⁶
WEIGHT_RTOL = 4e-6


@pytest.fixture(scope="module")
def mi():
    with scalar_spectral() as m:
        yield m


def samples():
    u = np.concatenate([np.linspace(0, 1, 1001), np.random.default_rng(2).random(1000),
                        [0.25, 0.5, 0.75, 1 - 2 ** -24, 2 ** -24]])
    return u.astype(np.float32)


def cdf(wavelengths):
    """P(λ) = (tanh(0.0072 (λ − 538)) + 0.8569106254698279) / 1.8275019724092267, float64."""
    return (np.tanh(0.0072 * (np.asarray(wavelengths, np.float64) - 538)) + 0.8569106254698279) / 1.8275019724092267


def test_sample_rgb_spectrum_matches_mitsuba(mi):
    u = samples()
    lam, weight = (np.array(a, np.float32) for a in wv.sample_rgb_spectrum(jt.floats(u)))
    theirs = np.array([mi.sample_rgb_spectrum(float(x)) for x in u], np.float32)
    np.testing.assert_allclose(lam, theirs[:, 0], rtol=0, atol=WAVELENGTH_ATOL)
    np.testing.assert_allclose(weight, theirs[:, 1], rtol=WEIGHT_RTOL)
    assert lam.min() >= 360 - WAVELENGTH_ATOL and lam.max() <= 830 + WAVELENGTH_ATOL


def test_pdf_matches_mitsuba(mi):
    lam = np.concatenate([np.linspace(300, 900, 2401), [360, 830, np.nextafter(np.float32(360), 0),
                                                        np.nextafter(np.float32(830), np.float32(1e4))]])
    lam = lam.astype(np.float32)
    ours = np.array(wv.pdf_rgb_spectrum(jt.floats(lam)), np.float32)
    theirs = np.array([mi.pdf_rgb_spectrum(float(x)) for x in lam], np.float32)
    np.testing.assert_array_equal(ours, theirs)
    assert (ours[(lam < 360) | (lam > 830)] == 0).all() and (ours[(lam >= 360) & (lam <= 830)] > 0).all()


def test_pdf_integrates_to_one():
    """∫ p dλ over [360, 830] (composite Simpson, 4·10⁴ intervals, on float32 values) is 1
    (the literals' rounding: < 10⁻⁶), and the cdf's closed form is 0 and 1 at the ends."""
    lam = np.linspace(360.0, 830.0, 40001)
    p = np.array(wv.pdf_rgb_spectrum(jt.floats(lam)), np.float64)
    h = lam[1] - lam[0]
    integral = h / 3 * (p[0] + p[-1] + 4 * p[1:-1:2].sum() + 2 * p[2:-1:2].sum())
    assert abs(integral - 1) < 2e-6, integral
    assert cdf(360) == pytest.approx(0, abs=1e-9) and cdf(830) == pytest.approx(1, abs=1e-9)


def test_weights_are_the_inverse_pdf():
    lam, weight = wv.sample_rgb_spectrum(jt.floats(samples()))
    product = np.array(weight, np.float64) * np.array(wv.pdf_rgb_spectrum(lam), np.float64)
    np.testing.assert_allclose(product, 1, rtol=4e-7 * 8)


def test_sensor_wavelengths_match_mitsuba(mi):
    u = samples()
    lam, weight = wv.sample_wavelengths(jt.floats(u))
    sensor, si = mi.load_dict({"type": "perspective"}), mi.SurfaceInteraction3f()
    theirs = [sensor.sample_wavelengths(si, float(x)) for x in u]
    np.testing.assert_allclose(lanes(lam), np.array([list(a) for a, _ in theirs], np.float32),
                               rtol=0, atol=WAVELENGTH_ATOL)
    np.testing.assert_allclose(lanes(weight), np.array([list(b) for _, b in theirs], np.float32),
                               rtol=WEIGHT_RTOL)


def test_the_four_wavelengths_are_shifted_strata():
    """P(λ_k) − P(λ_0) ≡ k/4 (mod 1): the lanes are u + k/4 mapped through P⁻¹."""
    u = samples()
    shifted = lanes(wv.sample_shifted(jt.floats(u)))
    np.testing.assert_array_equal(shifted[:, 0], u)
    assert (shifted >= 0).all() and (shifted <= 1).all()
    p = cdf(lanes(wv.sample_wavelengths(jt.floats(u))[0]))
    steps = np.mod(p - p[:, :1] + 1e-9, 1.0)
    np.testing.assert_allclose(steps, np.broadcast_to([0, 0.25, 0.5, 0.75], steps.shape), atol=1e-5)


def bin_masses(edges, pdf):
    """∫ pdf over each bin (Simpson's rule on 64 intervals per bin), float64."""
    t = np.linspace(0, 1, 65)
    x = edges[:-1, None] + (edges[1:] - edges[:-1])[:, None] * t
    p = np.array(pdf(jt.floats(x.ravel())), np.float64).reshape(x.shape)
    w = np.ones(65)
    w[1:-1:2], w[2:-1:2] = 4, 2
    return (p * w).sum(axis=1) * (edges[1:] - edges[:-1]) / (3 * 64)


def chi2_p_value(lam, pdf, bins=96):
    edges = np.linspace(360.0, 830.0, bins + 1)
    observed = np.histogram(np.asarray(lam, np.float64), bins=edges)[0].astype(np.float64)
    stat, dof, _ = chi2_statistic(observed, lam.size * bin_masses(edges, pdf), 5.0)
    return chi2_sf(stat, dof)


def wrong_pdf(lam):
    """A density of the same family with a 3 % wider lobe, normalised on [360, 830]."""
    a = 0.0072 / 1.03
    norm = a / (math.tanh(a * 292) + math.tanh(a * 178))
    tmp = 1 / np.cosh(a * (np.array(lam, np.float64) - 538))
    return jt.floats(norm * tmp * tmp)


N = 300_000


def test_chi2_sample_rgb_spectrum():
    u = np.random.default_rng(11).random(N).astype(np.float32)
    lam = np.array(wv.sample_rgb_spectrum(jt.floats(u))[0], np.float32)
    assert chi2_p_value(lam, wv.pdf_rgb_spectrum) > 0.01
    assert chi2_p_value(lam, wrong_pdf) < 1e-6          # the test can fail


def test_chi2_each_of_the_four_wavelengths():
    u = np.random.default_rng(12).random(N).astype(np.float32)
    lam = lanes(wv.sample_wavelengths(jt.floats(u))[0])
    significance = 1 - (1 - 0.01) ** (1 / 4)            # Šidák, 4 tests
    for k in range(4):
        assert chi2_p_value(lam[:, k], wv.pdf_rgb_spectrum) > significance, k
