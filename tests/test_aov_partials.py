"""The `aov` integrator's dp_du, dp_dv, duv_dx and duv_dy against Mitsuba's, ray by ray.

For random film positions Mitsuba's sensor gives camera ray differentials, scaled by
1/√spp as its SamplingIntegrator scales them; its `aov` integrator evaluates them, and
pbr's evaluates the same rays (o, d), its differentials rebuilt from its own sensor
(pbr.textures.differentials.offset_rays). On a rectangle, a scaled sphere, a cube and a
disk, perspective, thin lens (rays through the whole aperture) and orthographic, the AOVs agree on every ray that hits, and are 0
(pbr) where Mitsuba's duv partials are 0/0 = NaN (a miss).

Tolerances: dp_du, dp_dv are the same float32 formulas of the hit point, which the two
renderers' intersection routines round differently (~1e-6 at t ≈ 4; the sphere's dp_du is
2π times the local hit point): 1e-5 relative plus 2e-5 absolute.
duv_dx goes through ∂p/∂x = q_x − p, q_x the offset ray's hit on the tangent plane at
t ≈ |p − o| ≈ 4: float32 rounding of the points (ε t, ε ≈ 6e-8) against a footprint
|∂p/∂x| ≳ t·2 tan(20°)/W/√spp ≈ 0.07 is ~3e-6 relative (the typical error seen), and the
plane intersection divides by n·d_x, amplifying the direction's rounding by 1/|n·d|:
1e-4 + 1e-5/|n·d| relative to |∂uv/∂x| (the largest ratio of error to bound is printed).
"""
from __future__ import annotations

import drjit as dr
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.ray import Ray
from pbr.core.transform import Transform
from test_aov import for_mitsuba

import mitsuba as mi
mi.set_variant("llvm_ad_rgb")

AOVS = "a:dp_du,b:dp_dv,c:duv_dx,e:duv_dy"
N_RAYS = 4096
W, H = 40, 30


def scene_dict(sensor: str, spp: int) -> dict:
    def m(t):
        return t.matrix.tolist()
    cam = {"perspective": {"type": "perspective", "fov": 40},
           "thinlens": {"type": "thinlens", "fov": 40, "aperture_radius": 0.2, "focus_distance": 3.5},
           "orthographic": {"type": "orthographic"}}[sensor]
    look = Transform.lookat([0.4, 1.8, 3.6], [0, 0.3, 0], [0, 1, 0])
    if sensor == "orthographic":
        look = look @ Transform.scale([1.8, 1.8, 1.0])
    return {
        "type": "scene", "integrator": {"type": "aov", "aovs": AOVS},
        "sensor": {**cam, "to_world": m(look),
                   "film": {"type": "hdrfilm", "width": W, "height": H, "rfilter": {"type": "box"}},
                   "sampler": {"type": "independent", "sample_count": spp}},
        "floor": {"type": "rectangle", "to_world": m(Transform.rotate([1, 0, 0], -90) @ Transform.scale([2, 1.5, 1]))},
        "ball": {"type": "sphere", "to_world": m(Transform.translate([-0.7, 0.45, 0.2]) @ Transform.scale([0.45, 0.45, 0.45]))},
        "box": {"type": "cube", "to_world": m(Transform.translate([0.8, 0.3, -0.3]) @ Transform.rotate([0, 1, 0], 30)
                                              @ Transform.scale([0.3, 0.3, 0.3]))},
        "disk": {"type": "disk", "to_world": m(Transform.translate([0.1, 0.9, -0.8]) @ Transform.rotate([1, 0, 0], 20)
                                               @ Transform.scale([0.4, 0.4, 1]))},
    }


