"""The batch sensor: its rays against Mitsuba's batch for the same samples, a batch render
against its children rendered one by one and put side by side, and bad input."""
import mitsuba as mi
import numpy as np
import pytest

import pbr
from mitsuba_compare import for_mitsuba
from pbr import jit as jt
from pbr.compare import compare
from pbr.errors import SceneError
from pbr.integrators.moment import MomentIntegrator
from pbr.reference import Reference, rgb_to_xyz
from pbr.core.transform import Transform


@pytest.fixture
def mitsuba():
    """Mitsuba's llvm_ad_rgb variant, restored afterwards (other tests choose their own)."""
    previous = mi.variant()
    mi.set_variant("llvm_ad_rgb")
    yield mi
    if previous is not None:
        mi.set_variant(previous)


LOOK_FRONT = Transform.lookat([0, 1, 5], [0, 0, 0], [0, 1, 0])
LOOK_SIDE = Transform.lookat([4, 1, 0.5], [0, 0, 0], [0, 1, 0])
LOOK_DOWN = Transform.lookat([0.5, 4, 2], [0, 0, 0], [0, 1, 0])

CHILDREN = {
    # fov along y of the child's own 64x48 film: the x fov it implies is kept after resizing
    "perspective": {"type": "perspective", "fov": 30, "fov_axis": "y", "to_world": LOOK_FRONT,
                    "near_clip": 0.5, "film": {"type": "hdrfilm", "width": 64, "height": 48}},
    "orthographic": {"type": "orthographic", "to_world": LOOK_SIDE @ Transform.scale([1.5, 1.5, 1])},
    "thinlens": {"type": "thinlens", "fov": 35, "aperture_radius": 0.2, "focus_distance": 4.0,
                 "to_world": LOOK_DOWN},
    "perspective_offset": {"type": "perspective", "fov": 50, "to_world": LOOK_DOWN,
                           "principal_point_offset_x": 0.1, "principal_point_offset_y": -0.05},
}


def batch_dict(children, width=96, height=48):
    d = {"type": "batch", "film": {"type": "hdrfilm", "width": width, "height": height}}
    for i, name in enumerate(children):
        d[f"s{i}"] = CHILDREN[name]
    return d


@pytest.mark.parametrize("children", [("perspective", "orthographic"),
                                      ("orthographic", "thinlens", "perspective_offset"),
                                      ("perspective",)])
def test_rays_match_mitsuba(mitsuba, children):
    d = batch_dict(children)
    ours = pbr.load_dict({"type": "scene", "sensor": d}).sensors[0]
    theirs = mitsuba.load_dict(for_mitsuba(d))
    n = 3000
    rng = np.random.default_rng(len(children))
    film = rng.random((2, n)).astype(np.float32)
    film[0] = film[0] * 1.1 - 0.05          # a sample_border margin on either side
    aperture = rng.random((2, n)).astype(np.float32)
    ray, w = ours.sample_ray(jt.Array2f(*film), jt.Array2f(*aperture))
    mray, mw = theirs.sample_ray(0.0, 0.5, mi.Point2f(*film), mi.Point2f(*aperture))
    np.testing.assert_allclose(np.array(ray.o), np.array(mray.o), atol=2e-5)
    np.testing.assert_allclose(np.array(ray.d), np.array(mray.d), atol=2e-6)
    np.testing.assert_allclose(np.array(ray.maxt), np.broadcast_to(np.array(mray.maxt), (n,)), rtol=2e-6)
    np.testing.assert_allclose(np.broadcast_to(np.array(w)[0], (n,)), np.broadcast_to(np.array(mw)[0], (n,)))


