"""radiancemeter, irradiancemeter, orthographic and thinlens rays against Mitsuba 3's `sample_ray`
for the same film and aperture samples, and their parameter errors."""
import math
import warnings

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.errors import SceneError
from pbr.renderer import render

mi.set_variant("llvm_ad_rgb")

# float32 rounding: Mitsuba goes through 4×4 matrices (projective ones for the cameras),
# pbr through tangents and 3×4 products; both are within a few ulp of positions ~10.
ATOL = 2e-5


def look_at(origin, target, up):
    return mi.ScalarTransform4f().look_at(origin=origin, target=target, up=up)


ODD = look_at([3.0, -2.0, 7.5], [-1.0, 4.0, 0.5], [0.3, 0.2, 1.0])   # up not orthogonal to dir
POSE = (mi.ScalarTransform4f().translate([1.0, 2.0, 3.0]) @ mi.ScalarTransform4f().rotate([1, 1, 0], 30)
        @ mi.ScalarTransform4f().scale(1.5))
PIXEL = {"type": "hdrfilm", "width": 1, "height": 1, "rfilter": {"type": "box"}}


def samples():
    """Film positions (corners, edges, centre, random) and independent aperture samples."""
    g = np.array([0.0, 1e-3, 0.25, 0.5, 0.77, 1.0])
    gx, gy = np.meshgrid(g, g)
    r = np.random.default_rng(11).uniform(0, 1, (4, 200))
    x, y = np.concatenate([gx.ravel(), r[0]]), np.concatenate([gy.ravel(), r[1]])
    u, v = np.concatenate([gy.ravel(), r[2]]), np.concatenate([gx.ravel(), r[3]])
    return x, y, u, v


def both_rays(ours, theirs):
    x, y, u, v = samples()
    ray, weight = ours.sample_ray(jt.Array2f(x, y), jt.Array2f(u, v))
    ref, ref_weight = theirs.sample_ray_differential(0.0, 0.5, mi.Point2f(x, y), mi.Point2f(u, v))
    return ray, weight.numpy(), ref, np.array(ref_weight)


def assert_same_rays(ours, theirs, origins=True, lanes=slice(None)):
    ray, w, ref, ref_w = both_rays(ours, theirs)
    n = dr.width(ray.d)

    def full(a):   # values that do not depend on the sample may come back as width-1 arrays
        a = np.array(a)
        return np.broadcast_to(a, a.shape[:-1] + (n,))[..., lanes]
    np.testing.assert_allclose(full(ray.d.numpy()), full(ref.d), atol=ATOL)
    if origins:
        np.testing.assert_allclose(full(ray.o.numpy()), full(ref.o), atol=ATOL)
    np.testing.assert_allclose(full(ray.maxt.numpy()), full(ref.maxt), rtol=1e-5)
    np.testing.assert_allclose(full(w), full(ref_w), rtol=1e-6)
    return ray, full(w)


def sensors(d):
    return pbr.load_dict(d), mi.load_dict(d)


# ---------------------------------------------------------------- radiance meter

@pytest.mark.parametrize("pose", [
    {},                                                       # origin, looking along +z
    {"origin": [1.0, -2.0, 0.5], "direction": [0.3, -1.0, 2.0]},
    {"origin": [0.0, 0.0, 0.0], "direction": [0.0, 0.0, -3.0]},  # opposite to the frame's z
    {"to_world": ODD},
    {"to_world": POSE},                                       # scaled: d is not renormalised
])
def test_radiancemeter_rays(pose):
    ours, theirs = sensors({"type": "radiancemeter", **pose, "film": PIXEL})
    ray, w = assert_same_rays(ours, theirs)
    assert np.all(w == 1.0)
    assert np.ptp(ray.o.numpy(), axis=1).max() == 0 and np.ptp(ray.d.numpy(), axis=1).max() == 0


