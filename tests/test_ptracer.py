"""ptracer: the sensor and emitter sampling it uses against Mitsuba's, and its images against
the path tracer's references (block means) and against path on a caustic (error at equal time)."""
import time
from dataclasses import dataclass

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest
from scipy import stats

import pbr
from pbr import jit as jt
from render_blocks import block_means, mitsuba_renders, renders
from pbr.compare import BLOCK_ALPHA, sidak
from pbr.image import read_exr
from pbr.interaction import Interaction
from pbr.reference import REFERENCE_SCENES
from pbr.renderer import render
from pbr.core import load_dict

mi.set_variant("llvm_ad_rgb")
T = mi.ScalarTransform4f
RGB = {"type": "rgb", "value": [1.0, 2.0, 3.0]}


def full(a, n):
    a = np.array(a)
    return np.broadcast_to(a, a.shape[:-1] + (n,)) if a.ndim else np.full(n, a)


# ------------------------------------------------------------------ sensor importance

def cropped_camera(kind, **extra):
    """A camera of `kind` looking across the scene, its 64×48 film cropped to 30×20."""
    return {"type": kind, "fov": 50, "near_clip": 0.5, "far_clip": 30, **extra,
            "to_world": T().look_at([3, -2, 7.5], [-1, 4, 0.5], [0.3, 0.2, 1]),
            "film": {"type": "hdrfilm", "width": 64, "height": 48, "crop_width": 30, "crop_height": 20,
                     "crop_offset_x": 10, "crop_offset_y": 5}}


def sample_directions(d, p, u=None):
    """Mitsuba's and pbr's sensor.sample_direction towards the points p (3, n), aperture
    samples u (2, n) (None: Mitsuba's at the centre, pbr's default), and the lanes Mitsuba
    sees on the film, 300 < count < n / 2: (ds, w), (pbr's ds, w), on."""
    theirs, ours = mi.load_dict(d), pbr.load_dict(d)
    it = mi.Interaction3f()
    it.p = mi.Point3f(p)
    n = p.shape[1]
    if u is None:
        ds, w = theirs.sample_direction(it, mi.Point2f(0.5, 0.5))
        ods, ow = ours.sample_direction(Interaction(jt.Array3f(p), dr.zeros(jt.Array3f, n)))
    else:
        ds, w = theirs.sample_direction(it, mi.Point2f(u))
        ods, ow = ours.sample_direction(Interaction(jt.Array3f(p), dr.zeros(jt.Array3f, n)), jt.Array2f(u))
    on = np.array(ds.pdf) > 0
    assert 300 < on.sum() < 0.5 * n                        # on the film, and off it
    np.testing.assert_array_equal(ods.pdf.numpy() > 0, on)
    return (ds, w), (ods, ow), on


@pytest.mark.parametrize("extra", [{}, {"principal_point_offset_x": 0.1, "principal_point_offset_y": -0.05}])
def test_perspective_sample_direction_matches_mitsuba(extra):
    """Points all around a cropped perspective camera: the same pdf (1 on the film, 0 off it
    and outside the clip range), film uv, direction, distance and importance W/d²."""
    p = np.random.default_rng(1).uniform(-12, 12, (3, 40000))
    (ds, w), (ods, ow), on = sample_directions(cropped_camera("perspective", **extra), p)
    np.testing.assert_allclose(ods.uv.numpy()[:, on], np.array(ds.uv)[:, on], atol=3e-5)
    np.testing.assert_allclose(ods.d.numpy()[:, on], np.array(ds.d)[:, on], atol=1e-6)
    np.testing.assert_allclose(ods.dist.numpy()[on], np.array(ds.dist)[on], rtol=1e-6)
    np.testing.assert_allclose(full(ods.p.numpy(), on.size)[:, on], full(ds.p, on.size)[:, on], atol=1e-6)
    ref_w = np.array(w)[:, on]
    np.testing.assert_allclose(ow.numpy()[:, on], ref_w, rtol=1e-5, atol=1e-6 * ref_w.max())
    assert (ref_w > 0).any() and np.all(ow.numpy()[:, ~on] == 0)


