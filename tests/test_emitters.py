"""Emitters (point, spot, directional, directionalarea, projector, envmap) against Mitsuba 3's
plugins of the same name and parameters, value by value; χ² tests of envmap sampling;
parameter errors.

Every comparison builds the emitter inside a scene (a sphere of radius 1.5 at (0.2, 0, 0.1)),
so that set_scene gives both renderers the same bounding sphere, and evaluates both on the
same reference points and uniform variates. Tolerances (float32 on both sides):

* delta emitters: closed forms evaluated in a slightly different order (and Mitsuba's
  float32 inverse of to_world): 2e-6 relative. The spot's ramp (θc − θ)/(θc − β) cancels
  near the cutoff, where float32 acos is off by ~1e-7/sin θ: its falloff is compared with
  atol 2e-5 (of a maximum of 1);
* envmap: the hierarchical warp is bit-identical to Mitsuba's (tested on equal data), but
  its input grid differs from Mitsuba's in ulps (luminance, the nadir row's sin θ kept at 0
  instead of −9e-8): directions agree to 1e-4 and densities near the bright texel, whose
  gradient amplifies the position error, to 1e-3 relative; eval and pdf_direction at equal
  directions to 1e-4 relative (both use float32 atan2/acos on identical inputs).

Point, spot, projector and directional lights are deltas in position or direction (their
``sample`` is unused: tested to ignore the variates), and directionalarea cannot be sampled
from a point (pdf 0). The lights that sample a density over directions are χ²-tested
against their pdf_direction: envmap, constant, and area lights on spheres (the cone seen
from outside, by area from inside), rectangles, disks and a cube mesh.
"""
import math

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

import pbr
from emitter_queries import direction_sample, interaction, miss
from pbr import jit as jt
from pbr.chi2 import ChiSquareTest, SphericalDomain
from pbr.distribution2d import Hierarchical2D
from pbr.errors import SceneError
from pbr.image import write_exr
from pbr.interaction import DirectionSample, Interaction
from pbr.ray import Ray
from pbr.core.transform import Transform
from pbr.textures.base import Texture

mi.set_variant("llvm_ad_rgb")

N = 4000
SPHERE = {"type": "sphere", "center": [0.2, 0.0, 0.1], "radius": 1.5}
LOOKAT = dict(origin=[0.3, 2.5, 0.8], target=[0.0, 0.0, 0.0], up=[0.0, 0.0, 1.0])


def lookat():
    return mi.ScalarTransform4f().look_at(**LOOKAT)


# ----------------------------------------------------------------------------- helpers

class Checker(Texture):
    """Mitsuba's checkerboard with to_uv = scale(4): color0 where frac(4u) > ½ equals frac(4v) > ½."""
    plugin_category, plugin_name = "texture", "test_checker"

    def __init__(self, c0, c1):
        self.c0, self.c1 = c0, c1

    def eval(self, si, active=True):
        uv = si.uv * 4.0
        upper = (uv - dr.floor(uv)) > 0.5
        return dr.select(upper.x == upper.y, jt.Spectrum(*self.c0), jt.Spectrum(*self.c1))


def mi_checker(c0, c1):
    return {"type": "checkerboard", "color0": {"type": "rgb", "value": c0},
            "color1": {"type": "rgb", "value": c1}, "to_uv": mi.ScalarTransform4f().scale([4, 4, 1])}


def both_emitters(pbr_params, mi_params=None):
    """The same emitter in a pbr and a Mitsuba scene (with the scene's bounds set)."""
    ps = pbr.load_dict({"type": "scene", "light": pbr_params, "ball": SPHERE})
    ms = mi.load_dict({"type": "scene", "light": mi_params or pbr_params, "ball": SPHERE})
    return ps.emitters[0], ms.emitters()[0]


def reference_points(seed=1, n=N):
    rng = np.random.default_rng(seed)
    p = (rng.normal(size=(n, 3)) * 2.0).astype(np.float32)
    u = rng.random((n, 2)).astype(np.float32)
    return p, u


def mi_it(p):
    it = dr.zeros(mi.Interaction3f, len(p))
    it.p = mi.Point3f(*p.T)
    return it


