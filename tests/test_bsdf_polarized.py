"""Mitsuba's polarized-variant BSDFs as its RGB variants compute them — `pplastic` (rough
coating over a diffuse base) and the Null-lobe filters `polarizer`, `retarder`,
`circular` — against Mitsuba's plugins in llvm_ad_rgb (eval, pdf, sample for the same
random numbers, null transmission, albedo), and pplastic's sample() against its pdf() (χ²)."""
import mitsuba as mi
import numpy as np
import pytest

import pbr
from pbr.bsdfs.base import BSDFContext, BSDFFlags
from pbr.bsdfs.plastic import specular_sampling_weight
from pbr.chi2 import ChiSquareTest, SphericalDomain
from pbr.errors import SceneError
from pbr.core.transform import Transform
from test_bsdf_rough import chi2_pdf, chi2_sampler, sampling_slack
from test_bsdf_smooth import (ATOL, RTOL, Checker, arr, assert_eval_pdf_close, assert_flags_match,
                              assert_samples_match, direction, eval_pdf_both, label, local_si, mitsuba_si,
                              random_uv, run_sample, test_directions, uniforms)

mi.set_variant("llvm_ad_rgb")

RGB = {"type": "rgb", "value": [0.9, 0.4, 0.2]}
PPLASTICS = [
    {"type": "pplastic"},
    {"type": "pplastic", "distribution": "ggx", "alpha": 0.3, "diffuse_reflectance": RGB},
    {"type": "pplastic", "alpha_u": 0.1, "alpha_v": 0.4, "sample_visible": False, "int_ior": 2.0},
    {"type": "pplastic", "distribution": "GGX", "alpha_u": 0.4, "alpha_v": 0.15, "eta": 1.33,
     "specular_reflectance": 0.6, "diffuse_reflectance": 0.2},
    {"type": "pplastic", "distribution": "ggx", "alpha": 0.2, "sample_visible": False,
     "int_ior": "water", "ext_ior": "bk7"},                                  # η < 1
]
FILTERS = [
    {"type": "polarizer"},
    {"type": "polarizer", "theta": 30.0, "transmittance": RGB, "polarizing": False},
    {"type": "retarder"},
    {"type": "retarder", "theta": 45.0, "delta": 180.0, "transmittance": 0.3},
    {"type": "circular"},
    {"type": "circular", "left_handed": True, "transmittance": RGB},
]


@pytest.mark.parametrize("d", PPLASTICS + FILTERS, ids=label)
def test_flags_match_mitsuba(d):
    assert_flags_match(d)


@pytest.mark.parametrize("mode", ["radiance", "importance"])
@pytest.mark.parametrize("d", PPLASTICS, ids=label)
def test_pplastic_eval_pdf_match_mitsuba(d, mode):
    wi, wo = test_directions(20_000, 31), test_directions(20_000, 32)
    f_a, p_a, f_b, p_b = eval_pdf_both(pbr.load_dict(d), mi.load_dict(d), wi, wo, mode=mode)
    assert_eval_pdf_close(f_a, p_a, f_b, p_b)


@pytest.mark.parametrize("mode", ["radiance", "importance"])
@pytest.mark.parametrize("d", PPLASTICS, ids=label)
def test_pplastic_sample_matches_mitsuba(d, mode):
    wi = test_directions(20_000, 33)
    s1, s2 = uniforms(wi.shape[1], 34)
    ours = pbr.load_dict(d)
    a, b = run_sample(ours, mi.load_dict(d), wi, s1, s2, mode=mode)
    assert_samples_match(a, b, rel_slack=sampling_slack(d, wi, a) + critical_angle_slack(ours, a["wo"]))
    assert {2, 8} <= set(np.unique(a["type"][np.any(a["w"] > 0, axis=0)]))   # both lobes drawn


def critical_angle_slack(bsdf, wo, d_cos=1e-5):
    """For η < 1 the diffuse term's 1 − F(cos θo) ∝ cos θt = √(cos²θo − c²)/η near the
    critical cosine c = √(1 − η²): its relative error is cos θo Δcos/|cos²θo − c²| for wo
    agreeing to Δcos (1e-5, what assert_samples_match asserts of wo)."""
    eta = float(bsdf.eta.value[0])
    if eta >= 1:
        return np.zeros(wo.shape[1])
    c2 = 1.0 - eta * eta
    return np.abs(wo[2]) * d_cos / np.maximum(np.abs(wo[2] ** 2 - c2), 1e-12)


