"""Property-based tests of every emitter plugin (issue 12, item 5): for random and extreme
parameters (zero and huge intensities, cutoff angles near 0 and 180°, axis-aligned
directions, black and single-pixel environment maps) and random reference points (on the
emitter's surface and at a point light's position included), sample_direction(),
pdf_direction() and eval() give no NaN or Inf, nonnegative weights and pdfs, and for
emitters that rays can hit

    pdf_direction(it, ds) = ds.pdf   and   weight = eval(the point seen along ds.d) / ds.pdf

wherever the sample succeeds (weight > 0), the point found by tracing the scene's ray.

Hypothesis draws the parameters (derandomized, a bounded number of examples per plugin);
each example evaluates a batch of reference points and random numbers (0 and 1 − 2⁻²⁴
included).
"""
from __future__ import annotations

import drjit as dr
import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

import pbr
from pbr import jit as jt
from pbr.emitters.base import EmitterFlags
from pbr.errors import SceneError
from pbr.image import write_exr
from pbr.interaction import Interaction
from pbr.ray import Ray
from pbr.registry import names
from pbr.core.transform import Transform

EXAMPLES = 30
SETTINGS = settings(phases=[Phase.explicit, Phase.generate], report_multiple_bugs=False, derandomize=True,
                    max_examples=EXAMPLES, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
pytestmark = [pytest.mark.filterwarnings("ignore:.*has values outside \\[0, 1\\]:UserWarning"),
              pytest.mark.filterwarnings("ignore:.*below the horizon.*:UserWarning")]
N_POINTS = 256
LUMINANCE = np.array([0.212671, 0.715160, 0.072169])     # Rec.709 Y
# emitters whose RGB radiance may have negative channels (their luminance may not): a
# spectrum outside Rec.709's gamut, as in Mitsuba (tests/test_sunsky.py checks the values)
OUT_OF_GAMUT = {"SunskyEmitter": "the reddened sun and sky near the horizon",
                "TimedSunskyEmitter": "the reddened sun and sky near the horizon"}


def near(*values, lo, hi):
    return st.one_of(st.sampled_from(values), st.floats(lo, hi, allow_nan=False, allow_infinity=False))


# (no values in (0, 1e-30), whose products are float32 subnormals that the LLVM backend flushes)
INTENSITY = near(0.0, 1e-6, 1.0, 1e6, lo=0.0, hi=100.0).map(lambda x: x if x >= 1e-30 else 0.0)


def rgb(values=INTENSITY):
    return st.lists(values, min_size=3, max_size=3).map(lambda v: {"type": "rgb", "value": v})


# directions: random, or along the axes (where a frame built from an 'up' vector degenerates)
AXES = [[0, 0, 1], [0, 0, -1], [0, 1, 0], [0, -1, 0], [1, 0, 0], [1e-7, 1, 0]]
DIRECTION = st.one_of(st.sampled_from(AXES),
                      st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 0.1))
POSITION = st.one_of(st.sampled_from([[0, 0, 0], [0, 0, 3], [1e-3, 0, 0]]),
                     st.lists(st.floats(-4, 4), min_size=3, max_size=3))
ANGLE = near(1e-3, 0.5, 89.9, 90.0, 179.0, 179.99, lo=1e-3, hi=179.99)

SHAPES = {
    "sphere": lambda: {"type": "sphere", "radius": 0.7},
    "inverted_sphere": lambda: {"type": "sphere", "radius": 3.0, "flip_normals": True},
    "rectangle": lambda: {"type": "rectangle", "to_world": Transform.rotate([1, 0, 0], 30)},
    "disk": lambda: {"type": "disk", "to_world": Transform.scale(1e-3)},        # tiny
    "cube": lambda: {"type": "cube", "to_world": Transform.scale([2, 1e-3, 1])},  # a thin slab
    "cylinder": lambda: {"type": "cylinder", "radius": 0.3},
}


def lookat(direction, origin=(0, 0, 0)):
    d = np.asarray(direction, float)
    up = [0, 0, 1] if abs(d[2]) < 0.9 * np.linalg.norm(d) else [0, 1, 0]
    return Transform.lookat(list(origin), list(np.asarray(origin) + d), up)


