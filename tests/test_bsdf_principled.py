"""principled and principledthin against Mitsuba's plugins of the same name and parameters:
eval and pdf value by value, sample() draw by draw; χ² of sampling against pdf for several
incident directions (grazing and back side included); energy and reciprocity where the
model has them. Also the BSDF-check helpers the other BSDF test files use.

Tolerances: value by value, |pbr − Mitsuba| ≤ 1e-4·|Mitsuba| + 1e-6·max|Mitsuba| — both
evaluate the same float32 formulas in different order, and narrow lobes (α ≥ 0.001²...)
turn 1-ulp differences of h into ~1e-5 relative ones. Samples: the same wo to 1e-3 (the
refraction of a visible-normal sample magnifies ulp differences), weights to 1e-3.
"""
import drjit as dr
import mitsuba as mi
import numpy as np
import pytest
from test_textures import make_mi_si, make_si

import pbr
from pbr import jit as jt
from pbr.bsdfs.base import BSDFContext, BSDFFlags, TransportMode
from pbr.chi2 import ChiSquareTest, SphericalDomain
from pbr.errors import SceneError
from test_bsdf_smooth import unit_vectors

mi.set_variant("llvm_ad_rgb")

RTOL, ATOL_REL = 1e-4, 1e-6


# ------------------------------------------------------------------------------ helpers

def direction(theta_deg, phi_deg=30.0):
    t, p = np.radians(theta_deg), np.radians(phi_deg)
    return np.array([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)])


def tiled_si(wi, n, uv=(0.3, 0.6)):
    """n copies of one interaction (pbr) with local incident direction wi."""
    w = np.tile(np.asarray(wi, np.float64).reshape(3, 1), (1, n))
    return make_si(np.tile(np.reshape(uv, (2, 1)), (1, n)), w)


def assert_close(p, m, what):
    p, m = np.asarray(p, np.float64), np.asarray(m, np.float64)
    tol = RTOL * np.abs(m) + ATOL_REL * np.abs(m).max()
    bad = np.abs(p - m) > tol
    assert not bad.any(), (f"{what}: {bad.sum()} of {bad.size} values differ, worst "
                           f"{np.abs(p - m).max():.3g} (Mitsuba max {np.abs(m).max():.3g})")


def compare_with_mitsuba(d, n=20_000, seed=1, mode=TransportMode.Radiance, pbr_fails=None):
    """eval, pdf and sample of pbr's and Mitsuba's plugin for the dict d, at random wi, wo
    (both hemispheres) and uv, plus a band of grazing wi. ``pbr_fails(msi, s1, s2)``: lanes
    (numpy bool) where pbr's sample fails by design and Mitsuba's need not. Components are
    compared for non-Null samples (Mitsuba numbers the pass-through lobe after the nested ones)."""
    pb, mb = pbr.load_dict(d), mi.load_dict(d)
    rng = np.random.default_rng(seed)
    wi = unit_vectors(n, seed)
    wi[:, :500] = unit_vectors(500, seed + 1) * np.array([[1], [1], [1e-3]])   # grazing
    wi /= np.linalg.norm(wi, axis=0)
    wo = unit_vectors(n, seed + 2)
    uv = rng.random((2, n)).astype(np.float32)
    si, msi = make_si(uv, wi), make_mi_si(uv, wi)
    ctx = BSDFContext(mode=mode)
    mctx = mi.BSDFContext(mi.TransportMode.Radiance if mode == TransportMode.Radiance else mi.TransportMode.Importance)
    assert_close(pb.eval(ctx, si, jt.Array3f(*wo)), mb.eval(mctx, msi, mi.Vector3f(*wo)), "eval")
    assert_close(pb.pdf(ctx, si, jt.Array3f(*wo)), mb.pdf(mctx, msi, mi.Vector3f(*wo)), "pdf")
    pe, pp = pb.eval_pdf(ctx, si, jt.Array3f(*wo))
    assert_close(pe, mb.eval(mctx, msi, mi.Vector3f(*wo)), "eval_pdf value")
    assert_close(pp, mb.pdf(mctx, msi, mi.Vector3f(*wo)), "eval_pdf pdf")

    s1, s2 = rng.random(n).astype(np.float32), rng.random((2, n)).astype(np.float32)
    bs, w = pb.sample(ctx, si, jt.Float(s1), jt.Array2f(*s2))
    mbs, mw = mb.sample(mctx, msi, mi.Float(s1), mi.Point2f(*s2))

    def lanes(x):   # Dr.Jit keeps lane-invariant results as width-1 literals
        return np.broadcast_to(np.array(x), np.shape(np.array(x))[:-1] + (n,))

    w, mw = lanes(w), lanes(mw)
    ok, m_ok = np.abs(w).max(0) > 0, np.abs(mw).max(0) > 0
    if pbr_fails is not None:
        fails = pbr_fails(msi, s1, s2)
        assert not ok[fails].any()
        m_ok &= ~fails
    assert (ok != m_ok).sum() <= n * 1e-4, f"{(ok != m_ok).sum()} samples succeed on one side only"
    both = ok & m_ok

    assert np.abs(lanes(bs.wo) - lanes(mbs.wo))[:, both].max() < 1e-3
    assert np.all(lanes(bs.sampled_type)[both] == lanes(mbs.sampled_type)[both])
    scattered = both & (lanes(bs.sampled_type) != int(BSDFFlags.Null))
    assert np.all(lanes(bs.sampled_component)[scattered] == lanes(mbs.sampled_component)[scattered])
    assert np.allclose(lanes(bs.eta)[both], lanes(mbs.eta)[both], rtol=1e-6)
    assert np.allclose(w[:, both], mw[:, both], rtol=1e-3, atol=1e-4)
    assert np.allclose(lanes(bs.pdf)[both], lanes(mbs.pdf)[both], rtol=1e-3)


