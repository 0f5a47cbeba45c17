"""Area lights whose radiance is a texture: points by area, weighted by the texel at the point.

Mitsuba importance-samples the texture's uv and maps it onto the shape instead; so its
samples differ from pbr's, and the checks are: pbr's weights against Mitsuba's texel at
pbr's points (value by value), the expectations of both samplers (within standard errors),
and images: ptracer against path, and path against Mitsuba's path.
"""
import numpy as np
import pytest
from scipy import stats

import pbr
import pbr.errors
from render_blocks import block_means, mitsuba_renders, renders
import pbr.image
from pbr import jit as jt
from pbr.chi2 import ChiSquareTest, SphericalDomain
from pbr.compare import BLOCK_ALPHA, sidak
from pbr.interaction import DirectionSample, Interaction
from pbr.ray import Ray
from pbr.core import load_dict

import drjit as dr  # noqa: E402  (after pbr, which picks the LLVM library)
import mitsuba as mi  # noqa: E402

mi.set_variant("llvm_ad_rgb")
T = mi.ScalarTransform4f

SHAPES = {
    "rectangle": {"type": "rectangle", "to_world": T().translate([0.2, 0.1, 0.5]) @ T().rotate([1, 0, 0], 30)
                  @ T().scale([0.7, 0.4, 1])},
    "disk": {"type": "disk", "to_world": T().translate([0.5, 0, 1]) @ T().rotate([0, 1, 0], 50) @ T().scale(0.5)},
    "sphere": {"type": "sphere", "center": [0.3, 0.1, -0.5], "radius": 0.6},
}


@pytest.fixture(scope="module")
def glow(tmp_path_factory):
    """A 4×6 EXR of radiances in [0.1, 2]."""
    path = tmp_path_factory.mktemp("glow") / "glow.exr"
    rgb = np.random.default_rng(2).uniform(0.1, 2.0, (4, 6, 3)).astype(np.float32)
    pbr.image.write_exr(path, rgb)
    return str(path)


def textured(shape: str, glow: str) -> dict:
    return {"type": "scene", "light": {**SHAPES[shape], "emitter": {
        "type": "area", "radiance": {"type": "bitmap", "filename": glow}}}}


def both(shape, glow):
    d = textured(shape, glow)
    with pytest.warns(UserWarning, match="outside"):        # texels above 1: fine for a radiance
        ours = pbr.load_dict(d)
    theirs = mi.load_dict(d)
    return ours, theirs


def mitsuba_radiance_at(mi_scene, p, n):
    """Mitsuba's radiance seen at points p (on its emitter's front side, normals n)."""
    ray = mi.Ray3f(mi.Point3f(p + 1e-3 * n), mi.Vector3f(-n))
    si = mi_scene.ray_intersect(ray)
    return np.array(si.emitter(mi_scene).eval(si)), np.array(si.is_valid())


@pytest.mark.parametrize("shape", SHAPES)
def test_sample_ray_weight_is_the_texel_at_its_origin(shape, glow):
    """weight = L(uv) π A (points by area, cosine directions), L as Mitsuba looks it up there."""
    ours, theirs = both(shape, glow)
    e = ours.emitters[0]
    r = np.random.default_rng(3)
    n = 2000
    s1, s2, s3 = r.uniform(size=n), r.uniform(size=(2, n)), r.uniform(size=(2, n))
    ray, w = e.sample_ray(jt.Float(s1), jt.Array2f(s2), jt.Array2f(s3))
    o, d = ray.o.numpy(), ray.d.numpy()
    ps = e.shape.sample_position(jt.Array2f(s2))
    normal = ps.n.numpy()
    assert np.all(np.sum(d * normal, axis=0) > -1e-6)               # leaving the front side
    L, hit = mitsuba_radiance_at(theirs, o, normal)
    assert hit.mean() > 0.99
    expected = L * np.pi * e.shape.surface_area()
    np.testing.assert_allclose(w.numpy()[:, hit], expected[:, hit], rtol=2e-4, atol=1e-4)
    assert np.ptp(expected[0, hit]) > 1.0                           # the texture varies


