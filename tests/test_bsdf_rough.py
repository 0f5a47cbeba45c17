"""Rough BSDFs (roughconductor, roughdielectric, roughplastic) against Mitsuba's plugins
(eval, pdf, sample for the same random numbers), sample() against pdf() (χ²), energy
and reciprocity."""
import math

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.bsdfs.base import BSDFContext, BSDFFlags, TransportMode
from pbr.chi2 import ChiSquareTest, SphericalDomain
from pbr.errors import SceneError
from test_bsdf_smooth import (ATOL, RTOL, Checker, assert_eval_pdf_close, assert_flags_match,
                              assert_samples_match, direction, eval_pdf_both, label, local_si, random_uv,
                              run_sample, sample_both, test_directions, uniforms, unit_vectors)

mi.set_variant("llvm_ad_rgb")

CONDUCTORS = [
    {"type": "roughconductor"},
    {"type": "roughconductor", "distribution": "ggx", "alpha": 0.3, "material": "Cu"},
    {"type": "roughconductor", "alpha_u": 0.1, "alpha_v": 0.4, "sample_visible": False},
    {"type": "roughconductor", "distribution": "ggx", "alpha_u": 0.4, "alpha_v": 0.15,
     "specular_reflectance": {"type": "rgb", "value": [0.9, 0.6, 0.3]}},
    {"type": "roughconductor", "distribution": "GGX", "alpha": 0.6, "sample_visible": False,
     "eta": {"type": "rgb", "value": [0.2, 0.9, 1.1]}, "k": {"type": "rgb", "value": [3.9, 2.4, 2.1]}},
]
DIELECTRICS = [
    {"type": "roughdielectric"},
    {"type": "roughdielectric", "distribution": "ggx", "alpha": 0.3},
    {"type": "roughdielectric", "alpha_u": 0.2, "alpha_v": 0.5, "sample_visible": False},
    {"type": "roughdielectric", "distribution": "ggx", "int_ior": "water", "ext_ior": "bk7", "alpha": 0.2},
    {"type": "roughdielectric", "distribution": "ggx", "alpha": 0.5, "sample_visible": False,
     "specular_reflectance": 0.7, "specular_transmittance": {"type": "rgb", "value": [0.9, 0.5, 0.2]}},
]
PLASTICS = [
    {"type": "roughplastic"},
    {"type": "roughplastic", "distribution": "ggx", "alpha": 0.3, "nonlinear": True,
     "diffuse_reflectance": {"type": "rgb", "value": [0.8, 0.3, 0.1]}},
    {"type": "roughplastic", "alpha": 0.2, "sample_visible": False},
    {"type": "roughplastic", "distribution": "ggx", "alpha_u": 0.4, "alpha_v": 0.4, "int_ior": 2.0,
     "diffuse_reflectance": 0.1, "specular_reflectance": 0.7},
]
ALL = CONDUCTORS + DIELECTRICS + PLASTICS


def sampling_slack(d, wi, a, alpha=None):
    """Extra relative tolerance of sample() weights and pdfs on ill-conditioned lanes.

    The two renderers map the same random numbers to microfacet normals that agree to
    |Δm| ≤ 1e-5/m_z (test_microfacet.py; float32 rounding amplified near the horizon).
    Weights and pdfs contain factors that vanish at the edges of their domain — wo.z
    (G1(wo), the cosine), wi·m and wo·m (Fresnel at grazing facet incidence, the
    Jacobians), and under refraction cos θt = wo·m inside the square root of Snell's
    law — so each factor x contributes a relative error |Δm|/|x| (1/cos²θt for the root).
    Beckmann's visible normals come from float32 Newton steps on erf; D's exponential
    amplifies their ~2e-6 difference by 2 tan²θm/α² (per lane).
    """
    wo = a["wo"]
    refr = wi[2] * wo[2] < 0
    eta = pbr.load_dict(d).eta if d["type"] == "roughdielectric" else 1.0
    m = wi + wo * np.where(refr, np.where(wi[2] > 0, eta, 1 / eta), 1.0)   # the half vector
    m = m / np.maximum(np.linalg.norm(m, axis=0), 1e-12) * np.where(m[2] < 0, -1.0, 1.0)
    tiny = 1e-12
    dm = 5e-7 + 1e-5 / np.maximum(m[2], tiny)
    wi_m, wo_m = np.abs(np.sum(wi * m, axis=0)), np.abs(np.sum(wo * m, axis=0))
    inv = 1 / np.maximum(np.abs(wo[2]), tiny) + 1 / np.maximum(wi_m, tiny) + 1 / np.maximum(wo_m, tiny)
    inv = inv + np.where(refr, 1 / np.maximum(wo_m, tiny) ** 2, 0.0)
    slack = dm * inv
    # D itself: d ln D / dθ_m is at most 2/(α cos²θ_m) + 4 tan θ_m (GGX; Beckmann's is
    # 2 tan θ_m/(α² cos²θ_m)), α the smallest roughness the lane can see
    alpha = min(float(d.get(k, 0.1)) for k in ("alpha", "alpha_u", "alpha_v")) if alpha is None else alpha
    mz = np.clip(m[2], tiny, 1.0)
    tan = np.sqrt(1 - mz ** 2) / mz
    beckmann = d.get("distribution", "beckmann").lower() == "beckmann"
    slope = 2 * tan / (alpha ** 2 * mz ** 2) if beckmann else 2 / (alpha * mz ** 2) + 4 * tan
    slack = slack + dm * slope
    if beckmann and d.get("sample_visible", True):
        slack = slack + 2e-6 * 2 * tan ** 2 / alpha ** 2
    return slack