def chi2_test(bsdf, wi, sample_count=400_000, ctx=BSDFContext(), uv=(0.3, 0.6)):
    """Pearson χ² of bsdf.sample's directions against bsdf.pdf, for incident direction wi
    (failed samples, those with pdf 0, are the 'defective' mass 1 − ∫pdf; samples of weight
    0 but positive pdf, e.g. under total internal reflection, are ordinary samples)."""
    def sample(u):
        s1, s2 = u
        bs, _ = bsdf.sample(ctx, tiled_si(wi, dr.width(s1), uv), s1, s2)
        return dr.select(bs.pdf > 0, bs.wo, jt.Array3f(0.0))

    def pdf(wo):
        return bsdf.pdf(ctx, tiled_si(wi, dr.width(wo), uv), wo)

    test = ChiSquareTest(SphericalDomain(), sample, pdf, sample_dim=3, sample_count=sample_count,
                         res=61, defective=True)
    assert test.run(), "\n".join(test.messages)


def sample_albedo(bsdf, wi, n=400_000, seed=0, ctx=BSDFContext(), uv=(0.3, 0.6)):
    """Monte Carlo albedo ∫ f |cos θo| dωo (per channel) and its standard error, by sampling."""
    rng = np.random.default_rng(seed)
    bs, w = bsdf.sample(ctx, tiled_si(wi, n, uv), jt.Float(rng.random(n).astype(np.float32)),
                        jt.Array2f(*rng.random((2, n)).astype(np.float32)))
    w = np.array(w, np.float64)
    return w.mean(1), w.std(1) / np.sqrt(n)


def assert_energy_conserving(bsdf, wi, **kw):
    """Albedo ≤ 1 within 4 standard errors (and a 1e-3 margin for float32 sums)."""
    a, se = sample_albedo(bsdf, wi, **kw)
    assert np.all(a <= 1.0 + 4 * se + 1e-3), f"albedo {a} (± {se}) exceeds 1 at wi = {wi}"
    return a