@pytest.mark.parametrize("params, message", [
    ({"origin": [0, 0, 0]}, "together"),
    ({"direction": [0, 0, 1]}, "together"),
    ({"origin": [0, 0, 0], "direction": [0, 0, 1], "to_world": ODD}, "not both"),
    ({"origin": [0, 0, 0], "direction": [0, 0, 0]}, "zero vector"),
])
def test_radiancemeter_pose_errors(params, message):
    with pytest.raises(SceneError, match=message):
        pbr.load_dict({"type": "radiancemeter", **params, "film": PIXEL})


def test_meter_needs_one_pixel():
    with pytest.raises(SceneError, match="1×1 pixels, got 2×1"):
        pbr.load_dict({"type": "radiancemeter", "film": {**PIXEL, "width": 2}})
    with pytest.raises(SceneError, match="1×1 pixels, got 768×576"):     # the default film
        pbr.load_dict({"type": "scene", "s": {"type": "sphere", "sensor": {"type": "irradiancemeter"}}})
    with pytest.warns(UserWarning, match="radius ≤ 0.5"):
        pbr.load_dict({"type": "radiancemeter", "film": {**PIXEL, "rfilter": {"type": "gaussian"}}})


# ---------------------------------------------------------------- irradiance meter

def meter_scenes(shape):
    d = {"type": "scene", "s": {**shape, "sensor": {"type": "irradiancemeter", "film": PIXEL}}}
    ours, theirs = sensors(d)
    return ours, theirs, ours.sensors[0], theirs.sensors()[0]


@pytest.mark.parametrize("shape", [
    {"type": "sphere", "center": [1.0, 0.0, 2.0], "radius": 0.7},
    {"type": "sphere", "radius": 2.0, "flip_normals": True},
    {"type": "disk", "to_world": POSE},
    {"type": "disk", "to_world": POSE, "flip_normals": True},
])
def test_irradiancemeter_rays(shape):
    """Analytic shapes sample positions as Mitsuba's: the same samples give the same rays
    (but for normals with n.z = -0, see the next test)."""
    ours, _, meter, ref = meter_scenes(shape)
    assert ours.sensors == [meter] and meter.shape is ours.shapes[0]
    _, w = assert_same_rays(meter, ref, lanes=~negative_zero_z(meter))
    assert np.all(w == np.float32(math.pi))


def negative_zero_z(meter):
    x, y, _, _ = samples()
    nz = meter.shape.sample_position(jt.Array2f(x, y)).n.z.numpy()
    return (nz == 0) & np.signbit(nz)


def test_irradiancemeter_rays_where_normal_z_is_negative_zero():
    _, _, meter, ref = meter_scenes({"type": "sphere", "radius": 2.0, "flip_normals": True})
    lanes = negative_zero_z(meter)
    assert lanes.sum() >= 5
    assert_same_rays(meter, ref, lanes=lanes)


def test_irradiancemeter_on_a_mesh():
    """A rectangle is two triangles in pbr, an analytic shape in Mitsuba: the directions
    (set by the normal) agree sample by sample; the origins are both uniform over the
    rectangle, checked by their mean and covariance in its local frame."""
    _, _, meter, ref = meter_scenes({"type": "rectangle", "to_world": POSE})
    ray, _ = assert_same_rays(meter, ref, origins=False)
    n = 1 << 16
    u = np.random.default_rng(5).uniform(0, 1, (4, n))
    ray, _ = meter.sample_ray(jt.Array2f(u[0], u[1]), jt.Array2f(u[2], u[3]))
    local = np.linalg.inv(np.array(POSE.matrix, np.float64)) @ np.vstack([ray.o.numpy(), np.ones(n)])
    # the origin is pushed off the surface along d by RayEpsilon (~9e-5, times the 1/1.5 scale)
    assert np.all(np.abs(local[2]) < 1e-4) and np.all(np.abs(local[:2]) <= 1 + 1e-5)
    # uniform on [-1,1]²: mean 0, variance 1/3, no covariance; se of each = sqrt(var/n) ≲ 0.0023
    se = math.sqrt(0.2 / n)
    assert np.all(np.abs(local[:2].mean(1)) < 4 * math.sqrt(1 / 3 / n))
    assert np.all(np.abs(local[:2].var(1) - 1 / 3) < 4 * se)
    assert abs(np.mean(local[0] * local[1])) < 4 * math.sqrt(1 / 9 / n)


