"""Surface interactions of pbr against Mitsuba's for the same rays, shared by the shape tests.

A scene dict is loaded by both renderers (`for_mitsuba` turns pbr Transforms into Mitsuba's);
rays from a sphere around the shapes (`sphere_rays`) are traced by both (`intersect_both`);
the lanes where both hit at the same distance (`common_hits`) are compared field by field
(`assert_interactions_match`): a lane is bad where any component differs by more than
tol · max(|Mitsuba's vector|, 1), and at most a fraction `max_bad` of the lanes may be bad.
"""
import numpy as np

from pbr import jit as jt
from pbr.core.transform import Transform
from pbr.ray import Ray

import mitsuba as mi  # noqa: E402  (after pbr, which picks the LLVM library)

#: (attribute path, name in messages) of the interaction fields compared, in order.
INTERACTION_FIELDS = [("p", "p"), ("n", "geometric normal"), ("sh_frame.n", "shading normal"),
                      ("uv", "uv"), ("dp_du", "dp_du"), ("dp_dv", "dp_dv"),
                      ("sh_frame.s", "shading tangent s")]


def for_mitsuba(v):
    """A scene dict (nested) with every pbr Transform as a mi.ScalarTransform4f."""
    if isinstance(v, dict):
        return {k: for_mitsuba(x) for k, x in v.items()}
    if isinstance(v, Transform):
        return mi.ScalarTransform4f(v.matrix.tolist())
    return v


def np3(v):
    """A Dr.Jit vector (or scalar) array as float64 numpy, one row per lane."""
    return np.array(v, dtype=np.float64).T


def sphere_rays(n, seed=3, radius=6.0, spread=1.2):
    """n rays (float32 origins, unit directions) from a sphere of `radius` around the origin
    towards uniform points of the cube [-spread, spread]³."""
    rng = np.random.default_rng(seed)
    o = rng.normal(size=(n, 3))
    o = radius * o / np.linalg.norm(o, axis=1, keepdims=True)
    d = rng.uniform(-spread, spread, (n, 3)) - o
    return o.astype(np.float32), (d / np.linalg.norm(d, axis=1, keepdims=True)).astype(np.float32)


def jt_ray(o, d, maxt=np.inf):
    """pbr's Ray for (n, 3) numpy origins and directions."""
    return Ray(jt.Array3f(*o.T), jt.Array3f(*d.T), jt.Float(np.full(len(o), maxt, np.float32)))


def intersect_both(ours, theirs, o, d):
    """pbr's and Mitsuba's SurfaceInteractions for the same rays."""
    return ours.ray_intersect(jt_ray(o, d)), theirs.ray_intersect(mi.Ray3f(mi.Point3f(*o.T), mi.Vector3f(*d.T)))


def common_hits(si, msi, agree, least, what=""):
    """The lanes where both hit, within 1e-4 · max(1, t) of each other; asserts that more than
    a fraction `agree` of the lanes agree on hit or miss and that more than `least` lanes are common."""
    t, mt = np.array(si.t, np.float64), np.array(msi.t, np.float64)
    hit, mhit = np.isfinite(t), np.array(msi.is_valid())
    assert np.mean(hit == mhit) > agree
    both = hit & mhit
    both[both] = np.abs(t[both] - mt[both]) <= 1e-4 * np.maximum(1.0, mt[both])
    assert both.sum() > least, f"{what}: only {both.sum()} rays hit"
    return both


def off_sphere_seams(both, muv):
    """`both` without the lanes within 1e-3 of a sphere's uv seam or pole (Mitsuba's uv
    `muv`): there u jumps, and ∂p/∂v."""
    return both & (np.minimum(muv[:, 0], 1 - muv[:, 0]) > 1e-3) & (np.minimum(muv[:, 1], 1 - muv[:, 1]) > 1e-3)


def field(si, path):
    for name in path.split("."):
        si = getattr(si, name)
    return si


def assert_close(a, b, both, what, tol, max_bad):
    """At most a fraction `max_bad` of the lanes `both` with |a − b| > tol · max(|b|, 1)."""
    a, b = a[both], b[both]
    scale = np.maximum(np.linalg.norm(b, axis=-1, keepdims=True) if b.ndim == 2 else np.abs(b), 1.0)
    err = np.abs(a - b) / scale
    bad = (err > tol).any(axis=-1) if err.ndim == 2 else err > tol
    assert bad.mean() < max_bad, f"{what} differs on {bad.sum()} of {both.sum()} hits, max error {err.max():.2e}"


def assert_interactions_match(si, msi, both, tol, max_bad, what="", fields=INTERACTION_FIELDS):
    """Each of `fields` of pbr's interaction `si` against Mitsuba's `msi` on the lanes `both`."""
    prefix = f"{what}: " if what else ""
    for path, name in fields:
        assert_close(np3(field(si, path)), np3(field(msi, path)), both, prefix + name, tol, max_bad)