# ------------------------------------------------------------------ emitter rays

EMITTERS = {
    "point": ({"type": "point", "position": [1, 2, 3], "intensity": RGB}, True),
    "spot": ({"type": "spot", "to_world": T().look_at([1, 2, 3], [0, 0, 0], [0, 0, 1]),
              "cutoff_angle": 30, "beam_width": 20, "intensity": RGB}, True),
    "directional": ({"type": "directional", "direction": [0.3, -0.5, -1], "irradiance": RGB}, True),
    "directional_to_world": ({"type": "directional", "irradiance": RGB,
                              "to_world": T().look_at([0, 0, 0], [1, -1, -2], [0, 1, 0])}, True),
    # The bounding sphere of the scene differs in float32 rounding (~1e-4 relative, ~1e-5 for envmap)
    "constant": ({"type": "constant", "radiance": RGB}, False),
    "envmap": ({"type": "envmap", "filename": str(REFERENCE_SCENES / "emitter_envmap" / "sky.exr"),
                "scale": 1.5}, False),
    "area_sphere": ({"type": "sphere", "center": [0.3, 0.1, -0.5], "radius": 0.6,
                     "emitter": {"type": "area", "radiance": RGB}}, True),
    "area_disk": ({"type": "disk", "flip_normals": True, "emitter": {"type": "area", "radiance": RGB},
                   "to_world": T().translate([0.5, 0, 1]) @ T().rotate([1, 1, 0], 50) @ T().scale(0.5)}, True),
}


@dataclass
class RaySamples:
    """Mitsuba's and pbr's Emitter.sample_ray for the same n samples: origins, directions and
    weights as (3, n) arrays (a constant one broadcast)."""
    n: int
    o: np.ndarray           # Mitsuba's
    d: np.ndarray
    w: np.ndarray
    our_o: np.ndarray       # pbr's
    our_d: np.ndarray
    our_w: np.ndarray
    oray: object            # pbr's ray as sampled
    ours: object            # pbr's emitter


def sample_rays(scene, seed, n):
    """Both renderers' first emitter of `scene` (a dict), sampled with the same n uniform samples."""
    mi_scene = mi.load_dict(scene)      # kept alive while sampled: its emitters die with it
    theirs, ours = mi_scene.emitters()[0], pbr.load_dict(scene).emitters[0]
    r = np.random.default_rng(seed)
    s1, s2, s3 = r.uniform(size=n), r.uniform(size=(2, n)), r.uniform(size=(2, n))
    ray, w = theirs.sample_ray(0.0, mi.Float(s1), mi.Point2f(s2), mi.Point2f(s3))
    oray, ow = ours.sample_ray(jt.Float(s1), jt.Array2f(s2), jt.Array2f(s3))
    return RaySamples(n, full(ray.o, n), full(ray.d, n), full(w, n),
                      full(oray.o.numpy(), n), full(oray.d.numpy(), n), full(ow.numpy(), n), oray, ours)


@pytest.mark.parametrize("name", EMITTERS)
def test_emitter_sample_ray_matches_mitsuba(name):
    """Emitter.sample_ray: the same origin, direction and weight as Mitsuba's for the same samples."""
    obj, exact = EMITTERS[name]
    scene = {"type": "scene", "obj": obj, "box": {"type": "cube", "to_world": T().scale(2)}}
    s = sample_rays(scene, seed=3, n=2000)
    tol = dict(rtol=1e-5, atol=2e-6) if exact else dict(rtol=1e-3, atol=1e-3)
    np.testing.assert_allclose(s.our_o, s.o, **tol)
    # envmap: a few directions ~1e-5 apart (float32 rounding of the texel lookup)
    np.testing.assert_allclose(s.our_d, s.d, atol=2e-6 if exact else 5e-5)
    np.testing.assert_allclose(s.our_w, s.w, **tol)


