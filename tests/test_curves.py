"""The curve shapes (linearcurve, bsplinecurve): hits against a float64 brute force and against
Mitsuba's (Embree's round curves) for the same rays, the surface interaction value by value
against Mitsuba's, bounds, and malformed curve files.

Curves have no area sampling in Mitsuba 3.9.1 (Shape::surface_area and sample_position are
not implemented for them), so there is no χ² test: pbr refuses them as area emitters.
"""
import math
from dataclasses import dataclass

import mitsuba as mi
import numpy as np
import pytest

import pbr
from mitsuba_compare import for_mitsuba, intersect_both, jt_ray
from pbr.errors import SceneError
from pbr.core.transform import Transform

mi.set_variant("llvm_ad_rgb")

AXIS = np.array([1.0, 2.0, 0.5]) / np.linalg.norm([1.0, 2.0, 0.5])
TO_WORLD = Transform.translate([0.3, -0.2, 0.1]) @ Transform.rotate(AXIS, 40) @ Transform.scale([1.3, 0.8, 1.1])


def write_curves(path, curves):
    """Curves as lists of (x, y, z, r) rows, separated by empty lines."""
    path.write_text("\n\n".join("\n".join(" ".join(f"{x:.7g}" for x in row) for row in c)
                                for c in curves) + "\n")
    return str(path)


def linear_sets(rng):
    """name -> list of linear curves (arrays (k, 4): x, y, z, r)."""
    zigzag = np.array([[-1.0, -0.4, 0.0, 0.25], [-0.4, 0.5, 0.2, 0.15], [0.2, -0.5, -0.1, 0.3],
                       [0.9, 0.4, 0.3, 0.1], [1.2, -0.1, 0.6, 0.2]])
    s = np.linspace(0, 1, 9)
    helix = np.stack([0.8 * np.cos(5 * s), 0.8 * np.sin(5 * s), 1.6 * s - 0.8, 0.05 + 0.15 * s], 1)
    strands = [np.concatenate([rng.uniform(-1, 1, (1, 3)) + np.cumsum(rng.normal(0, 0.3, (k, 3)), 0),
                               rng.uniform(0.03, 0.2, (k, 1))], 1) for k in (4, 5, 6, 7)]
    return {"zigzag": [zigzag], "helix": [helix], "strands": strands}


def bspline_sets(rng):
    """name -> list of B-spline curves, each with its radius below its centre line's radius
    of curvature (max r κ 0.27, 0.51, 0.27), where the swept surface is well defined."""
    s = np.linspace(0, 1, 12)
    helix = np.stack([0.8 * np.cos(6 * s), 0.8 * np.sin(6 * s), 1.8 * s - 0.9, 0.05 + 0.2 * s], 1)
    x = np.linspace(-1.2, 1.2, 10)
    wave = np.stack([x, 0.5 * np.sin(3 * x), 0.3 * np.cos(2 * x), 0.12 + 0.08 * np.sin(5 * x)], 1)
    strands = []
    for k in (5, 6, 7, 8):
        steps = np.array([0, 0, 0.3]) + rng.normal(0, 0.08, (k - 1, 3))
        pts = np.vstack([rng.uniform(-0.8, 0.8, (1, 3)), np.zeros((k - 1, 3))])
        pts[1:] = pts[0] + np.cumsum(steps, 0)
        strands.append(np.concatenate([pts, np.linspace(0.08, 0.02, k)[:, None]], 1))
    return {"helix": [helix], "wave": [wave], "strands": strands}


CASES = ["zigzag", "helix", "strands", "strands_to_world"]
BSPLINE_CASES = ["helix", "wave", "strands", "strands_to_world"]


def load_case(tmp_path, kind, name):
    sets = linear_sets if kind == "linearcurve" else bspline_sets
    curves = sets(np.random.default_rng(7))[name.replace("_to_world", "")]
    shape = {"type": kind, "filename": write_curves(tmp_path / f"{name}.txt", curves)}
    if name.endswith("_to_world"):
        shape["to_world"] = TO_WORLD
    ours = pbr.load_dict({"type": "scene", "c": shape})
    return ours, mi.load_dict({"type": "scene", "c": for_mitsuba(shape)})


