"""The hair BSDF (Mitsuba's `hair`, Chiang et al. 2016) against Mitsuba's plugin (eval, pdf,
sample for the same random numbers), sample() against pdf() (χ²), energy conservation of a
non-absorbing fiber, dispatch by kind, and the parameters Mitsuba refuses."""
import contextlib

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest
from scipy import special

import pbr
import pbr.bsdfs.hair as hair_module
from pbr import jit as jt
from pbr.bsdfs.base import BSDFContext, BSDFFlags
from pbr.bsdfs.hair import FIBER_AXIS, P_MAX, choose_segment, fiber_angles
from pbr.chi2 import ChiSquareTest, SphericalDomain
from pbr.errors import SceneError
from pbr.kinds import KindTable, kind_key
from pbr.warp import square_to_rough_fiber_pdf
from test_bsdf_smooth import (Checker, assert_eval_pdf_close, assert_flags_match, assert_samples_match,
                              direction, eval_pdf_both, label, local_si, random_uv, run_sample,
                              sample_both, test_directions, uniforms)

mi.set_variant("llvm_ad_rgb")

CONFIGS = [
    {"type": "hair"},
    {"type": "hair", "eumelanin": 0.2, "pheomelanin": 0.6, "longitudinal_roughness": 0.1,
     "azimuthal_roughness": 0.8, "scale_tilt": 5.0},
    {"type": "hair", "sigma_a": {"type": "rgb", "value": [0.2, 0.25, 0.7]}, "scale": 2.0},
    {"type": "hair", "sigma_a": 0.0, "longitudinal_roughness": 0.9, "azimuthal_roughness": 0.05,
     "int_ior": 1.33},
    {"type": "hair", "sigma_a": 1.5, "longitudinal_roughness": 0.45, "azimuthal_roughness": 1.0,
     "scale_tilt": -3.0, "int_ior": "diamond", "ext_ior": "water"},
    {"type": "hair", "eumelanin": 8.0, "longitudinal_roughness": 0.02, "azimuthal_roughness": 0.3,
     "scale_tilt": 0.0},
]


@pytest.mark.parametrize("d", CONFIGS, ids=label)
def test_flags_match_mitsuba(d):
    assert_flags_match(d)


@pytest.mark.parametrize("mode", ["radiance", "importance"])
@pytest.mark.parametrize("d", CONFIGS, ids=label)
def test_eval_pdf_match_mitsuba(d, mode):
    wi, wo = test_directions(20_000, 31), test_directions(20_000, 32)
    f_a, p_a, f_b, p_b = eval_pdf_both(pbr.load_dict(d), mi.load_dict(d), wi, wo, random_uv(wi.shape[1], 33),
                                       mode=mode)
    assert_eval_pdf_close(f_a, p_a, f_b, p_b)


@pytest.mark.parametrize("d", CONFIGS, ids=label)
def test_sample_matches_mitsuba(d):
    """Mitsuba's consumption of the samples: sample1 picks the segment and, rescaled, the
    azimuth; sample2 the longitudinal angle (all four segments occur here)."""
    _, a, b = sample_both(d, 34)
    assert_samples_match(a, b)


def test_absorption_texture_is_evaluated_at_si():
    colors = ([0.1, 0.4, 1.0], [0.9, 0.5, 0.05])
    d = {"type": "hair", "sigma_a": Checker.mitsuba(*colors), "scale": 3.0}
    ours, theirs = pbr.load_dict(d), mi.load_dict(d)
    wi, wo = test_directions(20_000, 36), test_directions(20_000, 37)
    uv = random_uv(wi.shape[1], 38)
    f_a, p_a, f_b, p_b = eval_pdf_both(ours, theirs, wi, wo, uv)
    assert_eval_pdf_close(f_a, p_a, f_b, p_b, nonzero=False)
    s1, s2 = uniforms(wi.shape[1], 39)
    a, b = run_sample(ours, theirs, wi, s1, s2, uv)
    assert_samples_match(a, b)
    # and the texture matters: the two squares give different weights
    first = np.asarray(Checker(*colors)._first(local_si(wi, uv)))
    ok = np.any(a["w"] != 0, axis=0)
    assert not np.allclose(a["w"][:, ok & first].mean(axis=1), a["w"][:, ok & ~first].mean(axis=1), rtol=1e-2)