def test_rotated_envmap_sample_ray():
    """A rotated envmap: Mitsuba's directions and weights; the origins on a disk of radius r
    perpendicular to the ray, at distance r behind the bounding sphere's centre (Mitsuba
    tilts the disk with the rotation, see EnvironmentMap.sample_ray)."""
    obj = {"type": "envmap", "filename": str(REFERENCE_SCENES / "emitter_envmap" / "sky.exr"),
           "to_world": T().rotate([0, 1, 0], 30)}
    scene = {"type": "scene", "obj": obj, "box": {"type": "cube", "to_world": T().scale(2)}}
    s = sample_rays(scene, seed=4, n=2000)
    np.testing.assert_allclose(s.our_d, s.d, atol=5e-5)
    np.testing.assert_allclose(s.our_w, s.w, rtol=1e-3)
    center, radius = s.ours.bsphere
    rel = s.our_o - np.asarray(center)[:, None]
    d = s.our_d
    along = np.sum(rel * d, axis=0)
    np.testing.assert_allclose(along, -radius, rtol=1e-4)                 # r behind the centre
    assert np.all(np.linalg.norm(rel - along * d, axis=0) <= radius * (1 + 1e-4))


def test_thinlens_sample_direction_matches_mitsuba():
    """thinlens: a lens point per sample; the same pdf (|x − a|²/(πR² cos θ) on the film, 0 off
    it), lens point, film uv, direction and weight."""
    r = np.random.default_rng(1)
    n = 40000
    p, u = r.uniform(-12, 12, (3, n)), r.uniform(size=(2, n))
    camera = cropped_camera("thinlens", aperture_radius=0.3, focus_distance=6)
    (ds, w), (ods, ow), on = sample_directions(camera, p, u)
    np.testing.assert_allclose(ods.pdf.numpy()[on], np.array(ds.pdf)[on], rtol=1e-5)
    np.testing.assert_allclose(ods.uv.numpy()[:, on], np.array(ds.uv)[:, on], atol=3e-5)
    np.testing.assert_allclose(ods.p.numpy()[:, on], np.array(ds.p)[:, on], atol=2e-6)
    np.testing.assert_allclose(ods.d.numpy()[:, on], np.array(ds.d)[:, on], atol=1e-6)
    np.testing.assert_allclose(ow.numpy()[:, on], np.array(w)[:, on], rtol=1e-5)


def test_directionalarea_sample_ray():
    """directionalarea (a disk: pbr and Mitsuba sample its points alike): from a point by area
    along the normal, weight E·A, as Mitsuba's."""
    obj = {"type": "disk", "emitter": {"type": "directionalarea", "radiance": RGB},
           "to_world": T().translate([0.5, 0, 1]) @ T().rotate([1, 1, 0], 50) @ T().scale(0.5)}
    s = sample_rays({"type": "scene", "o": obj}, seed=6, n=1000)
    np.testing.assert_allclose(s.our_o, s.o, atol=2e-6)
    np.testing.assert_allclose(s.our_d, s.d, atol=2e-6)
    np.testing.assert_allclose(s.our_w, s.w, rtol=1e-5)