def test_irradiancemeter_errors():
    with pytest.raises(SceneError, match="no 'to_world'"):
        pbr.load_dict({"type": "irradiancemeter", "to_world": ODD, "film": PIXEL})
    top_level = pbr.load_dict({"type": "irradiancemeter", "film": PIXEL})
    with pytest.raises(ValueError, match="nested in a <shape>"):
        top_level.sample_ray(jt.Array2f(0.5, 0.5), jt.Array2f(0.5, 0.5))


# ---------------------------------------------------------------- orthographic camera

ORTHO_CASES = {
    "default": ({}, {"width": 64, "height": 48}),
    "tall": ({"to_world": ODD}, {"width": 30, "height": 70}),
    "scaled": ({"to_world": ODD @ mi.ScalarTransform4f().scale([2.0, 3.0, 4.0])},
               {"width": 64, "height": 48}),
    "near_far": ({"near_clip": 0.5, "far_clip": 20.0, "to_world": POSE}, {"width": 40, "height": 30}),
    "crop": ({"to_world": ODD}, {"width": 80, "height": 60, "crop_offset_x": 10, "crop_offset_y": 7,
                                 "crop_width": 33, "crop_height": 21}),
}


@pytest.mark.parametrize("case", ORTHO_CASES)
def test_orthographic_rays(case):
    params, film = ORTHO_CASES[case]
    ours, theirs = sensors({"type": "orthographic", **params, "film": {"type": "hdrfilm", **film}})
    ray, _ = assert_same_rays(ours, theirs)
    np.testing.assert_allclose(dr.norm(ray.d).numpy(), 1.0, atol=1e-6)


def test_orthographic_errors():
    with pytest.raises(SceneError, match="far_clip"):
        pbr.load_dict({"type": "orthographic", "near_clip": 2.0, "far_clip": 1.0})
    with pytest.raises(SceneError, match="near_clip"):
        pbr.load_dict({"type": "orthographic", "near_clip": 0.0})


# ---------------------------------------------------------------- thin-lens camera

LENS_CASES = {
    "fov_x": ({"fov": 37.0, "aperture_radius": 0.2, "focus_distance": 4.0, "to_world": ODD},
              {"width": 64, "height": 48}),
    "fov_y_tall": ({"fov": 37.0, "fov_axis": "y", "aperture_radius": 0.05, "focus_distance": 9.0},
                   {"width": 30, "height": 70}),
    "fov_diagonal": ({"fov": 52.0, "fov_axis": "diagonal", "aperture_radius": 1.0,
                      "focus_distance": 2.0, "to_world": ODD}, {"width": 64, "height": 48}),
    "focal_length": ({"focal_length": "35mm", "aperture_radius": 0.1, "focus_distance": 3.0},
                     {"width": 50, "height": 90}),
    "focus_default": ({"fov": 45.0, "aperture_radius": 0.3, "far_clip": 50.0, "to_world": ODD},
                      {"width": 40, "height": 30}),
    "near_far": ({"fov": 45.0, "aperture_radius": 0.3, "focus_distance": 6.0, "near_clip": 0.5,
                  "far_clip": 20.0, "to_world": ODD}, {"width": 40, "height": 30}),
    "crop": ({"fov": 45.0, "aperture_radius": 0.25, "focus_distance": 5.0, "to_world": ODD},
             {"width": 80, "height": 60, "crop_offset_x": 10, "crop_offset_y": 7,
              "crop_width": 33, "crop_height": 21}),
}


