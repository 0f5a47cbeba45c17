"""The perspective camera against Mitsuba 3's, and the independent sampler's random streams."""
import math

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.errors import SceneError
from pbr.samplers import IndependentSampler

mi.set_variant("llvm_ad_rgb")


def look_at(origin, target, up):
    return mi.ScalarTransform4f().look_at(origin=origin, target=target, up=up)


def cameras(params, film):
    """The same perspective sensor dict loaded in pbr and in Mitsuba."""
    d = {"type": "perspective", **params, "film": {"type": "hdrfilm", **film}}
    return pbr.load_dict(d), mi.load_dict(d)


def film_positions():
    """The corners, edges and centre of the film, and random points."""
    g = np.array([0.0, 1e-3, 0.25, 0.5, 0.77, 1.0])
    gx, gy = np.meshgrid(g, g)
    r = np.random.default_rng(7).uniform(0, 1, (2, 200))
    return np.concatenate([gx.ravel(), r[0]]), np.concatenate([gy.ravel(), r[1]])


ODD = look_at([3.0, -2.0, 7.5], [-1.0, 4.0, 0.5], [0.3, 0.2, 1.0])   # up not orthogonal to dir
DOWN = look_at([0.0, 10.0, 0.0], [0.01, 0.0, 0.0], [0.0, 0.0, -1.0])  # looking nearly along -y
CASES = {
    "fov_x": ({"fov": 37.0}, {"width": 64, "height": 48}),
    "fov_y": ({"fov": 37.0, "fov_axis": "y"}, {"width": 64, "height": 48}),
    "fov_diagonal": ({"fov": 52.0, "fov_axis": "diagonal"}, {"width": 64, "height": 48}),
    "fov_smaller_wide": ({"fov": 40.0, "fov_axis": "smaller"}, {"width": 64, "height": 48}),
    "fov_smaller_tall": ({"fov": 40.0, "fov_axis": "smaller"}, {"width": 30, "height": 70}),
    "fov_larger_wide": ({"fov": 40.0, "fov_axis": "larger"}, {"width": 64, "height": 48}),
    "fov_larger_tall": ({"fov": 40.0, "fov_axis": "Larger"}, {"width": 30, "height": 70}),
    "fov_wide_angle": ({"fov": 160.0}, {"width": 20, "height": 20}),
    "focal_default": ({}, {"width": 64, "height": 48}),
    "focal_35mm": ({"focal_length": "35mm"}, {"width": 50, "height": 90}),
    "focal_plain_number": ({"focal_length": "85"}, {"width": 64, "height": 48}),
    "near_far": ({"fov": 45.0, "near_clip": 0.5, "far_clip": 20.0, "to_world": ODD},
                 {"width": 40, "height": 30}),
    "crop": ({"fov": 45.0, "to_world": ODD},
             {"width": 80, "height": 60, "crop_offset_x": 10, "crop_offset_y": 7,
              "crop_width": 33, "crop_height": 21}),
    "principal_point": ({"fov": 45.0, "principal_point_offset_x": 0.13,
                         "principal_point_offset_y": -0.07}, {"width": 64, "height": 48}),
    "principal_point_crop": ({"fov": 30.0, "principal_point_offset_x": -0.2,
                              "principal_point_offset_y": 0.1, "to_world": DOWN},
                             {"width": 80, "height": 60, "crop_offset_x": 50, "crop_offset_y": 3,
                              "crop_width": 30, "crop_height": 40}),
    "lookat_down": ({"fov": 60.0, "fov_axis": "y", "to_world": DOWN}, {"width": 33, "height": 17}),
    "lookat_mirrored": ({"fov": 50.0, "to_world": mi.ScalarTransform4f().scale([-1, 1, 1]) @ ODD},
                        {"width": 64, "height": 48}),
}


