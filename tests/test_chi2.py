"""The chi^2 tester itself: its statistics, its quadrature, its power and its checks.

(Every warp passing it is tested in test_warp.py.)
"""
import drjit as dr
import numpy as np
import pytest

from pbr import jit as jt
from pbr import warp
from pbr.chi2 import (INTEGRAL_TOL, ChiSquareTest, PlanarDomain, SphericalDomain,
                      chi2_sf, chi2_statistic)


def test_chi2_sf_matches_scipy():
    stats = pytest.importorskip("scipy.stats")
    for dof in (1, 2, 7, 100, 961, 10_200):
        for x in (0.01 * dof, 0.5 * dof, dof, dof + 3 * np.sqrt(2 * dof), 2.0 * dof + 10):
            # Both are double-precision series / continued fractions converged to ~1e-15.
            assert chi2_sf(x, dof) == pytest.approx(stats.chi2.sf(x, dof), rel=1e-9, abs=1e-300)


def test_chi2_sf_limits():
    assert chi2_sf(0.0, 5) == 1.0
    assert chi2_sf(np.inf, 5) == 0.0
    with pytest.raises(ValueError, match="dof"):
        chi2_sf(1.0, 0)


def test_statistic_pools_small_cells():
    # Sorted by E: 1, 2, 3 (< 5) pool into one group (E 6, O 7); 10 and 20 stand alone.
    stat, dof, pooled = chi2_statistic(np.array([12.0, 0, 3, 4, 18]),
                                       np.array([10.0, 1, 2, 3, 20]), 5.0)
    assert stat == pytest.approx(1 / 6 + 4 / 10 + 4 / 20)
    assert (dof, pooled) == (2, 3)
    # A short last pool (E 3) joins the next cell: groups (E 13, O 11) and (E 20, O 21).
    stat, dof, pooled = chi2_statistic(np.array([1.0, 1, 9, 21]), np.array([1.0, 2, 10, 20]), 5.0)
    assert stat == pytest.approx(4 / 13 + 1 / 20)
    assert (dof, pooled) == (1, 2)
    # Cells with O = E = 0 do not count.
    stat, dof, _ = chi2_statistic(np.array([0.0, 9, 11]), np.array([0.0, 10, 10]), 5.0)
    assert (stat, dof) == (pytest.approx(0.2), 1)


def analytic_cone_cells(test, cos_cutoff):
    """Exact mass of every (phi, cos theta) cell under the uniform cone pdf."""
    rows, cols = test.shape
    z = np.linspace(-1, 1, rows + 1)
    overlap = np.clip(np.minimum(z[1:], 1) - np.maximum(z[:-1], cos_cutoff), 0, None)
    return np.repeat((overlap / (1 - cos_cutoff) / cols)[:, None], cols, axis=1)


@pytest.mark.parametrize("cos_cutoff", [0.95, 0.3])
def test_quadrature_follows_jumps(cos_cutoff):
    """The cone's rim cuts through a row of cells; the adaptive quadrature still gets
    each cell's mass and the total right."""
    test = ChiSquareTest(SphericalDomain(), None,
                         lambda v: warp.square_to_uniform_cone_pdf(v, cos_cutoff), sample_count=1)
    test.tabulate_pdf()
    exact = analytic_cone_cells(test, cos_cutoff)
    # Per cell <= 2e-6 of the total mass: 2 counts per million samples, far below the
    # Poisson noise (~60) of a rim cell's count. Measured: 9e-7.
    assert np.abs(test.pdf - exact).max() <= 2e-6
    # Total <= 2e-4 (measured 9e-5), so INTEGRAL_TOL leaves a wide margin.
    assert abs(test.pdf.sum() - 1) <= 2e-4 < INTEGRAL_TOL


# --- power: wrong pdfs must be rejected ----------------------------------------------

def test_rejects_cosine_samples_against_uniform_pdf():
    test = ChiSquareTest(SphericalDomain(), warp.square_to_cosine_hemisphere,
                         warp.square_to_uniform_hemisphere_pdf)
    assert not test.run()
    assert test.p_value < 1e-100
    assert abs(test.integral - 1) < INTEGRAL_TOL  # rejected by the statistic itself


def cap_pdf(excess):
    """Uniform sphere pdf, (1 + excess) times higher on the cap z > 0.5 (mass 1/4)
    and lower elsewhere so that it still integrates to 1."""
    def pdf(v):
        return dr.select(v.z > 0.5, (1 + excess) / (4 * dr.pi), (1 - excess / 3) / (4 * dr.pi))
    return pdf


