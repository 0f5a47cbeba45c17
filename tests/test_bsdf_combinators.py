"""null, mask, blendbsdf, normalmap and bumpmap against Mitsuba's plugins (eval, pdf and
sample value by value, tolerances as in test_bsdf_principled), χ² of their sampling, energy
and reciprocity where the combination keeps them.
"""

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest
from PIL import Image
from test_bsdf_principled import (assert_close, assert_energy_conserving, assert_reciprocal, chi2_test,
                                  compare_with_mitsuba, direction, sample_albedo, tiled_si)
from test_bsdf_smooth import unit_vectors as random_directions
from test_textures import make_mi_si

import pbr
from pbr import jit as jt
from pbr.bsdfs.base import BSDFContext, BSDFFlags
from pbr.errors import SceneError
from pbr.frame import Frame
from pbr.interaction import SurfaceInteraction

mi.set_variant("llvm_ad_rgb")

DIFFUSE = {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.7, 0.5, 0.3]}}
METAL = {"type": "roughconductor", "distribution": "ggx", "alpha": 0.3}
GLASS = {"type": "dielectric", "int_ior": 1.5}
CHECKER = {"type": "checkerboard", "color0": 0.2, "color1": 0.9, "to_uv": mi.ScalarTransform4f().scale([5, 5, 1])}


@pytest.fixture(scope="module")
def maps(tmp_path_factory):
    """A raw normal map (normals within 60° of +z, encoded as (n + 1)/2) and a height map."""
    d = tmp_path_factory.mktemp("maps")
    rng = np.random.default_rng(8)
    n = rng.normal(size=(6, 9, 3)) * [0.5, 0.5, 0.0]
    n[..., 2] = 1.0
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    Image.fromarray(np.round((n + 1) * 127.5).astype(np.uint8)).save(d / "normals.png")
    Image.fromarray(rng.integers(0, 256, (6, 9)).astype(np.uint8)).save(d / "height.png")
    return d


def normalmap(maps, nested):
    return {"type": "normalmap", "normalmap": {"type": "bitmap", "filename": str(maps / "normals.png"),
                                               "raw": True}, "bsdf": nested}


def bumpmap(maps, nested, **kw):
    return {"type": "bumpmap", "height": {"type": "bitmap", "filename": str(maps / "height.png"), "raw": True},
            "bsdf": nested, "scale": 0.05, **kw}


# -------------------------------------------------------------------- against Mitsuba

CASES = {
    "null": lambda m: {"type": "null"},
    "mask_diffuse": lambda m: {"type": "mask", "opacity": 0.3, "bsdf": DIFFUSE},
    "mask_textured_metal": lambda m: {"type": "mask", "opacity": CHECKER, "bsdf": METAL},
    "mask_glass": lambda m: {"type": "mask", "opacity": 0.6, "bsdf": GLASS},
    "blend": lambda m: {"type": "blendbsdf", "weight": 0.3, "a": DIFFUSE, "b": METAL},
    "blend_textured": lambda m: {"type": "blendbsdf", "weight": CHECKER, "a": METAL, "b": DIFFUSE},
    "blend_delta": lambda m: {"type": "blendbsdf", "weight": 0.4, "a": GLASS, "b": DIFFUSE},
    "blend_twosided": lambda m: {"type": "blendbsdf", "weight": 0.5, "a": {"type": "twosided", "bsdf": DIFFUSE},
                                 "b": {"type": "principled", "spec_trans": 1.0, "roughness": 0.3}},
    "normalmap_diffuse": lambda m: normalmap(m, DIFFUSE),
    "normalmap_metal": lambda m: normalmap(m, METAL),
    "normalmap_no_flip_no_shadow": lambda m: {**normalmap(m, METAL), "flip_invalid_normals": False,
                                              "use_shadowing_function": False},
}


@pytest.mark.parametrize("name", list(CASES))
def test_matches_mitsuba(maps, name):
    compare_with_mitsuba(CASES[name](maps), pbr_fails=failed_nested_sample(CASES[name](maps)))


def failed_nested_sample(d):
    """For a blend: the lanes where Mitsuba's chosen nested BSDF fails to sample (weight 0)
    but reports a positive pdf. Mitsuba's blend goes on with that direction; pbr's fails."""
    if d["type"] != "blendbsdf":
        return None
    b0, b1 = mi.load_dict(d["a"]), mi.load_dict(d["b"])

    def fails(msi, s1, s2):
        w = float(d["weight"])
        first = s1 > w
        ctx = mi.BSDFContext()
        bs0, w0 = b0.sample(ctx, msi, mi.Float(np.where(first, (s1 - w) / (1 - w), 0)), mi.Point2f(*s2))
        bs1, w1 = b1.sample(ctx, msi, mi.Float(np.where(first, 0, s1 / w)), mi.Point2f(*s2))
        dead0 = (np.abs(np.array(w0)).max(0) == 0) & (np.array(bs0.pdf) > 0)
        dead1 = (np.abs(np.array(w1)).max(0) == 0) & (np.array(bs1.pdf) > 0)
        return np.where(first, dead0, dead1)
    return fails if not isinstance(d["weight"], dict) else None