def test_no_glossy_lobe_in_the_context_gives_nothing():
    bsdf = pbr.load_dict({"type": "hair"})
    ctx = BSDFContext(type_mask=int(BSDFFlags.Reflection & ~BSDFFlags.GlossyReflection))
    wi = test_directions(1000, 40)
    si = local_si(wi)
    f, p = bsdf.eval_pdf(ctx, si, jt.Array3f(test_directions(1000, 41)))
    s1, s2 = uniforms(wi.shape[1], 42)
    _, w = bsdf.sample(ctx, si, jt.Float(s1), jt.Array2f(s2))
    assert not np.any(np.asarray(f)) and not np.any(np.asarray(p)) and not np.any(np.asarray(w))


# -- the remainder segment: Mitsuba's sampling of p = 3 ------------------------------------

def rest_probability(bsdf, wi):
    """Probability of segment p = 3 at wi."""
    si = local_si(np.asarray(wi, np.float32)[:, None])
    return float(bsdf.segment_pdf(si, fiber_angles(si.wi), True)[P_MAX][0])


def test_rest_segment_samples_the_normal_plane_as_mitsuba():
    """Mitsuba's sample() leaves sin θi' = cos θi' = 0 for p = 3, so that θo = 0 whatever
    sample2 is (its pdf() counts M_3(θi, θo)); pbr does the same, and the χ² test below
    leaves this segment out."""
    d = {"type": "hair", "sigma_a": 0.0}
    wi = np.repeat(np.asarray(direction(0.6), np.float32)[:, None], 64, axis=1)
    s1 = np.full(64, 0.99999, np.float32)
    s2 = np.random.default_rng(43).random((2, 64)).astype(np.float32)
    a, b = run_sample(pbr.load_dict(d), mi.load_dict(d), wi, s1, s2)
    assert rest_probability(pbr.load_dict(d), wi[:, 0]) > 1e-3     # p = 3 is chosen
    assert np.all(a["wo"][1] == 0) and np.all(b["wo"][1] == 0)
    assert_samples_match(a, b)


# -- χ²: sample() follows pdf() ------------------------------------------------------------

@contextlib.contextmanager
def patched(module, name, value):
    old = getattr(module, name)
    setattr(module, name, value)
    try:
        yield
    finally:
        setattr(module, name, old)


def exact_rough_fiber_pdf(v, wi, tangent, kappa):
    """square_to_rough_fiber_pdf with I0 exact (scipy's i0e, in double precision):

        M = exp(−s + log i0e(c) + c − κ + log(κ / (1 − e^(−2κ)))) / (2π)."""
    sin_i, sin_o = (np.asarray(dr.dot(w, tangent), np.float64) for w in (wi, v))
    k = np.asarray(kappa, np.float64)
    c = np.sqrt(np.maximum(1 - sin_i ** 2, 0)) * np.sqrt(np.maximum(1 - sin_o ** 2, 0)) * k
    log_m = -sin_i * sin_o * k + np.log(special.i0e(c)) + c - k + np.log(k / -np.expm1(-2 * k))
    return jt.Float(np.exp(log_m) / (2 * np.pi))


def chi2_functions(bsdf, wi, exact_bessel=True, factors=(1.0, 1.0, 1.0)):
    """sample() with the p = 3 samples made the null point, and pdf() with the probability
    of p = 3 set to 0 (and those of p < 3 multiplied by ``factors``); exact_bessel: pdf()
    with the exact I0 (see test_rough_fiber_lobe_*)."""
    ctx = BSDFContext()
    segment_pdf = type(bsdf).segment_pdf

    def si_of(n):
        return local_si(np.repeat(np.asarray(wi, np.float32)[:, None], n, axis=1))

    def sample(u):
        s1, s2 = u
        si = si_of(dr.width(s1))
        p, _ = choose_segment(s1, bsdf.segment_pdf(si, fiber_angles(si.wi), True))
        bs, w = bsdf.sample(ctx, si, s1, s2)
        return dr.select((dr.max(w) > 0) & (p < P_MAX), bs.wo, jt.Array3f(0, 0, 0))

    def without_rest(self, si, angles, active):
        return [q * f for q, f in zip(segment_pdf(self, si, angles, active), factors)] + [0.0]

    def pdf(wo):
        with patched(type(bsdf), "segment_pdf", without_rest):
            if not exact_bessel:
                return bsdf.pdf(ctx, si_of(dr.width(wo)), wo)
            with patched(hair_module, "square_to_rough_fiber_pdf", exact_rough_fiber_pdf):
                return bsdf.pdf(ctx, si_of(dr.width(wo)), wo)
    return sample, pdf