@pytest.mark.slow
def test_directionalarea_lights_like_mitsubas_ptracer():
    """Light tracing is the only way a directionalarea light lights anything (path sees
    nothing of it): the emitter_directionalarea scene's block means with ptracer equal
    Mitsuba's ptracer's (k renders each, t test with both variances)."""
    name, k, spp = "emitter_directionalarea", 8, 128
    xml = str(REFERENCE_SCENES / name / "scene.xml")
    pt = load_dict({"type": "ptracer", "max_depth": 3})
    ours = block_means(renders(pbr.load_file(xml), pt, spp, k, seed=100), BLOCKS)
    mi_scene, mi_pt = mi.load_file(xml), mi.load_dict({"type": "ptracer", "max_depth": 3})
    theirs = block_means(mitsuba_renders(mi_scene, spp, k, seed=50, integrator=mi_pt), BLOCKS)
    path = np.asarray(read_exr(REFERENCE_SCENES / name / "reference.exr"), dtype=np.float64)[..., :3]
    # the light adds to what path sees: where it lights the sphere, ~17 standard errors
    z = (ours.mean(0) - block_means(path, BLOCKS)) / np.sqrt(ours.var(0, ddof=1) / k + 1e-30)
    assert z.max() > 10
    t = (ours.mean(0) - theirs.mean(0)) / np.sqrt(ours.var(0, ddof=1) / k + theirs.var(0, ddof=1) / k + 1e-30)
    p = 2 * stats.t.sf(np.abs(t), k - 1)
    assert p.min() > sidak(BLOCK_ALPHA, p.size), f"block p {p.min():.2e}"


def test_area_rectangle_sample_ray_weight():
    """A rectangle (a two-triangle mesh, whose points pbr and Mitsuba pick by different
    uses of the sample): the same directions and weights L·π·area; origins on the rectangle."""
    obj = {"type": "rectangle", "emitter": {"type": "area", "radiance": RGB},
           "to_world": T().translate([0.5, 0, 1]) @ T().rotate([1, 0, 0], 30) @ T().scale([0.7, 0.4, 1])}
    s = sample_rays({"type": "scene", "o": obj}, seed=5, n=1000)
    np.testing.assert_allclose(s.our_d, s.d, atol=2e-6)
    np.testing.assert_allclose(s.our_w, s.w, rtol=1e-5)
    np.testing.assert_allclose(s.our_w[:, 0], np.pi * 4 * 0.7 * 0.4 * np.array([1, 2, 3]), rtol=1e-5)
    local = np.linalg.inv(np.array(obj["to_world"].matrix)) @ np.vstack([s.oray.o.numpy(), np.ones(s.n)])
    assert np.all(np.abs(local[:2]) <= 1 + 1e-5) and np.all(np.abs(local[2]) < 1e-3)


# ------------------------------------------------------------------ images

#: Block grid of the block tests: 8 × 8 blocks.
BLOCKS = (8, 8)


def block_test(name, k=12, spp=16, max_depth=None):
    """p-value (Šidák-corrected over blocks and channels) that ptracer's block means equal the
    path reference's. A light path splats into many pixels, so pixels are correlated: the block
    variance comes from k independent renders (Student t, k − 1 dof), plus the reference's."""
    scene = pbr.load_file(str(REFERENCE_SCENES / name / "scene.xml"))
    depth = scene.integrator.max_depth if max_depth is None else max_depth
    pt = load_dict({"type": "ptracer", "max_depth": -1 if depth == 0xFFFFFFFF else depth})
    b = block_means(renders(scene, pt, spp, k, seed=100), BLOCKS)
    ref = np.asarray(read_exr(REFERENCE_SCENES / name / "reference.exr"), dtype=np.float64)[..., :3]
    ref_var = np.asarray(read_exr(REFERENCE_SCENES / name / "reference_var.exr"), dtype=np.float64)[..., :3]
    ref_spp = pbr.reference.read_meta(REFERENCE_SCENES / name)["spp"]
    rb = block_means(ref, BLOCKS)
    counts = block_means(np.ones_like(ref), BLOCKS)   # 1: a block's var of the mean is Σvar/n²
    n_pix = (ref.shape[0] / 8) * (ref.shape[1] / 8)
    var_ref = block_means(ref_var, BLOCKS) / n_pix / ref_spp * counts   # XYZ variance as a scale only
    mean, se2 = b.mean(axis=0), b.var(axis=0, ddof=1) / k
    t = (mean - rb) / np.sqrt(se2 + var_ref.mean(axis=-1, keepdims=True) + 1e-30)
    p = 2 * stats.t.sf(np.abs(t), k - 1)
    return p.min(), sidak(BLOCK_ALPHA, p.size), mean, rb


