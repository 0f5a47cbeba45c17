"""Beckmann visible-normal sampling at grazing incidence (silhouettes: cos θi down to
0.001), at α = 0.3 and anisotropic α: pbr's sampled normals, densities and roughconductor
samples against Mitsuba's value by value, and the samples of the distribution and of
roughconductor against the density they are drawn from (χ²).

The visible-normal density D_wi(m) = G1(wi, m) |wi·m| D(m) / cos θi holds with Smith's
exact G1; pdf() uses Walter et al.'s rational fit of it, as Mitsuba, so the χ² tests
compare the samples with pdf() rescaled by G1_exact(wi) / G1_fit(wi) (G1(wi, m) depends on
m only through the side test wi·m > 0, which the sampler never violates)."""

import math

import mitsuba as mi
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.bsdfs.base import BSDFContext
from pbr.bsdfs.microfacet import MicrofacetDistribution
from pbr.chi2 import ChiSquareTest, SphericalDomain
from test_bsdf_rough import chi2_sampler, exact_g1_pdf, sampling_slack
from test_bsdf_smooth import assert_eval_pdf_close, assert_samples_match, direction, eval_pdf_both, run_sample
from test_microfacet import close, open_unit_square, smith_g1_exact

mi.set_variant("llvm_ad_rgb")

ALPHAS = [(0.3, 0.3), (0.3, 0.1), (0.05, 0.5)]          # α_u == α_v: one 'alpha'
GRAZING_COS = (0.02, 0.01, 0.003, 0.001)


def ours(au, av):
    return MicrofacetDistribution("beckmann", au, av, True, isotropic=(au == av))


def theirs(au, av):
    if au == av:
        return mi.MicrofacetDistribution(mi.MicrofacetType.Beckmann, au, True)
    return mi.MicrofacetDistribution(mi.MicrofacetType.Beckmann, au, av, True)


def grazing_wi(n_per_cos, seed):
    """Directions at each cos θi of GRAZING_COS, with random azimuths."""
    phi = np.random.default_rng(seed).uniform(-math.pi, math.pi, n_per_cos * len(GRAZING_COS))
    cos = np.repeat(GRAZING_COS, n_per_cos)
    sin = np.sqrt(1 - cos ** 2)
    return np.array([sin * np.cos(phi), sin * np.sin(phi), cos], np.float32)


def ab_id(c):
    return f"{c[0]}-{c[1]}"


@pytest.mark.parametrize("alphas", ALPHAS, ids=ab_id)
def test_grazing_samples_match_mitsuba(alphas):
    """Same u, same normal (to |Δm| m_z <= 1e-5, as test_microfacet.py); the sample's
    density is Mitsuba's pdf() there, and D, pdf() agree at random normals."""
    a, b = ours(*alphas), theirs(*alphas)
    wi = grazing_wi(5_000, 1)
    u = np.random.default_rng(2).random((2, wi.shape[1])).astype(np.float32)
    m_a, pdf_a = a.sample(jt.Array3f(wi), jt.Array2f(u))
    m_b, pdf_b = b.sample(mi.Vector3f(wi), mi.Point2f(u))
    m_a_np, m_b_np = np.asarray(m_a), np.asarray(m_b)
    assert np.all(m_a_np[2] > 0) and np.all(np.asarray(pdf_a) > 0)
    dm = np.abs(m_a_np - m_b_np).max(axis=0) * m_a_np[2]
    assert dm.max() <= 1e-5, f"sampled normals differ: {dm.max()} at {np.argmax(dm)}"
    close(pdf_a, b.pdf(mi.Vector3f(wi), mi.Vector3f(m_a_np)), "sample pdf vs Mitsuba's pdf()")
    close(pdf_a, pdf_b, "sample pdf vs Mitsuba's sample pdf")
    m = np.ascontiguousarray(m_a_np[:, ::-1])          # other lanes' normals
    close(a.eval(jt.Array3f(m)), b.eval(mi.Vector3f(m)), "D")
    close(a.pdf(jt.Array3f(wi), jt.Array3f(m)), b.pdf(mi.Vector3f(wi), mi.Vector3f(m)), "pdf")


def conductor(au, av):
    d = {"type": "roughconductor", "distribution": "beckmann", "material": "Cu"}
    return {**d, "alpha": au} if au == av else {**d, "alpha_u": au, "alpha_v": av}


