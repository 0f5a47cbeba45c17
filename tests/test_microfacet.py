"""pbr.bsdfs.microfacet: D, Smith G1, pdf and both samplers against Mitsuba's
MicrofacetDistribution value by value, against the exact Smith functions, and the
samplers against their densities (χ²)."""

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

from pbr import jit as jt
from pbr.bsdfs.microfacet import MicrofacetDistribution
from pbr.chi2 import ChiSquareTest, SphericalDomain
from test_bsdf_smooth import direction, unit_vectors

mi.set_variant("llvm_ad_rgb")

# (type, α_u, α_v); α_u == α_v means one 'alpha' (Mitsuba's isotropic code paths)
CONFIGS = [("beckmann", 0.1, 0.1), ("beckmann", 0.5, 0.5), ("ggx", 0.3, 0.3),
           ("beckmann", 0.1, 0.4), ("ggx", 0.5, 0.15)]
COS_WI = (1.0, 0.6, 0.05)

# Same float32 formulas: 1e-4 relative + 1e-6 absolute (a few ulps, amplified by exp()
# in the Beckmann D and by normalisations).
RTOL, ATOL = 1e-4, 1e-6


def ours(t, au, av, vis):
    return MicrofacetDistribution(t, au, av, vis, isotropic=(au == av))


def theirs(t, au, av, vis):
    kind = mi.MicrofacetType.Beckmann if t == "beckmann" else mi.MicrofacetType.GGX
    if au == av:
        return mi.MicrofacetDistribution(kind, au, vis)
    return mi.MicrofacetDistribution(kind, au, av, vis)


def wi_set(n, seed):
    """Random upper-hemisphere directions plus the grazing and normal ones."""
    v = unit_vectors(n, seed, upper=True)
    extra = np.array([direction(c) for c in COS_WI], np.float32).T
    return np.concatenate([v, extra], axis=1)


def close(a, b, what):
    a, b = np.asarray(a, np.float64), np.broadcast_to(np.asarray(b, np.float64), np.shape(a))
    np.testing.assert_allclose(a, b, rtol=RTOL, atol=ATOL, err_msg=what)


@pytest.mark.parametrize("vis", [True, False])
@pytest.mark.parametrize("cfg", CONFIGS, ids=lambda c: f"{c[0]}-{c[1]}-{c[2]}")
def test_matches_mitsuba(cfg, vis):
    a, b = ours(*cfg, vis), theirs(*cfg, vis)
    n = 20_000
    wi = wi_set(n, 1)
    m = unit_vectors(wi.shape[1], 2)
    v = unit_vectors(wi.shape[1], 3)
    close(a.eval(jt.Array3f(m)), b.eval(mi.Vector3f(m)), "D")
    close(a.smith_g1(jt.Array3f(v), jt.Array3f(m)), b.smith_g1(mi.Vector3f(v), mi.Vector3f(m)), "G1")
    close(a.G(jt.Array3f(wi), jt.Array3f(v), jt.Array3f(m)),
          b.G(mi.Vector3f(wi), mi.Vector3f(v), mi.Vector3f(m)), "G")
    m_up = unit_vectors(wi.shape[1], 4, upper=True)
    close(a.pdf(jt.Array3f(wi), jt.Array3f(m_up)), b.pdf(mi.Vector3f(wi), mi.Vector3f(m_up)), "pdf")

    u = np.random.default_rng(5).random((2, wi.shape[1])).astype(np.float32)
    m_a, pdf_a = a.sample(jt.Array3f(wi), jt.Array2f(u))
    m_b, pdf_b = b.sample(mi.Vector3f(wi), mi.Point2f(u))
    # The same u gives the same normal up to float32 rounding, which the slope
    # construction amplifies near the horizon (slopes ~ 1/m_z; pbr.warp's and mi.warp's
    # concentric maps differ by ~1 ulp): |Δm| m_z <= 1e-5. The densities are compared
    # at one normal, where the formulas agree tightly.
    m_a_np, m_b_np = np.asarray(m_a), np.asarray(m_b)
    assert np.all(m_a_np[2] > 0)
    dm = np.abs(m_a_np - m_b_np).max(axis=0) * m_a_np[2]
    assert dm.max() <= 1e-5, f"sampled normals differ: {dm.max()} at {np.argmax(dm)}"
    close(pdf_a, b.pdf(mi.Vector3f(wi), mi.Vector3f(m_a_np)), "sample pdf vs Mitsuba's pdf()")
    close(pdf_a, a.pdf(jt.Array3f(wi), m_a), "sample pdf vs pdf()")


def smith_g1_exact(t, au, av, v, m):
    """Smith's G1 = 1/(1 + Λ): GGX Λ = (√(1 + 1/a²) − 1)/2, Beckmann
    Λ = (erf(a) − 1)/2 + e^{−a²}/(2a√π), a = 1/(α(φ) tan θ) — in double precision."""
    v = np.asarray(v, np.float64)
    tan2 = (au ** 2 * v[0] ** 2 + av ** 2 * v[1] ** 2) / v[2] ** 2
    with np.errstate(divide="ignore"):         # a = ∞ at the pole: Λ = 0
        a = 1 / np.sqrt(tan2)
    if t == "ggx":
        lam = (np.sqrt(1 + 1 / a ** 2) - 1) / 2
    else:
        from math import erf
        lam = (np.vectorize(erf)(a) - 1) / 2 + np.exp(-a * a) / (2 * a * np.sqrt(np.pi))
    g = 1 / (1 + lam)
    return np.where(np.sum(v * np.asarray(m, np.float64), axis=0) * v[2] > 0, g, 0.0)