def rays(rng, lo, hi, n, inside_from=None):
    """Rays from a sphere of radius 4 around the bounds towards points in them; a tenth from
    points inside the tubes (inside_from, (k, 3)) in any direction."""
    o = rng.normal(size=(n, 3))
    o = 0.5 * (lo + hi) + 4.0 * o / np.linalg.norm(o, axis=1, keepdims=True)
    d = rng.uniform(lo, hi, (n, 3)) - o
    if inside_from is not None:
        k = n // 10
        o[:k] = inside_from[rng.integers(0, len(inside_from), k)]
        d[:k] = rng.normal(size=(k, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return o.astype(np.float32), d.astype(np.float32)


@dataclass
class Traced:
    """A curve case traced by both renderers: the rays, and each one's hit distance and hit mask."""
    shape: object           # pbr's curve shape
    o: np.ndarray
    d: np.ndarray
    t: np.ndarray           # pbr's
    hit: np.ndarray
    mt: np.ndarray          # Mitsuba's
    mhit: np.ndarray


def trace_case(tmp_path, kind, name):
    """20000 rays (seed 11) around the case's bounds, a tenth from its control points."""
    ours, theirs = load_case(tmp_path, kind, name)
    shape = ours.shapes[0]
    lo, hi = shape.bbox()
    o, d = rays(np.random.default_rng(11), lo, hi, 20000, inside_from=shape.points)
    si, msi = intersect_both(ours, theirs, o, d)
    t, mt = np.array(si.t, np.float64), np.array(msi.t, np.float64)
    return Traced(shape, o, d, t, np.isfinite(t), mt, np.array(msi.is_valid()))


def agree(t, t_ref, hit, hit_ref):
    """Fractions of lanes agreeing on hit or miss, and of common hits within 1e-4 relative in t."""
    both = hit & hit_ref
    close = np.abs(t[both] - t_ref[both]) <= 1e-4 * np.maximum(1.0, np.abs(t_ref[both]))
    return np.mean(hit == hit_ref), np.mean(close)


# ----------------------------------------------------------------------- linear curves

def swept_sphere_entry(o, d, c0, r0, c1, r1, samples=2049):
    """float64 first t of the ray o + t d into the union of spheres (c(s), r(s)) with c and r
    linear in s in [0, 1] (the convex hull of the end spheres): the least front root over a
    grid of s, refined by golden-section search. inf on a miss; t < 0 when the origin is in it."""
    def front(s):
        c = c0 + s[..., None] * (c1 - c0)
        r = r0 + s * (r1 - r0)
        f = o[:, None, :] - c if s.ndim == 2 else o - c
        b = np.sum(f * (d[:, None, :] if s.ndim == 2 else d), -1)
        disc = b * b - (np.sum(f * f, -1) - r * r)
        with np.errstate(invalid="ignore"):
            return np.where(disc >= 0, -b - np.sqrt(np.maximum(disc, 0)), np.inf)
    s = np.linspace(0, 1, samples)[None, :].repeat(len(o), 0)
    t = front(s)
    k = np.argmin(t, axis=1)
    a = np.clip(k - 1, 0, samples - 1) / (samples - 1)
    b = np.clip(k + 1, 0, samples - 1) / (samples - 1)
    phi = (math.sqrt(5) - 1) / 2
    for _ in range(40):
        x1, x2 = b - phi * (b - a), a + phi * (b - a)
        f1, f2 = front(x1), front(x2)
        a, b = np.where(f1 < f2, a, x1), np.where(f1 < f2, x2, b)
    best = np.minimum(t.min(axis=1), front(0.5 * (a + b)))
    return best


def linear_brute_force(shape, o, d):
    """First t > 0 over the segments' swept-sphere hulls (float64); a segment whose hull holds
    the origin does not count, as under Embree's backface culling."""
    p, r = shape.points.astype(np.float64), shape.radius.astype(np.float64)
    best = np.full(len(o), np.inf)
    for s in shape.segments:
        t = swept_sphere_entry(o, d, p[s], r[s], p[s + 1], r[s + 1])
        best = np.where((t > 0) & (t < best), t, best)
    return best


@pytest.mark.slow
@pytest.mark.parametrize("name", CASES)
def test_linear_hits_match_brute_force_and_mitsuba(tmp_path, name):
    c = trace_case(tmp_path, "linearcurve", name)
    shape, o, d, t, mt, hit, mhit = c.shape, c.o, c.d, c.t, c.mt, c.hit, c.mhit
    assert 0.15 < hit.mean() < 0.9
    same, close = agree(t, mt, hit, mhit)
    assert same >= 0.999 and close >= 0.999, (same, close)

    k = 3000        # rays from outside against the float64 brute force
    o64, d64 = o[-k:].astype(np.float64), d[-k:].astype(np.float64)
    t64 = linear_brute_force(shape, o64, d64 / np.linalg.norm(d64, axis=1, keepdims=True))
    same, close = agree(t[-k:], t64, hit[-k:], np.isfinite(t64))
    assert same >= 0.999 and close >= 0.999, (same, close)


def test_linear_joints_and_end_caps(tmp_path):
    """A straight two-segment tube of radius 0.5 along x from -1 to 1. Rays down -z hit its
    top, z = sqrt(0.25 - y^2), along it and at the joint, and the end spheres beyond its ends;
    a ray from inside sees nothing (backfaces are culled). A ray towards the end cap hits the
    end sphere, except one exactly parallel to the axis of a tube of constant radius: Embree
    drops rays whose cone quadratic has |A| <= 1e-18 (all rays parallel to such an axis), and
    with them the spheres; so do we (Mitsuba misses these rays too)."""
    path = tmp_path / "c.txt"
    path.write_text("-1 0 0 0.5\n0 0 0 0.5\n1 0 0 0.5\n")
    scene = pbr.load_dict({"type": "scene", "c": {"type": "linearcurve", "filename": str(path)}})
    cases = [  # origin, direction, expected t
        ((0.0, 0.0, 3.0), (0, 0, -1), 2.5),
        ((-0.7, 0.1, 3.0), (0, 0, -1), 3 - math.sqrt(0.25 - 0.01)),
        ((0.0, 0.0, 0.1), (0, 0, -1), math.inf),
        ((1.3, 0.0, 3.0), (0, 0, -1), 3 - math.sqrt(0.25 - 0.09)),
        ((-1.4, 0.0, 3.0), (0, 0, -1), 3 - math.sqrt(0.25 - 0.16)),
        ((2.0, 0.0, 1.0), (-math.sqrt(0.5), 0, -math.sqrt(0.5)), math.sqrt(2) - 0.5),
        ((3.0, 0.0, 0.0), (-1, 0, 0), math.inf),
        ((3.0, 0.0, 0.3), (-1, 0, 0), math.inf),
    ]
    o = np.array([c[0] for c in cases], np.float32)
    d = np.array([c[1] for c in cases], np.float32)
    si = scene.ray_intersect(jt_ray(o, d))
    np.testing.assert_allclose(np.array(si.t), [c[2] for c in cases], rtol=1e-5)
    n_ = np.array(si.n).T
    np.testing.assert_allclose(n_[0], [0, 0, 1], atol=1e-6)
    np.testing.assert_allclose(n_[5], [math.sqrt(0.5), 0, math.sqrt(0.5)], atol=1e-5)     # on the end sphere


# --------------------------------------------------------------------- B-spline curves

_BSPLINE = np.array([[-1, 3, -3, 1], [3, -6, 0, 4], [-3, 3, 3, 1], [1, 0, 0, 0]], np.float64) / 6


def bspline_eval(q, v):
    """c, c', c'' (position and radius) of the B-spline segment q (4, 4) at v (float64)."""
    V = np.stack([v ** 3, v ** 2, v, np.ones_like(v)], -1)
    V1 = np.stack([3 * v ** 2, 2 * v, np.ones_like(v), 0 * v], -1)
    V2 = np.stack([6 * v, 2 * np.ones_like(v), 0 * v, 0 * v], -1)
    return V @ _BSPLINE.T @ q, V1 @ _BSPLINE.T @ q, V2 @ _BSPLINE.T @ q


def _normal_plane(q, o, d, v):
    """For rays o + t d and curve parameters v (same leading shape): the ray's t in the plane
    normal to the curve at v, |Q - c|² - r² there, and d·T."""
    c, c1, _ = bspline_eval(q, v)
    T = c1[..., :3] / np.linalg.norm(c1[..., :3], axis=-1, keepdims=True)
    dT = np.sum(d * T, -1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.sum((c[..., :3] - o) * T, -1) / dT
    x = o + t[..., None] * d - c[..., :3]
    return t, np.sum(x * x, -1) - c[..., 3] ** 2, dT


def swept_circle_first(q, o, d, samples=2000):
    """float64 first front hit t > 0 of each ray on the swept circle of segment q: the ray
    meets the circle at v where e(v) = |Q(t(v)) - c(v)|² - r(v)² = 0, Q(t(v)) the ray's point
    in the normal plane at v; sign changes of e over a grid of v (not across a pole of t(v),
    where d·T changes sign) are bisected, and roots whose normal
    (|c'|² - R·c'') R - r r' c' faces away from the ray are dropped (backface culling)."""
    v = np.linspace(0, 1, samples)
    _, e, dT = _normal_plane(q, o[:, None, :], d[:, None, :], v[None, :])
    change = (np.sign(e[:, :-1]) != np.sign(e[:, 1:])) & (np.sign(dT[:, :-1]) == np.sign(dT[:, 1:]))
    ray, k = np.nonzero(change)
    lo, hi, oo, dd = v[k], v[k + 1], o[ray], d[ray]
    e_lo = _normal_plane(q, oo, dd, lo)[1]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        e_mid = _normal_plane(q, oo, dd, mid)[1]
        same = np.sign(e_mid) == np.sign(e_lo)
        lo, e_lo, hi = np.where(same, mid, lo), np.where(same, e_mid, e_lo), np.where(same, hi, mid)
    root = 0.5 * (lo + hi)
    t = _normal_plane(q, oo, dd, root)[0]
    c, c1, c2 = bspline_eval(q, root)
    R = oo + t[:, None] * dd - c[:, :3]
    n = (np.sum(c1[:, :3] ** 2, 1) - np.sum(R * c2[:, :3], 1))[:, None] * R - (c[:, 3] * c1[:, 3])[:, None] * c1[:, :3]
    ok = (t > 0) & (np.sum(n * dd, 1) < 0)
    best = np.full(len(o), np.inf)
    np.minimum.at(best, ray[ok], t[ok])
    return best


def bspline_brute_force(shape, o, d):
    cp = np.concatenate([shape.points, shape.radius[:, None]], 1).astype(np.float64)
    best = np.full(len(o), np.inf)
    for s in shape.segments:
        best = np.minimum(best, swept_circle_first(cp[s: s + 4], o, d))
    return best


def test_bspline_to_bezier_is_the_same_cubic():
    from pbr.shapes.bsplinecurve import bezier_piece, bspline_to_bezier
    q = np.random.default_rng(1).normal(size=(4, 4))
    b = bspline_to_bezier(q)
    v = np.linspace(0, 1, 7)[:, None]
    bern = np.hstack([(1 - v) ** 3, 3 * (1 - v) ** 2 * v, 3 * (1 - v) * v ** 2, v ** 3])
    np.testing.assert_allclose(bern @ b, bspline_eval(q, v[:, 0])[0], atol=1e-12)
    piece = bezier_piece(b, 0.25, 0.75)                  # the same curve on [0.25, 0.75]
    np.testing.assert_allclose(bern @ piece, bspline_eval(q, 0.25 + 0.5 * v[:, 0])[0], atol=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("name", BSPLINE_CASES)
def test_bspline_hits_match_brute_force_and_mitsuba(tmp_path, name):
    """20000 rays (a tenth from control points, which may lie inside the tube). Against the
    float64 brute force (2000 rays, and every ray where pbr and Mitsuba disagree) pbr agrees on
    >= 99.9 %. Against Mitsuba >= 99.9 %, except on the thick wave (radius up to 0.2 on
    segments 0.27 long), where Embree misses 0.1 % of the hits (at incidence cosines up to
    0.22), which the brute force confirms: its Newton iteration, seeded from two levels of
    7-way subdivision, does not converge there; there pbr must side with the brute force."""
    c = trace_case(tmp_path, "bsplinecurve", name)
    shape, o, d, t, mt, hit, mhit = c.shape, c.o, c.d, c.t, c.mt, c.hit, c.mhit
    assert 0.03 < hit.mean() < 0.9
    same, close = agree(t, mt, hit, mhit)
    assert close >= 0.999, close
    assert same >= (0.998 if name == "wave" else 0.999), same

    differ = (hit != mhit)
    both = hit & mhit
    differ[both] = np.abs(t[both] - mt[both]) > 1e-4 * np.maximum(1, mt[both])
    check = np.zeros(len(o), bool)
    check[-2000:] = True
    check |= differ
    o64, d64 = o[check].astype(np.float64), d[check].astype(np.float64)
    t64 = bspline_brute_force(shape, o64, d64 / np.linalg.norm(d64, axis=1, keepdims=True))
    same, close = agree(t[check], t64, hit[check], np.isfinite(t64))
    assert same >= 0.999 and close >= 0.999, (same, close)
    if name == "wave":       # where pbr and Mitsuba differ, the brute force sides with pbr
        ours_ok = (hit[differ] == np.isfinite(t64[differ[check]]))
        assert ours_ok.mean() >= 0.9, ours_ok.mean()


@pytest.mark.slow
def test_bspline_straight_tube_is_an_open_cylinder(tmp_path):
    """Collinear, evenly spaced control points x = -1 .. 3 of radius 0.5 give the cylinder of
    radius 0.5 around the x axis from x = 0 to 2 (c(0) = (q0 + 4 q1 + q2) / 6), open at both
    ends: rays down -z hit z = sqrt(0.25 - y²) over it, miss beyond its end, and a ray from
    inside or one entering through the open end meets only back faces and sees nothing."""
    path = tmp_path / "c.txt"
    path.write_text("".join(f"{x} 0 0 0.5\n" for x in (-1, 0, 1, 2, 3)))
    scene = pbr.load_dict({"type": "scene", "c": {"type": "bsplinecurve", "filename": str(path)}})
    end = np.array([-1.5, 0.0, -0.5]) / np.linalg.norm([-1.5, 0.0, -0.5])
    cases = [  # origin, direction, expected t
        ((1.0, 0.3, 3.0), (0, 0, -1), 3 - math.sqrt(0.25 - 0.09)),
        ((0.2, -0.1, 3.0), (0, 0, -1), 3 - math.sqrt(0.25 - 0.01)),
        ((1.9, 0.0, 3.0), (0, 0, -1), 2.5),
        ((2.2, 0.0, 3.0), (0, 0, -1), math.inf),
        ((1.0, 0.0, 0.1), (0, 0, -1), math.inf),
        ((3.0, 0.0, 0.2), tuple(end), math.inf),
    ]
    o = np.array([c[0] for c in cases], np.float32)
    d = np.array([c[1] for c in cases], np.float32)
    si = scene.ray_intersect(jt_ray(o, d))
    np.testing.assert_allclose(np.array(si.t), [c[2] for c in cases], rtol=1e-5)
    np.testing.assert_allclose(np.array(si.n).T[0], [0, 0.6, 0.8], atol=1e-5)
    np.testing.assert_allclose(np.array(si.uv).T[0, 1], 0.5, atol=1e-5)     # v: half way along


@pytest.mark.slow
def test_curves_in_instances_match_mitsuba(tmp_path):
    """Both curve kinds in a shapegroup, instanced twice (once rotated and moved): hits and
    the interaction match Mitsuba's."""
    lin = write_curves(tmp_path / "l.txt", linear_sets(np.random.default_rng(7))["zigzag"])
    spl = write_curves(tmp_path / "b.txt", bspline_sets(np.random.default_rng(7))["helix"])
    move = Transform.translate([2.5, 0, 0]) @ Transform.rotate(np.array([0.0, 0.0, 1.0]), 30)

    def scene():
        return {"type": "scene",
                "g": {"type": "shapegroup", "l": {"type": "linearcurve", "filename": lin},
                      "b": {"type": "bsplinecurve", "filename": spl}},
                "i1": {"type": "instance", "shapegroup": {"type": "ref", "id": "g"}},
                "i2": {"type": "instance", "shapegroup": {"type": "ref", "id": "g"}, "to_world": move}}
    ours = pbr.load_dict(scene())
    theirs = mi.load_dict(for_mitsuba(scene()))
    o, d = rays(np.random.default_rng(1), np.array([-1.5, -1.5, -1.5]), np.array([4.0, 1.5, 1.5]), 10000)
    si, msi = intersect_both(ours, theirs, o, d)
    t, mt = np.array(si.t, np.float64), np.array(msi.t, np.float64)
    hit, mhit = np.isfinite(t), np.array(msi.is_valid())
    same, close = agree(t, mt, hit, mhit)
    assert hit.mean() > 0.2 and same >= 0.999 and close >= 0.999, (same, close)
    both = hit & mhit
    for what in ("n", "uv", "dp_du", "dp_dv"):
        err = np.abs(np.array(getattr(si, what)) - np.array(getattr(msi, what))).max(axis=0)[both]
        assert np.mean(err <= 1e-3) > 0.999, (what, np.quantile(err, [0.5, 0.999]))


# ------------------------------------------------------------------ interaction, bounds

INTERACTION = [("linearcurve", "helix"), ("linearcurve", "strands_to_world"),
               ("bsplinecurve", "helix"), ("bsplinecurve", "wave"), ("bsplinecurve", "strands_to_world")]


@pytest.mark.slow
@pytest.mark.parametrize("kind,name", INTERACTION)
def test_interaction_matches_mitsuba(tmp_path, kind, name):
    ours, theirs = load_case(tmp_path, kind, name)
    lo, hi = ours.shapes[0].bbox()
    o, d = rays(np.random.default_rng(3), lo, hi, 6000)
    si, msi = intersect_both(ours, theirs, o, d)
    t, mt = np.array(si.t, np.float64), np.array(msi.t, np.float64)
    both = np.isfinite(t) & np.array(msi.is_valid())
    both[both] = np.abs(t[both] - mt[both]) <= 1e-5 * np.maximum(1, mt[both])
    assert both.sum() > 150

    def np3(v):
        return np.array(v, np.float64).T[both]

    def close(a, b, what, tol=2e-4):
        err = np.abs(a - b).max(axis=-1) if a.ndim > 1 else np.abs(a - b)
        assert np.mean(err <= tol * np.maximum(1, np.abs(b).max(axis=-1) if b.ndim > 1 else 1)) > 0.999, \
            (what, np.quantile(err, [0.5, 0.999, 1]))

    close(np3(si.p), np3(msi.p), "p")
    close(np3(si.n), np3(msi.n), "n")
    close(np3(si.sh_frame.n), np3(msi.sh_frame.n), "sh_frame.n")
    close(np3(si.sh_frame.s), np3(msi.sh_frame.s), "sh_frame.s", 1e-3)
    close(np3(si.sh_frame.t), np3(msi.sh_frame.t), "sh_frame.t", 1e-3)
    uv, muv = np3(si.uv), np3(msi.uv)
    seam = np.minimum(muv[:, 0], 1 - muv[:, 0]) < 1e-3
    close(uv[~seam], muv[~seam], "uv")
    close(np3(si.dp_du)[~seam], np3(msi.dp_du)[~seam], "dp_du", 1e-3)
    close(np3(si.dp_dv)[~seam], np3(msi.dp_dv)[~seam], "dp_dv", 1e-3)


@pytest.mark.parametrize("kind", ["linearcurve", "bsplinecurve"])
def test_bounds_match_mitsuba(tmp_path, kind):
    ours, theirs = load_case(tmp_path, kind, "strands_to_world")
    lo, hi = ours.shapes[0].bbox()
    box = theirs.shapes()[0].bbox()
    np.testing.assert_allclose(lo, np.array(box.min), atol=1e-5)
    np.testing.assert_allclose(hi, np.array(box.max), atol=1e-5)


# ---------------------------------------------------------------------------- bad input

BAD = {
    "bad_number": ("0 0 0 0.1\n1 0 x 0.1\n", r"bad\.txt:2: could not parse line '1 0 x 0.1'"),
    "three_numbers": ("0 0 0 0.1\n1 0 0\n", r"bad\.txt:2: could not parse"),
    "nan_position": ("0 0 0 0.1\nnan 0 0 0.1\n", r"bad\.txt:2: control point contains invalid position"),
    "inf_radius": ("0 0 0 0.1\n1 0 0 inf\n", r"bad\.txt:2: control point contains invalid radius"),
    "negative_radius": ("0 0 0 0.1\n1 0 0 -0.2\n", r"bad\.txt:2: control point has a negative radius"),
    "empty": ("\n  \n", r"bad\.txt: empty .* file: no control points"),
    "long_line": ("0 0 0 0.1\n" + "1" * 1030 + "\n", r"bad\.txt:2: file contains an excessively long line"),
}


@pytest.mark.parametrize("case", BAD)
@pytest.mark.parametrize("kind", ["linearcurve", "bsplinecurve"])
def test_malformed_curve_files_name_file_and_line(tmp_path, kind, case):
    text, pattern = BAD[case]
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(SceneError, match=pattern) as e:
        pbr.load_dict({"type": "scene", "c": {"type": kind, "filename": str(path)}})
    assert e.value.location == f"dict['c'] (shape '{kind}')"


def test_unknown_parameter_is_named(tmp_path):
    path = write_curves(tmp_path / "c.txt", [np.array([[0, 0, 0, 0.1], [1, 0, 0, 0.1]])])
    with pytest.raises(SceneError, match=r"unknown parameter 'radius'"):
        pbr.load_dict({"type": "scene", "c": {"type": "linearcurve", "filename": path, "radius": 0.2}})


@pytest.mark.parametrize("kind,least,noun", [("linearcurve", 2, "Linear curves"),
                                              ("bsplinecurve", 4, "B-spline curves")])
def test_too_few_points_per_curve(tmp_path, kind, least, noun):
    path = tmp_path / "few.txt"
    path.write_text("0 0 0 0.1\n1 0 0 0.1\n2 0 1 0.1\n3 0 0 0.1\n\n4 0 0 0.1\n\n")
    with pytest.raises(SceneError, match=rf"few\.txt:6: {noun} must have at least {least} control "
                                         rf"points; the curve starting on line 6 has 1"):
        pbr.load_dict({"type": "scene", "c": {"type": kind, "filename": str(path)}})


@pytest.mark.parametrize("kind", ["linearcurve", "bsplinecurve"])
def test_curves_cannot_emit(tmp_path, kind):
    path = write_curves(tmp_path / "c.txt", [np.array([[0, 0, 0, 0.1], [1, 0, 0, 0.1], [2, 1, 0, 0.1],
                                                       [3, 0, 0, 0.1]])])
    with pytest.raises(SceneError, match=r"cannot be an area emitter"):
        pbr.load_dict({"type": "scene", "c": {"type": kind, "filename": path,
                                              "e": {"type": "area", "radiance": 1.0}}})