@pytest.mark.parametrize("d", ALL, ids=label)
def test_flags_match_mitsuba(d):
    assert_flags_match(d)


@pytest.mark.parametrize("mode", ["radiance", "importance"])
@pytest.mark.parametrize("d", ALL, ids=label)
def test_eval_pdf_match_mitsuba(d, mode):
    wi, wo = test_directions(20_000, 21), test_directions(20_000, 22)
    f_a, p_a, f_b, p_b = eval_pdf_both(pbr.load_dict(d), mi.load_dict(d), wi, wo, mode=mode)
    if d["type"] == "roughplastic":
        # Mitsuba's roughplastic pdf() leaves lanes below the surface unmasked (its eval()
        # is 0 there, so images do not depend on it); pbr's pdf is 0 there.
        both_up = (wi[2] > 0) & (wo[2] > 0)
        assert not p_a[~both_up].any()
        p_a, p_b = p_a[both_up], p_b[both_up]
    assert_eval_pdf_close(f_a, p_a, f_b, p_b)


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["radiance", "importance"])
@pytest.mark.parametrize("d", ALL, ids=label)
def test_sample_matches_mitsuba(d, mode):
    wi, a, b = sample_both(d, 23, mode)
    assert_samples_match(a, b, rel_slack=sampling_slack(d, wi, a))


LOBE_MASKS = {"roughdielectric": [("GlossyReflection",), ("GlossyTransmission",)],
              "roughplastic": [("GlossyReflection",), ("DiffuseReflection",)],
              "roughconductor": [("DiffuseReflection",)]}


@pytest.mark.parametrize("plugin, mask", [(p, m) for p, ms in LOBE_MASKS.items() for m in ms])
def test_one_lobe_contexts_match_mitsuba(plugin, mask):
    d = {"type": plugin, "distribution": "ggx", "alpha": 0.3}
    ours, theirs = pbr.load_dict(d), mi.load_dict(d)
    wi = test_directions(10_000, 25)
    s1, s2 = uniforms(wi.shape[1], 26)
    a, b = run_sample(ours, theirs, wi, s1, s2, mask=mask)
    f_a, p_a, f_b, p_b = eval_pdf_both(ours, theirs, wi, test_directions(10_000, 27), mask=mask)
    if plugin == "roughconductor":         # its only lobe is masked out
        assert not (a["w"].any() or b["w"].any() or f_a.any() or p_a.any())
        return
    assert_samples_match(a, b, rel_slack=sampling_slack(d, wi, a))
    np.testing.assert_allclose(f_a, f_b, rtol=RTOL, atol=ATOL)
    up = (wi[2] > 0) if plugin == "roughplastic" else np.ones(wi.shape[1], bool)
    up &= (test_directions(10_000, 27)[2] > 0) if plugin == "roughplastic" else True
    np.testing.assert_allclose(p_a[up], p_b[up], rtol=RTOL, atol=ATOL)