def both(sensor: str, spp: int, seed: int = 5):
    """(pbr AOVs, Mitsuba AOVs), each (channels, N_RAYS), for the same camera rays."""
    d = scene_dict(sensor, spp)
    ms = mi.load_dict(for_mitsuba(d))
    pos, aperture = np.random.default_rng(seed).random((2, 2, N_RAYS)).astype(np.float32)
    ray, _ = ms.sensors()[0].sample_ray_differential(0.0, 0.5, mi.Point2f(pos), mi.Point2f(aperture))
    ray.scale_differential(mi.Float(float(1.0 / np.sqrt(spp))))
    sampler = ms.sensors()[0].sampler().clone()
    sampler.seed(0, N_RAYS)
    theirs = np.array([np.asarray(c) for c in ms.integrator().sample(ms, sampler, ray)[2]], np.float64)
    ps = pbr.load_dict(d)
    n = N_RAYS
    pray = Ray(jt.Array3f(np.asarray(ray.o)), jt.Array3f(np.asarray(ray.d)), dr.full(jt.Float, np.inf, n))
    values = ps.integrator.sample_channels(ps, None, pray, dr.ones(jt.Spectrum, n), True)
    ours = np.array([np.asarray(c) + np.zeros(n) for c in values], np.float64)
    cos = np.asarray(dr.abs(dr.dot(ps.ray_intersect(pray).n, pray.d)), np.float64)
    return ours, theirs, cos


@pytest.mark.slow
@pytest.mark.parametrize("sensor, spp", [("perspective", 1), ("perspective", 16), ("thinlens", 4),
                                         ("orthographic", 4)])
def test_partials_match_mitsuba(sensor, spp):
    ours, theirs, cos = both(sensor, spp)
    miss = np.isnan(theirs[6])
    assert 0.1 < miss.mean() < 0.6
    assert not np.isnan(theirs[:, ~miss]).any()
    assert not ours[:, miss].any(), "pbr's AOVs are 0 where nothing is hit"
    hit = ~miss
    for rows, name in ((slice(0, 3), "dp_du"), (slice(3, 6), "dp_dv")):
        a, b = ours[rows, hit], theirs[rows, hit]
        err = np.linalg.norm(a - b, axis=0) - (1e-5 * np.linalg.norm(b, axis=0) + 2e-5)
        assert err.max() <= 0, f"{name}: error {err.max():.3g} above the bound"
    for rows, name in ((slice(6, 8), "duv_dx"), (slice(8, 10), "duv_dy")):
        a, b = ours[rows, hit], theirs[rows, hit]
        scale = np.linalg.norm(b, axis=0)
        err = np.linalg.norm(a - b, axis=0) / np.maximum(scale, 1e-30)
        bound = 1e-4 + 1e-5 / cos[hit]
        print(f"{name}: max relative error {err.max():.3g}, max ratio to bound {(err / bound).max():.3g}")
        assert (err <= bound).all(), f"{name}: relative error {err[err > bound].max():.3g} at |n·d| = " \
                                     f"{cos[hit][err > bound].min():.3g}"
        assert (scale > 0).mean() > 0.99


@pytest.mark.slow
def test_partials_shrink_with_the_square_root_of_spp():
    """Power: the footprint of 16 spp is a quarter of 1 spp's (Mitsuba's scale_differential),
    so the unscaled differentials would fail test_partials_match_mitsuba."""
    one, _, _ = both("orthographic", 1)
    sixteen, _, _ = both("orthographic", 16)
    hit = one[0] != 0
    np.testing.assert_allclose(sixteen[6:, hit], one[6:, hit] / 4, rtol=1e-2, atol=1e-6)   # (rounding: see the module)
    np.testing.assert_array_equal(sixteen[:6], one[:6])


def test_rendered_partials_match_mitsuba():
    """Through the renderers (film, box filter, 1/√spp from the render): per pixel-channel
    Welch tests of K passes as tests/test_aov.py, on the pixels where every Mitsuba sample
    hits (its misses are NaN)."""
    from test_aov import sidak, welch_p
    spp, passes = 16, 8
    d = scene_dict("perspective", spp)
    d["sensor"]["film"].update(width=24, height=18)
    ms, ps = mi.load_dict(for_mitsuba(d)), pbr.load_dict(d)
    film = ms.sensors()[0].film()
    theirs, ours = [], []
    for k in range(passes):
        mi.render(ms, seed=k, spp=spp)
        layers = dict(film.bitmap(raw=False).split())
        theirs.append(np.concatenate([np.array(layers[n], np.float64) for n in "abce"], axis=-1))
        ours.append(np.asarray(pbr.render(ps, spp=spp, seed=k), np.float64))
    theirs, ours = np.stack(theirs), np.stack(ours)
    finite = np.isfinite(theirs).all(axis=(0, 3))
    assert 0.4 < finite.mean() < 0.95
    p = welch_p(ours[:, finite], theirs[:, finite])
    assert p.min() >= sidak(0.01, p.size), f"min p {p.min():.3g} over {p.size} pixel-channels"
