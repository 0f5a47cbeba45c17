"""pbr.spectral.cie against Mitsuba 3.9.1's scalar_spectral variant (cie1931_xyz, cie1931_y,
linear_rgb_rec, spectrum_to_xyz, spectrum_to_srgb, luminance: bit for bit, but z̄ near 650 nm,
where colour-science's table has 2.1·10⁻²² and Mitsuba's 0), against colour-science's 1 nm CIE
1931 table (equal at the 5 nm nodes, within the linear interpolation's error bound between
them), and the estimators' expectations for a unit spectrum and D65 within three standard
errors."""
import warnings

import numpy as np
import pytest

from pbr import color
from pbr import jit as jt
from pbr.core import spectrum as spectra
from pbr.spectral import cie
from pbr.spectral import wavelengths as wv
from spectral_mitsuba import array4, lanes, rows, scalar_spectral

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    import colour

#: |z̄ difference| allowed: colour-science's z̄(650 nm) = 2.1·10⁻²², 0 in Mitsuba's table
Z650 = 2.2e-22


@pytest.fixture(scope="module")
def mi():
    with scalar_spectral() as m:
        yield m


def wavelengths():
    rng = np.random.default_rng(3)
    return np.concatenate([np.linspace(350, 840, 981), rng.uniform(355, 835, 1000),
                           [360, 830, np.nextafter(np.float32(830), np.float32(1e4))]]).astype(np.float32)


def test_matching_functions_match_mitsuba(mi):
    lam = wavelengths()
    xyz = rows(cie.cie1931_xyz(jt.floats(lam)))
    np.testing.assert_allclose(xyz, np.array([list(mi.cie1931_xyz(float(x))) for x in lam], np.float32),
                               rtol=0, atol=Z650)
    np.testing.assert_array_equal(np.array(cie.cie1931_y(jt.floats(lam)), np.float32),
                                  np.array([mi.cie1931_y(float(x)) for x in lam], np.float32))
    np.testing.assert_array_equal(rows(cie.linear_rgb_rec(jt.floats(lam))),
                                  np.array([list(mi.linear_rgb_rec(float(x))) for x in lam], np.float32))
    assert (xyz[(lam < 360) | (lam > 830)] == 0).all()


def test_four_wavelengths_are_four_lookups():
    lam = wavelengths()[:1980].reshape(-1, 4)
    for ours, one in zip(cie.cie1931_xyz(array4(lam)), cie.cie1931_xyz(jt.floats(lam.ravel()))):
        np.testing.assert_array_equal(lanes(ours), np.array(one, np.float32).reshape(-1, 4))


def path_samples(n, seed):
    """Wavelengths of n paths (4 each) as a sensor draws them, their weights 1/p, and values."""
    rng = np.random.default_rng(seed)
    lam, weight = wv.sample_wavelengths(jt.floats(rng.random(n)))
    return lam, weight, rng.uniform(0, 3, (n, 4)).astype(np.float32)


def test_estimators_match_mitsuba(mi):
    lam, _, values = path_samples(600, 4)
    v, wl = array4(values), lanes(lam)
    pairs = [(mi.Spectrum(*map(float, a)), mi.Spectrum(*map(float, b))) for a, b in zip(values, wl)]
    np.testing.assert_array_equal(rows(cie.spectrum_to_xyz(v, lam)),
                                  np.array([list(mi.spectrum_to_xyz(a, b)) for a, b in pairs], np.float32))
    np.testing.assert_array_equal(rows(cie.spectrum_to_srgb(v, lam)),
                                  np.array([list(mi.spectrum_to_srgb(a, b)) for a, b in pairs], np.float32))
    np.testing.assert_array_equal(np.array(cie.luminance(v, lam), np.float32),
                                  np.array([mi.luminance(a, b) for a, b in pairs], np.float32))


def test_table_is_colour_sciences_cie_1931_observer():
    """At the 5 nm nodes the curves are colour-science's to float32; between them the linear
    interpolation is within its error bound h²/8 · max|f''| (h = 5 nm, f'' from the 1 nm table's
    second differences over the interval and a nanometre either side)."""
    lam = np.arange(360, 831).astype(np.float64)
    ref = np.asarray(colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"][lam])
    ours = rows(cie.cie1931_xyz(jt.floats(lam))).astype(np.float64)
    np.testing.assert_allclose(ours[::5], ref[::5], rtol=1.2e-7, atol=Z650)
    second = np.abs(ref[2:] - 2 * ref[1:-1] + ref[:-2])           # at lam[1:-1]
    bound = np.zeros_like(ref)
    for j in range(94):
        m = second[max(5 * j - 1, 0):min(5 * j + 5, second.shape[0] - 1) + 1].max(axis=0)
        bound[5 * j:5 * j + 6] = np.maximum(bound[5 * j:5 * j + 6], 25 / 8 * m)
    assert (np.abs(ours - ref) <= bound + 1e-7).all()


def interpolated_integral(spectrum):
    """(1/Ȳ) ∫ (x̄, ȳ, z̄) s dλ over [360, 830] of the interpolated tables (pbr.core.spectrum's,
    float64), by the trapezoidal rule on 0.025 nm steps (their products are piecewise quadratic:
    error < 10⁻⁷)."""
    lam = np.linspace(360.0, 830.0, 18801)
    return np.trapezoid(spectra.cie1931_xyz(lam) * spectrum(lam)[:, None], lam, axis=0) * spectra.CIE_Y_NORMALIZATION


def monte_carlo(estimator, spectrum, n=500_000, seed=9):
    """Mean and standard error over n paths of estimator(s(λ)/p(λ), λ)."""
    lam, weight, _ = path_samples(n, seed)
    s = array4(spectrum(lanes(lam).astype(np.float64).ravel()).reshape(-1, 4))
    per_path = rows(estimator(s * weight, lam)).astype(np.float64)
    return per_path.mean(axis=0), per_path.std(axis=0) / np.sqrt(n)


def test_unit_spectrum_has_the_luminance_of_the_normalisation():
    """A unit spectrum: E[XYZ] = ∫ x̄ȳz̄ dλ / Ȳ, Y = 106.857 / 106.750 (Ȳ, Mitsuba's
    MI_CIE_Y_NORMALIZATION, is a Riemann sum of ȳ, pbr.core.spectrum.spectrum_list_to_srgb's)."""
    expected = interpolated_integral(np.ones_like)
    assert expected[1] == pytest.approx(106.857029 / 106.7502593994140625, rel=1e-6)
    mean, se = monte_carlo(cie.spectrum_to_xyz, np.ones_like)
    assert (np.abs(mean - expected) < 3 * se).all(), (mean, expected, se)


def test_d65_is_the_d65_white_point():
    """D65 (Mitsuba's normalised table): its XYZ by quadrature has colour-science's D65
    chromaticity to the 4 digits the standard gives, its sRGB is grey to 2·10⁻³, and
    spectrum_to_xyz / spectrum_to_srgb estimate them within three standard errors."""
    expected = interpolated_integral(spectra.cie_d65)
    xy = expected[:2] / expected.sum()
    white = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]
    np.testing.assert_allclose(xy, white, atol=1e-4)
    rgb = np.array(color.XYZ_TO_RGB) @ expected
    np.testing.assert_allclose(rgb, expected[1], atol=2e-3)
    for estimator, target in [(cie.spectrum_to_xyz, expected), (cie.spectrum_to_srgb, rgb)]:
        mean, se = monte_carlo(estimator, spectra.cie_d65)
        assert (np.abs(mean - target) < 3 * se).all(), (estimator.__name__, mean, target, se)