# spp per render: enough that a render's block means are near normal (a light path's rare
# large splats make them skewed at a few spp, and the t test then fails too often)
@pytest.mark.slow
@pytest.mark.parametrize("name,spp", [("cbox", 32), ("furnace", 256), ("emitter_point", 128),
                                      ("emitter_spot", 128), ("emitter_directional", 128),
                                      ("constant_env", 64), ("emitter_envmap", 64), ("cbox_depth2", 32), ("sensor_thinlens", 64),
                                      ("integrator_ptracer", 256)])
def test_block_means_equal_path_reference(name, spp):
    p, alpha, mean, ref = block_test(name, k=8, spp=spp)
    assert p > alpha, f"{name}: block p {p:.2e} <= {alpha:.2e}; means {mean.mean((0, 1))} vs {ref.mean((0, 1))}"


@pytest.mark.slow
def test_block_test_power():
    """One bounce fewer than the reference (cbox, max_depth 3 against unbounded) fails."""
    p, alpha, _, _ = block_test("cbox", k=8, spp=32, max_depth=3)
    assert p < alpha


# ------------------------------------------------------------------ a caustic

CAUSTIC = REFERENCE_SCENES / "integrator_ptracer" / "scene.xml"


def relmse(img, ref):
    return float(np.mean(np.square(img - ref) / (np.square(ref) + 1e-2 * np.mean(ref) ** 2)))


def timed(scene, integrator, spp, seed):
    t = time.perf_counter()
    img = np.asarray(render(scene, spp=spp, seed=seed, integrator=integrator, progress=False), dtype=np.float64)
    return img[..., :3], time.perf_counter() - t


@pytest.mark.slow
def test_caustic_converges_faster_than_path():
    """Light focused by a glass ball onto a floor: path finds it only when a BSDF sample from the
    floor happens to refract to the small light; ptracer splats every particle the ball focuses.
    Path gets at least ptracer's time (its spp doubled until it has), and its relMSE against
    Mitsuba's 8192-spp ptracer is still several times ptracer's (measured: 3.4 vs 30-500, the
    path image dominated by caustic fireflies)."""
    reference = np.array(mi.render(mi.load_file(str(CAUSTIC)), spp=8192, seed=1))[..., :3].astype(np.float64)
    scene = pbr.load_file(str(CAUSTIC))
    pt, path = scene.integrator, load_dict({"type": "path", "max_depth": 6})
    timed(scene, pt, 4, 0), timed(scene, path, 4, 0)          # compile both kernels first
    img_pt, t_pt = timed(scene, pt, 512, 2)
    spp_path = 32
    while True:
        img_path, t_path = timed(scene, path, spp_path, 4)
        if t_path >= t_pt:
            break
        spp_path *= 2
    e_pt, e_path = relmse(img_pt, reference), relmse(img_path, reference)
    print(f"ptracer 512 spp {t_pt:.2f} s relMSE {e_pt:.3f}; path {spp_path} spp {t_path:.2f} s relMSE {e_path:.3f}")
    assert e_pt < 0.25 * e_path


# ------------------------------------------------------------------ χ² of the ray directions

def _spot_axis_pdf(v, cos_cutoff, axis):
    return dr.select(dr.dot(v, jt.Array3f(*(float(c) for c in axis))) >= cos_cutoff, 1.0 / (2 * np.pi * (1 - cos_cutoff)), 0.0)


AXIS = np.array([-1.0, -2.0, -3.0]) / np.sqrt(14.0)        # the spot's look_at([1, 2, 3] -> 0)