@pytest.mark.parametrize("case", CASES)
def test_rays_match_mitsuba(case):
    params, film = CASES[case]
    ours, theirs = cameras(params, film)
    x, y = film_positions()
    ray, weight = ours.sample_ray(jt.Array2f(x, y))
    ref, ref_weight = theirs.sample_ray(0.0, 0.5, mi.Point2f(x, y), mi.Point2f(0.5, 0.5))
    # float32 rounding: Mitsuba goes through a 4x4 projective matrix, pbr through tangents.
    np.testing.assert_allclose(ray.d.numpy(), np.array(ref.d), atol=1e-5)
    np.testing.assert_allclose(ray.o.numpy(), np.array(ref.o), atol=1e-5)
    np.testing.assert_allclose(ray.maxt.numpy(), np.array(ref.maxt), rtol=1e-5)
    np.testing.assert_allclose(dr.norm(ray.d).numpy(), 1.0, atol=1e-6)
    assert np.allclose(weight.numpy(), np.array(ref_weight)) and np.allclose(weight.numpy(), 1.0)
    assert ours.x_fov == pytest.approx(mi.traverse(theirs)["x_fov"][0], rel=1e-6)


def test_clip_planes_bound_the_ray():
    """The ray starts on the near plane and ends on the far plane (camera-space z)."""
    ours, _ = cameras({"fov": 70.0, "near_clip": 0.25, "far_clip": 9.0, "to_world": ODD},
                      {"width": 32, "height": 24})
    x, y = film_positions()
    ray, _ = ours.sample_ray(jt.Array2f(x, y))
    world_to_camera = np.linalg.inv(np.array(ODD.matrix, dtype=np.float64))
    o, d, t = ray.o.numpy(), ray.d.numpy(), ray.maxt.numpy()     # (3, n), (3, n), (n,)
    z = lambda p: (world_to_camera[:3, :3] @ p + world_to_camera[:3, 3:])[2]
    np.testing.assert_allclose(z(o), 0.25, atol=1e-5)
    np.testing.assert_allclose(z(o + d * t), 9.0, rtol=1e-5)


def test_image_axes():
    """Film x grows to the camera's right (-left), film y grows down (-up)."""
    ours, _ = cameras({"fov": 40.0}, {"width": 20, "height": 10})
    ray, _ = ours.sample_ray(jt.Array2f([0.0, 1.0, 0.5, 0.5], [0.5, 0.5, 0.0, 1.0]))
    (dx, dy, dz) = ray.d.numpy()
    assert dx[0] > 0 > dx[1] and dy[2] > 0 > dy[3]
    assert dx[0] == pytest.approx(math.tan(math.radians(20.0)) * dz[0], rel=1e-6)


def test_defaults_match_mitsuba():
    ours, theirs = pbr.load_dict({"type": "perspective"}), mi.load_dict({"type": "perspective"})
    assert ours.film.full_size == tuple(theirs.film().size()) == (768, 576)
    assert type(ours.film.rfilter).plugin_name == "gaussian"
    assert ours.sampler.sample_count == theirs.sampler().sample_count() == 4
    assert ours.near_clip == pytest.approx(theirs.near_clip(), rel=1e-7)   # Mitsuba's is float32
    assert ours.far_clip == pytest.approx(theirs.far_clip(), rel=1e-7)
    assert ours.x_fov == pytest.approx(mi.traverse(theirs)["x_fov"][0], rel=1e-6)