TEXTURED = [
    ("roughconductor", {}, ("alpha",), (0.05, 0.5)),
    ("roughconductor", {"distribution": "ggx"}, ("alpha_u",), (0.1, 0.6)),
    ("roughconductor", {"alpha": 0.3}, ("k",), ([0.9, 0.5, 0.1], [0.2, 0.3, 0.95])),
    ("roughconductor", {"alpha": 0.3, "sample_visible": False}, ("specular_reflectance",), (0.9, [0.2, 0.5, 1.0])),
    ("roughdielectric", {}, ("alpha",), (0.05, 0.5)),
    ("roughdielectric", {"distribution": "ggx", "sample_visible": False}, ("alpha_v",), (0.1, 0.6)),
    ("roughdielectric", {"alpha": 0.3}, ("specular_transmittance",), ([0.9, 0.5, 0.1], [0.2, 0.3, 0.95])),
    ("roughplastic", {}, ("diffuse_reflectance",), ([0.9, 0.5, 0.1], [0.2, 0.3, 0.95])),
]


def textured_pair(plugin, extra, names, colors):
    """Both renderers' plugin with the parameter given by a checkerboard (pbr's built
    from a constant, then the texture put in its place)."""
    name = names[0]
    d = dict(extra)
    if name in ("alpha_u", "alpha_v"):
        d["alpha_v" if name == "alpha_u" else "alpha_u"] = 0.25
    theirs = mi.load_dict({"type": plugin, **d, name: Checker.mitsuba(*colors)})
    ours = pbr.load_dict({"type": plugin, **d, name: 0.5})
    tex = Checker(*colors)
    if name == "alpha":
        ours.alpha_u = ours.alpha_v = tex
    else:
        setattr(ours, name, tex)
    if plugin == "roughplastic":           # the lobe-sampling weight uses the texture's mean
        from pbr.bsdfs.plastic import specular_sampling_weight
        ours.specular_weight = specular_sampling_weight(ours.diffuse_reflectance, ours.specular_reflectance)
    return ours, theirs


@pytest.mark.parametrize("plugin, extra, names, colors", TEXTURED, ids=lambda x: x[0] if isinstance(x, tuple) and isinstance(x[0], str) else (x if isinstance(x, str) else ""))
def test_textured_parameters_are_evaluated_at_si(plugin, extra, names, colors):
    ours, theirs = textured_pair(plugin, extra, names, colors)
    wi = test_directions(20_000, 28)
    wo = test_directions(20_000, 29)
    uv = random_uv(wi.shape[1], 30)
    s1, s2 = uniforms(wi.shape[1], 31)
    a, b = run_sample(ours, theirs, wi, s1, s2, uv=uv)
    alphas = [c for c in colors if np.ndim(c) == 0] if names[0].startswith("alpha") else []
    alpha = min([float(extra.get(k, 0.1)) for k in ("alpha", "alpha_u", "alpha_v")] + alphas)
    assert_samples_match(a, b, rel_slack=sampling_slack({"type": plugin, **extra}, wi, a, alpha=alpha))
    f_a, p_a, f_b, p_b = eval_pdf_both(ours, theirs, wi, wo, uv=uv)
    np.testing.assert_allclose(f_a, f_b, rtol=RTOL, atol=ATOL)
    up = (wi[2] > 0) & (wo[2] > 0) if plugin == "roughplastic" else np.ones(wi.shape[1], bool)
    np.testing.assert_allclose(p_a[up], p_b[up], rtol=RTOL, atol=ATOL)


@pytest.mark.slow
def test_roughplastic_tables_match_mitsuba_through_eval():
    """The tabulated coating transmittance and internal reflectance show in the diffuse
    lobe alone: compared with Mitsuba for several roughnesses and IORs (eval, diffuse only)."""
    wi, wo = test_directions(4000, 32), test_directions(4000, 33)
    for d in [{"alpha": 0.05, "int_ior": 1.3}, {"alpha": 0.7, "distribution": "ggx"},
              {"alpha": 0.3, "int_ior": 1.2, "ext_ior": 1.6}]:
        d = {"type": "roughplastic", **d}
        f_a, _, f_b, _ = eval_pdf_both(pbr.load_dict(d), mi.load_dict(d), wi, wo, mask=("DiffuseReflection",))
        np.testing.assert_allclose(f_a, f_b, rtol=RTOL, atol=ATOL, err_msg=str(d))
        assert f_a.any()


# -- χ²: sample() follows pdf() ------------------------------------------------------------