def _chi2_cases():
    spot = {"type": "spot", "to_world": T().look_at([1, 2, 3], [0, 0, 0], [0, 0, 1]), "cutoff_angle": 30,
            "intensity": RGB}
    disk = {"type": "disk", "to_world": T().rotate([1, 1, 0], 50), "emitter": {"type": "area", "radiance": RGB}}
    n = np.array(T().rotate([1, 1, 0], 50) @ mi.ScalarVector3f(0, 0, 1))
    n = n / np.linalg.norm(n)
    cos_cut = float(np.cos(np.radians(np.float32(30))))
    return {
        # direction uniform on S²
        "point": ({"type": "point", "intensity": RGB}, lambda v: dr.full(jt.Float, 1 / (4 * np.pi), dr.width(v))),
        # uniform in the cone about the spot's axis
        "spot": (spot, lambda v: _spot_axis_pdf(v, cos_cut, AXIS)),
        # cos θ / π about the disk's normal
        "area_disk": (disk, lambda v: dr.maximum(dr.dot(v, jt.Array3f(*(float(c) for c in n))), 0.0) / np.pi),
        # cosine about −v from a point v on the bounding sphere: uniform on S² overall
        "constant": ({"type": "constant", "radiance": RGB},
                     lambda v: dr.full(jt.Float, 1 / (4 * np.pi), dr.width(v))),
    }


def _envmap_case():
    """Rays travel along −d for d drawn by the map: density pdf_direction(−v)."""
    obj = {"type": "envmap", "filename": str(REFERENCE_SCENES / "emitter_envmap" / "sky.exr"),
           "to_world": T().rotate([0, 1, 0], 30)}
    emitter = pbr.load_dict({"type": "scene", "obj": obj}).emitters[0]

    def pdf(v):
        from pbr.interaction import zero_direction_sample
        ds = zero_direction_sample(dr.width(v))
        ds.d = -v
        return emitter.pdf_direction(None, ds)
    return obj, pdf


CHI2 = {**_chi2_cases(), "envmap": _envmap_case()}


@pytest.mark.parametrize("name", CHI2)
def test_sample_ray_direction_chi2(name):
    """The directions of Emitter.sample_ray follow the density its weight divides by."""
    obj, pdf = CHI2[name]
    scene = pbr.load_dict({"type": "scene", "obj": obj})
    emitter = scene.emitters[0]

    def sample(u):
        s1, s2 = u
        m = dr.width(s1)
        other = dr.rng(7)
        s3 = jt.Array2f(other.random(jt.Float, m), other.random(jt.Float, m))
        # the direction comes from sample3 (point, area, constant) or sample2 (spot)
        ray, _ = emitter.sample_ray(s1, s2, s2 if name in ("point", "area_disk", "envmap") else s3)
        return ray.d

    from pbr.chi2 import ChiSquareTest, SphericalDomain
    test = ChiSquareTest(SphericalDomain(), sample, pdf, sample_dim=3, sample_count=1_000_000)
    assert test.run(test_count=len(CHI2)), "\n".join(test.messages)


# ------------------------------------------------------------------ parameters and errors

SMALL = {"type": "scene",
         "sensor": {"type": "perspective", "fov": 60, "to_world": T().look_at([0, 0, 3], [0, 0, 0], [0, 1, 0]),
                    "film": {"type": "hdrfilm", "width": 16, "height": 12, "rfilter": {"type": "box"}}},
         "light": {"type": "rectangle", "to_world": T().scale(0.3), "emitter": {"type": "area", "radiance": RGB}},
         # faces the floor, away from the camera
         "down": {"type": "rectangle", "to_world": T().translate([0, 0, -0.5]) @ T().rotate([1, 0, 0], 180)
                  @ T().scale(0.2), "emitter": {"type": "area", "radiance": RGB}},
         "floor": {"type": "rectangle", "to_world": T().translate([0, 0, -1]) @ T().scale(3)}}


def ptrace(scene, **params):
    return np.asarray(render(pbr.load_dict(scene), spp=64, integrator=load_dict({"type": "ptracer", **params}),
                             progress=False))