def test_sample_direction_matches_mitsuba(mitsuba):
    """Light tracing's connection to the batch: Mitsuba's reservoir choice among the children
    that see the point (same sample reuse), the film position shifted to the child's
    columns, pdf / (v/N) and weight · v/N (v children see the point, here 0 to 3)."""
    from pbr.interaction import Interaction
    d = {"type": "batch", "film": {"type": "hdrfilm", "width": 96, "height": 48}}
    for i, (fov, origin) in enumerate([(60, [0, 1, 5]), (50, [0.5, 1, 4.5]), (40, [4, 1, 0])]):
        d[f"s{i}"] = {"type": "perspective", "fov": fov, "to_world": Transform.lookat(origin, [0, 0, 0], [0, 1, 0])}
    ours = pbr.load_dict({"type": "scene", "sensor": d}).sensors[0]
    theirs = mitsuba.load_dict(for_mitsuba(d))
    n = 4000
    rng = np.random.default_rng(0)
    p = (rng.random((3, n)) * 8 - 4).astype(np.float32)
    u = rng.random((2, n)).astype(np.float32)
    it = mi.Interaction3f()
    it.p, it.n, it.t = mi.Point3f(p), mi.Normal3f(0, 1, 0), mi.Float(np.ones(n, np.float32))
    mds, mw = theirs.sample_direction(it, mi.Point2f(u))
    zero = np.zeros(n, np.float32)
    ds, w = ours.sample_direction(Interaction(jt.Array3f(*p), jt.Array3f(zero, zero + 1, zero)), jt.Array2f(*u))
    pdf = np.array(mds.pdf)
    assert set(np.unique(pdf)) == {0.0, 1.0, 1.5, 3.0}      # every count of children seeing p
    np.testing.assert_array_equal(np.array(ds.pdf), pdf)
    seen = pdf > 0
    np.testing.assert_allclose(np.array(ds.uv)[:, seen], np.array(mds.uv)[:, seen], atol=5e-5)
    np.testing.assert_allclose(np.array(ds.p)[:, seen], np.array(mds.p)[:, seen], atol=1e-6)
    np.testing.assert_allclose(np.array(w)[:, seen], np.array(mw)[:, seen], rtol=2e-5)


def test_children_are_resized():
    """Each child's film is (W/N, H) with no crop; a perspective child keeps its x fov."""
    d = batch_dict(("perspective", "orthographic", "thinlens"))
    d["film"]["crop_width"] = 40
    batch = pbr.load_dict({"type": "scene", "sensor": d}).sensors[0]
    alone = pbr.load_dict({"type": "scene", "sensor": CHILDREN["perspective"]}).sensors[0]
    for s in batch.sensors:
        assert (s.film.full_size, s.film.size, s.film.crop_offset) == ((32, 48), (32, 48), (0, 0))
    persp = batch.sensors[0]
    assert persp.x_fov == alone.x_fov
    assert persp.aspect == 32 / 48 and alone.aspect == 64 / 48


