"""The distant sensor: its rays against Mitsuba's for the same samples (no target, a point, a
shape), the radiance it measures against a closed form, and bad input."""
import math

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

import pbr
from mitsuba_compare import for_mitsuba
from pbr import jit as jt
from pbr.errors import SceneError
from pbr.core.transform import Transform

mi.set_variant("llvm_ad_rgb")

FILM = {"type": "hdrfilm", "width": 1, "height": 1, "rfilter": {"type": "box"}}
TARGETS = {"none": None, "point": [0.2, 0.1, -0.3],
           "shape": {"type": "disk", "to_world": Transform.translate([0.3, 0.0, 0.2]) @ Transform.scale(0.5)}}


def scene_dict(sensor):
    return {"type": "scene", "sensor": sensor,
            "ball": {"type": "sphere", "center": [0, 0.5, 0], "radius": 0.7},
            "floor": {"type": "rectangle", "to_world": Transform.rotate([1, 0, 0], -90) @ Transform.scale(2)}}


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("pose", ["direction", "to_world"])
def test_rays_match_mitsuba(target, pose):
    sensor = {"type": "distant", "film": FILM}
    if pose == "direction":
        sensor["direction"] = [0.3, -1.0, 0.4]
    else:
        sensor["to_world"] = Transform.lookat([1, 2, 3], [0, 0, 0], [0, 1, 0])
    if TARGETS[target] is not None:
        sensor["target"] = TARGETS[target]
    ours, theirs = pbr.load_dict(scene_dict(sensor)), mi.load_dict(for_mitsuba(scene_dict(sensor)))
    n = 2000
    u = np.random.default_rng(0).random((n, 2)).astype(np.float32)
    half = dr.full(jt.Float, 0.5, n)
    ray, w = ours.sensors[0].sample_ray(jt.Array2f(half, half), jt.Array2f(*u.T))
    mray, mw = theirs.sensors()[0].sample_ray(0.0, 0.5, mi.Point2f(0.5, 0.5), mi.Point2f(*u.T))
    np.testing.assert_allclose(np.broadcast_to(np.array(ray.o), (3, n)), np.broadcast_to(np.array(mray.o), (3, n)), atol=2e-6)
    np.testing.assert_allclose(np.array(ray.d), np.broadcast_to(np.array(mray.d), (3, n)), atol=1e-7)
    np.testing.assert_allclose(np.broadcast_to(np.array(w)[0], (n,)), np.broadcast_to(np.array(mw)[0], (n,)), rtol=1e-6)


@pytest.mark.slow
def test_measures_a_lambertian_plane_under_a_constant_sky():
    """Straight down onto a diffuse plane of albedo ρ under a constant environment Le, aimed
    at a disk on it (direct light only): L = ρ Le exactly; within three standard errors."""
    rho, le, spp = 0.6, 1.5, 1 << 15
    scene = pbr.load_dict({
        "type": "scene", "integrator": {"type": "path", "max_depth": 2},
        "sensor": {"type": "distant", "direction": [0.0, -1.0, 0.0], "film": FILM,
                   "target": {"type": "disk", "to_world": Transform.rotate([1, 0, 0], -90) @ Transform.scale(0.5)},
                   "sampler": {"type": "independent", "sample_count": spp}},
        "floor": {"type": "rectangle", "to_world": Transform.rotate([1, 0, 0], -90) @ Transform.scale(3),
                  "bsdf": {"type": "diffuse", "reflectance": rho}},
        "sky": {"type": "constant", "radiance": le}})
    from pbr.integrators.moment import MomentIntegrator
    img = np.asarray(pbr.render(scene, seed=3, integrator=MomentIntegrator.wrap(scene.integrator)), np.float64)
    mean, m2 = img[0, 0, 1], img[0, 0, 4]
    se = math.sqrt(max(m2 - mean ** 2, 0.0) / spp)
    assert abs(mean - rho * le) < 3 * se + 1e-6, (mean, rho * le, se)


def test_bad_input_is_named():
    def load(**kw):
        return pbr.load_dict(scene_dict({"type": "distant", "film": FILM, **kw}))
    with pytest.raises(SceneError, match="Only one of the parameters 'direction' and 'to_world'"):
        load(direction=[0, 0, 1], to_world=Transform.translate([1, 0, 0]))
    with pytest.raises(SceneError, match="films of size 1x1"):
        pbr.load_dict(scene_dict({"type": "distant", "film": {**FILM, "width": 4, "height": 3}}))
    with pytest.raises(SceneError, match="zero vector"):
        load(direction=[0, 0, 0])
    with pytest.raises(SceneError, match="unsupported 'target'"):
        load(target="ball")