def test_max_depth_and_hide_emitters():
    """max_depth 1: only the emitter seen directly, exactly its radiance on the pixels fully
    covered by it (the direct connection is deterministic there up to its area sampling:
    Le·cos·W·d²/(cos_cam·...) integrates to Le); hidden, nothing at all; max_depth 0: nothing."""
    direct = ptrace(SMALL, max_depth=1)
    centre = direct[5:7, 7:9]
    np.testing.assert_allclose(centre.mean((0, 1)), [1, 2, 3], rtol=0.05)
    assert np.all(direct[0] == 0)                            # the floor is not lit at depth 1
    assert np.all(ptrace(SMALL, max_depth=1, hide_emitters=True) == 0)
    assert np.all(ptrace(SMALL, max_depth=0) == 0)
    lit = ptrace(SMALL, max_depth=2, hide_emitters=True)
    assert lit[0].mean() > 0 and np.all(lit[5:7, 7:9] == 0)   # the floor lit, the light hidden


@pytest.mark.parametrize("change,message", [
    ({"proj": {"type": "projector", "irradiance": 1.0,
               "to_world": T().look_at([0, 0, 2], [0, 0, 0], [0, 1, 0])}}, "projector"),
    ({"sensor": {"type": "orthographic", "film": {"type": "hdrfilm", "width": 4, "height": 4}}}, "sensor"),
])
def test_unsupported_emitters_and_sensors_are_refused(change, message):
    from pbr.errors import SceneError
    with pytest.raises(SceneError, match=message):
        ptrace({**SMALL, **change})


def test_samples_per_pass_must_divide_spp():
    from pbr.errors import SceneError
    with pytest.raises(SceneError, match="multiple of samples_per_pass"):
        ptrace(SMALL, samples_per_pass=48)
    ptrace(SMALL, samples_per_pass=16)
    with pytest.raises(SceneError, match="samples_per_pass"):
        load_dict({"type": "ptracer", "samples_per_pass": 0})


# ------------------------------------------------------------------ splatting

@pytest.mark.parametrize("rfilter", [{"type": "gaussian"}, {"type": "tent", "radius": 1.3}, {"type": "box"}])
def test_film_splat_matches_mitsubas_normalised_imageblock(rfilter):
    """HDRFilm.splat against Mitsuba's ImageBlock(normalize=True) put, as the adjoint integrators
    use it: every sample's weights scaled to sum 1 over the pixels in reach (beyond the edge
    too), no weight channel."""
    w, h, n = 13, 9, 3000
    r = np.random.default_rng(9)
    pos = np.vstack([r.uniform(-2, w + 2, n), r.uniform(-2, h + 2, n)])
    vals = r.uniform(0, 1, (3, n))
    block = mi.ImageBlock([w, h], [0, 0], 3, mi.load_dict(rfilter), border=False, normalize=True)
    block.put(mi.Point2f(pos), [mi.Float(v) for v in vals])
    theirs = np.array(block.tensor())
    film = pbr.load_dict({"type": "hdrfilm", "width": w, "height": h, "rfilter": rfilter})
    film.prepare(3, 1)
    film.splat(jt.Array2f(pos), [jt.Float(v) for v in vals])
    # the Gaussian's weights agree to ~2e-5 (tests/test_rfilter.py), the others' to float32 rounding
    rtol = 1e-4 if rfilter["type"] == "gaussian" else 2e-5
    np.testing.assert_allclose(film.develop(), theirs, rtol=rtol, atol=1e-5)
    assert np.all(film.weights() == 0)


def test_image_does_not_depend_on_the_passes():
    """Particle j draws from the same stream whatever pass it falls in and the film sums in
    fixed point: one pass or many small ones give the same bits."""
    scene = pbr.load_dict(SMALL)
    pt = load_dict({"type": "ptracer"})
    one = np.asarray(render(scene, spp=32, integrator=pt, progress=False))
    many_img = render(scene, spp=32, integrator=pt, progress=False, max_lanes=1000)
    many = np.asarray(many_img)
    assert many_img.stats.passes > 5
    np.testing.assert_array_equal(one, many)