# A tilted, sheared parameterisation: ∂p/∂u, ∂p/∂v not orthogonal to each other or to n.
DP_DU, DP_DV = np.array([2.0, 0.1, 0.3]), np.array([0.2, 1.5, -0.1])


def bump_interactions(uv, wi):
    n = uv.shape[1]
    z = dr.zeros(jt.Array3f, n)
    frame = Frame(jt.Array3f(1, 0, 0) + z, jt.Array3f(0, 1, 0) + z, jt.Array3f(0, 0, 1) + z)
    uv, wi = uv.astype(np.float32), wi.astype(np.float32)
    si = SurfaceInteraction(dr.zeros(jt.Float, n), z, frame.n, frame, jt.Array2f(uv[0], uv[1]),
                            jt.Array3f(*DP_DU.tolist()) + z, jt.Array3f(wi[0], wi[1], wi[2]),
                            dr.zeros(jt.UInt32, n), dr.zeros(jt.UInt32, n), dp_dv=jt.Array3f(*DP_DV.tolist()) + z)
    msi = make_mi_si(uv, wi)
    msi.n = mi.Normal3f(0, 0, 1)
    msi.dp_du, msi.dp_dv = mi.Vector3f(*DP_DU.tolist()), mi.Vector3f(*DP_DV.tolist())
    return si, msi


@pytest.mark.parametrize("nested", ["diffuse", "metal"])
@pytest.mark.parametrize("options", [{}, {"flip_invalid_normals": False, "use_shadowing_function": False}])
def test_bumpmap_matches_mitsuba(maps, nested, options):
    d = bumpmap(maps, DIFFUSE if nested == "diffuse" else METAL, **options)
    pb, mb = pbr.load_dict(d), mi.load_dict(d)
    n = 20_000
    rng = np.random.default_rng(2)
    uv = rng.random((2, n))
    wi, wo = random_directions(n, 3), random_directions(n, 4)
    si, msi = bump_interactions(uv, wi)
    ctx, mctx = BSDFContext(), mi.BSDFContext()
    assert_close(pb.eval(ctx, si, jt.Array3f(*wo)), mb.eval(mctx, msi, mi.Vector3f(*wo)), "eval")
    assert_close(pb.pdf(ctx, si, jt.Array3f(*wo)), mb.pdf(mctx, msi, mi.Vector3f(*wo)), "pdf")
    s1, s2 = rng.random(n).astype(np.float32), rng.random((2, n)).astype(np.float32)
    bs, w = pb.sample(ctx, si, jt.Float(s1), jt.Array2f(*s2))
    mbs, mw = mb.sample(mctx, msi, mi.Float(s1), mi.Point2f(*s2))
    w, mw = np.array(w), np.array(mw)
    assert np.allclose(w, mw, rtol=1e-3, atol=1e-5)
    ok = np.abs(mw).max(0) > 0
    assert np.abs(np.array(bs.wo) - np.array(mbs.wo))[:, ok].max() < 1e-4
    assert np.allclose(np.array(bs.pdf)[ok], np.array(mbs.pdf)[ok], rtol=1e-3)


def test_bumpmap_needs_dp_dv(maps):
    bsdf = pbr.load_dict(bumpmap(maps, DIFFUSE))
    with pytest.raises(TypeError, match="dp_dv"):
        bsdf.eval(BSDFContext(), tiled_si(direction(30), 4), jt.Array3f(0, 0, 1))


# ------------------------------------------------------------------------ semantics

def test_null_passes_straight_through():
    bsdf = pbr.load_dict({"type": "null"})
    wi = direction(40)
    bs, w = bsdf.sample(BSDFContext(), tiled_si(wi, 8), jt.Float(np.linspace(0, 1, 8, dtype=np.float32)),
                        jt.Array2f(0.5, 0.5))
    assert np.allclose(np.array(bs.wo), -wi[:, None], atol=1e-7)
    assert np.all(np.array(w) == 1) and np.all(np.array(bs.pdf) == 1)
    assert np.all(np.array(bs.sampled_type) == int(BSDFFlags.Null))
    assert bsdf.flags & BSDFFlags.Null