CHI2_PARAMS = [
    {"longitudinal_roughness": 0.3, "azimuthal_roughness": 0.3},
    {"longitudinal_roughness": 0.6, "azimuthal_roughness": 0.9, "sigma_a": 0.0},
    {"longitudinal_roughness": 0.2, "azimuthal_roughness": 0.6, "sigma_a": 0.4, "scale_tilt": 6.0},
    {"longitudinal_roughness": 1.0, "azimuthal_roughness": 0.15, "eumelanin": 0.3, "pheomelanin": 0.1},
]
WI = ((0.3, 0.5, 0.81), (-0.7, 0.05, 0.2), (0.1, -0.95, 0.3))
#: (parameters, wi, exact I0): Mitsuba's I0 (pdf() as it is) where every lobe has κ < 5.
CHI2_CASES = ([(d, wi, True) for d in CHI2_PARAMS for wi in WI]
              + [({"longitudinal_roughness": 0.7, "azimuthal_roughness": 0.5}, wi, False) for wi in WI[:2]])


@pytest.mark.slow
@pytest.mark.parametrize("params, wi, exact", CHI2_CASES,
                         ids=lambda x: label(x) if isinstance(x, dict) else str(x))
def test_sample_follows_pdf_chi2(params, wi, exact):
    """Segments R, TT, TRT (the rest: test_rest_segment_*). sample() draws θo from the
    exact d'Eon lobe; pdf() has it with Mitsuba's approximate I0, which the χ² test tells
    from the exact one (150k samples) where a lobe is narrow (κ ~ 10 or more)."""
    bsdf = pbr.load_dict({"type": "hair", **params})
    wi = np.asarray(wi) / np.linalg.norm(wi)
    sample, pdf = chi2_functions(bsdf, wi, exact)
    test = ChiSquareTest(SphericalDomain(), sample, pdf, sample_dim=3, sample_count=150_000, res=41,
                         defective=True)
    assert test.run(test_count=len(CHI2_CASES)), "\n".join(test.messages)


@pytest.mark.slow
def test_chi2_rejects_a_wrong_segment_probability():
    """The χ² test above can fail: with the TT segment's share in pdf() doubled."""
    bsdf = pbr.load_dict({"type": "hair", "sigma_a": 0.2})
    wi = np.array([0.3, 0.5, 0.81]) / np.linalg.norm([0.3, 0.5, 0.81])
    sample, wrong_pdf = chi2_functions(bsdf, wi, factors=(1.0, 2.0, 1.0))
    test = ChiSquareTest(SphericalDomain(), sample, wrong_pdf, sample_dim=3, sample_count=150_000, res=41,
                         defective=True)
    assert not test.run()


@pytest.mark.parametrize("kappa", [0.5, 5.0, 9.0, 10.5, 12.0, 20.0, 47.0, 100.0, 400.0])
def test_rough_fiber_lobe_is_normalised_to_mitsubas_accuracy(kappa):
    """∫ M(θi, θo) dωo over the sphere: 1 to 1e-6 for κ <= 5, and within Mitsuba's 0.5 % for
    narrower lobes (its I0 series of 11 terms up to c = 12, the asymptote above); the exact
    I0 gives 1 to 1e-6. Midpoint rule in θo over 2·10⁵ intervals."""
    k = 200_000
    theta = (np.arange(k) + 0.5) / k * np.pi - np.pi / 2
    wo = jt.Array3f(np.stack([np.cos(theta), np.sin(theta), 0 * theta]).astype(np.float32))
    for theta_i in (0.0, 0.5, 1.2, -1.45):
        wi = jt.Array3f(float(np.cos(theta_i)), float(np.sin(theta_i)), 0.0)
        mitsuba_tol = 1e-6 if kappa <= 5 else 5e-3
        for fn, tol in ((square_to_rough_fiber_pdf, mitsuba_tol), (exact_rough_fiber_pdf, 1e-6)):
            m = np.asarray(fn(wo, wi, jt.Array3f(*FIBER_AXIS), jt.Float(kappa)), np.float64)
            total = 2 * np.pi * np.sum(m * np.cos(theta)) * np.pi / k
            assert total <= 1 + 1e-6 and total >= 1 - tol, (fn.__name__, theta_i, total)


# -- energy ----------------------------------------------------------------------------------