def chi2_sampler(bsdf, wi, ctx):
    """Sampled directions; failed samples (weight 0) give the null point. Variates of
    exactly 0 or 1 are moved inwards by an ulp (the visible-normal map degenerates there)."""
    def sample(u):
        s1, s2 = u
        s2 = dr.clip(s2, 2.0 ** -24, 1.0 - 2.0 ** -24)
        si = local_si(np.repeat(np.asarray(wi, np.float32)[:, None], dr.width(s1), axis=1))
        bs, w = bsdf.sample(ctx, si, s1, s2)
        return dr.select(dr.max(w) > 0, bs.wo, jt.Array3f(0, 0, 0))
    return sample


def chi2_pdf(bsdf, wi, ctx):
    def pdf(wo):
        return bsdf.pdf(ctx, local_si(np.repeat(np.asarray(wi, np.float32)[:, None], dr.width(wo), axis=1)), wo)
    return pdf


def exact_g1_pdf(bsdf, wi, ctx):
    """pdf() with Beckmann's fitted G1(wi) replaced by the exact one, the density the
    visible-normal sampler really draws from: pdf() then integrates to 1 only within the
    fit's 0.35 % (0.28 % at cos θi = 0.05, α = 0.1, which 150k samples detect). G1(wi, m)
    does not depend on m here, so the glossy density scales by one factor."""
    from test_microfacet import smith_g1_exact
    up = np.array(wi, np.float64) * np.sign(wi[2])
    if bsdf.plugin_name == "roughplastic":
        alpha_u = alpha_v = bsdf.alpha
        distr = bsdf.distribution()
    else:
        alpha_u, alpha_v = float(bsdf.alpha_u.value[0]), float(bsdf.alpha_v.value[0])
        distr = bsdf.distribution(None, True)
    g1_fit = float(np.asarray(distr.smith_g1(jt.Array3f(*map(float, up)), jt.Array3f(0, 0, 1)))[0])
    scale = float(smith_g1_exact("beckmann", alpha_u, alpha_v, up[:, None], np.array([[0], [0], [1.0]]))[0]) / g1_fit
    total = chi2_pdf(bsdf, wi, ctx)
    if bsdf.plugin_name != "roughplastic":
        return lambda wo: total(wo) * scale
    glossy = chi2_pdf(bsdf, wi, BSDFContext(ctx.mode, int(BSDFFlags.GlossyReflection)))
    diffuse = chi2_pdf(bsdf, wi, BSDFContext(ctx.mode, int(BSDFFlags.DiffuseReflection)))
    p_s = bsdf._prob_specular(ctx, bsdf.transmittance(jt.Float(wi[2]), True))
    return lambda wo: p_s * scale * glossy(wo) + (1.0 - p_s) * diffuse(wo)


CHI2_CASES = ([(d, c) for d in CONDUCTORS for c in (0.9, 0.4, 0.05)]
              + [(d, c) for d in DIELECTRICS for c in (0.9, 0.05, -0.5, -0.05)]
              + [(d, c) for d in PLASTICS[:3] for c in (0.9, 0.4, 0.05)])


@pytest.mark.slow
@pytest.mark.parametrize("d, cos_i", CHI2_CASES, ids=lambda x: label(x) if isinstance(x, dict) else str(x))
def test_sample_follows_pdf_chi2(d, cos_i):
    bsdf = pbr.load_dict(d)
    wi = direction(cos_i)
    ctx = BSDFContext()
    beckmann_visible = (d.get("distribution", "beckmann").lower() == "beckmann" and d.get("sample_visible", True))
    pdf = exact_g1_pdf(bsdf, wi, ctx) if beckmann_visible else chi2_pdf(bsdf, wi, ctx)
    test = ChiSquareTest(SphericalDomain(), chi2_sampler(bsdf, wi, ctx), pdf,
                         sample_dim=3, sample_count=150_000, res=41, defective=True)
    assert test.run(test_count=len(CHI2_CASES)), "\n".join(test.messages)


def test_chi2_rejects_a_wrong_lobe_probability():
    """Power: a roughdielectric whose pdf() weighs reflection by F² instead of F must fail."""
    bsdf = pbr.load_dict({"type": "roughdielectric", "distribution": "ggx", "alpha": 0.3, "int_ior": 2.4})
    wi, ctx = direction(0.3), BSDFContext()
    right = chi2_pdf(bsdf, wi, ctx)

    def wrong(wo):
        from pbr.bsdfs.fresnel import fresnel
        refl = wo.z * wi[2] > 0
        h = dr.normalize(jt.Array3f(*wi) + wo)
        F = fresnel(dr.dot(jt.Array3f(*wi), h), bsdf.eta)[0]
        return dr.select(refl, right(wo) * F, right(wo))
    test = ChiSquareTest(SphericalDomain(), chi2_sampler(bsdf, wi, ctx), wrong,
                         sample_dim=3, sample_count=150_000, res=41, defective=True)
    assert not test.run()