@pytest.mark.parametrize("case", LENS_CASES)
def test_thinlens_rays(case):
    params, film = LENS_CASES[case]
    ours, theirs = sensors({"type": "thinlens", **params, "film": {"type": "hdrfilm", **film}})
    ray, _ = assert_same_rays(ours, theirs)
    np.testing.assert_allclose(dr.norm(ray.d).numpy(), 1.0, atol=1e-6)
    assert ours.x_fov == pytest.approx(mi.traverse(theirs)["x_fov"][0], rel=1e-6)


def test_thinlens_focuses_on_the_focal_plane():
    """Rays through one film point from anywhere on the lens meet on the focal plane, and
    spread over the lens (radius R) at the lens plane: the circle of confusion."""
    R, fd = 0.4, 5.0
    cam = pbr.load_dict({"type": "thinlens", "fov": 40.0, "aperture_radius": R, "focus_distance": fd,
                         "to_world": ODD, "film": {"type": "hdrfilm", "width": 32, "height": 32}})
    n = 4096
    u = np.random.default_rng(2).uniform(0, 1, (2, n))
    ray, _ = cam.sample_ray(jt.Array2f(np.full(n, 0.3), np.full(n, 0.8)), jt.Array2f(u[0], u[1]))
    m = np.array(ODD.matrix, np.float64)
    o = (np.linalg.inv(m) @ np.vstack([ray.o.numpy(), np.ones(n)]))[:3]
    d = m[:3, :3].T @ ray.d.numpy()
    focus = o + d * (fd - o[2]) / d[2]
    lens = o - d * o[2] / d[2]
    assert np.ptp(focus[:2], axis=1).max() < 1e-4 * fd
    assert np.all(np.hypot(lens[0], lens[1]) <= R * (1 + 1e-5))
    assert np.hypot(lens[0], lens[1]).max() > 0.99 * R


def test_zero_aperture_warns_as_mitsuba():
    params = {"type": "thinlens", "fov": 40.0, "aperture_radius": 0.0, "focus_distance": 3.0,
              "film": {"type": "hdrfilm", "width": 16, "height": 16}}
    with pytest.warns(UserWarning, match="aperture_radius 0"):
        ours = pbr.load_dict(params)
    assert_same_rays(ours, mi.load_dict(params))


@pytest.mark.parametrize("params, message", [
    ({"fov": 40.0}, "aperture_radius"),
    ({"fov": 40.0, "aperture_radius": -0.1}, "aperture_radius"),
    ({"fov": 40.0, "aperture_radius": 0.1, "focus_distance": 0.0}, "focus_distance"),
    ({"fov": 40.0, "aperture_radius": 0.1, "principal_point_offset_x": 0.1}, "principal_point"),
    ({"fov": 40.0, "aperture_radius": 0.1, "to_world": mi.ScalarTransform4f().scale(2.0)}, "scale"),
    ({"fov": 190.0, "aperture_radius": 0.1}, "fov"),
])
def test_thinlens_errors(params, message):
    with pytest.raises(SceneError, match=message):
        pbr.load_dict({"type": "thinlens", **params})


def test_new_sensors_render():
    """Every sensor goes through pbr.render: a uniform emitting shell is seen as its radiance."""
    shell = {"type": "sphere", "radius": 10.0, "flip_normals": True,
             "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [1.0, 2.0, 3.0]}}}
    small = {"type": "hdrfilm", "width": 4, "height": 3, "rfilter": {"type": "box"}}
    for sensor in ({"type": "radiancemeter", "film": PIXEL},
                   {"type": "orthographic", "film": small},
                   {"type": "thinlens", "fov": 30.0, "aperture_radius": 0.5, "film": small}):
        scene = pbr.load_dict({"type": "scene", "shell": shell, "sensor": sensor,
                               "integrator": {"type": "direct"}})
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            img = np.asarray(pbr.render(scene, spp=4))
        np.testing.assert_allclose(img.reshape(-1, 3), np.tile([1.0, 2.0, 3.0], (img.shape[0] * img.shape[1], 1)),
                                   rtol=1e-6, err_msg=sensor["type"])