@pytest.mark.parametrize("mask", [("GlossyReflection",), ("DiffuseReflection",)])
def test_pplastic_one_lobe_eval_matches_mitsuba(mask):
    """eval() of one lobe is Mitsuba's; the pdf is that lobe's alone (see the module)."""
    d = {"type": "pplastic", "distribution": "ggx", "alpha": 0.3}
    ours = pbr.load_dict(d)
    wi, wo = test_directions(10_000, 35), test_directions(10_000, 36)
    f_a, p_a, f_b, _ = eval_pdf_both(ours, mi.load_dict(d), wi, wo, mask=mask)
    np.testing.assert_allclose(f_a, f_b, rtol=RTOL, atol=ATOL)
    assert f_a.any()
    _, p_full, _, _ = eval_pdf_both(ours, mi.load_dict(d), wi, wo)
    assert p_a.any() and not np.allclose(p_a, p_full)


def test_pplastic_textured_parameters_are_evaluated_at_si():
    colors = ([0.9, 0.1, 0.1], [0.1, 0.2, 0.8])
    ours = pbr.load_dict({"type": "pplastic", "distribution": "ggx"})
    ours.diffuse_reflectance = Checker(*colors)
    ours.alpha_u = ours.alpha_v = Checker(0.05, 0.5)
    theirs = mi.load_dict({"type": "pplastic", "distribution": "ggx", "diffuse_reflectance": Checker.mitsuba(*colors),
                           "alpha": Checker.mitsuba(0.05, 0.5)})
    ours.specular_weight = specular_sampling_weight(ours.diffuse_reflectance, None)
    wi, wo = test_directions(10_000, 37), test_directions(10_000, 38)
    uv = random_uv(wi.shape[1], 39)
    f_a, p_a, f_b, p_b = eval_pdf_both(ours, theirs, wi, wo, uv=uv)
    np.testing.assert_allclose(f_a, f_b, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(p_a, p_b, rtol=RTOL, atol=ATOL)


@pytest.mark.parametrize("d", PPLASTICS[:2], ids=label)
def test_pplastic_albedo_matches_mitsuba(d):
    wi = test_directions(2_000, 40)
    ours = np.asarray(pbr.load_dict(d).albedo(local_si(wi), True))
    theirs = np.asarray(mi.load_dict(d).eval_diffuse_reflectance(mitsuba_si(wi)))
    np.testing.assert_allclose(ours, theirs, rtol=RTOL, atol=ATOL)


CHI2_CASES = [(d, c) for d in PPLASTICS for c in (0.9, 0.3, 0.05)]


@pytest.mark.parametrize("d, cos_i", CHI2_CASES, ids=lambda x: label(x) if isinstance(x, dict) else str(x))
def test_pplastic_sample_follows_pdf_chi2(d, cos_i):
    bsdf = pbr.load_dict(d)
    wi = direction(cos_i)
    ctx = BSDFContext()
    pdf = chi2_pdf(bsdf, wi, ctx)
    if d.get("distribution", "beckmann").lower() == "beckmann" and d.get("sample_visible", True):
        # Beckmann's fitted G1 in the pdf: weigh the glossy part by the exact G1 instead
        glossy = chi2_pdf(bsdf, wi, BSDFContext(ctx.mode, int(BSDFFlags.GlossyReflection)))
        scaled = exact_g1_pdf_scale(bsdf, wi)
        w_s = bsdf.specular_weight

        def pdf(wo, total=pdf):
            return total(wo) + w_s * (scaled - 1.0) * glossy(wo)
    test = ChiSquareTest(SphericalDomain(), chi2_sampler(bsdf, wi, ctx), pdf,
                         sample_dim=3, sample_count=150_000, res=41, defective=True)
    assert test.run(test_count=len(CHI2_CASES)), "\n".join(test.messages)


def exact_g1_pdf_scale(bsdf, wi) -> float:
    """Exact over fitted Beckmann G1(wi) (G1 at m = n: the sampler's normalisation)."""
    from pbr import jit as jt
    from test_microfacet import smith_g1_exact
    alpha_u, alpha_v = float(bsdf.alpha_u.value[0]), float(bsdf.alpha_v.value[0])
    up = np.array(wi, np.float64)
    fit = float(np.asarray(bsdf.distribution(None, True).smith_g1(jt.Array3f(*map(float, up)), jt.Array3f(0, 0, 1)))[0])
    exact = float(smith_g1_exact("beckmann", alpha_u, alpha_v, up[:, None], np.array([[0], [0], [1.0]]))[0])
    return exact / fit


# -- the filters ---------------------------------------------------------------------------

@pytest.mark.parametrize("mode", ["radiance", "importance"])
@pytest.mark.parametrize("d", FILTERS, ids=label)
def test_filter_sample_matches_mitsuba(d, mode):
    wi = test_directions(5_000, 41)
    s1, s2 = uniforms(wi.shape[1], 42)
    ours, theirs = pbr.load_dict(d), mi.load_dict(d)
    a, b = run_sample(ours, theirs, wi, s1, s2, mode=mode)
    assert_samples_match(a, b)
    np.testing.assert_array_equal(a["wo"], -wi)
    f_a, p_a, f_b, p_b = eval_pdf_both(ours, theirs, wi, test_directions(5_000, 43), mode=mode)
    assert not (f_a.any() or p_a.any() or f_b.any() or p_b.any())


@pytest.mark.parametrize("d", FILTERS, ids=label)
def test_filter_null_transmission_and_albedo_match_mitsuba(d):
    wi = test_directions(1_000, 44)
    ours, theirs = pbr.load_dict(d), mi.load_dict(d)
    n = wi.shape[1]
    t_a = arr(ours.eval_null_transmission(local_si(wi), True), (3, n))
    t_b = arr(theirs.eval_null_transmission(mitsuba_si(wi)), (3, n))
    np.testing.assert_allclose(t_a, t_b, rtol=1e-6)
    assert t_a.min() > 0
    np.testing.assert_allclose(arr(ours.albedo(local_si(wi), True), (3, n)),
                               arr(theirs.eval_diffuse_reflectance(mitsuba_si(wi)), (3, n)), rtol=1e-6)


def test_polarizers_in_series_pass_a_quarter():
    """Two sheets, whatever their axes: ½ · ½ of unpolarized light (no polarization state)."""
    scene = {"type": "scene", "integrator": {"type": "path", "max_depth": 4},
             "sensor": {"type": "perspective", "fov": 20, "to_world": Transform.lookat([0, 0, 5], [0, 0, 0], [0, 1, 0]).matrix.tolist(),
                 "film": {"type": "hdrfilm", "width": 8, "height": 8, "rfilter": {"type": "box"}},
                 "sampler": {"type": "independent", "sample_count": 4}},
             "light": {"type": "constant", "radiance": 1.0},
             "a": {"type": "rectangle", "bsdf": {"type": "polarizer", "theta": 0.0},
                   "to_world": [[3, 0, 0, 0], [0, 3, 0, 0], [0, 0, 3, 1], [0, 0, 0, 1]]},
             "b": {"type": "rectangle", "bsdf": {"type": "polarizer", "theta": 90.0},
                   "to_world": np.diag([3.0, 3, 3, 1]).tolist()}}
    img = np.asarray(pbr.render(pbr.load_dict(scene)))
    np.testing.assert_allclose(img[..., :3], 0.25, rtol=1e-5)


@pytest.mark.parametrize("d, match", [
    ({"type": "pplastic", "int_ior": 1.5, "ext_ior": 1.5}, "must differ"),
    ({"type": "pplastic", "eta": 1.5, "int_ior": 1.7}, "either 'eta'"),
    ({"type": "pplastic", "alpha_u": 0.1}, "both 'alpha_u' and 'alpha_v'"),
    ({"type": "pplastic", "distribution": "phong"}, "invalid distribution"),
    ({"type": "polarizer", "transmittance": -0.5}, "transmittance"),
])
def test_bad_parameters_are_named(d, match):
    with pytest.raises(SceneError, match=match):
        pbr.load_dict(d)