# -- energy and reciprocity ------------------------------------------------------------------

def albedo(bsdf, cos_i, n=300_000, mode=TransportMode.Radiance):
    wi = np.repeat(np.array(direction(cos_i), np.float32)[:, None], n, axis=1)
    s1, s2 = uniforms(n, 34)
    _, w = bsdf.sample(BSDFContext(mode), local_si(wi), jt.Float(s1), jt.Array2f(s2))
    w = np.asarray(w, np.float64).max(axis=0)
    return w.mean(), w.std() / math.sqrt(n)


# (roughdielectric without visible sampling is left out: Mitsuba's weights there are
# biased, see test_roughdielectric_plain_sampling_weight_is_mitsubas)
ENERGY = ([{**d, "specular_reflectance": 1.0} for d in CONDUCTORS[:3]]
          + [d for d in DIELECTRICS[:4] if d.get("sample_visible", True)]
          + [{**d, "diffuse_reflectance": 0.9} for d in PLASTICS[:3]])


@pytest.mark.parametrize("d", ENERGY, ids=label)
def test_albedo_at_most_one(d):
    """Mean sample weight ≤ 1 + 5σ (single-scattering microfacets lose energy; the
    perfect-mirror conductor reflects all light a facet receives). Dielectrics in
    importance mode, where no radiance scaling across the interface applies."""
    bsdf = pbr.load_dict(d)
    mode = TransportMode.Importance if d["type"] == "roughdielectric" else TransportMode.Radiance
    cosines = (1.0, 0.5, 0.05, -0.5, -0.05) if d["type"] == "roughdielectric" else (1.0, 0.5, 0.05)
    for cos_i in cosines:
        mean, err = albedo(bsdf, cos_i, mode=mode)
        assert 0 < mean <= 1 + 5 * err, f"albedo {mean} ± {err} at cos θi = {cos_i}"


def test_rough_mirror_albedo_approaches_one_when_smooth():
    """A nearly smooth perfect-mirror roughconductor at normal incidence reflects ~all light."""
    mean, err = albedo(pbr.load_dict({"type": "roughconductor", "alpha": 0.01}), 1.0)
    assert mean == pytest.approx(1.0, abs=1e-3 + 5 * err)


def test_roughdielectric_plain_sampling_weight_is_mitsubas():
    """Without visible sampling, Mitsuba's weight G |wi·m|/(|cos θi| cos θm) ignores the
    widened sampling roughness: weight = (f cos θo / pdf) · D'(m)/D(m), D' the widened
    distribution (its mean then exceeds the albedo, ~1.09 vs 0.97 at cos θi = 0.05).
    pbr keeps it (test_sample_matches_mitsuba); here the exact relation. Tolerance 1e-3:
    D's exponential amplifies the float32 rounding of m (~1e-7) by 2 tan²θm/α²."""
    d = {"type": "roughdielectric", "alpha_u": 0.2, "alpha_v": 0.5, "sample_visible": False}
    bsdf = pbr.load_dict(d)
    wi = test_directions(20_000, 40)
    s1, s2 = uniforms(wi.shape[1], 41)
    si, ctx = local_si(wi), BSDFContext(TransportMode.Importance)
    bs, w = bsdf.sample(ctx, si, jt.Float(s1), jt.Array2f(s2))
    f, pdf = bsdf.eval_pdf(ctx, si, bs.wo)
    w, f, pdf, wo = np.asarray(w)[0], np.asarray(f)[0], np.asarray(pdf), np.asarray(bs.wo)
    ok = (w > 0) & (f > 0)
    refr = wi[2] * wo[2] < 0
    m = wi + wo * np.where(refr, np.where(wi[2] > 0, bsdf.eta, 1 / bsdf.eta), 1.0)
    m = m / np.linalg.norm(m, axis=0) * np.sign(m[2])
    distr = bsdf.distribution(si, True)
    widened = bsdf.sampling_distribution(distr, si.wi.z)
    d_ratio = np.asarray(widened.eval(jt.Array3f(m)))[ok] / np.asarray(distr.eval(jt.Array3f(m)))[ok]
    np.testing.assert_allclose(w[ok] * pdf[ok] / f[ok], d_ratio, rtol=1e-3)
    assert np.abs(d_ratio - 1).max() > 0.1       # the widening matters