@pytest.mark.parametrize("alphas", ALPHAS, ids=ab_id)
def test_roughconductor_grazing_matches_mitsuba(alphas):
    """roughconductor's sample() (wo, weight, pdf) and eval()/pdf() at grazing wi."""
    d = conductor(*alphas)
    ours_b, theirs_b = pbr.load_dict(d), mi.load_dict(d)
    wi = grazing_wi(5_000, 3)
    rng = np.random.default_rng(4)
    s1, s2 = rng.random(wi.shape[1]).astype(np.float32), rng.random((2, wi.shape[1])).astype(np.float32)
    a, b = run_sample(ours_b, theirs_b, wi, s1, s2)
    assert_samples_match(a, b, rel_slack=sampling_slack(d, wi, a, alpha=min(alphas)))
    # wo: the sampled ones of other lanes (where the lobe is), so eval and pdf see it
    wo = np.roll(a["wo"], 1, axis=1)
    f_a, p_a, f_b, p_b = eval_pdf_both(ours_b, theirs_b, wi, wo)
    assert_eval_pdf_close(f_a, p_a, f_b, p_b)


def exact_visible_density(distr, alphas, wi):
    """pdf() with the fitted G1(wi) replaced by the exact one (the module docstring)."""
    up = np.array(wi, np.float64)[:, None]
    g1_fit = float(np.asarray(distr.smith_g1(jt.Array3f(*wi), jt.Array3f(0, 0, 1)))[0])
    scale = float(smith_g1_exact("beckmann", *alphas, up, np.array([[0], [0], [1.0]]))[0]) / g1_fit
    wi_j = jt.Array3f(*wi)
    return lambda m: distr.pdf(wi_j, m) * scale


CHI2_CASES = [(al, c, phi) for al in ALPHAS[:2] for c in (0.05, 0.01, 0.002) for phi in (0.0, 1.2)]


@pytest.mark.slow
@pytest.mark.parametrize("alphas, cos_i, phi", CHI2_CASES, ids=lambda x: ab_id(x) if isinstance(x, tuple) else str(x))
def test_visible_normals_chi2_at_grazing(alphas, cos_i, phi):
    distr = ours(*alphas)
    wi = direction(cos_i, phi)
    wi_j = jt.Array3f(*wi)
    test = ChiSquareTest(SphericalDomain(), lambda u: distr.sample(wi_j, open_unit_square(u))[0],
                         exact_visible_density(distr, alphas, wi), sample_count=300_000, res=51)
    assert test.run(test_count=len(CHI2_CASES)), "\n".join(test.messages)


CONDUCTOR_CASES = [(al, c) for al in ALPHAS[:2] for c in (0.05, 0.01, 0.002)]


@pytest.mark.slow
@pytest.mark.parametrize("alphas, cos_i", CONDUCTOR_CASES, ids=lambda x: ab_id(x) if isinstance(x, tuple) else str(x))
def test_roughconductor_chi2_at_grazing(alphas, cos_i):
    """Failed samples (wo below the horizon: 0.5 % of them at cos θi = 0.05) are the
    defective cell, expected N (1 − ∫ pdf)."""
    bsdf = pbr.load_dict(conductor(*alphas))
    wi, ctx = direction(cos_i), BSDFContext()
    test = ChiSquareTest(SphericalDomain(), chi2_sampler(bsdf, wi, ctx), exact_g1_pdf(bsdf, wi, ctx),
                         sample_dim=3, sample_count=300_000, res=51, defective=True)
    assert test.run(test_count=len(CONDUCTOR_CASES)), "\n".join(test.messages)


def test_chi2_at_grazing_rejects_a_10_percent_rougher_density():
    """Power at cos θi = 0.01: samples of α = 0.3 must not pass as α = 0.33."""
    wi = direction(0.01)
    sampler, other = ours(0.3, 0.3), ours(0.33, 0.33)
    wi_j = jt.Array3f(*wi)
    test = ChiSquareTest(SphericalDomain(), lambda u: sampler.sample(wi_j, open_unit_square(u))[0],
                         exact_visible_density(other, (0.33, 0.33), wi), sample_count=300_000, res=51)
    assert not test.run()