@pytest.mark.parametrize("shape", SHAPES)
def test_sample_ray_expectation_equals_mitsubas(shape, glow):
    """E[weight] = π ∫ L dA for both samplers: within 4 standard errors per channel."""
    ours, theirs = both(shape, glow)
    r = np.random.default_rng(4)
    n = 1 << 18

    def draws():
        return r.uniform(size=n), r.uniform(size=(2, n)), r.uniform(size=(2, n))
    s1, s2, s3 = draws()
    _, w = ours.emitters[0].sample_ray(jt.Float(s1), jt.Array2f(s2), jt.Array2f(s3))
    s1, s2, s3 = draws()
    _, mw = theirs.emitters()[0].sample_ray(0.0, mi.Float(s1), mi.Point2f(s2), mi.Point2f(s3))
    w, mw = w.numpy(), np.array(mw)
    se = np.sqrt(w.var(axis=1) / n + mw.var(axis=1) / n)
    assert np.all(np.abs(w.mean(axis=1) - mw.mean(axis=1)) < 4 * se), (w.mean(axis=1), mw.mean(axis=1), se)


@pytest.mark.parametrize("shape", SHAPES)
def test_sample_direction_pdf_and_weight(shape, glow):
    """From points around the light: ds.pdf = pdf_direction(ds) = p_A r²/cos θ, the weight
    L(uv)/pdf with Mitsuba's L at ds.p, and E[weight] = ∫ L dω equal to Mitsuba's."""
    ours, theirs = both(shape, glow)
    e = ours.emitters[0]
    r = np.random.default_rng(5)
    n = 1 << 16
    ref = np.array([1.5, -1.0, 2.5])
    it = Interaction(jt.Array3f(*(dr.full(jt.Float, float(c), n) for c in ref)), dr.zeros(jt.Array3f, n))
    ds, w = e.sample_direction(it, jt.Array2f(r.uniform(size=(2, n))))
    ok = ds.pdf.numpy() > 0
    assert 0.2 < ok.mean()
    pdf = e.pdf_direction(it, ds).numpy()
    np.testing.assert_allclose(pdf[ok], ds.pdf.numpy()[ok], rtol=1e-5)
    L, hit = mitsuba_radiance_at(theirs, ds.p.numpy(), ds.n.numpy())
    sel = ok & hit
    np.testing.assert_allclose(w.numpy()[:, sel] * ds.pdf.numpy()[sel], L[:, sel], rtol=2e-4, atol=1e-4)
    mit = mi.Interaction3f()
    mit.p = mi.Point3f(*(float(c) for c in ref))
    _, mw = theirs.emitters()[0].sample_direction(mit, mi.Point2f(r.uniform(size=(2, n))))
    w, mw = w.numpy(), np.array(mw)
    se = np.sqrt(w.var(axis=1) / n + mw.var(axis=1) / n)
    assert np.all(np.abs(w.mean(axis=1) - mw.mean(axis=1)) < 4 * se), (w.mean(axis=1), mw.mean(axis=1), se)


@pytest.mark.slow
@pytest.mark.parametrize("shape", ["rectangle", "disk"])
def test_sample_direction_chi2(shape, glow):
    """The directions sample_direction draws (by area) follow the density pdf_direction
    gives along them, at the front-facing point a ray from the reference point hits; points
    seen from behind are failed samples. (Not a sphere: p_A r²/cos θ is singular at its
    silhouette, beyond the quadrature's tolerance; the expectation tests cover it.)"""
    with pytest.warns(UserWarning, match="outside"):
        scene = pbr.load_dict(textured(shape, glow))
    e = scene.emitters[0]
    ref = [1.2, -0.8, 2.0]

    def origin(m):
        return Interaction(jt.Array3f(*(dr.full(jt.Float, c, m) for c in ref)), dr.zeros(jt.Array3f, m))

    def sample(u):
        ds, _ = e.sample_direction(origin(dr.width(u)), u)
        return dr.select(ds.pdf > 0, ds.d, jt.Array3f(0.0))

    def pdf(v):
        m = dr.width(v)
        it = origin(m)
        si = scene.ray_intersect(Ray(it.p, v, dr.full(jt.Float, dr.inf, m)))
        ok = si.is_valid() & (dr.dot(v, si.n) < 0)
        ds = DirectionSample(si.p, si.n, v, si.t, dr.zeros(jt.Float, m), dr.zeros(jt.Bool, m),
                             dr.zeros(jt.UInt32, m))
        return dr.select(ok, e.pdf_direction(it, ds, ok), 0.0)

    test = ChiSquareTest(SphericalDomain(), sample, pdf, sample_count=1_000_000, defective=True)
    assert test.run(test_count=2), "\n".join(test.messages)
    assert test.missing < 0.1 * test.sample_count          # the reference point faces the light