RECIPROCAL = CONDUCTORS + PLASTICS


@pytest.mark.parametrize("d", RECIPROCAL, ids=label)
def test_reflection_is_reciprocal(d):
    """f(wi, wo) = f(wo, wi), with f = eval / |cos θo|."""
    bsdf = pbr.load_dict(d)
    wi, wo = unit_vectors(20_000, 35, upper=True), unit_vectors(20_000, 36, upper=True)
    ctx = BSDFContext()
    f_io = np.asarray(bsdf.eval(ctx, local_si(wi), jt.Array3f(wo))) / wo[2]
    f_oi = np.asarray(bsdf.eval(ctx, local_si(wo), jt.Array3f(wi))) / wi[2]
    np.testing.assert_allclose(f_io, f_oi, rtol=1e-4, atol=1e-5)
    assert np.any(f_io > 0)


@pytest.mark.parametrize("d", DIELECTRICS, ids=label)
def test_roughdielectric_radiance_mode_is_the_adjoint(d):
    """The radiance-mode BSDF is the importance-mode one with the directions swapped,
    f_rad(wi, wo) = f_imp(wo, wi) (for refraction this includes the (η_i/η_t)² factor;
    for reflection it is plain reciprocity)."""
    bsdf = pbr.load_dict(d)
    wi, wo = unit_vectors(20_000, 37), unit_vectors(20_000, 38)
    f_rad = np.asarray(bsdf.eval(BSDFContext(TransportMode.Radiance), local_si(wi), jt.Array3f(wo))) / np.abs(wo[2])
    f_imp = np.asarray(bsdf.eval(BSDFContext(TransportMode.Importance), local_si(wo), jt.Array3f(wi))) / np.abs(wi[2])
    # Lanes that refract at near-grazing facet incidence from outside are left out: seen from
    # inside they sit just off the critical angle, cos θ_in − cos θ_c ≈ cos²θ_out / (2η² cos θ_c),
    # where 1 − F ∝ sqrt(cos θ_in − cos θ_c) turns float32 rounding of the cosines into relative
    # errors ≈ 1e-7 / (cos θ_in − cos θ_c): above 1e-3 once cos θ_out < ~0.02.
    refract = wi[2] * wo[2] < 0
    outside_in, eta = wi[2] > 0, bsdf.eta
    m = wi + wo * np.where(outside_in, eta, 1 / eta)
    m /= np.linalg.norm(m, axis=0)
    cos_out = np.abs(np.sum(np.where(outside_in, wi, wo) * m, axis=0))
    ok = ~refract | (cos_out > 0.02)
    assert ok[refract].mean() > 0.95      # most refracting lanes stay in the test
    np.testing.assert_allclose(f_rad[:, ok], f_imp[:, ok], rtol=1e-3, atol=1e-5)
    assert np.any(f_rad > 0)
    assert np.any(f_rad[:, refract] > 0)


# -- scene errors ---------------------------------------------------------------------------

@pytest.mark.parametrize("d, match", [
    ({"type": "roughconductor", "distribution": "phong"}, "invalid distribution 'phong'"),
    ({"type": "roughconductor", "alpha_u": 0.1}, "both 'alpha_u' and 'alpha_v'"),
    ({"type": "roughdielectric", "alpha": 0.1, "alpha_u": 0.1, "alpha_v": 0.2}, "either 'alpha' or"),
    ({"type": "roughdielectric", "alpha": -0.1}, "roughness 'alpha' = \\[-0.1, -0.1, -0.1\\] must be >= 0"),
    ({"type": "roughdielectric", "int_ior": 1.5, "ext_ior": 1.5}, "must differ"),
    ({"type": "roughplastic", "alpha_u": 0.1, "alpha_v": 0.3}, "does not support anisotropic"),
    ({"type": "roughplastic", "alpha": -1.0}, "roughness 'alpha' = \\[-1.0\\] must be >= 0"),
])
def test_bad_parameters_are_named(d, match):
    with pytest.raises(SceneError, match=match):
        pbr.load_dict(d)