@pytest.mark.slow
@pytest.mark.parametrize("excess", [0.0, 0.02])
def test_detects_two_percent_error_in_one_region(excess):
    """A pdf 2 % too high on a quarter of the sphere (and normalised) fails; the correct
    pdf passes in the same configuration.

    Non-centrality N sum (p - q)^2 / q = N (0.25 / 1.02 + 0.75 / 0.993 / 9) 0.02^2 = 526
    at N = 4e6, 31 x 31 cells (dof 960): chi^2 ~ 1486 +- 62 against a 1 % critical
    value of 1065, so the rejection (power > 1 - 1e-9) does not hinge on the seed.
    """
    test = ChiSquareTest(SphericalDomain(), warp.square_to_uniform_sphere, cap_pdf(excess),
                         sample_count=4_000_000, res=31)
    passed = test.run()
    assert abs(test.integral - 1) < INTEGRAL_TOL
    if excess == 0:
        assert passed, "\n".join(test.messages)
    else:
        assert not passed
        assert test.p_value < 0.01


# --- sanity checks ---------------------------------------------------------------------

def run_messages(*args, **kwargs):
    test = ChiSquareTest(*args, **kwargs)
    return test.run(), "\n".join(test.messages)


def test_nan_samples_fail():
    def sample(u):
        v = warp.square_to_uniform_sphere(u)
        return dr.select(u.x < 1e-3, dr.nan, v)
    passed, messages = run_messages(SphericalDomain(), sample, warp.square_to_uniform_sphere_pdf,
                                    sample_count=100_000, res=21)
    assert not passed
    assert "NaN" in messages


def test_samples_off_the_sphere_fail():
    def sample(u):
        return warp.square_to_uniform_sphere(u) * dr.select(u.x < 1e-3, 1.01, 1.0)
    passed, messages = run_messages(SphericalDomain(), sample, warp.square_to_uniform_sphere_pdf,
                                    sample_count=100_000, res=21)
    assert not passed
    assert "outside the domain" in messages


def test_samples_outside_planar_bounds_fail():
    passed, messages = run_messages(PlanarDomain(((0, 0), (1, 1))), warp.square_to_uniform_disk,
                                    warp.square_to_uniform_disk_pdf, sample_count=100_000, res=21)
    assert not passed
    assert "outside the domain" in messages


def test_pdf_integrating_to_two_fails():
    passed, messages = run_messages(SphericalDomain(), warp.square_to_uniform_sphere,
                                    lambda v: 2 * warp.square_to_uniform_sphere_pdf(v),
                                    sample_count=100_000, res=21)
    assert not passed
    assert "integrates to 2.000" in messages


def test_nan_pdf_fails():
    passed, messages = run_messages(SphericalDomain(), warp.square_to_uniform_sphere,
                                    lambda v: dr.select(v.z > 0.9, dr.nan, dr.inv_four_pi),
                                    sample_count=100_000, res=21)
    assert not passed
    assert "not finite" in messages


def absorbing_cosine(absorbed):
    """Cosine sampling that fails (returns the zero vector) when u0 < absorbed."""
    def sample(s):
        u0, u = s
        return dr.select(u0 < absorbed, jt.Array3f(0), warp.square_to_cosine_hemisphere(u))
    return sample


def scaled_cosine_pdf(scale):
    return lambda v: scale * warp.square_to_cosine_hemisphere_pdf(v)


def test_failed_samples_need_defective():
    passed, messages = run_messages(SphericalDomain(), absorbing_cosine(0.3), scaled_cosine_pdf(0.7),
                                    sample_dim=3)
    assert not passed
    assert "not declared defective" in messages


@pytest.mark.parametrize("claimed, expect_pass", [(0.7, True), (0.68, False)])
def test_defective_distribution(claimed, expect_pass):
    """30 % absorbed: the pdf must integrate to 0.7 and the failures fill the 'no
    sample' cell. Claiming 0.68 (3 % low everywhere) is rejected."""
    test = ChiSquareTest(SphericalDomain(), absorbing_cosine(0.3), scaled_cosine_pdf(claimed),
                         sample_dim=3, defective=True)
    assert test.run() == expect_pass, "\n".join(test.messages)
    assert test.missing / test.sample_count == pytest.approx(0.3, abs=0.002)  # ~4 sigma


def test_defective_distribution_with_shaped_support():
    """Samples with u.x < 0.3 fail; the pdf of the rest is the cosine pdf restricted to
    directions whose inverse warp has u.x >= 0.3 (a curved jump through cells)."""
    def sample(u):
        return dr.select(u.x < 0.3, jt.Array3f(0), warp.square_to_cosine_hemisphere(u))

    def pdf(v):
        kept = warp.cosine_hemisphere_to_square(v).x >= 0.3
        return dr.select(kept & (v.z >= 0), warp.square_to_cosine_hemisphere_pdf(v), 0.0)

    test = ChiSquareTest(SphericalDomain(), sample, pdf, defective=True)
    assert test.run(), "\n".join(test.messages)
    assert test.integral == pytest.approx(0.7, abs=1e-3)