# ------------------------------------------------------------------ images

def scene_dict(glow):
    """A textured rectangle light above a diffuse floor and ball, seen from the side."""
    return {"type": "scene",
            "light": {"type": "rectangle", "to_world": T().translate([0, 1.5, 0]) @ T().rotate([1, 0, 0], 90)
                      @ T().scale([0.8, 0.5, 1]),
                      "emitter": {"type": "area", "radiance": {"type": "bitmap", "filename": glow}}},
            "floor": {"type": "rectangle", "to_world": T().translate([0, -1, 0]) @ T().rotate([1, 0, 0], -90)
                      @ T().scale(3), "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.6}}},
            "ball": {"type": "sphere", "radius": 0.5, "center": [0.2, -0.5, 0],
                     "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.7, 0.5, 0.3]}}},
            "sensor": {"type": "perspective", "fov": 60,
                       "to_world": T().look_at([0, 0.4, 4], [0, -0.3, 0], [0, 1, 0]),
                       "film": {"type": "hdrfilm", "width": 32, "height": 24, "rfilter": {"type": "box"}}},
            "integrator": {"type": "path", "max_depth": 3}}


BLOCKS = (4, 4)


def block_p(a, b):
    """Smallest p of a two-sample t test per block and channel (k renders each): the means of
    independent renders are near normal, and a light path's splats correlate pixels."""
    ma, mb = block_means(a, BLOCKS), block_means(b, BLOCKS)
    k = a.shape[0]
    t = (ma.mean(0) - mb.mean(0)) / np.sqrt(ma.var(0, ddof=1) / k + mb.var(0, ddof=1) / k + 1e-30)
    return (2 * stats.t.sf(np.abs(t), 2 * k - 2)).min(), sidak(BLOCK_ALPHA, t.size)


@pytest.mark.slow
def test_ptracer_renders_a_textured_area_light_as_path(glow):
    with pytest.warns(UserWarning, match="outside"):
        scene = pbr.load_dict(scene_dict(glow))
    k = 8
    path = renders(scene, load_dict({"type": "path", "max_depth": 3}), 16, k, seed=10)
    pt = renders(scene, load_dict({"type": "ptracer", "max_depth": 3}), 16, k, seed=30)
    assert path.mean() > 0.01
    p, alpha = block_p(pt, path)
    assert p > alpha, f"block p {p:.2e} <= {alpha:.2e}: {block_means(pt, BLOCKS).mean(0).mean((0, 1))} vs " \
                      f"{block_means(path, BLOCKS).mean(0).mean((0, 1))}"


@pytest.mark.slow
def test_path_renders_a_textured_area_light_as_mitsubas(glow):
    d = scene_dict(glow)
    with pytest.warns(UserWarning, match="outside"):
        ours = renders(pbr.load_dict(d), None, 16, 8, seed=50)
    mi_scene = mi.load_dict(d)
    theirs = mitsuba_renders(mi_scene, 16, 8, seed=70)
    p, alpha = block_p(ours, theirs)
    assert p > alpha, f"block p {p:.2e} <= {alpha:.2e}"


def test_rasterizer_refuses_a_textured_area_light(glow):
    from pbr.raster.pipeline import render as rasterize
    with pytest.warns(UserWarning, match="outside"):
        scene = pbr.load_dict(scene_dict(glow))
    with pytest.raises(pbr.errors.SceneError, match="only a constant area-light radiance") as e:
        rasterize(scene)
    assert "dict['light']['emitter']" in str(e.value)