def mi_miss(d):
    si = dr.zeros(mi.SurfaceInteraction3f, len(d))
    si.wi = mi.Vector3f(*(-d).T)
    return si


def unit_directions(n=N, seed=5):
    d = np.random.default_rng(seed).normal(size=(n, 3))
    return (d / np.linalg.norm(d, axis=1, keepdims=True)).astype(np.float32)


def mi_direction_sample(d):
    ds = dr.zeros(mi.DirectionSample3f, len(d))
    ds.d = mi.Vector3f(*d.T)
    return ds


def arr(x):
    return np.array(x, dtype=np.float64)


def assert_close(name, a, b, rtol, atol=0.0):
    a, b = np.broadcast_arrays(arr(a), arr(b))   # Mitsuba keeps uniform fields at width 1
    err = np.abs(a - b) - (atol + rtol * np.abs(b))
    worst = np.unravel_index(np.argmax(err), err.shape)
    assert err.max() <= 0, f"{name}: pbr {a[worst]} vs Mitsuba {b[worst]} at {worst}"


def sample_both(pe, me, seed=1):
    p, u = reference_points(seed)
    ds, w = pe.sample_direction(interaction(p), jt.Array2f(*u.T))
    mds, mw = me.sample_direction(mi_it(p), mi.Point2f(*u.T))
    return p, u, ds, w, mds, mw


# ----------------------------------------------------------------- delta emitters

DELTA_CASES = {
    "point": {"type": "point", "position": [0.3, 2.2, -0.4],
              "intensity": {"type": "rgb", "value": [1.0, 2.0, 3.0]}},
    "point_to_world": {"type": "point", "to_world": mi.ScalarTransform4f().translate([-1, 0.5, 2]),
                       "intensity": {"type": "rgb", "value": [0.5, 0.25, 4.0]}},
    "spot": {"type": "spot", "to_world": lookat(), "cutoff_angle": 40.0, "beam_width": 25.0,
             "intensity": {"type": "rgb", "value": [3.0, 2.0, 1.0]}},
    "spot_default_beam": {"type": "spot", "to_world": lookat(), "cutoff_angle": 55.0},
    "spot_hard": {"type": "spot", "to_world": lookat(), "cutoff_angle": 30.0, "beam_width": 30.0},
    "directional": {"type": "directional", "direction": [0.3, -1.0, 0.2],
                    "irradiance": {"type": "rgb", "value": [1.0, 2.0, 3.0]}},
    "directional_to_world": {"type": "directional", "to_world": lookat(),
                             "irradiance": {"type": "rgb", "value": [2.0, 0.5, 1.0]}},
    "projector": {"type": "projector", "to_world": lookat(), "fov": 50.0, "scale": 1.5,
                  "irradiance": {"type": "rgb", "value": [1.0, 2.0, 3.0]}},
    "projector_focal": {"type": "projector", "to_world": lookat(), "focal_length": "28mm"},
}


@pytest.mark.parametrize("name", DELTA_CASES)
def test_delta_emitter_matches_mitsuba(name):
    pe, me = both_emitters(DELTA_CASES[name])
    p, u, ds, w, mds, mw = sample_both(pe, me)
    for field in ("p", "n", "d", "dist", "pdf"):
        scale = np.abs(arr(getattr(mds, field))).max()
        assert_close(f"{name} ds.{field}", getattr(ds, field), getattr(mds, field), 2e-6, 2e-6 * scale)
    assert np.all(arr(ds.delta)) and np.all(arr(mds.delta))
    if name.startswith("spot"):      # compare the falloff: the weight without I / dist²
        i = arr(pe.intensity)[:, None] / arr(ds.dist) ** 2
        assert_close(f"{name} falloff", arr(w) / i, arr(mw) / i, 2e-6, 2e-5)
    else:
        assert_close(f"{name} weight", w, mw, 2e-6, 1e-7 * np.abs(arr(mw)).max())
    assert np.any(arr(mw) > 0) and (not name.startswith(("spot", "projector")) or np.any(arr(mw) == 0)), \
        "the reference points must see the light lit and (spot, projector) unlit"
    # delta emitters have no density and are never hit
    assert not np.any(arr(pe.pdf_direction(interaction(p), ds)))
    assert not np.any(arr(me.pdf_direction(mi_it(p), mds)))
    d = unit_directions()
    assert not np.any(arr(pe.eval(miss(d))))
    # the variates are unused
    ds2, w2 = pe.sample_direction(interaction(p), jt.Array2f(*(1.0 - u).T))
    assert np.array_equal(arr(w2), arr(w)) and np.array_equal(arr(ds2.d), arr(ds.d))