@pytest.mark.parametrize("beta_m", [0.3, 0.6, 0.95])
@pytest.mark.parametrize("beta_n", [0.1, 0.5, 0.95])
def test_white_fiber_conserves_energy(beta_m, beta_n):
    """σa = 0: A_0 + ... + A_3 = 1 and every lobe is normalised, so ∫ f |cos θo| dωo = 1 for
    every wi. Estimated with uniform directions wo on the sphere (2¹⁹ per wi, four wi), within
    three standard errors plus the bias of Mitsuba's truncated series for I0 (11 terms, 2e-3
    relative at the narrowest lobe here)."""
    bsdf = pbr.load_dict({"type": "hair", "sigma_a": 0.0, "longitudinal_roughness": beta_m,
                          "azimuthal_roughness": beta_n})
    n = 1 << 19
    rng = np.random.default_rng(44)
    for wi in ((0.3, 0.5, 0.81), (-0.7, 0.05, 0.2), (0.1, -0.95, 0.3), (0.0, 0.0, 1.0)):
        wi = np.asarray(wi, np.float32) / np.linalg.norm(wi)
        wo = pbr.warp.square_to_uniform_sphere(jt.Array2f(rng.random((2, n)).astype(np.float32)))
        f = np.asarray(bsdf.eval(BSDFContext(), local_si(np.repeat(wi[:, None], n, axis=1)), wo), np.float64)
        est = f * (4.0 * np.pi)
        mean, se = est.mean(axis=1), est.std(axis=1) / np.sqrt(n)
        assert np.all(np.abs(mean - 1.0) < 3.0 * se + 2e-3), (wi, mean, se)


def test_white_fiber_sample_weight_is_one():
    """σa = 0: f |cos θo| / pdf = 1 for every sample (A_p equal their probabilities)."""
    bsdf = pbr.load_dict({"type": "hair", "sigma_a": 0.0, "longitudinal_roughness": 0.4})
    wi = test_directions(20_000, 45)
    s1, s2 = uniforms(wi.shape[1], 46)
    _, w = bsdf.sample(BSDFContext(), local_si(wi), jt.Float(s1), jt.Array2f(s2))
    w = np.asarray(w)
    ok = np.any(w != 0, axis=0)
    assert ok.mean() > 0.99
    np.testing.assert_allclose(w[:, ok], 1.0, rtol=1e-3)


# -- dispatch by kind ------------------------------------------------------------------------

def test_instances_of_one_kind_equal_each_instance():
    """Differing roughness, tilt, IOR and pigments are leaf parameters of one kind; gathered,
    each lane gives its instance's values (to the rounding of x / a of a gathered a)."""
    dicts = [{"type": "hair"},
             {"type": "hair", "longitudinal_roughness": 0.6, "azimuthal_roughness": 0.1, "scale_tilt": 4.0,
              "eumelanin": 0.1, "pheomelanin": 0.9, "int_ior": 1.4},
             {"type": "hair", "longitudinal_roughness": 0.15, "eumelanin": 3.0}]
    bsdfs = [pbr.load_dict(d) for d in dicts]
    assert len({kind_key(b) for b in bsdfs}) == 1
    assert kind_key(pbr.load_dict({"type": "hair", "sigma_a": 0.3})) != kind_key(bsdfs[0])
    wi, wo = test_directions(3000, 47), jt.Array3f(test_directions(3000, 48))
    n = wi.shape[1]
    local = np.arange(n, dtype=np.uint32) % 3
    f = np.asarray(KindTable(bsdfs).bind(jt.UInt32(local)).eval(BSDFContext(), local_si(wi), wo))
    for k, b in enumerate(bsdfs):
        ref = np.asarray(b.eval(BSDFContext(), local_si(wi), wo))
        np.testing.assert_allclose(f[:, local == k], ref[:, local == k], rtol=1e-5, atol=1e-7)


# -- bad input -------------------------------------------------------------------------------

@pytest.mark.parametrize("params, match", [
    ({"longitudinal_roughness": 1.5}, "'longitudinal_roughness' must be <= 1.0, got 1.5"),
    ({"longitudinal_roughness": -0.2}, "'longitudinal_roughness' must be >= 0.0, got -0.2"),
    ({"azimuthal_roughness": -0.1}, "'azimuthal_roughness' must be >= 0.0, got -0.1"),
    ({"azimuthal_roughness": 2.0}, "'azimuthal_roughness' must be <= 1.0, got 2.0"),
    ({"int_ior": 1.5, "ext_ior": 1.5}, "'int_ior' and 'ext_ior' must differ"),
    ({"int_ior": -1.2}, "'int_ior' must be > 0"),
    ({"sigma_a": 0.5, "eumelanin": 0.3}, "either 'sigma_a' or the pigments"),
    ({"sigma_a": 0.5, "pheomelanin": 0.3}, "either 'sigma_a' or the pigments"),
])
def test_bad_parameters_are_named(params, match):
    """Where Mitsuba refuses (hair.cpp's checks), pbr does, naming the parameter."""
    d = {"type": "hair", **params}
    with pytest.raises(Exception):
        mi.load_dict(d)
    with pytest.raises(SceneError, match=match):
        pbr.load_dict(d)