@pytest.mark.parametrize("cfg", CONFIGS, ids=lambda c: f"{c[0]}-{c[1]}-{c[2]}")
def test_smith_g1_is_exact_or_the_fit(cfg):
    """GGX's G1 is exact; Beckmann's rational fit is within 0.35 % (Walter et al. 2007)."""
    v = unit_vectors(20_000, 6, upper=True)
    v = v[:, v[2] > 1e-3]
    m = np.array([[0.0], [0.0], [1.0]], np.float32)
    g = np.asarray(ours(*cfg, True).smith_g1(jt.Array3f(v), jt.Array3f(m)))
    exact = smith_g1_exact(cfg[0], cfg[1], cfg[2], v, m)
    np.testing.assert_allclose(g, exact, rtol=1e-5 if cfg[0] == "ggx" else 3.5e-3, atol=1e-6)


def exact_visible_pdf(cfg, distr, wi):
    """D_wi(m) with the exact G1 (the density the visible sampler draws from)."""
    def pdf(m):
        g1 = smith_g1_exact(cfg[0], cfg[1], cfg[2], np.broadcast_to(np.asarray(wi), (3, dr.width(m))), np.asarray(m))
        d = np.asarray(distr.eval(m), np.float64)
        cos_wm = np.abs(np.sum(np.asarray(wi, np.float64) * np.asarray(m, np.float64), axis=0))
        return jt.Float(d * g1 * cos_wm / float(wi.z[0]))
    return pdf


def open_unit_square(u):
    """u with exact 0s and 1s moved inwards by one ulp: Dr.Jit's generator can return 0,
    where the visible GGX map lands on the horizon with pdf 0 (a measure-zero failure
    that the BSDFs discard with weight 0)."""
    return dr.clip(u, 2.0 ** -24, 1.0 - 2.0 ** -24)


@pytest.mark.slow
@pytest.mark.parametrize("cos_wi", COS_WI)
@pytest.mark.parametrize("vis", [True, False])
@pytest.mark.parametrize("cfg", CONFIGS, ids=lambda c: f"{c[0]}-{c[1]}-{c[2]}")
def test_sampler_chi2(cfg, vis, cos_wi):
    """Sampled normals follow the sampler's density: D(m) cos θm (plain), or the visible
    normals D_wi(m) (with the exact G1 for Beckmann, whose fitted G1 makes pdf() integrate
    to 1 only within the fit's 0.35 %)."""
    distr = ours(*cfg, vis)
    wi = jt.Array3f(*direction(cos_wi))
    if vis and cfg[0] == "beckmann":
        pdf = exact_visible_pdf(cfg, distr, wi)
    else:
        pdf = lambda m: distr.pdf(wi, m)
    test = ChiSquareTest(SphericalDomain(), lambda u: distr.sample(wi, open_unit_square(u))[0], pdf,
                         sample_count=200_000, res=51)
    assert test.run(test_count=len(CONFIGS) * 2 * len(COS_WI)), "\n".join(test.messages)


@pytest.mark.parametrize("cos_wi", COS_WI)
@pytest.mark.parametrize("cfg", CONFIGS, ids=lambda c: f"{c[0]}-{c[1]}-{c[2]}")
def test_visible_pdf_is_close_to_exact(cfg, cos_wi):
    """pdf() of the visible sampler against D_wi with the exact G1, at the sampled normals."""
    distr = ours(*cfg, True)
    wi = jt.Array3f(*direction(cos_wi))
    m, pdf = distr.sample(wi, open_unit_square(jt.Array2f(np.random.default_rng(7).random((2, 20_000)))))
    exact = np.asarray(exact_visible_pdf(cfg, distr, wi)(m))
    np.testing.assert_allclose(np.asarray(pdf), exact, rtol=1e-4 if cfg[0] == "ggx" else 3.5e-3)


@pytest.mark.parametrize("vis", [True, False])
def test_chi2_rejects_a_10_percent_rougher_pdf(vis):
    """Power: samples of α = 0.3 must not pass as α = 0.33."""
    wi = jt.Array3f(*direction(0.6))
    sampler, other = ours("ggx", 0.3, 0.3, vis), ours("ggx", 0.33, 0.33, vis)
    test = ChiSquareTest(SphericalDomain(), lambda u: sampler.sample(wi, open_unit_square(u))[0],
                         lambda m: other.pdf(wi, m), sample_count=200_000, res=51)
    assert not test.run()


def test_alpha_is_clamped_as_mitsuba():
    d = MicrofacetDistribution("ggx", 0.0, 1e-6, True)
    assert np.asarray(d.alpha_u)[0] == pytest.approx(1e-4) and np.asarray(d.alpha_v)[0] == pytest.approx(1e-4)
    with pytest.raises(ValueError, match="unknown microfacet distribution 'phong'"):
        MicrofacetDistribution("phong", 0.1, 0.1)