@pytest.mark.parametrize("params, message", [
    ({"fov": 0.0}, "fov 0.0 must lie"),
    ({"fov": 180.0}, "fov 180.0 must lie"),
    ({"fov": -10.0}, "fov -10.0 must lie"),
    ({"fov": float("nan")}, "'fov' must be a finite number, got nan"),   # Mitsuba: accepted
    ({"fov": 30.0, "fov_axis": "z"}, "fov_axis 'z'"),
    ({"fov": 30.0, "focal_length": "50mm"}, "not both"),
    ({"focal_length": "wide"}, "focal_length 'wide'"),
    ({"focal_length": "0mm"}, "focal_length '0mm'"),
    ({"focal_length": "-35mm"}, "focal_length '-35mm'"),
    ({"near_clip": 0.0}, "'near_clip' must be > 0.0, got 0.0"),
    ({"near_clip": -1.0}, "'near_clip' must be > 0.0, got -1.0"),
    ({"near_clip": 2.0, "far_clip": 2.0}, "far_clip 2.0 must be greater than near_clip 2.0"),
    ({"far_clip": float("inf")}, "'far_clip' must be a finite number, got inf"),   # Mitsuba: accepted
    ({"to_world": mi.ScalarTransform4f().scale(2.0)}, "scale factors are not allowed"),
    ({"shutter_open": 1.0, "shutter_close": 0.5}, "shutter_open"),
    ({"fov": 30.0, "focus_dist": 3.0}, "unknown parameter 'focus_dist'"),
])
def test_bad_parameters_are_errors_naming_the_value(params, message):
    d = {"type": "perspective", **params}
    with pytest.raises(SceneError, match=message):
        pbr.load_dict(d)
    if "finite" not in message:     # Mitsuba accepts a NaN fov and an infinite far clip
        with pytest.raises(RuntimeError):
            mi.load_dict(d)


def test_fov_axis_is_only_read_with_fov():
    # As in Mitsuba, fov_axis means nothing next to focal_length: an unused parameter.
    with pytest.raises(SceneError, match="unknown parameter 'fov_axis'"):
        pbr.load_dict({"type": "perspective", "focal_length": "35mm", "fov_axis": "y"})


def test_one_film():
    with pytest.raises(SceneError, match="one film"):
        pbr.load_dict({"type": "perspective", "a": {"type": "hdrfilm"}, "b": {"type": "hdrfilm"}})


# ---------------------------------------------------------------------------- sampler

N = 1 << 15  # lanes; a mean of N uniforms has standard deviation 1/sqrt(12 N) = 0.0016


def draws(seed, pass_index, count=2):
    rng = IndependentSampler.rng(N, seed, pass_index)
    return np.stack([rng.next_float32().numpy() for _ in range(count)])


def test_sampler_parameters():
    s = pbr.load_dict({"type": "independent", "sample_count": 16, "seed": 3})
    assert (s.sample_count, s.seed) == (16, 3)
    d = pbr.load_dict({"type": "independent"})
    assert (d.sample_count, d.seed) == (mi.load_dict({"type": "independent"}).sample_count(), 0)
    with pytest.raises(SceneError, match="'sample_count' must be >= 1, got 0"):
        pbr.load_dict({"type": "independent", "sample_count": 0})


def test_streams_are_uniform_and_decorrelated():
    streams = {"base": draws(0, 0), "next pass": draws(0, 1), "next seed": draws(1, 0),
               "swapped": draws(1, 1), "far": draws(123456, 789)}
    # Same arguments, same numbers.
    np.testing.assert_array_equal(draws(0, 0), streams["base"])
    flat = [v for s in streams.values() for v in s]      # 10 sequences of N numbers
    flat += [streams["base"][0][1:], streams["base"][0][:-1]]   # neighbouring lanes
    for v in flat:
        assert abs(v.mean() - 0.5) < 5 / math.sqrt(12 * N)      # 5 sigma
        assert abs(v.var() - 1 / 12) < 0.005
        assert ((v >= 0) & (v < 1)).all()
    # Correlation between any two of them (across passes, seeds, lanes and successive draws)
    # has standard deviation 1/sqrt(N) = 0.0055 if independent; 5 sigma bound.
    corr = np.corrcoef(np.stack(flat[:10]))
    assert np.abs(corr[~np.eye(10, dtype=bool)]).max() < 5 / math.sqrt(N)
    assert abs(np.corrcoef(flat[10], flat[11])[0, 1]) < 5 / math.sqrt(N)
    # No two streams share values lane by lane.
    for i in range(10):
        for j in range(i + 1, 10):
            assert np.count_nonzero(flat[i] == flat[j]) < 10


def test_rng_argument_ranges():
    with pytest.raises(ValueError, match="pass_index"):
        IndependentSampler.rng(4, 0, -1)
    with pytest.raises(ValueError, match="seed"):
        IndependentSampler.rng(4, 2 ** 32, 0)