def assert_reciprocal(bsdf, n=5000, seed=4, both_sides=False):
    """f(wi, wo) = f(wo, wi), with f = eval/|cos θo|."""
    wi = unit_vectors(n, seed, upper=not both_sides)
    wo = unit_vectors(n, seed + 1, upper=not both_sides)
    keep = (np.abs(wi[2]) > 0.05) & (np.abs(wo[2]) > 0.05)
    wi, wo = wi[:, keep], wo[:, keep]
    uv = np.full((2, wi.shape[1]), 0.5, np.float32)
    ctx = BSDFContext()
    f_io = np.array(bsdf.eval(ctx, make_si(uv, wi), jt.Array3f(*wo))) / np.abs(wo[2])
    f_oi = np.array(bsdf.eval(ctx, make_si(uv, wo), jt.Array3f(*wi))) / np.abs(wi[2])
    assert np.abs(f_io).max() > 0
    assert np.allclose(f_io, f_oi, rtol=1e-3, atol=1e-5 * np.abs(f_io).max())


# ------------------------------------------------------------------------------ cases

CHECKER = {"type": "checkerboard", "color0": 0.2, "color1": 0.7, "to_uv": mi.ScalarTransform4f().scale([4, 4, 1])}

PRINCIPLED = {
    "defaults": {"type": "principled"},
    "all_reflection": {"type": "principled", "base_color": {"type": "rgb", "value": [0.8, 0.3, 0.1]},
                       "metallic": 0.3, "spec_tint": 0.4, "roughness": 0.3, "anisotropic": 0.5,
                       "sheen": 0.6, "sheen_tint": 0.5, "clearcoat": 0.7, "clearcoat_gloss": 0.4,
                       "flatness": 0.3, "specular": 0.7, "main_specular_sampling_rate": 2.0,
                       "clearcoat_sampling_rate": 0.5, "diffuse_reflectance_sampling_rate": 1.5},
    "glass_mix": {"type": "principled", "base_color": {"type": "rgb", "value": [0.8, 0.9, 0.6]},
                  "spec_trans": 0.7, "roughness": 0.2, "eta": 1.4, "metallic": 0.1, "spec_tint": 0.2},
    "glass": {"type": "principled", "spec_trans": 1.0, "roughness": 0.5, "specular": 0.8, "anisotropic": 0.3},
    "metal": {"type": "principled", "metallic": 1.0, "roughness": 0.4,
              "base_color": {"type": "rgb", "value": [0.95, 0.7, 0.4]}},
    "textured": {"type": "principled", "roughness": CHECKER, "metallic": CHECKER, "clearcoat": CHECKER,
                 "base_color": {"type": "checkerboard", "color0": {"type": "rgb", "value": [0.9, 0.1, 0.1]},
                                "color1": {"type": "rgb", "value": [0.1, 0.1, 0.9]}}},
}

THIN = {
    "defaults": {"type": "principledthin"},
    "diffuse_lobes": {"type": "principledthin", "base_color": {"type": "rgb", "value": [0.8, 0.3, 0.1]},
                      "spec_tint": 0.4, "roughness": 0.3, "anisotropic": 0.5, "sheen": 0.6,
                      "sheen_tint": 0.5, "flatness": 0.3, "diff_trans": 0.8},
    "all_lobes": {"type": "principledthin", "base_color": {"type": "rgb", "value": [0.8, 0.9, 0.6]},
                  "spec_trans": 0.7, "roughness": 0.2, "eta": 1.4, "spec_tint": 0.2, "diff_trans": 1.3,
                  "specular_reflectance_sampling_rate": 2.0, "specular_transmittance_sampling_rate": 0.5,
                  "diffuse_transmittance_sampling_rate": 1.5, "diffuse_reflectance_sampling_rate": 0.7},
    "sheet": {"type": "principledthin", "spec_trans": 1.0, "roughness": 0.5, "eta": 1.8, "anisotropic": 0.3},
    "textured": {"type": "principledthin", "roughness": CHECKER, "spec_trans": CHECKER, "eta": CHECKER},
}


@pytest.mark.parametrize("name", list(PRINCIPLED))
def test_principled_matches_mitsuba(name):
    compare_with_mitsuba(PRINCIPLED[name])


def test_principled_importance_transport_matches_mitsuba():
    """Without the 1/η² radiance scaling of transmission."""
    compare_with_mitsuba(PRINCIPLED["glass_mix"], n=5000, mode=TransportMode.Importance)


@pytest.mark.parametrize("name", list(THIN))
def test_principledthin_matches_mitsuba(name):
    compare_with_mitsuba(THIN[name])