@pytest.mark.parametrize("kind", ["spot", "projector"])
def test_textured_emitter_matches_mitsuba(kind):
    c0, c1 = [0.9, 0.5, 0.1], [0.1, 0.3, 0.8]
    params = {"spot": {"type": "spot", "to_world": lookat(), "cutoff_angle": 35.0,
                       "intensity": {"type": "rgb", "value": [2.0, 2.0, 2.0]}},
              "projector": {"type": "projector", "to_world": lookat(), "fov": 40.0}}[kind]
    name = "texture" if kind == "spot" else "irradiance"
    pe, me = both_emitters({**params, name: Checker(c0, c1)}, {**params, name: mi_checker(c0, c1)})
    p, u, ds, w, mds, mw = sample_both(pe, me)
    lit = arr(mw).max(axis=0) > 0
    assert lit.sum() > 100
    # both colours of the checkerboard must appear among the lit points
    hue = arr(mw)[0, lit] > arr(mw)[2, lit]
    assert hue.any() and (~hue).any()
    i = 1.0 / arr(ds.dist) ** 2
    assert_close(f"{kind} weight · dist²", arr(w) / i, arr(mw) / i, 1e-5, 4e-5)


def test_directionalarea_matches_mitsuba():
    shape = {"type": "rectangle", "emitter": {"type": "directionalarea",
                                              "radiance": {"type": "rgb", "value": [1.0, 2.0, 3.0]}}}
    ps = pbr.load_dict({"type": "scene", "light": shape})
    ms = mi.load_dict({"type": "scene", "light": shape})
    pe, me = ps.emitters[0], ms.emitters()[0]
    assert pe.is_area and pe.shape is ps.shapes[0] and pe.area == pytest.approx(4.0)
    p, u, ds, w, mds, mw = sample_both(pe, me)
    for a, b in ((ds.pdf, mds.pdf), (w, mw)):
        assert not np.any(arr(a)) and not np.any(arr(b))
    assert not np.any(arr(pe.pdf_direction(interaction(p), ds)))
    assert not np.any(arr(pe.eval(miss(unit_directions()))))
    assert pe.flags == int(me.flags())


@pytest.mark.parametrize("name", ["point", "spot", "directional", "projector"])
def test_flags_match_mitsuba(name):
    pe, me = both_emitters(DELTA_CASES[name])
    assert pe.flags == int(me.flags())
    assert not pe.is_environment()


# -------------------------------------------------------------------------- envmap

def make_envmap(path, width=32, height=16):
    """A smooth sky with a coloured gradient and one bright texel (a 'sun')."""
    y, x = np.mgrid[0:height, 0:width]
    img = np.empty((height, width, 3), np.float32)
    img[..., 0] = 0.2 + x / width
    img[..., 1] = 0.1 + y / height
    img[..., 2] = 0.5 + 0.3 * np.cos(2 * np.pi * x / width)
    img[3, 5] = [50.0, 40.0, 30.0]
    write_exr(path, img)
    return str(path)


@pytest.fixture(scope="module")
def envmap_file(tmp_path_factory):
    return make_envmap(tmp_path_factory.mktemp("envmap") / "sky.exr")


def envmap_params(path, **extra):
    return {"type": "envmap", "filename": path, **extra}


ROTATION = mi.ScalarTransform4f().rotate(np.array([0.2, 1.0, 0.1]) / np.linalg.norm([0.2, 1.0, 0.1]), 30.0)
ENVMAP_CASES = {"plain": {}, "scaled_rotated": {"scale": 1.3, "to_world": ROTATION},
                "mis_compensation": {"mis_compensation": True}}