SCENE = {
    "type": "scene",
    "integrator": {"type": "path", "max_depth": 3},
    "floor": {"type": "rectangle", "to_world": Transform.rotate([1, 0, 0], -90) @ Transform.scale(3),
              "bsdf": {"type": "diffuse", "reflectance": {"type": "checkerboard",
                                                          "to_uv": Transform.scale([6, 6, 1])}}},
    "ball": {"type": "sphere", "center": [0.3, 0.6, 0], "radius": 0.6,
             "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.7, 0.3, 0.2]}}},
    "light": {"type": "sphere", "center": [-1.5, 3, 1], "radius": 0.4,
              "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [8, 8, 8]}}},
    "sky": {"type": "constant", "radiance": {"type": "rgb", "value": [0.2, 0.25, 0.3]}},
}
BOX = {"type": "box"}


def render_moments(scene, spp, seed):
    img = np.asarray(pbr.render(scene, spp=spp, seed=seed,
                                integrator=MomentIntegrator.wrap(scene.integrator)), np.float64)
    mean = img[..., :3]
    return mean, np.maximum(img[..., 3:6] - rgb_to_xyz(mean) ** 2, 0.0)


def side_by_side(children, size, spp, seed):
    """The children rendered one by one, each on a film of ``size`` (box filter), joined."""
    means, variances = [], []
    for name in children:
        sensor = {**CHILDREN[name], "film": {"type": "hdrfilm", "width": size[0], "height": size[1],
                                             "rfilter": BOX}}
        mean, var = render_moments(pbr.load_dict({**SCENE, "sensor": sensor}), spp, seed)
        means.append(mean)
        variances.append(var)
    return np.concatenate(means, axis=1), np.concatenate(variances, axis=1)


@pytest.mark.slow
@pytest.mark.parametrize("children", [("orthographic", "thinlens", "perspective_offset")])
def test_render_equals_children_side_by_side(children):
    """With a box filter every sample stays in its child's columns, so the batch image is the
    children's images side by side in expectation. Not bit for bit: the sample streams are
    indexed by pixel and sample over the whole film (sample j of pixel q draws from stream
    j·pixels + q), so a column of the batch draws other numbers than the same column of a
    child's own film. Judged as a reference test: the children's images at 8x the spp are
    the reference (with their own per-sample variance), the batch image must pass Mitsuba's
    per-pixel Z-test and the block-mean test against it; the children in another order fail."""
    n, (w, h) = len(children), (24, 24)
    ref_spp, spp = 512, 64
    ref_mean, ref_var = side_by_side(children, (w, h), ref_spp, seed=1)
    reference = Reference(ref_mean, rgb_to_xyz(ref_mean), ref_var, {"spp": ref_spp})

    def batch(order):
        d = batch_dict(order, width=n * w, height=h)
        d["film"]["rfilter"] = BOX
        return render_moments(pbr.load_dict({**SCENE, "sensor": d}), spp, seed=2)

    mean, var = batch(children)
    result = compare(mean, spp, reference, image_var=var, flip=False)
    print(result)
    assert result.passed, str(result)
    swapped = compare(*batch(children[::-1])[:1], spp, reference, image_var=None, flip=False)
    print(swapped)
    assert not swapped.passed, str(swapped)


def test_a_shape_child_carrying_a_sensor():
    """A shape with an irradiancemeter is a child like a sensor: its region measures the
    irradiance on the shape (here a disk under a constant sky of radiance Le: E = π Le)."""
    le, spp = 0.75, 256
    scene = pbr.load_dict({
        "type": "scene", "sky": {"type": "constant", "radiance": le},
        "sensor": {"type": "batch", "film": {"type": "hdrfilm", "width": 4, "height": 2, "rfilter": BOX},
                   "a": CHILDREN["orthographic"],
                   "b": {"type": "disk", "sensor": {"type": "irradiancemeter",
                                                    "film": {"type": "hdrfilm", "width": 1, "height": 1}}}}})
    img = np.asarray(pbr.render(scene, spp=spp, seed=0), np.float64)
    # the disk faces +z: the sky fills its hemisphere, every sample sees Le
    np.testing.assert_allclose(img[:, 2:, :], np.pi * le, rtol=1e-5)
    np.testing.assert_allclose(img[:, :2, :], le, rtol=1e-5)   # the camera sees only the sky


def write(tmp_path, body, width=96):
    path = tmp_path / "batch.xml"
    path.write_text(f"""<scene version="3.0.0">
    <sensor type="batch">
        <film type="hdrfilm"><integer name="width" value="{width}"/><integer name="height" value="48"/></film>
{body}
    </sensor>
</scene>""")
    return str(path)


PERSPECTIVE = '        <sensor type="perspective"/>'


@pytest.mark.parametrize("body, width, message", [
    ("", 96, r"batch needs at least one child sensor, got none"),
    (PERSPECTIVE * 3, 100, r"film width 100 must be divisible by the number of child sensors \(3\)"),
    (PERSPECTIVE + '\n        <bsdf type="diffuse"/>', 96, r"children, got a bsdf \(Diffuse\)"),
    (PERSPECTIVE + '\n        <shape type="sphere"/>', 96, r"shape child of batch must carry a sensor \(got shape Sphere"),
])
def test_bad_input_is_named(tmp_path, body, width, message):
    path = write(tmp_path, body, width)
    with pytest.raises(SceneError, match=message) as info:
        pbr.load_file(path)
    assert "batch.xml:2" in str(info.value) and "batch" in info.value.location, str(info.value)
