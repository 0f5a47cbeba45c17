"""pbr.spectral.blackbody against Mitsuba 3.9.1's ``blackbody`` spectrum in scalar_spectral
(the Dr.Jit version bit for bit, the numpy one within float32 ulps), against Planck's law in
float64 with Mitsuba's constants, its units (the Stefan–Boltzmann law over a wide range), and
how pbr.color.planck_radiance (colour-science's constants) differs from it."""
import math

import numpy as np
import pytest

from pbr import color
from pbr import jit as jt
from pbr.spectral import blackbody as bb
from spectral_mitsuba import array4, lanes, scalar_spectral

TEMPERATURES = [300.0, 1000.0, 2700.0, 5000.0, 6504.0, 10000.0, 50000.0]


@pytest.fixture(scope="module")
def mi():
    with scalar_spectral() as m:
        yield m


def wavelengths():
    rng = np.random.default_rng(3)
    lam = np.concatenate([np.linspace(340, 850, 256), rng.uniform(360, 830, 252), [360, 830, 359.99, 830.01]])
    return lam.astype(np.float32).reshape(-1, 4)


def mitsuba_blackbody(mi, lam, props):
    emitter, si = mi.load_dict({"type": "blackbody", **props}), mi.SurfaceInteraction3f()
    out = []
    for w in lam:
        si.wavelengths = mi.Spectrum(*map(float, w))
        out.append(list(emitter.eval(si)))
    return np.array(out, np.float32)


def exponent(lam_nm, temperature):
    """x = hc / (λkT), float64."""
    return bb.PLANCK * bb.SPEED_OF_LIGHT / (np.asarray(lam_nm, np.float64) * 1e-9 * bb.BOLTZMANN * temperature)


def planck(lam_nm, temperature):
    """10⁻⁹ · 2hc² / (λ⁵ (exp(hc / (λkT)) − 1)) in float64, Mitsuba's constants, λ in m."""
    lam = np.asarray(lam_nm, np.float64) * 1e-9
    h, c, k = bb.PLANCK, bb.SPEED_OF_LIGHT, bb.BOLTZMANN
    return 1e-9 * 2 * h * c * c / (lam ** 5 * np.expm1(h * c / (lam * k * temperature)))


@pytest.mark.parametrize("temperature", TEMPERATURES)
def test_matches_mitsuba(mi, temperature):
    lam = wavelengths()
    theirs = mitsuba_blackbody(mi, lam, {"temperature": temperature})
    np.testing.assert_array_equal(lanes(bb.blackbody_radiance_jit(array4(lam), temperature)), theirs)
    # numpy's float32 exp overflows a little later than Dr.Jit's (x ≈ 88.7): compare below it
    finite = exponent(lam, temperature) < 88
    np.testing.assert_allclose(bb.blackbody_radiance(lam, temperature)[finite], theirs[finite], rtol=1e-6, atol=0)
    assert (theirs[(lam < 360) | (lam > 830)] == 0).all()
    assert (theirs[(lam >= 360) & (lam <= 830) & finite] > 0).all()


def test_wavelength_range_matches_mitsuba(mi):
    lam = wavelengths()
    props = {"temperature": 3200.0, "wavelength_min": 420.0, "wavelength_max": 700.0}
    theirs = mitsuba_blackbody(mi, lam, props)
    ours = lanes(bb.blackbody_radiance_jit(array4(lam), 3200.0, (420.0, 700.0)))
    np.testing.assert_array_equal(ours, theirs)
    assert (ours[(lam < 420) | (lam > 700)] == 0).all() and (ours[(lam >= 420) & (lam <= 700)] > 0).all()


@pytest.mark.parametrize("temperature", TEMPERATURES)
def test_is_plancks_law(temperature):
    """Within float32: the exponent x = hc/(λkT) carries a relative error of a few ulps, which
    exp turns into x · ε; where exp overflows float32 (x > 88.7, with B < 10⁻³⁰) the value is 0."""
    lam = np.linspace(360, 830, 471).astype(np.float32)
    x, exact = exponent(lam, temperature), planck(lam, temperature)
    for ours in (bb.blackbody_radiance(lam, temperature),
                 np.array(bb.blackbody_radiance_jit(jt.floats(lam), temperature), np.float64)):
        finite = x < 88
        assert (np.abs(ours[finite] / exact[finite] - 1) < 3e-7 * (4 + x[finite])).all()
        assert (ours[x > 89] == 0).all() and (exact[x > 89] < 1e-30).all()


def test_radiation_constants_are_float32_roundings():
    c0, c1 = bb.radiation_constants()
    h, c, k = bb.PLANCK, bb.SPEED_OF_LIGHT, bb.BOLTZMANN
    assert c0.dtype == np.float32 and c1.dtype == np.float32
    assert float(c0) == pytest.approx(2 * h * c * c, rel=3e-7)
    assert float(c1) == pytest.approx(h * c / k, rel=3e-7)


def test_units_are_watts_per_square_metre_steradian_nanometre():
    """π ∫ B dλ over 50 nm – 1 mm is the Stefan–Boltzmann exitance σT⁴ (σ = 2π⁵k⁴/(15h³c²)):
    the tails outside hold < 10⁻⁸ of it at 5000 K."""
    temperature = 5000.0
    lam = np.geomspace(50.0, 1e6, 200001)
    b = bb.blackbody_radiance(lam, temperature, (50.0, 1e6)).astype(np.float64)
    h, c, k = bb.PLANCK, bb.SPEED_OF_LIGHT, bb.BOLTZMANN
    sigma = 2 * math.pi ** 5 * k ** 4 / (15 * h ** 3 * c ** 2)
    assert math.pi * np.trapezoid(b, lam) == pytest.approx(sigma * temperature ** 4, rel=1e-5)


def test_pbr_color_planck_radiance_differs_by_its_constants():
    """pbr.color.planck_radiance is Planck's law with c₁/π = 3.741771·10⁻¹⁶/π and c₂ = 1.4388·10⁻²
    (colour-science's) where Mitsuba has 2hc² and hc/k = 1.438777·10⁻²: its ratio to Mitsuba's
    blackbody is the two laws' ratio in float64 (to float32: the exponents' rounding, x ≤ 40
    here): 1 − 1.58·10⁻⁵ x / (1 − e⁻ˣ) to first order, x = hc/(λkT); 6·10⁻⁴ off at 1000 K, 360 nm."""
    lam = np.linspace(360, 830, 95)
    h, c, k = bb.PLANCK, bb.SPEED_OF_LIGHT, bb.BOLTZMANN
    for temperature in (1000.0, 2700.0, 6504.0, 10000.0):
        lam_t = lam * 1e-9 * temperature
        law_ratio = (color.PLANCK_C1 / math.pi / (2 * h * c * c)
                     * np.expm1(h * c / (k * lam_t)) / np.expm1(color.PLANCK_C2 / lam_t))
        ratio = color.planck_radiance(lam, temperature) / bb.blackbody_radiance(lam, temperature)
        np.testing.assert_allclose(ratio, law_ratio, rtol=1e-5)
        x, delta = exponent(lam, temperature), color.PLANCK_C2 / (h * c / k) - 1
        assert (np.abs(ratio - 1 + delta * x / -np.expm1(-x)) < 3e-7 * (4 + x)).all()