@pytest.mark.parametrize("opacity", [0.0, 0.25, 1.0])
def test_mask_passes_one_minus_opacity(opacity):
    """The Null lobe is taken with probability 1 − α (binomial, 5σ); nested samples keep
    the nested weight; eval is α f_nested."""
    n = 200_000
    mask = pbr.load_dict({"type": "mask", "opacity": opacity, "bsdf": DIFFUSE})
    diffuse = pbr.load_dict(DIFFUSE)
    si = tiled_si(direction(30), n)
    rng = np.random.default_rng(1)
    bs, w = mask.sample(BSDFContext(), si, jt.Float(rng.random(n).astype(np.float32)),
                        jt.Array2f(*rng.random((2, n)).astype(np.float32)))
    through = np.array(bs.sampled_type) == int(BSDFFlags.Null)
    sigma = np.sqrt(opacity * (1 - opacity) / n)
    assert abs(through.mean() - (1 - opacity)) <= 5 * sigma + 1e-9
    assert np.allclose(np.array(w)[:, through], 1.0)
    assert np.allclose(np.array(w)[:, ~through], [[0.7], [0.5], [0.3]], rtol=1e-6)
    wo = jt.Array3f(*random_directions(n, 2, upper=True))
    assert np.allclose(np.array(mask.eval(BSDFContext(), si, wo)),
                       opacity * np.array(diffuse.eval(BSDFContext(), si, wo)), rtol=1e-6, atol=1e-8)


# ------------------------------------------------------------------------------- χ²

NO_NULL = BSDFContext(type_mask=int(BSDFFlags.All & ~BSDFFlags.Null))
CHI2 = {
    "mask_textured_metal": NO_NULL,     # the Null lobe is a delta: test the rest of the mixture
    "mask_diffuse": NO_NULL,
    "blend": BSDFContext(),
    "blend_textured": BSDFContext(),
    "blend_twosided": BSDFContext(),
    "normalmap_metal": BSDFContext(),
    "normalmap_diffuse": BSDFContext(),
}


# (from below, θ > 90°, only the two-sided case: the others are one-sided, black there)
@pytest.mark.slow
@pytest.mark.parametrize("name, theta", [(name, theta) for name in CHI2 for theta in (10.0, 60.0, 87.0, 120.0)
                                         if theta < 90 or name == "blend_twosided"])
def test_chi2(maps, name, theta):
    chi2_test(pbr.load_dict(CASES[name](maps)), direction(theta), ctx=CHI2[name])


@pytest.mark.parametrize("theta", [10.0, 60.0, 87.0])
def test_bumpmap_chi2(maps, theta):
    bsdf = pbr.load_dict(bumpmap(maps, METAL))
    wi = direction(theta)
    uv = np.array([[0.37], [0.61]])

    def si_for(n):
        return bump_interactions(np.tile(uv, (1, n)), np.tile(wi[:, None], (1, n)))[0]

    class Tiled:   # chi2_test builds pbr interactions without dp_dv: give it these
        flags = bsdf.flags

        def sample(self, ctx, si, s1, s2):
            return bsdf.sample(ctx, si_for(dr.width(s1)), s1, s2)

        def pdf(self, ctx, si, wo):
            return bsdf.pdf(ctx, si_for(dr.width(wo)), wo)

    chi2_test(Tiled(), wi)


# ------------------------------------------------------------ energy and reciprocity

@pytest.mark.parametrize("theta", [0.0, 70.0, 89.0])
@pytest.mark.parametrize("name", ["mask_diffuse", "mask_textured_metal", "blend", "blend_textured"])
def test_energy(maps, name, theta):
    """Masks and blends of energy-conserving BSDFs conserve energy (pass-through counts: it
    carries weight 1 with probability 1 − α)."""
    assert_energy_conserving(pbr.load_dict(CASES[name](maps)), direction(theta))


def test_mask_albedo_adds_pass_through():
    """Albedo of mask = α·albedo(nested) + (1 − α), within 5 standard errors."""
    mask = pbr.load_dict({"type": "mask", "opacity": 0.3, "bsdf": DIFFUSE})
    a, se = sample_albedo(mask, direction(20))
    assert np.all(np.abs(a - (0.3 * np.array([0.7, 0.5, 0.3]) + 0.7)) <= 5 * se + 1e-6)


@pytest.mark.parametrize("name", ["mask_diffuse", "mask_textured_metal", "blend", "blend_textured"])
def test_reciprocity(maps, name):
    assert_reciprocal(pbr.load_dict(CASES[name](maps)))


@pytest.mark.parametrize("d, message", [
    ({"type": "mask", "opacity": 1.5, "bsdf": DIFFUSE}, "opacity"),
    ({"type": "mask", "a": DIFFUSE, "b": DIFFUSE}, "exactly one nested BSDF"),
    ({"type": "blendbsdf", "weight": 0.5, "a": DIFFUSE}, "exactly two nested BSDFs"),
    ({"type": "blendbsdf", "a": DIFFUSE, "b": DIFFUSE}, "weight"),
    ({"type": "blendbsdf", "weight": -0.1, "a": DIFFUSE, "b": DIFFUSE}, "weight"),
    ({"type": "bumpmap", "bsdf": DIFFUSE, "t": {"type": "checkerboard"}}, "gradient"),
    ({"type": "normalmap", "bsdf": DIFFUSE}, "normalmap"),
])
def test_bad_parameters(d, message):
    with pytest.raises(SceneError, match=message):
        pbr.load_dict(d)