CHI2_PRINCIPLED = ["defaults", "all_reflection", "glass_mix", "glass", "metal", "textured"]
THETAS = [0.0, 45.0, 88.0, 135.0]


# (from below, θ > 90°, only the cases with spec_trans: the others have no back-side lobe)
@pytest.mark.slow
@pytest.mark.parametrize("name, theta", [(name, theta) for name in CHI2_PRINCIPLED for theta in THETAS
                                         if theta < 90 or "spec_trans" in PRINCIPLED[name]])
def test_principled_chi2(name, theta):
    chi2_test(pbr.load_dict(PRINCIPLED[name]), direction(theta))


@pytest.mark.slow
@pytest.mark.parametrize("theta", THETAS)
@pytest.mark.parametrize("name", list(THIN))
def test_principledthin_chi2(name, theta):
    chi2_test(pbr.load_dict(THIN[name]), direction(theta))


@pytest.mark.parametrize("theta", [0.0, 60.0, 85.0, 89.5, 120.0, 170.0])
@pytest.mark.parametrize("roughness", [0.1, 0.5, 1.0])
def test_principled_energy(roughness, theta):
    """The specular-only configurations conserve energy: a white metal (Schlick F ≤ 1, Smith
    G) and clear glass (reflection + transmission, seen from either side; in importance
    transport: radiance crossing into the optically thinner side legitimately grows by η²).
    (The full model does not conserve energy: diffuse retro-reflection and sheen are added
    on top of the specular lobe.)"""
    metal = pbr.load_dict({"type": "principled", "metallic": 1.0, "roughness": roughness,
                           "base_color": {"type": "rgb", "value": [1.0, 1.0, 1.0]}})
    glass = pbr.load_dict({"type": "principled", "spec_trans": 1.0, "roughness": roughness, "eta": 1.5,
                           "base_color": {"type": "rgb", "value": [1.0, 1.0, 1.0]}})
    if theta < 90:
        assert_energy_conserving(metal, direction(theta))
    assert_energy_conserving(glass, direction(theta), ctx=BSDFContext(mode=TransportMode.Importance))


@pytest.mark.parametrize("theta", [0.0, 60.0, 89.5, 150.0])
def test_principledthin_energy(theta):
    """A clear sheet (spec_trans 1, white): reflection t·F plus transmission t·(1 − F)."""
    sheet = pbr.load_dict({"type": "principledthin", "spec_trans": 1.0, "roughness": 0.4, "eta": 1.5,
                           "base_color": {"type": "rgb", "value": [1.0, 1.0, 1.0]}})
    assert_energy_conserving(sheet, direction(theta))


@pytest.mark.parametrize("name", ["defaults", "all_reflection", "metal"])
def test_principled_reciprocity(name):
    """Without transmission every lobe depends on wi, wo symmetrically."""
    assert_reciprocal(pbr.load_dict(PRINCIPLED[name]))


@pytest.mark.parametrize("name, both_sides", [("diffuse_lobes", True), ("all_lobes", False)])
def test_principledthin_reciprocity(name, both_sides):
    """Reflection lobes and Lambertian transmission are reciprocal. Mitsuba's rough specular
    transmission is not (it is a mirrored reflection whose masking G1(wo, h) and microfacet
    side test use the unmirrored wo, so f(wi, wo) > 0 = f(wo, wi) for many pairs), and pbr
    reproduces it: "all_lobes" is checked on one side only."""
    assert_reciprocal(pbr.load_dict(THIN[name]), both_sides=both_sides)


@pytest.mark.parametrize("d, message", [
    ({"type": "principled", "eta": 1.5, "specular": 0.5}, "either 'eta' or 'specular'"),
    ({"type": "principled", "metallic": 1.5}, "metallic"),
    ({"type": "principled", "roughness": -0.1}, "roughness"),
    ({"type": "principled", "specular": 20.0}, "specular"),
    ({"type": "principled", "eta": 0.0}, "eta"),
    ({"type": "principledthin", "diff_trans": 2.5}, "diff_trans"),
    ({"type": "principledthin", "eta": -1.0}, "eta"),
])
def test_bad_parameters(d, message):
    with pytest.raises(SceneError, match=message):
        pbr.load_dict(d)