@pytest.mark.parametrize("case", ENVMAP_CASES)
def test_envmap_sample_direction_matches_mitsuba(envmap_file, case):
    pe, me = both_emitters(envmap_params(envmap_file, **ENVMAP_CASES[case]))
    assert pe.is_environment() and pe.flags == int(me.flags())
    p, u, ds, w, mds, mw = sample_both(pe, me)
    assert_close("ds.d", ds.d, mds.d, 0.0, 1e-4)
    assert_close("ds.n", ds.n, mds.n, 0.0, 1e-4)
    assert_close("ds.dist", ds.dist, mds.dist, 1e-6)
    assert_close("ds.p", ds.p, mds.p, 0.0, 1e-4 * arr(mds.dist).max())
    assert_close("ds.pdf", ds.pdf, mds.pdf, 1e-3)
    assert_close("weight", w, mw, 1e-3)
    assert not np.any(arr(ds.delta))


@pytest.mark.parametrize("case", ENVMAP_CASES)
def test_envmap_eval_and_pdf_match_mitsuba(envmap_file, case):
    pe, me = both_emitters(envmap_params(envmap_file, **ENVMAP_CASES[case]))
    d = unit_directions()
    assert_close("eval", pe.eval(miss(d)), me.eval(mi_miss(d)), 1e-4)
    p, _ = reference_points()
    pdf = pe.pdf_direction(interaction(p), direction_sample(d))
    assert_close("pdf_direction", pdf, me.pdf_direction(mi_it(p), mi_direction_sample(d)), 1e-4)


def test_envmap_sampled_pdf_is_pdf_direction(envmap_file):
    """ds.pdf of a sample equals pdf_direction(ds) away from the poles (where the round trip
    through atan2/acos loses float32 precision)."""
    pe, _ = both_emitters(envmap_params(envmap_file, to_world=ROTATION))
    p, u = reference_points()
    ds, _ = pe.sample_direction(interaction(p), jt.Array2f(*u.T))
    local = arr(ds.d).T @ np.array(ROTATION.matrix)[:3, :3]
    away = np.abs(local[:, 1]) < 0.95
    assert_close("pdf round trip", arr(pe.pdf_direction(interaction(p), ds))[away], arr(ds.pdf)[away], 1e-3)


@pytest.mark.parametrize("case", ENVMAP_CASES)
def test_envmap_chi2(envmap_file, case):
    pe, _ = both_emitters(envmap_params(envmap_file, **ENVMAP_CASES[case]))

    def sample(u):
        it = interaction(np.zeros((dr.width(u), 3), np.float32))
        return pe.sample_direction(it, u)[0].d

    def pdf(v):
        n = dr.width(v)
        it = Interaction(dr.zeros(jt.Array3f, n), dr.zeros(jt.Array3f, n))
        ds = DirectionSample(dr.zeros(jt.Array3f, n), dr.zeros(jt.Array3f, n), v, dr.ones(jt.Float, n),
                             dr.zeros(jt.Float, n), dr.zeros(jt.Bool, n), dr.zeros(jt.UInt32, n))
        return pe.pdf_direction(it, ds)

    test = ChiSquareTest(SphericalDomain(), sample, pdf, sample_count=500_000, res=64)
    assert test.run(test_count=len(ENVMAP_CASES)), "\n".join(test.messages)


def test_chi2_rejects_a_wrong_envmap_pdf(envmap_file):
    """Power: the density of the map without the sin θ Jacobian must fail the test."""
    pe, _ = both_emitters(envmap_params(envmap_file))

    def sample(u):
        return pe.sample_direction(interaction(np.zeros((dr.width(u), 3), np.float32)), u)[0].d

    def wrong_pdf(v):
        n = dr.width(v)
        it = Interaction(dr.zeros(jt.Array3f, n), dr.zeros(jt.Array3f, n))
        ds = DirectionSample(dr.zeros(jt.Array3f, n), dr.zeros(jt.Array3f, n), v, dr.ones(jt.Float, n),
                             dr.zeros(jt.Float, n), dr.zeros(jt.Bool, n), dr.zeros(jt.UInt32, n))
        sin_theta = dr.safe_sqrt(1.0 - dr.square(v.y))
        return pe.pdf_direction(it, ds) * sin_theta * (4.0 / math.pi)   # still ≈ normalised

    test = ChiSquareTest(SphericalDomain(), sample, wrong_pdf, sample_count=200_000, res=48)
    assert not test.run(), "a pdf off by the Jacobian must be rejected"