@st.composite
def emitter_scene(draw, plugin, files):
    """A scene dict holding one emitter of `plugin` (on a shape where it needs one)."""
    shape_name = draw(st.sampled_from(sorted(SHAPES)))
    shape = SHAPES[shape_name]()
    scene = {"type": "scene", "ball": {"type": "sphere", "center": [0, 0, -0.2], "radius": 0.1}}
    if plugin in ("area", "directionalarea"):
        shape["emitter"] = {"type": plugin, "radiance": draw(rgb())}
        scene["light"] = shape
        return scene, shape_name
    if plugin == "point":
        e = {"type": "point", "intensity": draw(rgb()), "position": draw(POSITION)}
    elif plugin == "spot":
        cutoff = draw(ANGLE)
        e = {"type": "spot", "intensity": draw(rgb()), "cutoff_angle": cutoff,
             "to_world": lookat(draw(DIRECTION), draw(POSITION))}
        if draw(st.booleans()):
            e["beam_width"] = draw(near(1e-3, cutoff, lo=1e-3, hi=cutoff))
    elif plugin == "projector":
        e = {"type": "projector", "fov": draw(near(1e-2, 179.0, lo=1e-2, hi=179.0)),
             "scale": draw(near(0.0, 1.0, 1e6, lo=0.0, hi=10.0)),
             "to_world": lookat(draw(DIRECTION), draw(POSITION))}
        if draw(st.booleans()):
            e["irradiance"] = {"type": "bitmap", "filename": str(draw(st.sampled_from(files)))}
    elif plugin == "directional":
        e = {"type": "directional", "irradiance": draw(rgb()), "direction": draw(DIRECTION)}
    elif plugin == "constant":
        e = {"type": "constant", "radiance": draw(rgb())}
    elif plugin == "envmap":
        e = {"type": "envmap", "filename": str(draw(st.sampled_from(files))),
             "scale": draw(near(0.0, 1e-6, 1.0, 1e6, lo=0.0, hi=10.0)),
             "to_world": Transform.rotate(draw(st.sampled_from(AXES[:5])), draw(st.floats(0, 360)))}
    elif plugin == "sunsky":
        e = {"type": "sunsky", "turbidity": draw(near(1.0, 10.0, lo=1.0, hi=10.0)),
             "albedo": draw(near(0.0, 1.0, lo=0.0, hi=1.0)),
             "sun_scale": draw(near(0.0, 1.0, 1e3, lo=0.0, hi=10.0)),
             "sky_scale": draw(near(0.0, 1.0, lo=0.0, hi=10.0)),
             "sun_aperture": draw(near(0.01, 0.5358, 20.0, lo=0.01, hi=20.0)),
             "complex_sun": draw(st.booleans())}
        # the sun at the zenith, grazing the horizon, below it (a black sky), or anywhere
        e["sun_direction"] = draw(st.one_of(st.sampled_from([[0, 0, 1], [1, 0, 1e-3], [0, 1, 0.05], [1, 1, -0.2]]),
                                            DIRECTION))
    elif plugin == "timed_sunsky":
        e = {"type": "timed_sunsky", "turbidity": draw(near(1.0, 10.0, lo=1.0, hi=10.0)),
             "albedo": draw(near(0.0, 1.0, lo=0.0, hi=1.0)),
             "sun_scale": draw(near(0.0, 1.0, 1e3, lo=0.0, hi=10.0)),
             "sky_scale": draw(near(0.0, 1.0, lo=0.0, hi=10.0)),
             # (apertures below 0.028° are refused: the sunsky strategy draws them)
             "sun_aperture": draw(near(0.03, 0.5358, 20.0, lo=0.03, hi=20.0)),
             "complex_sun": draw(st.booleans()),
             "latitude": draw(near(-89.0, 0.0, 89.0, lo=-89.0, hi=89.0)),
             "window_start_time": draw(near(0.0, 7.0, lo=0.0, hi=12.0)),
             "window_end_time": draw(near(12.0, 24.0, lo=12.0, hi=24.0))}
        # an instant, the sensor's shutter_open (= shutter_close), anywhere in the year; or the
        # shutter open over the year, each query at its own time (query_times)
        t = draw(near(0.0, 0.5, 1.0 - 1e-6, lo=0.0, hi=1.0))
        t_close = 1.0 if draw(st.booleans()) else t
        scene["sensor"] = {**scene.get("sensor", {"type": "perspective"}), "shutter_open": 0.0 if t_close > t else t,
                           "shutter_close": t_close}
    else:
        raise AssertionError(f"no strategy for emitter plugin {plugin!r}: add one")
    scene["light"] = e
    return scene, None


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Environment images: random with a hot pixel and black rows, all black, one pixel, 1 x 2."""
    d = tmp_path_factory.mktemp("env")
    rng = np.random.default_rng(4)
    img = rng.random((16, 32, 3)).astype(np.float32) ** 4
    img[0], img[-1], img[5, 7] = 0.0, 0.0, 1e5
    paths = []
    for name, a in (("random.exr", img), ("black.exr", np.zeros((8, 16, 3), np.float32)),
                    ("pixel.exr", np.full((1, 1, 3), 2.0, np.float32)),
                    ("two.exr", np.array([[[0, 0, 0], [1, 2, 3]]], np.float32))):
        write_exr(d / name, a)
        paths.append(d / name)
    return paths


def reference_points(rng, shape_name):
    """Random points, points on the emitter's surface (sphere of radius 0.7, rectangle's
    plane) and the origin (a point or spot light's usual position)."""
    p = rng.normal(size=(N_POINTS, 3)) * 2.0
    p[:16] *= 0.7 / np.linalg.norm(p[:16], axis=1, keepdims=True)        # on the sphere
    p[16:24] = 0.0
    p[24:32, 2] = 0.0                                                       # plane z = 0
    return p.astype(np.float32)


def uniforms(rng):
    u = rng.random((2, N_POINTS)).astype(np.float32)
    ends = np.float32([0.0, 1.0 - 2 ** -24])
    pick = rng.integers(0, 4, u.shape) == 0
    return np.where(pick, ends[rng.integers(0, 2, u.shape)], u)


def np3(x, n):
    return np.broadcast_to(np.asarray(x, np.float64), (3, n))


def np1(x, n):
    return np.broadcast_to(np.asarray(x, np.float64), (n,))


def finite(label, **arrays):
    for key, a in arrays.items():
        bad = ~np.isfinite(a)
        assert not bad.any(), f"{label}: {key} is not finite at lane {np.argwhere(bad)[0][-1]}"


def query_times(emitter, rng, n):
    """A time per query, uniform in the shutter, for an emitter that reads one (timed_sunsky
    under a shutter interval); else None."""
    if not getattr(emitter, "needs_time", False):
        return None
    return jt.Float(rng.uniform(emitter.shutter_open, emitter.shutter_close, n).astype(np.float32))


def check(scene, shape_name, seed, label):
    rng = np.random.default_rng(seed)
    emitter = scene.emitters[0]
    p = reference_points(rng, shape_name)
    n = len(p)
    times = query_times(emitter, rng, n)
    it = Interaction(jt.Array3f(*p.T), dr.zeros(jt.Array3f, n), times)
    u = uniforms(rng)
    ds, weight = emitter.sample_direction(it, jt.Array2f(u))
    pdf_again = emitter.pdf_direction(it, ds)
    dr.eval(ds.d, ds.dist, ds.pdf, weight, pdf_again)
    w, pdf, d = np3(weight, n), np1(ds.pdf, n), np3(ds.d, n)
    dist, again = np1(ds.dist, n), np1(pdf_again, n)
    finite(label, weight=w, pdf=pdf, pdf_direction=again)
    assert (LUMINANCE @ w >= -1e-6 * np.abs(w).max()).all(), f"{label}: negative luminance of a weight"
    if type(emitter).__name__ not in OUT_OF_GAMUT:
        assert (w >= 0).all(), f"{label}: negative weight {w.min()}"
    assert (pdf >= 0).all() and (again >= 0).all(), f"{label}: negative pdf"
    ok = w.max(axis=0) > 0
    finite(label, d=d[:, ok], dist=dist[ok])
    np.testing.assert_allclose(np.linalg.norm(d[:, ok], axis=0), 1.0, atol=1e-5, err_msg=f"{label}: |d|")
    assert (dist[ok] > 0).all(), f"{label}: a successful sample at distance 0"
    delta = bool(emitter.flags & EmitterFlags.Delta)
    if delta:
        assert (again == 0).all(), f"{label}: a delta emitter's pdf_direction is not 0"
        if emitter.flags & EmitterFlags.Surface:      # no reference point sees it: its rays do
            return int(ok.sum()) + check_emitted_rays(scene, seed, label)
        return int(ok.sum())
    # pdf_direction reproduces the sample's pdf: both float32 evaluations of one formula.
    # Not at an envmap's poles (u.y = 0 or 1 − 2⁻²⁴): there sin θ ≈ 2e-7, below the
    # rounding of the to_world-rotated direction's components (~3e-8), so the pdf ∝ 1/sin θ
    # of the direction pdf_direction is given differs from the sample's by tens of percent.
    pole = np.isin(u[1], [0.0, np.float32(1 - 2 ** -24)]) & emitter.is_environment()
    conditioned = ok & ~pole
    # (plus 1e-6 of the largest pdf: an image's pdf is bilinear between its texels, so near a
    # black texel the rounding of the direction's (u, v) changes it by up to |∇p| · 1e-7)
    np.testing.assert_allclose(again[conditioned], pdf[conditioned], rtol=1e-4, atol=1e-6 * pdf.max(),
                               err_msg=f"{label}: pdf_direction != ds.pdf")
    # the scene's ray towards the sample sees the emitter, whose eval / pdf is the weight
    ray = Ray(jt.Array3f(*p.T), jt.Array3f(*d), dr.full(jt.Float, dr.largest(jt.Float), n), times)
    si = scene.ray_intersect(ray)
    L = np3(emitter.eval(si), n)
    finite(label, eval=L)
    t = np1(si.t, n)
    # (not from points on the surfaces, lanes 0-31: within RayEpsilon of a sphere the
    # sampler counts a point as outside while the unoffset ray sees the inside)
    conditioned[:32] = False
    if emitter.is_environment():
        seen = conditioned & np.isinf(t)
    else:   # the sampled face itself (on an edge shared by two faces the hit may be the other's)
        same_face = np.sum(np3(si.n, n) * np3(ds.n, n), axis=0) > 0.999
        # and not at a silhouette, where the side (sign of d·n ≈ 0) is a matter of rounding
        facing = np.abs(np.sum(d * np3(ds.n, n), axis=0)) > 1e-3
        seen = conditioned & (np.abs(t - dist) <= 1e-5 * dist) & same_face & facing
    # |w·pdf − L| ≤ 1e-4 |L| + 1e-6 max |L|: the sample's radiance and eval's, looked up at uv
    # that agree to ~1e-7; an image's bilinear lookup amplifies that by its gradient, at
    # most ~(resolution · largest texel) per unit uv
    L_s = w[:, seen] * pdf[seen]
    err = np.abs(L_s - L[:, seen]) - (1e-4 * np.abs(L[:, seen]) + 1e-6 * np.abs(L).max())
    if err.size:
        k = np.unravel_index(np.argmax(err), err.shape)
        assert err.max() <= 0, f"{label}: weight·pdf {L_s[k]} != eval {L[:, seen][k]}"
    return int(seen.sum())


def check_emitted_rays(scene, seed, label):
    """A surface emitter of a delta direction (directionalarea: no reference point sees it,
    so sample_direction and eval always give 0, as in Mitsuba) is checked where it does
    emit, on the rays of sample_ray: each leaves the emitter's surface (the reverse ray
    meets it within a spawn offset) along the surface's normal there, with the weight E·A
    (the radiance a constant E). -> the number of lanes checked."""
    rng = np.random.default_rng(seed)
    emitter = scene.emitters[0]
    u2, u3 = uniforms(rng), uniforms(rng)
    ray, weight = emitter.sample_ray(jt.Float(rng.random(N_POINTS).astype(np.float32)), jt.Array2f(u2), jt.Array2f(u3))
    o, d, w = np3(ray.o, N_POINTS), np3(ray.d, N_POINTS), np3(weight, N_POINTS)
    finite(label, o=o, d=d, weight=w)
    np.testing.assert_allclose(np.linalg.norm(d, axis=0), 1.0, atol=1e-5, err_msg=f"{label}: |d|")
    np.testing.assert_allclose(w, np.broadcast_to(emitter.area * emitter.radiance.value[:, None], w.shape),
                               rtol=1e-5, err_msg=f"{label}: weight != E·A")
    offset = 1e-3 * (1.0 + np.abs(o).max(axis=0))        # far beyond the spawn offset
    back = Ray(jt.Array3f(*o), jt.Array3f(*(-d)), jt.Float(offset.astype(np.float32)))
    si = scene.ray_intersect(back)
    # (not from points sampled with u = 0 or 1 − 2⁻²⁴: on a shape's rim or edge, where the
    # reverse ray may pass beside it)
    inner = ~np.isin(u2, np.float32([0.0, 1.0 - 2 ** -24])).any(axis=0)
    hit = np1(si.is_valid(), N_POINTS).astype(bool) | ~inner
    assert hit.all(), f"{label}: a ray of sample_ray does not leave the surface (lane {np.argmin(hit)})"
    own = (np1(si.shape, N_POINTS) == scene.shapes.index(emitter.shape)) | ~inner
    assert own.all(), f"{label}: a ray of sample_ray leaves another shape (lane {np.argmin(own)})"
    cos = np.where(inner, np.sum(np3(si.n, N_POINTS) * d, axis=0), 1.0)
    assert (cos > 0.999).all(), f"{label}: a ray leaves at {np.degrees(np.arccos(cos.min())):.3g}° from the normal"
    return int((inner & (w.max(axis=0) > 0)).sum())


def plugins():
    import pbr.plugins  # noqa: F401
    return names("emitter")


@pytest.mark.slow
@pytest.mark.parametrize("plugin", plugins())
def test_emitter_properties(plugin, files):
    counts = {"checked": 0, "refused": 0, "lanes": 0}

    @SETTINGS
    @given(case=emitter_scene(plugin, files), seed=st.integers(0, 2 ** 32 - 1))
    def run(case, seed):
        d, shape_name = case
        try:
            scene = pbr.load_dict(d)
        except SceneError as e:
            assert e.location and e.detail, e
            counts["refused"] += 1
            return
        counts["lanes"] += check(scene, shape_name, seed, f"{d['light']} (seed {seed})")
        counts["checked"] += 1

    run()
    assert counts["checked"] >= 0.5 * EXAMPLES, counts      # (an all-black envmap is refused)
    assert counts["lanes"] > 0, counts


# -- the fixes these tests found, one case each -------------------------------------------

def test_point_light_at_the_reference_point_gives_no_sample():
    scene = pbr.load_dict({"type": "scene", "light": {"type": "point", "position": [1, 2, 3], "intensity": 5.0}})
    p = np.array([[1, 2, 3], [1, 2, 4]], np.float32)
    it = Interaction(jt.Array3f(*p.T), dr.zeros(jt.Array3f, 2))
    _, w = scene.emitters[0].sample_direction(it, jt.Array2f([0.5, 0.5], [0.5, 0.5]))
    np.testing.assert_allclose(np.asarray(w).reshape(3, 2), [[0, 5], [0, 5], [0, 5]])   # (was inf)


@pytest.mark.parametrize("flip", [False, True])
def test_sphere_pdf_direction_agrees_with_sampling_next_to_the_surface(flip):
    """Within RayEpsilon·r inside the surface sample_direction samples the cone (a
    hemisphere there); pdf_direction took the area density, smaller by ~1e15."""
    scene = pbr.load_dict({"type": "scene", "light": {"type": "sphere", "radius": 2.0, "flip_normals": flip,
                                                      "emitter": {"type": "area", "radiance": 1.0}}})
    e = scene.emitters[0]
    r = np.float32(2.0) * np.float32([1 - 3e-5, 1 - 1e-7, 1.0, 1 + 1e-7, 1 + 3e-5, 0.5, 3.0])
    p = np.stack([r * 0.6, r * 0.0, r * 0.8], axis=1).astype(np.float32)
    n = len(p)
    it = Interaction(jt.Array3f(*p.T), dr.zeros(jt.Array3f, n))
    u = np.random.default_rng(0).random((2, n)).astype(np.float32)
    ds, w = e.sample_direction(it, jt.Array2f(u))
    pdf, again = np.asarray(ds.pdf), np.asarray(e.pdf_direction(it, ds))
    ok = np.asarray(w)[0] > 0
    assert ok.sum() >= 3
    np.testing.assert_allclose(again[ok], pdf[ok], rtol=1e-5)


def test_black_envmap_is_refused_by_name(files):
    with pytest.raises(SceneError, match=r"black.exr': all values are zero"):
        pbr.load_dict({"type": "scene", "light": {"type": "envmap", "filename": str(files[1])}})
