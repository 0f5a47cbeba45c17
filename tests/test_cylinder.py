"""The cylinder shape: hits against a float64 closed form and against Mitsuba's cylinder,
its area and parameters against Mitsuba's, and bad input. Its surface interaction is
compared with Mitsuba's in test_interaction.py, its area sampling by χ² in test_emitters.py."""
import math
import warnings

import mitsuba as mi
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.errors import SceneError
from pbr.ray import Ray
from pbr.core.transform import Transform

mi.set_variant("llvm_ad_rgb")

CASES = {
    "axis_z": {"type": "cylinder", "radius": 0.5},
    "p0_p1": {"type": "cylinder", "p0": [0.3, -1.0, 0.2], "p1": [-0.4, 1.2, 0.5], "radius": 0.35},
    "to_world": {"type": "cylinder", "radius": 0.8,
                 "to_world": Transform.translate([0.2, 0.1, -0.3]) @ Transform.rotate(np.array([1, 2, 0.5]) / np.linalg.norm([1, 2, 0.5]), 70)
                 @ Transform.scale(0.9)},
}


def rays(rng, shape, n):
    """A fifth from points on the axis (inside), any direction; the rest from a sphere of
    radius 4 towards points in the bounds; a tenth of those along the axis."""
    lo, hi = shape.bbox()
    m = shape.to_world.matrix
    o = rng.normal(size=(n, 3))
    o = 0.5 * (lo + hi) + 4.0 * o / np.linalg.norm(o, axis=1, keepdims=True)
    d = rng.uniform(lo, hi, (n, 3)) - o
    k = n // 5
    o[:k] = m[:3, 3] + np.outer(rng.uniform(0, shape.length, k), m[:3, 2])
    d[:k] = rng.normal(size=(k, 3))
    d[k: k + n // 10] = m[:3, 2]
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return o.astype(np.float32), d.astype(np.float32)


def closed_form(shape, o, d):
    """First t > 0 on the open cylinder, in float64 (inf on a miss)."""
    m, r, length = shape.to_world.matrix, shape.radius, shape.length
    inv = np.linalg.inv(m)
    lo = o @ inv[:3, :3].T + inv[:3, 3]
    ld = d @ inv[:3, :3].T
    a = ld[:, 0] ** 2 + ld[:, 1] ** 2
    b = 2 * (ld[:, 0] * lo[:, 0] + ld[:, 1] * lo[:, 1])
    c = lo[:, 0] ** 2 + lo[:, 1] ** 2 - r * r
    disc = b * b - 4 * a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        sq = np.sqrt(np.maximum(disc, 0))
        roots = np.stack([(-b - sq) / (2 * a), (-b + sq) / (2 * a)], 1)
    z = lo[:, 2:3] + ld[:, 2:3] * roots
    ok = (disc[:, None] >= 0) & (a[:, None] > 0) & (roots > 0) & (z >= 0) & (z <= length)
    return np.where(ok, roots, np.inf).min(axis=1)


@pytest.mark.parametrize("name", CASES)
def test_hits_match_closed_form_and_mitsuba(name):
    rng = np.random.default_rng(5)
    n = 20000
    ours = pbr.load_dict({"type": "scene", "c": CASES[name]})
    shape = ours.shapes[0]
    o, d = rays(rng, shape, n)
    si = ours.ray_intersect(Ray(jt.Array3f(*o.T), jt.Array3f(*d.T), jt.Float(np.full(n, np.inf, np.float32))))
    t = np.array(si.t, np.float64)
    t64 = closed_form(shape, o.astype(np.float64), d.astype(np.float64))
    hit = np.isfinite(t)
    assert 0.2 < hit.mean() < 0.9
    assert np.mean(hit == np.isfinite(t64)) > 0.999
    both = hit & np.isfinite(t64)
    assert np.mean(np.abs(t[both] - t64[both]) <= 1e-4 * np.maximum(1, t64[both])) > 0.999

    shape_mi = {k: mi.ScalarTransform4f(v.matrix.tolist()) if isinstance(v, Transform) else v
                for k, v in CASES[name].items()}
    theirs = mi.load_dict({"type": "scene", "c": shape_mi})
    msi = theirs.ray_intersect(mi.Ray3f(mi.Point3f(*o.T), mi.Vector3f(*d.T)))
    mt = np.array(msi.t, np.float64)
    mhit = np.array(msi.is_valid())
    assert np.mean(hit == mhit) > 0.999
    both = hit & mhit
    assert np.mean(np.abs(t[both] - mt[both]) <= 1e-4 * np.maximum(1, mt[both])) > 0.999
    # rays from inside (on the axis, within the length) always leave through the wall
    assert mhit[: n // 5][np.isfinite(t64[: n // 5])].all()


@pytest.mark.parametrize("name", CASES)
def test_area_and_bounds_match_mitsuba(name):
    shape = pbr.load_dict({"type": "scene", "c": CASES[name]}).shapes[0]
    shape_mi = {k: mi.ScalarTransform4f(v.matrix.tolist()) if isinstance(v, Transform) else v
                for k, v in CASES[name].items()}
    m = mi.load_dict(shape_mi)
    assert shape.surface_area() == pytest.approx(float(m.surface_area()[0]), rel=1e-5)
    lo, hi = shape.bbox()
    box = m.bbox()
    np.testing.assert_allclose(lo, np.array(box.min), atol=1e-5)
    np.testing.assert_allclose(hi, np.array(box.max), atol=1e-5)


def test_bad_input_is_named():
    with pytest.raises(SceneError, match=r"p0 and p1 coincide"):
        pbr.load_dict({"type": "scene", "c": {"type": "cylinder", "p0": [1, 1, 1], "p1": [1, 1, 1]}})
    with pytest.raises(SceneError, match=r"degenerate cylinder"):
        pbr.load_dict({"type": "scene", "c": {"type": "cylinder", "radius": 0.0}})
    with pytest.raises(SceneError, match=r"radius"):
        pbr.load_dict({"type": "scene", "c": {"type": "cylinder", "radius": "wide"}})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pbr.load_dict({"type": "scene", "c": {"type": "cylinder",
                                              "to_world": Transform.scale([1.0, 2.0, 1.0])}})
    assert any("non-uniform scaling" in str(w.message) for w in caught)


def test_area_sampling_is_uniform_on_the_surface():
    """Sampled points lie on the surface, their normals are unit and radial, and the pdf is
    1/A; z and φ of 2^16 samples are uniform (means within three standard errors)."""
    shape = pbr.load_dict({"type": "scene", "c": CASES["p0_p1"]}).shapes[0]
    n = 1 << 16
    u = np.random.default_rng(2).random((n, 2)).astype(np.float32)
    ps = shape.sample_position(jt.Array2f(*u.T))
    p, nrm = np.array(ps.p, np.float64).T, np.array(ps.n, np.float64).T
    inv = np.linalg.inv(shape.to_world.matrix)
    local = p @ inv[:3, :3].T + inv[:3, 3]
    np.testing.assert_allclose(np.hypot(local[:, 0], local[:, 1]), shape.radius, rtol=1e-5)
    np.testing.assert_allclose(np.linalg.norm(nrm, axis=1), 1.0, rtol=1e-5)
    radial = local.copy()
    radial[:, 2] = 0
    np.testing.assert_allclose(nrm @ shape.to_world.matrix[:3, :3], radial / shape.radius, atol=1e-5)
    np.testing.assert_allclose(np.array(ps.pdf), 1.0 / shape.surface_area(), rtol=1e-6)
    z = local[:, 2] / shape.length
    phi = np.arctan2(local[:, 1], local[:, 0])
    se = 1.0 / math.sqrt(12 * n)
    assert abs(z.mean() - 0.5) < 3 * se
    assert abs(np.cos(phi).mean()) < 3 / math.sqrt(2 * n) and abs(np.sin(phi).mean()) < 3 / math.sqrt(2 * n)