def test_envmap_tiny_image_is_padded(tmp_path):
    """A 1×1 map is padded to 2×3 as Mitsuba pads it: a constant environment."""
    path = tmp_path / "one.exr"
    write_exr(path, np.array([[[0.5, 1.0, 2.0]]], np.float32))
    pe, me = both_emitters(envmap_params(str(path)))
    d = unit_directions(200)
    assert_close("eval", pe.eval(miss(d)), me.eval(mi_miss(d)), 1e-6)
    assert_close("eval is constant", pe.eval(miss(d)), np.tile([[0.5], [1.0], [2.0]], 200), 1e-6)


# ----------------------------------------------------------- Hierarchical2D warp

@pytest.mark.parametrize("shape", [(2, 2), (3, 9), (17, 33), (30, 7), (5, 64)])
def test_hierarchical2d_matches_mitsuba(shape):
    """Same data, same variates: pbr's warp gives Mitsuba's points and densities exactly."""
    rng = np.random.default_rng(sum(shape))
    data = (rng.random(shape) ** 3).astype(np.float32)
    data[0, :] = 0.0                                  # empty cells must never be chosen
    ours, theirs = Hierarchical2D(data), mi.Hierarchical2D0(data)
    u = rng.random((20_000, 2)).astype(np.float32)
    p, pdf = ours.sample(jt.Array2f(*u.T))
    mp, mpdf = theirs.sample(mi.Point2f(*u.T))
    assert np.array_equal(arr(p), arr(mp))
    assert np.array_equal(arr(pdf), arr(mpdf))
    assert np.array_equal(arr(ours.eval(jt.Array2f(*u.T))), arr(theirs.eval(mi.Point2f(*u.T))))


def test_hierarchical2d_never_picks_empty_cells():
    """Variates on the borders of empty cells (0 and 1 here) still give points in the
    support, [1/8, 4/8] × [3/8, 6/8] (Mitsuba's warp returns NaN for all but (1, 1))."""
    data = np.zeros((9, 9), np.float32)
    data[4:6, 2:4] = 1.0                       # vertices: the patches around them have mass
    h = Hierarchical2D(data)
    corners = np.array([[0, 0], [0, 1], [1, 0], [1, 1], [0.5, 0], [0, 0.5]], np.float32)
    p, pdf = h.sample(jt.Array2f(*corners.T))
    p = arr(p)
    assert np.all(np.isfinite(p)) and np.all(np.isfinite(arr(pdf))), (p, arr(pdf))
    assert np.all((p[0] >= 1 / 8) & (p[0] <= 4 / 8) & (p[1] >= 3 / 8) & (p[1] <= 6 / 8)), p


def test_hierarchical2d_rejects_bad_grids():
    with pytest.raises(ValueError, match="H, W >= 2"):
        Hierarchical2D(np.ones((1, 5)))
    with pytest.raises(ValueError, match="finite and >= 0"):
        Hierarchical2D(np.array([[1.0, -1.0], [1.0, 1.0]]))
    with pytest.raises(ValueError, match="all values are zero"):
        Hierarchical2D(np.zeros((3, 3)))


# ------------------------------------------------- χ² of area and constant lights

def scene_light(shape):
    """A pbr scene holding only ``shape`` (with an area emitter) and that emitter."""
    scene = pbr.load_dict({"type": "scene", "light": {**shape, "emitter": {
        "type": "area", "radiance": {"type": "rgb", "value": [1.0, 2.0, 3.0]}}}})
    return scene, scene.emitters[0]


def fixed_point(p, n):
    return Interaction(jt.Array3f(*[dr.full(jt.Float, float(c), n) for c in p]), dr.zeros(jt.Array3f, n))


def light_sampler(emitter, p):
    """Directions sampled from p; failed samples (pdf 0: the back of the light) are null."""
    def sample(u):
        ds, _ = emitter.sample_direction(fixed_point(p, dr.width(u)), u)
        return dr.select(ds.pdf > 0, ds.d, jt.Array3f(0.0))
    return sample


def light_pdf(scene, emitter, p):
    """pdf_direction of the point a ray from p along v meets on the light (0 on a miss)."""
    def pdf(v):
        n = dr.width(v)
        it = fixed_point(p, n)
        si = scene.ray_intersect(Ray(it.p, v, dr.full(jt.Float, dr.inf, n)))
        hit = si.is_valid()
        ds = DirectionSample(si.p, si.n, v, dr.select(hit, si.t, 0.0), dr.zeros(jt.Float, n),
                             dr.zeros(jt.Bool, n), dr.zeros(jt.UInt32, n))
        return dr.select(hit, emitter.pdf_direction(it, ds, hit), 0.0)
    return pdf


SQUARE = Transform.rotate([1, 0, 0], 20.0) @ Transform.scale([1.0, 0.6, 1.0])
AREA_CASES = {
    # sin θmax = 1/1.5: a 42° cone
    "sphere_outside": ({"type": "sphere", "center": [0.2, 0.0, 0.1], "radius": 1.0}, [0.9, 1.2, 0.5]),
    # by area from inside (normals inward, so that the inside emits), off-centre
    "sphere_inside": ({"type": "sphere", "center": [0.2, 0.0, 0.1], "radius": 1.0, "flip_normals": True},
                      [0.5, -0.3, 0.4]),
    "rectangle": ({"type": "rectangle", "to_world": SQUARE}, [0.4, -0.7, 0.5]),
    "disk": ({"type": "disk", "to_world": Transform.translate([0.3, 0.0, 0.0])}, [-0.6, 0.4, 0.3]),
    # half of the area samples land on faces turned away: rejected (defective sampling)
    "cube": ({"type": "cube", "to_world": Transform.rotate([1, 1, 0], 30.0) @ Transform.scale(0.5)},
             [1.1, -0.4, 0.6]),
    # a tilted open cylinder seen from outside: samples on its far, inward-facing half are rejected
    "cylinder": ({"type": "cylinder", "p0": [0.0, -0.5, 0.1], "p1": [0.3, 0.6, -0.2], "radius": 0.4},
                 [1.0, 0.2, 0.7]),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", AREA_CASES)
def test_area_light_chi2(case):
    shape, p = AREA_CASES[case]
    scene, light = scene_light(shape)
    test = ChiSquareTest(SphericalDomain(), light_sampler(light, p), light_pdf(scene, light, p),
                         sample_count=300_000, res=48, defective=True)
    assert test.run(test_count=len(AREA_CASES) + 1), "\n".join(test.messages)
    if case not in ("cube", "cylinder"):    # every sample is of the light's front side
        assert test.missing == 0 and test.integral == pytest.approx(1.0, abs=2e-3)


def test_area_light_chi2_rejects_a_cosine_weighted_cone():
    """Power: the sphere light seen from outside, sampled uniformly in its cone, against the
    density of cosine-weighted cone sampling, cos θ / (π sin²θmax) for θ < θmax (also
    normalised: the test must see the wrong shape)."""
    shape, p = AREA_CASES["sphere_outside"]
    _, light = scene_light(shape)
    axis = np.subtract(shape["center"], p)
    sin2_max = float(shape["radius"] / np.linalg.norm(axis)) ** 2
    axis = jt.Array3f(*(float(c) for c in axis / np.linalg.norm(axis)))

    def wrong(v):
        cos = dr.dot(v, axis)
        return dr.select(cos * cos > 1.0 - sin2_max, cos / (math.pi * sin2_max), 0.0)

    test = ChiSquareTest(SphericalDomain(), light_sampler(light, p), wrong, sample_count=300_000,
                         res=48, defective=True)
    assert not test.run(), "a density of the wrong shape must be rejected"
    assert test.integral == pytest.approx(1.0, abs=2e-3), "rejected for its shape, not its integral"


def test_area_light_seen_from_behind_samples_nothing():
    scene, light = scene_light({"type": "rectangle", "to_world": SQUARE})
    u = jt.Array2f(*np.random.default_rng(3).random((1000, 2)).astype(np.float32).T)
    ds, w = light.sample_direction(fixed_point([0.1, 0.7, -0.5], 1000), u)
    assert not np.any(arr(ds.pdf)) and not np.any(arr(w))


def test_constant_chi2():
    light = pbr.load_dict({"type": "scene", "env": {"type": "constant"}}).emitters[0]
    origin = [0.3, -0.2, 0.5]

    def sample(u):
        return light.sample_direction(fixed_point(origin, dr.width(u)), u)[0].d

    def pdf(v):
        return light.pdf_direction(fixed_point(origin, dr.width(v)), direction_sample(np.zeros((dr.width(v), 3))))

    test = ChiSquareTest(SphericalDomain(), sample, pdf, sample_count=200_000, res=32)
    assert test.run(test_count=len(AREA_CASES) + 1), "\n".join(test.messages)


# -------------------------------------------------------------------------- errors

@pytest.mark.parametrize("params, message", [
    ({"type": "point", "position": [0, 0, 0], "to_world": mi.ScalarTransform4f()}, "either 'position' or 'to_world'"),
    ({"type": "point", "intensity": {"type": "rgb", "value": [1, -1, 1]}}, "is negative"),
    ({"type": "spot", "cutoff_angle": 20.0, "beam_width": 25.0}, "beam_width 25.0 exceeds cutoff_angle 20.0"),
    ({"type": "spot", "cutoff_angle": 0.0}, "'cutoff_angle' must be > 0"),
    ({"type": "spot", "texture": {"type": "rgb", "value": [0.5, 0.5, 0.5]}}, "'texture' must vary spatially"),
    ({"type": "directional", "direction": [0, 0, 0]}, "must not be the zero vector"),
    ({"type": "directional", "direction": [0, 0, 1], "to_world": mi.ScalarTransform4f()}, "either 'direction'"),
    ({"type": "directional", "to_world": mi.ScalarTransform4f().scale(2.0)}, "must not scale"),
    ({"type": "projector", "to_world": mi.ScalarTransform4f().scale(2.0)}, "rotation and translation"),
    ({"type": "projector", "fov": 180.0}, "fov 180.0"),
])
def test_bad_parameters_are_rejected(params, message):
    with pytest.raises(SceneError, match=message):
        pbr.load_dict(params)


def test_envmap_errors(tmp_path, envmap_file):
    with pytest.raises(SceneError, match="must be a rotation"):
        pbr.load_dict(envmap_params(envmap_file, to_world=mi.ScalarTransform4f().scale(2.0)))
    with pytest.raises(SceneError, match="not found"):
        pbr.load_dict(envmap_params(str(tmp_path / "missing.exr")))
    bad = tmp_path / "bad.exr"
    write_exr(bad, np.array([[[1.0, 1.0, 1.0], [1.0, -2.0, 0.0]]], np.float32))
    with pytest.raises(SceneError, match=r"negative or not finite, e.g. \(1, 0\)"):
        pbr.load_dict(envmap_params(str(bad)))
    png = tmp_path / "sky.png"
    pbr.image.write_png(png, np.ones((4, 8, 3), np.float32) * 0.5)
    with pytest.raises(SceneError, match="linear EXR or HDR"):
        pbr.load_dict(envmap_params(str(png)))


def test_directionalarea_errors():
    with pytest.raises(SceneError, match="'to_world' is not allowed"):
        pbr.load_dict({"type": "rectangle", "emitter": {"type": "directionalarea",
                                                        "to_world": mi.ScalarTransform4f()}})
    with pytest.warns(UserWarning, match="attached to no shape"):       # ignored, as by Mitsuba
        assert not pbr.load_dict({"type": "scene", "light": {"type": "directionalarea"}}).emitters
