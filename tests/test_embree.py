"""Embree traced from inside Dr.Jit kernels (pbr.accel.embree) against pbr's own BVH.

Both accelerators trace in float32 with different triangle tests (Embree's Moeller variant
with precomputed normals, pbr's Moeller-Trumbore), so they agree exactly only up to rounding.
Per scene, >= 99.9 % of rays must agree: both miss, or both hit the same triangle with t
to 1e-4 relative and u, v to 1e-4, or both hit at the same t (1e-4 relative) on different
triangles that the ray meets there in float64 (a tie: a shared edge or vertex of a mesh, or
overlapping coplanar triangles). Every other ray must be one of the cases where float32
rounding decides, checked in float64 against every triangle (``Reference``):
- an edge graze: a reported hit, or the nearer hit that one of them missed, lies within
  EDGE_TOL (barycentric units) of the triangle's boundary;
- a hit close to the origin, where t's absolute float32 error (ORIGIN_TOL of the scene's
  size) exceeds 1e-4 relative;
- for shadow rays, a hit within 1e-4 relative of maxt.
"""
import gc
import os

import numpy as np
import pytest

import drjit as dr
from pbr import jit as jt
from pbr.accel import Accel, embree
from pbr.ray import Ray
from pbr.shapes.mesh import MeshGroup

pytestmark = pytest.mark.skipif(not embree.available()[0],
                                reason=f"Embree unavailable: {embree.available()[1]}")

AGREE = 0.999          # fraction of rays that must agree strictly
REL = 1e-4             # t, relative
BARY = 1e-4            # u, v, absolute
EDGE_TOL = 1e-4        # barycentric distance from a triangle's boundary that counts as on it
ORIGIN_TOL = 1e-6      # absolute t error floor, in units of the scene size / |d|


# ---------------------------------------------------------------------------------------------
# Scenes: (positions (V, 3) float32, faces (F, 3) uint32)


def soup(rng, n=4000):
    """Unconnected random triangles, axis-aligned ones on exact coordinates, degenerate ones."""
    c = rng.uniform(-2, 2, (n, 1, 3))
    tris = [c + rng.normal(size=(n, 3, 3)) * 0.3]
    g = np.round(rng.uniform(-2, 2, (60, 1, 3)) * 4) / 4
    flat = np.repeat(g, 3, axis=1)
    for k in range(60):
        a, b = [(0, 1), (1, 2), (0, 2)][k % 3]
        flat[k, 1, a] += 0.5
        flat[k, 2, b] += 0.5
    tris.append(flat)
    tris.append(np.array([[[0, 0, 0], [1, 1, 1], [0, 0, 0]],
                          [[0, 0, 0], [0.5, 0.5, 0.5], [1, 1, 1]],
                          [[1, -1, 0], [1, -1, 0], [1, -1, 0]]], float))
    tris = np.concatenate(tris).astype(np.float32)
    return tris.reshape(-1, 3), np.arange(3 * len(tris), dtype=np.uint32).reshape(-1, 3)


def _rotate_y(deg):
    a = np.radians(deg)
    return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])


def _rotate_x(deg):
    a = np.radians(deg)
    return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])


def cornell_box():
    """The geometry of reference_scenes/common/cbox_geometry.xml: five walls and the light as
    two-triangle rectangles, two cubes of twelve triangles (36 triangles, shared edges)."""
    quad = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], float)
    quad_f = np.array([[0, 1, 2], [2, 3, 0]])
    cube = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    cube_f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                       [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    parts = [  # (vertices, faces, scale, rotation, translation), scale applied first
        (quad, quad_f, [0.23, 0.19, 0.19], _rotate_x(90), [0, 0.99, 0.01]),
        (quad, quad_f, 1, _rotate_x(-90), [0, -1, 0]),
        (quad, quad_f, 1, _rotate_x(90), [0, 1, 0]),
        (quad, quad_f, 1, np.eye(3), [0, 0, -1]),
        (quad, quad_f, 1, _rotate_y(-90), [1, 0, 0]),
        (quad, quad_f, 1, _rotate_y(90), [-1, 0, 0]),
        (cube, cube_f, 0.3, _rotate_y(-17), [0.335, -0.7, 0.38]),
        (cube, cube_f, [0.3, 0.61, 0.3], _rotate_y(18.25), [-0.33, -0.4, -0.28]),
    ]
    pos, faces, off = [], [], 0
    for v, f, s, r, t in parts:
        pos.append((v * s) @ r.T + t)
        faces.append(f + off)
        off += len(v)
    return np.concatenate(pos).astype(np.float32), np.concatenate(faces).astype(np.uint32)


def height_field(rng, cells=224):
    """A jittered grid over [-1, 1]^2 of 2 cells^2 = 100 352 triangles sharing edges."""
    x, y = np.meshgrid(np.linspace(-1, 1, cells + 1), np.linspace(-1, 1, cells + 1), indexing="ij")
    z = 0.15 * np.sin(3 * x) * np.cos(2 * y) + rng.uniform(-0.005, 0.005, x.shape)
    pos = np.stack([x, y, z], -1).reshape(-1, 3)
    i = np.arange(cells)[:, None] * (cells + 1) + np.arange(cells)[None, :]
    a, b, c, d = i, i + cells + 1, i + cells + 2, i + 1
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3),
                            np.stack([a, c, d], -1).reshape(-1, 3)])
    return pos.astype(np.float32), faces.astype(np.uint32)


SCENES = {"soup": lambda rng: soup(rng), "cbox": lambda rng: cornell_box(),
          "height_field": height_field}


def random_rays(rng, pos, n=100_000):
    """Origins uniform in the scene's box grown by 20 %, directions of any length (0.1-10)
    with a tenth of them axis-parallel; maxt inf for half, else up to twice the box size."""
    lo, hi = pos.min(0), pos.max(0)
    size = hi - lo
    o = lo - 0.2 * size + 1.4 * size * rng.random((n, 3))
    d = rng.normal(size=(n, 3))
    axis = rng.random(n) < 0.1
    d[axis] = np.eye(3)[rng.integers(0, 3, axis.sum())] * rng.choice([-1, 1], (axis.sum(), 1))
    d *= rng.uniform(0.1, 10, (n, 1))
    maxt = np.where(rng.random(n) < 0.5, np.inf,
                    rng.uniform(0, 2, n) * np.linalg.norm(size) / np.linalg.norm(d, axis=1))
    return o.astype(np.float32), d.astype(np.float32), maxt.astype(np.float32)


def pbr_bvh(pos, faces):
    """pbr's own BVH over the same triangles (same primitive indices)."""
    return Accel([MeshGroup(pos, faces)])


def jit_rays(o, d, maxt):
    return jt.Array3f(*o.T), jt.Array3f(*d.T), jt.Float(maxt)


# ---------------------------------------------------------------------------------------------
# float64 reference for the rays where the two disagree


class Reference:
    """Every triangle's float64 Moeller-Trumbore result for one ray."""

    def __init__(self, pos, faces, o, d):
        v = pos.astype(np.float64)[faces.astype(np.int64)]
        e1, e2 = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
        o, d = o.astype(np.float64), d.astype(np.float64)
        p = np.cross(d, e2)
        det = np.einsum("ij,ij->i", e1, p)
        with np.errstate(divide="ignore", invalid="ignore"):
            s = o - v[:, 0]
            q = np.cross(s, e1)
            self.u = np.einsum("ij,ij->i", s, p) / det
            self.v = (q @ d) / det
            self.t = np.einsum("ij,ij->i", e2, q) / det
            # Signed barycentric distance to the boundary: > 0 inside; NaN for det = 0.
            self.margin = np.minimum(np.minimum(self.u, self.v), 1 - self.u - self.v)
        scale = np.abs(pos).max() + np.abs(o).max()
        self.t_floor = ORIGIN_TOL * scale / np.linalg.norm(d)

    def close(self, t_a, t_b):
        return np.abs(t_a - t_b) <= REL * np.abs(t_b) + self.t_floor

    def surely_hit(self, maxt):
        """Triangles that any float32 test must find: inside by EDGE_TOL, t clear of 0, maxt."""
        return ((self.margin > EDGE_TOL) & (self.t > self.t_floor)
                & (self.t < maxt * (1 - REL) - self.t_floor))

    def possibly_hit(self, prim, t):
        """Whether a reported hit (prim, t) is on the triangle up to EDGE_TOL and rounding."""
        return bool(self.margin[prim] > -EDGE_TOL) and bool(self.close(t, self.t[prim]))

    def closest_hit_is_plausible(self, valid, t, prim, maxt):
        """A float32 closest hit: a miss only if no triangle is surely hit; a hit on a possible
        triangle and no farther than the nearest sure hit (ties and grazes allowed)."""
        sure = self.surely_hit(maxt)
        t_sure = self.t[sure].min() if sure.any() else np.inf
        if not valid:
            return not sure.any()
        return self.possibly_hit(prim, t) and (t <= t_sure or self.close(t, t_sure))

    def occluded_is_plausible(self, occluded, maxt):
        if occluded:
            ok = (self.margin > -EDGE_TOL) & (self.t > -self.t_floor) \
                & (self.t < maxt * (1 + REL) + self.t_floor)
            return bool(ok.any())
        return not self.surely_hit(maxt).any()


def closest_hits(pos, faces, o, d, maxt):
    """(valid, t, u, v, prim) numpy arrays of Embree's and of pbr's BVH."""
    O, D, M = jit_rays(o, d, maxt)
    e = embree.EmbreeTriangles(pos, faces).intersect(O, D, M)
    b = pbr_bvh(pos, faces).intersect(Ray(O, D, M))
    dr.eval(e, b.valid, b.t, b.u, b.v, b.prim)
    he = tuple(x.numpy() for x in e[:5])      # geom is 0: one geometry
    hb = tuple(x.numpy() for x in (b.valid, b.t, b.u, b.v, b.prim))
    return he, hb


@pytest.mark.parametrize("name", SCENES)
def test_closest_hits_agree_with_bvh(name):
    rng = np.random.default_rng(7)
    pos, faces = SCENES[name](rng)
    o, d, maxt = random_rays(rng, pos)
    (ve, te, ue, we, pe), (vb, tb, ub, wb, pb) = closest_hits(pos, faces, o, d, maxt)
    assert ve.mean() > 0.2, "too few hits for a test"
    with np.errstate(invalid="ignore"):
        same_t = ve & vb & (np.abs(te - tb) <= REL * tb)
    same = same_t & (pe == pb) & (np.abs(ue - ub) <= BARY) & (np.abs(we - wb) <= BARY)
    # Ties: different triangles at the same t, both on their triangle in float64 (the cbox's
    # small box stands on the floor: its bottom faces and the floor overlap).
    tie = np.zeros_like(same)
    for i in np.flatnonzero(same_t & (pe != pb)):
        ref = Reference(pos, faces, o[i], d[i])
        tie[i] = ref.possibly_hit(pe[i], te[i]) and ref.possibly_hit(pb[i], tb[i])
    agree = same | tie | (~ve & ~vb)
    assert agree.mean() >= AGREE, f"{name}: {agree.mean():.5f} of rays agree ({tie.sum()} ties)"
    # Misses are reported as t = inf, u = v = prim = 0 by both.
    assert np.all(np.isinf(te[~ve])) and np.all(ue[~ve] == 0) and np.all(pe[~ve] == 0)
    for i in np.flatnonzero(~agree):
        ref = Reference(pos, faces, o[i], d[i])
        for who, (v_, t_, p_) in (("embree", (ve[i], te[i], pe[i])),
                                  ("bvh", (vb[i], tb[i], pb[i]))):
            assert ref.closest_hit_is_plausible(v_, t_, p_, maxt[i]), \
                f"{name} ray {i}: {who} hit valid={v_} t={t_} prim={p_} unexplained " \
                f"(embree {ve[i], te[i], pe[i]}, bvh {vb[i], tb[i], pb[i]})"


@pytest.mark.parametrize("name", SCENES)
def test_any_hits_agree_with_bvh(name):
    rng = np.random.default_rng(8)
    pos, faces = SCENES[name](rng)
    o, d, maxt = random_rays(rng, pos)
    O, D, M = jit_rays(o, d, maxt)
    occ_e = embree.EmbreeTriangles(pos, faces).occluded(O, D, M)
    occ_b = pbr_bvh(pos, faces).occluded(Ray(O, D, M))
    dr.eval(occ_e, occ_b)
    occ_e, occ_b = occ_e.numpy(), occ_b.numpy()
    assert 0.2 < occ_e.mean() < 0.95
    agree = occ_e == occ_b
    assert agree.mean() >= AGREE, f"{name}: {agree.mean():.5f} of rays agree"
    for i in np.flatnonzero(~agree):
        ref = Reference(pos, faces, o[i], d[i])
        for who, occ in (("embree", occ_e[i]), ("bvh", occ_b[i])):
            assert ref.occluded_is_plausible(occ, maxt[i]), f"{name} ray {i}: {who} {occ}"


def combined_intersect(tris, bvh, first, o, d, maxt):
    """The scene-level recipe: triangles in Embree, other shapes in pbr's BVH, whose maxt is
    Embree's t, so that a BVH hit is always the nearer one. first: the BVH's first global id."""
    e = tris.intersect(o, d, maxt)
    rest = bvh.intersect(Ray(o, d, dr.select(e.valid, e.t, maxt)))
    take = rest.valid
    return (e.valid | take, dr.select(take, rest.t, e.t), dr.select(take, rest.u, e.u),
            dr.select(take, rest.v, e.v), dr.select(take, rest.prim + first, e.prim))


def test_triangles_in_embree_analytic_shapes_in_bvh():
    """Embree for the triangles plus pbr's BVH for spheres and disks, keeping the nearer hit,
    gives what one BVH over all of them gives (up to the rounding cases above)."""
    from pbr.shapes.disk import DiskGroup
    from pbr.shapes.sphere import SphereGroup
    rng = np.random.default_rng(11)
    pos, faces = soup(rng, 1000)
    spheres = SphereGroup(rng.uniform(-2, 2, (30, 3)), rng.uniform(0.05, 0.4, 30))
    m = np.zeros((20, 4, 4))
    for k in range(20):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        m[k, :3, :3] = q * rng.uniform(0.1, 0.5, 3)
        m[k, :3, 3], m[k, 3, 3] = rng.uniform(-2, 2, 3), 1
    disks = DiskGroup(m)
    mesh = MeshGroup(pos, faces)
    one = Accel([mesh, spheres, disks])
    o, d, maxt = random_rays(rng, pos, 50_000)
    O, D, M = jit_rays(o, d, maxt)
    got = combined_intersect(embree.EmbreeTriangles(*mesh.triangles()),
                             Accel([spheres, disks]), mesh.size, O, D, M)
    ref = one.intersect(Ray(O, D, M))
    dr.eval(got, ref.valid, ref.t, ref.u, ref.v, ref.prim)
    (vg, tg, ug, wg, pg) = (x.numpy() for x in got)
    vr, tr, ur, wr, pr = (x.numpy() for x in (ref.valid, ref.t, ref.u, ref.v, ref.prim))
    assert (vg & (pg >= mesh.size)).mean() > 0.02 and (vg & (pg < mesh.size)).mean() > 0.1
    with np.errstate(invalid="ignore"):
        same = (vg == vr) & (~vg | ((pg == pr) & (np.abs(tg - tr) <= REL * tr)
                                    & (np.abs(ug - ur) <= BARY) & (np.abs(wg - wr) <= BARY)))
    assert same.mean() >= AGREE, same.mean()
    # The rest: triangle hits that Embree and the BVH round differently (analytic hits are
    # the BVH's own on both sides).
    bad = ~same
    assert np.all((pg[bad] < mesh.size) | (pr[bad] < mesh.size))


def _analytic_groups(rng, circular=True):
    from pbr.shapes.disk import DiskGroup
    from pbr.shapes.sphere import SphereGroup
    spheres = SphereGroup(rng.uniform(-2, 2, (30, 3)), rng.uniform(0.05, 0.4, 30))
    m = np.zeros((20, 4, 4))
    for k in range(20):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        scale = np.full(3, rng.uniform(0.1, 0.5)) if circular else rng.uniform(0.1, 0.5, 3)
        m[k, :3, :3] = q * scale
        m[k, :3, 3], m[k, 3, 3] = rng.uniform(-2, 2, 3), 1
    return spheres, DiskGroup(m)


def test_spheres_and_discs_native_in_embree():
    """Spheres and circular disks go to Embree as built-in primitives (one scene with the
    triangles, no pbr BVH left to traverse), and each hit is re-solved analytically: on the
    rays where Embree and pbr's BVH pick the same primitive, t is bit for bit the BVH's."""
    rng = np.random.default_rng(12)
    pos, faces = soup(rng, 1000)
    spheres, disks = _analytic_groups(rng)
    assert spheres.native().kind == "spheres" and disks.native().kind == "discs"
    groups = [MeshGroup(pos, faces), spheres, disks]
    native, ref = Accel(groups, kind="embree"), Accel(groups, kind="bvh")
    assert native._trees == [] and len(native._native_groups) == 3
    o, d, maxt = random_rays(rng, pos, 50_000)
    O, D, M = jit_rays(o, d, maxt)
    got, want = native.intersect(Ray(O, D, M)), ref.intersect(Ray(O, D, M))
    occ_got, occ_want = native.occluded(Ray(O, D, M)), ref.occluded(Ray(O, D, M))
    dr.eval(got.valid, got.t, got.prim, want.valid, want.t, want.prim, occ_got, occ_want)
    vg, tg, pg = got.valid.numpy(), got.t.numpy(), got.prim.numpy()
    vr, tr, pr = want.valid.numpy(), want.t.numpy(), want.prim.numpy()
    first_analytic = groups[0].size
    on_analytic = vg & vr & (pg == pr) & (pg >= first_analytic)
    assert on_analytic.mean() > 0.02
    np.testing.assert_array_equal(tg[on_analytic], tr[on_analytic])
    with np.errstate(invalid="ignore"):
        same = (vg == vr) & (~vg | ((pg == pr) & (np.abs(tg - tr) <= REL * tr)))
    assert same.mean() >= AGREE, same.mean()
    assert (occ_got.numpy() == occ_want.numpy()).mean() >= AGREE


def test_elliptic_disks_stay_in_the_bvh():
    rng = np.random.default_rng(13)
    spheres, disks = _analytic_groups(rng, circular=False)
    assert disks.native() is None
    accel = Accel([spheres, disks], kind="embree")
    assert len(accel._native_groups) == 1 and len(accel._trees) == 1


def test_reference_explains_agreeing_rays():
    """The float64 plausibility checks accept the hits both agree on (they are not vacuous:
    the next test shows that they reject wrong ones)."""
    rng = np.random.default_rng(9)
    pos, faces = cornell_box()
    o, d, maxt = random_rays(rng, pos, 2000)
    (ve, te, _, _, pe), _ = closest_hits(pos, faces, o, d, maxt)
    for i in range(300):
        ref = Reference(pos, faces, o[i], d[i])
        assert ref.closest_hit_is_plausible(ve[i], te[i], pe[i], maxt[i])
        # A wrong triangle, a farther t or a miss where something is surely hit are rejected.
        if ve[i] and ref.margin[pe[i]] > 10 * EDGE_TOL:
            assert not ref.closest_hit_is_plausible(True, te[i] * 1.01 + 1e-3, pe[i], maxt[i])
            assert not ref.closest_hit_is_plausible(False, np.inf, 0, maxt[i])
            others = np.flatnonzero(~(ref.margin > -EDGE_TOL))
            if others.size:
                assert not ref.closest_hit_is_plausible(True, te[i], others[0], maxt[i])


def test_barycentrics_and_maxt_on_one_triangle():
    """p = (1 - u - v) v0 + u v1 + v v2, both faces hit, 0 < t <= maxt."""
    pos = np.array([[0, 0, 0], [2, 0, 0], [0, 1, 0]], np.float32)
    tri = embree.EmbreeTriangles(pos, np.array([[0, 1, 2]], np.uint32))
    o = jt.Array3f(jt.Float(0.5, 0.5, 0.5, 0.5, 0.5, 3.0),
                   jt.Float(0.25, 0.25, 0.25, 0.25, 0.25, 0),
                   jt.Float(1, -1, 1, 1, 0, 1))
    d = jt.Array3f(0, 0, jt.Float(-1, 1, -1, -2, -1, -1))
    maxt = jt.Float(np.inf, np.inf, 1.0, 0.4, np.inf, np.inf)
    h = tri.intersect(o, d, maxt)
    np.testing.assert_array_equal(h.valid.numpy(), [True, True, True, False, False, False])
    np.testing.assert_allclose(h.t.numpy()[:3], [1, 1, 1])
    np.testing.assert_allclose(h.u.numpy()[:3], 0.25)       # x = u * 2
    np.testing.assert_allclose(h.v.numpy()[:3], 0.25)       # y = v * 1
    np.testing.assert_array_equal(tri.occluded(o, d, maxt).numpy(), h.valid.numpy())


def test_active_mask_degenerate_and_empty():
    pos, faces = cornell_box()
    tri = embree.EmbreeTriangles(pos, faces)
    o = jt.Array3f(jt.Float(0, 0, 0, 0), 0, 0)
    d = jt.Array3f(0, 0, jt.Float(-1, -1, 1, -1))        # the third leaves through the open side
    active = jt.Bool(True, False, True, True)
    h = tri.intersect(o, d, np.inf, active)
    np.testing.assert_array_equal(h.valid.numpy(), [True, False, False, True])
    np.testing.assert_array_equal(tri.occluded(o, d, np.inf, active).numpy(), h.valid.numpy())
    # Degenerate triangles (repeated vertex, collinear) and empty geometry never hit.
    deg = np.array([[0, 0, -1], [1, 1, -1], [0, 0, -1], [2, 2, -1]], np.float32)
    for p, f in ((deg, np.array([[0, 1, 2], [0, 1, 3]], np.uint32)),
                 (np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint32))):
        t = embree.EmbreeTriangles(p, f)
        ray = (jt.Array3f(jt.Float(0.5, 0), jt.Float(0.5, 0), 0), jt.Array3f(0, 0, -1), np.inf)
        assert not t.intersect(*ray).valid.numpy().any()
        assert not t.occluded(*ray).numpy().any()


def test_bad_input():
    with pytest.raises(ValueError, match="face index"):
        embree.EmbreeTriangles(np.zeros((3, 3), np.float32), np.array([[0, 1, 3]]))
    with pytest.raises(ValueError, match="non-finite"):
        embree.EmbreeTriangles(np.full((3, 3), np.nan, np.float32), np.array([[0, 1, 2]]))
    tri = embree.EmbreeTriangles(np.eye(3, dtype=np.float32), np.array([[0, 1, 2]]))
    with pytest.raises(ValueError, match="different widths"):
        tri.intersect(jt.Array3f(jt.Float(0, 1), 0, 0), jt.Array3f(jt.Float(1, 1, 1), 0, 0), 1.0)
    with pytest.raises(ValueError, match=r"must be \(V, 3\)"):
        embree.EmbreeTriangles(np.zeros((3, 2), np.float32), np.array([[0, 1, 2]]))


def test_available_after_importing_mitsuba(monkeypatch):
    """Importing Mitsuba (which loads its own Embree 3) does not change which Embree pbr uses:
    libembree4, by its public names."""
    import mitsuba  # noqa: F401
    monkeypatch.setattr(embree, "_libs", None)
    monkeypatch.setattr(embree, "_reason", None)
    assert embree.available() == (True, "")
    assert "libembree4" in os.path.basename(embree._libs.embree.path)


def test_unchecked_versions_are_refused(monkeypatch):
    """An Embree or Dr.Jit version whose interfaces were not checked turns Embree off (pbr's
    BVH then traces), with a reason naming the version."""
    from pbr.accel import embree_abi
    monkeypatch.setattr(embree, "_libs", None)
    monkeypatch.setattr(embree, "_reason", None)
    monkeypatch.setattr(embree_abi, "EMBREE_CHECKED", {(4, 3)})
    ok, why = embree.available()
    assert not ok and "Embree 4.4" in why and "checked: 4.3" in why
    monkeypatch.setattr(embree, "_reason", None)
    monkeypatch.setattr(embree_abi, "EMBREE_CHECKED", {(4, 4)})
    monkeypatch.setattr(embree_abi, "DRJIT_CHECKED", {(9, 9)})
    ok, why = embree.available()
    assert not ok and f"Dr.Jit {dr.__version__}" in why


def test_probe_measures_the_hit_record():
    """The probe finds Embree 4.4's hit record one field longer than Dr.Jit's packet
    (instPrimID after instID[0]: instance arrays are on in the wheel's build), and the adapter's
    frame has room for it; a layout that differs from Dr.Jit's is refused."""
    from pbr.accel import embree_abi
    libs = embree._require()
    for w in embree_abi.WIDTHS:
        layout = embree_abi.probe_layout(libs.embree, libs.device, w)
        assert layout.hit_extra_fields == 1
    # Embree 4's entry points called as if they were Embree 3's (context where the packet
    # goes) read the wrong memory: the probe must notice. Pointing "intersect" at rtcOccluded
    # is a safe stand-in that writes tfar only.
    wrong = type("Swapped", (), {"rtc": libs.embree.rtc, "error": libs.embree.error,
                                 "intersect": libs.embree.occluded,
                                 "occluded": libs.embree.occluded})()
    with pytest.raises(OSError, match="not laid out"):
        embree_abi.probe_layout(wrong, libs.device, 16)


def test_no_mangled_mitsuba_symbols_in_pbr():
    root = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "pbr")
    for folder, _, files in os.walk(root):
        for name in files:
            if name.endswith(".py"):
                with open(os.path.join(folder, name), encoding="utf-8") as f:
                    assert "_ZN7mitsuba" not in f.read(), name


@pytest.mark.slow
def test_render_loads_no_mitsuba_library(tmp_path):
    """After ``pbr render`` of the Cornell box (Embree tracing), no shared library of the
    mitsuba wheel is mapped into the process."""
    import subprocess
    import sys
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    code = (
        "import sys, pbr.cli\n"
        "assert pbr.cli.main(sys.argv[1:]) in (0, None)\n"
        "from pbr.accel import embree\n"
        "assert embree.live_scenes() >= 0 and embree._libs is not None\n"
        "print(''.join(l for l in open('/proc/self/maps') if '.so' in l))\n")
    out = subprocess.run(
        [sys.executable, "-c", code, "render", os.path.join(here, "reference_scenes", "cbox",
                                                            "scene.xml"),
         "-o", str(tmp_path / "cbox.exr"), "--spp", "4", "-q",
         "--accel", "embree"],
        capture_output=True, text=True, cwd=here, timeout=300)
    assert out.returncode == 0, out.stderr
    libs = [line.split()[-1] for line in out.stdout.splitlines() if line.strip()]
    assert any("libembree4" in lib for lib in libs)
    assert not [lib for lib in libs if os.sep + "mitsuba" + os.sep in lib]


def test_adapter_compiled_by_drjits_libllvm():
    """Loading a scene with Embree imports no llvmlite and maps exactly one libLLVM: the
    adapter is compiled by the copy Dr.Jit loaded (pbr.accel.llvm_c, RTLD_NOLOAD)."""
    import subprocess
    import sys
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    code = (
        "import sys, pbr\n"
        "from pbr.accel import embree\n"
        "scene = pbr.load_file('benchmarks/scenes/cbox.xml', accel='embree')\n"
        "assert embree._libs is not None and embree._libs.adapter.scene_freed\n"
        "assert 'llvmlite' not in sys.modules, 'llvmlite imported'\n"
        "print('\\n'.join(sorted({l.split()[-1] for l in open('/proc/self/maps')\n"
        "                          if 'LLVM' in l or 'llvmlite' in l})))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=here, timeout=300)
    assert out.returncode == 0, out.stderr
    libs = [line for line in out.stdout.splitlines() if line.strip()]
    assert len(libs) == 1 and "libLLVM" in os.path.basename(libs[0]), libs


def test_llvm_errors_are_surfaced():
    """A parse error and a verifier error come back as OSError with LLVM's message."""
    from pbr.accel import llvm_c
    with pytest.raises(OSError, match="could not parse.*expected"):
        llvm_c.compile_ir("define void @f( {", name="broken")
    undominated = ("define i32 @f(i1 %c) {\nentry:\n  br i1 %c, label %a, label %b\n"
                   "a:\n  %x = add i32 1, 2\n  br label %b\nb:\n  ret i32 %x\n}\n")
    with pytest.raises(OSError, match="rejected.*does not dominate"):
        llvm_c.compile_ir(undominated, name="undominated")
    engine = llvm_c.compile_ir("@g = global i32 7\ndefine i32 @f() {\n  ret i32 42\n}\n")
    import ctypes
    assert ctypes.CFUNCTYPE(ctypes.c_int32)(engine.function("f"))() == 42
    assert ctypes.c_int32.from_address(engine.global_value("g")).value == 7
    with pytest.raises(OSError, match="no symbol"):
        engine.function("missing")


def test_llvm_refuses_other_architectures(monkeypatch):
    from pbr.accel import llvm_c
    monkeypatch.setattr(llvm_c.platform, "machine", lambda: "aarch64")
    with pytest.raises(OSError, match="x86-64 only.*aarch64"):
        llvm_c.compile_ir("define void @f() {\n  ret void\n}\n")


def test_unavailable_on_cuda(monkeypatch):
    monkeypatch.setattr(jt, "backend", "cuda")
    ok, why = embree.available()
    assert not ok and "CPU" in why


# ---------------------------------------------------------------------------------------------
# Kernels and lifetime


def _bounce_inputs(n=20_000):
    rng = np.random.default_rng(3)
    o = rng.uniform(-0.9, 0.9, (n, 3)).astype(np.float32)
    d = rng.normal(size=(n, 3)).astype(np.float32)
    return o, d


def _mirror(d, prim, pos_jt, faces_jt):
    """Reflection of d at the hit triangle's plane (geometry only: a deterministic bounce)."""
    idx = [dr.gather(jt.UInt32, faces_jt, 3 * prim + k) for k in range(3)]
    v = [dr.gather(jt.Array3f, pos_jt, i) for i in idx]
    n = dr.normalize(dr.cross(v[1] - v[0], v[2] - v[0]))
    return d - 2 * dr.dot(d, n) * n


def _bounces_eager(tri, o, d, pos_jt, faces_jt, depth):
    """Reference: one evaluated query per bounce."""
    o, d = jt.Array3f(*o.T), jt.Array3f(*d.T)
    active = dr.full(jt.Bool, True, dr.width(o))
    length = dr.zeros(jt.Float, dr.width(o))
    shadowed = dr.zeros(jt.UInt32, dr.width(o))
    for _ in range(depth):
        h = tri.intersect(o, d, np.inf, active)
        active &= h.valid
        p = dr.fma(d, h.t, o)
        length += dr.select(active, h.t, 0)
        shadowed += dr.select(active & tri.occluded(p, jt.Array3f(0.1, 1, 0.2), 0.5, active), 1, 0)
        d = dr.select(active, _mirror(d, h.prim, pos_jt, faces_jt), d)
        o = dr.select(active, p + 1e-4 * d, o)
        dr.eval(o, d, active, length, shadowed)
    return length, shadowed


def test_bounce_loop_is_one_kernel():
    """dr.while_loop with a closest-hit and a shadow query per bounce: one kernel, and the
    same result as evaluating every bounce on its own."""
    pos, faces = cornell_box()
    tri = embree.EmbreeTriangles(pos, faces)
    pos_jt, faces_jt = jt.Array3f(*pos.T), jt.UInt32(faces.ravel())
    o_np, d_np = _bounce_inputs()
    o, d = jt.Array3f(*o_np.T), jt.Array3f(*d_np.T)
    n = dr.width(o)
    dr.eval(o, d, pos_jt, faces_jt)
    dr.sync_thread()

    def cond(o, d, depth, length, shadowed, active):
        return active & (depth < 4)

    def body(o, d, depth, length, shadowed, active):
        h = tri.intersect(o, d, np.inf, active)
        active = active & h.valid
        p = dr.fma(d, h.t, o)
        length = length + dr.select(active, h.t, 0)
        occ = tri.occluded(p, jt.Array3f(0.1, 1, 0.2), 0.5, active)
        shadowed = shadowed + dr.select(active & occ, 1, 0)
        d = dr.select(active, _mirror(d, h.prim, pos_jt, faces_jt), d)
        o = dr.select(active, p + 1e-4 * d, o)
        return o, d, depth + 1, length, shadowed, active

    with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
        dr.kernel_history_clear()
        state = dr.while_loop((o, d, dr.zeros(jt.UInt32, n), dr.zeros(jt.Float, n),
                               dr.zeros(jt.UInt32, n), dr.full(jt.Bool, True, n)), cond, body)
        length, shadowed = state[3], state[4]
        dr.eval(length, shadowed)
        dr.sync_thread()
        kernels = [k for k in dr.kernel_history() if k["type"] == dr.KernelType.JIT]
    assert len(kernels) == 1, [k.get("ir", "")[:200] for k in kernels]
    ref_length, ref_shadowed = _bounces_eager(tri, o_np, d_np, pos_jt, faces_jt, 4)
    np.testing.assert_allclose(length.numpy(), ref_length.numpy(), rtol=1e-5)
    np.testing.assert_array_equal(shadowed.numpy(), ref_shadowed.numpy())
    assert shadowed.numpy().max() > 0 and (length.numpy() > 0).mean() > 0.5


@dr.syntax
def _syntax_loop(tri, o, d):
    depth = jt.UInt32(0)
    hits = dr.zeros(jt.UInt32, dr.width(o))
    active = dr.full(jt.Bool, True, dr.width(o))
    while active & (depth < 3):
        h = tri.intersect(o, d, np.inf, active)
        active &= h.valid
        hits += dr.select(active, 1, 0)
        o = dr.fma(d, h.t * 0.5, o)       # halfway to the hit: the next query hits it again
        depth += 1
    return hits


def test_syntax_loop_is_one_kernel():
    pos, faces = cornell_box()
    tri = embree.EmbreeTriangles(pos, faces)
    o_np, d_np = _bounce_inputs(5000)
    o, d = jt.Array3f(*o_np.T), jt.Array3f(*d_np.T)
    dr.eval(o, d)
    dr.sync_thread()
    with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
        dr.kernel_history_clear()
        hits = _syntax_loop(tri, o, d)
        dr.eval(hits)
        dr.sync_thread()
        kernels = [k for k in dr.kernel_history() if k["type"] == dr.KernelType.JIT]
    assert len(kernels) == 1
    first = tri.intersect(o, d, np.inf).valid.numpy()
    np.testing.assert_array_equal(hits.numpy(), np.where(first, 3, 0))


_KEEP_ALIVE = []


@pytest.mark.slow
def test_scene_outlives_queued_and_traced_work():
    """A query traced (not evaluated) before the accelerator is dropped still runs against
    its scene; the scene's release is queued only once nothing refers to it."""
    rng = np.random.default_rng(4)
    pos, faces = height_field(rng, 64)
    o, d, maxt = random_rays(rng, pos, 50_000)
    O, D, M = jit_rays(o, d, maxt)
    dr.eval(O, D, M)
    tri = embree.EmbreeTriangles(pos, faces)
    expected = tri.intersect(O, D, M)
    dr.eval(expected)
    expected = [x.numpy() for x in expected]
    del tri
    gc.collect()
    dr.sync_thread()
    live = embree.live_scenes()

    tri = embree.EmbreeTriangles(pos, faces)
    assert embree.live_scenes() == live + 1
    pending = tri.intersect(O, D, M)            # traced, not evaluated
    queued = tri.occluded(O, D, M)
    dr.schedule(queued)
    dr.eval()                                   # queued, maybe running
    del tri
    gc.collect()
    dr.sync_thread()
    assert embree.live_scenes() == live + 1     # `pending` still refers to the scene
    got = [x.numpy() for x in pending]          # evaluated now, after `tri` is gone
    del pending, queued
    gc.collect()
    dr.sync_thread()
    assert embree.live_scenes() == live
    for a, b in zip(got, expected):
        np.testing.assert_array_equal(a, b)


def test_arrays_a_scene_reads_outlive_it_and_no_longer(monkeypatch):
    """The geometry Embree reads in place lives as long as the scene: a query traced before
    the scene is dropped, evaluated after memory of the geometry's size was reused, gives
    the scene's hits; once that query is gone, the geometry's memory is freed too."""
    import weakref
    holders = []

    class Watched(embree._Holder):
        def __init__(self, buffers):
            super().__init__(buffers)
            holders.append(weakref.ref(self))

    rng = np.random.default_rng(6)
    pos, faces = height_field(rng, 128)               # 16641 vertices, 32768 faces: 580 KiB
    O, D, M = jit_rays(*random_rays(rng, pos, 20_000))
    dr.eval(O, D, M)
    expected = [x.numpy() for x in embree.EmbreeTriangles(pos, faces).intersect(O, D, M)]
    monkeypatch.setattr(embree, "_Holder", Watched)
    tri = embree.EmbreeTriangles(pos, faces)
    assert len(holders) == 1 and sum(w.nbytes for w in holders[0]().buffers) > 500_000
    pending = tri.intersect(O, D, M)                  # traced, not evaluated
    del tri
    gc.collect()
    garbage = [np.full(150_000, np.nan, np.float32) for _ in range(8)]   # would take freed memory
    assert holders[0]() is not None                   # a query may still read them
    got = [x.numpy().copy() for x in pending]        # copies: a view would hold the array
    for a, b in zip(got, expected):
        np.testing.assert_array_equal(a, b)
    del garbage, pending
    gc.collect()
    dr.sync_thread()
    assert holders[0]() is None                       # freed behind the scene's release


def test_symbols_resolve():
    """Every Embree function that the binding uses is exported by libembree4 under its C name,
    and the adapter has entry points for every packet width."""
    from pbr.accel import embree_abi
    assert embree.vector_width() in embree_abi.WIDTHS
    libs = embree._require()
    assert libs.embree.release_scene and libs.adapter.scene_freed
    for w in embree_abi.WIDTHS:
        assert libs.embree.intersect[w] and libs.embree.occluded[w]
        assert libs.adapter.intersect[w] and libs.adapter.occluded[w]


def test_every_packet_width():
    """rtcIntersect4/8/16 and rtcOccluded4/8/16 give the same hits (Dr.Jit's LLVM target set
    to each width in turn, then restored)."""
    import ctypes
    core = ctypes.CDLL(os.path.join(os.path.dirname(dr.__file__), "libdrjit-core.so"))
    set_target = core._Z19jit_llvm_set_targetPKcS0_j
    set_target.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_uint32]
    cpu, features = core._Z19jit_llvm_target_cpuv, core._Z24jit_llvm_target_featuresv
    cpu.restype = features.restype = ctypes.c_char_p
    target = (cpu(), features(), embree.vector_width())
    rng = np.random.default_rng(5)
    pos, faces = height_field(rng, 32)
    tri = embree.EmbreeTriangles(pos, faces)
    rays = jit_rays(*random_rays(rng, pos, 10_007))       # not a multiple of any width
    results = {}
    try:
        for width in (4, 8, 16):
            set_target(target[0], target[1], width)
            assert embree.vector_width() == width
            h = tri.intersect(*rays)
            results[width] = [x.numpy() for x in h] + [tri.occluded(*rays).numpy()]
    finally:
        set_target(*target)
    assert results[16][0].mean() > 0.1
    for width in (4, 8):
        for a, b in zip(results[width], results[16]):
            np.testing.assert_array_equal(a, b)


def test_coherent_packets_give_the_same_hits():
    """Camera rays flagged coherent (Embree traverses each packet together) hit exactly what
    the same rays traced one by one hit, closest and any hit, in a grid of camera rays and in
    random rays (mixed packets: the flag is set only where all of a packet's lanes have it)."""
    rng = np.random.default_rng(11)
    pos, faces = height_field(rng, 32)
    tri = embree.EmbreeTriangles(pos, faces)
    # A pinhole camera's rays over the height field: neighbouring lanes, neighbouring pixels.
    y, x = np.mgrid[0:96, 0:128]
    d = np.stack([(x - 64) / 64.0, (y - 48) / 64.0 - 1.5, np.ones_like(x, float)], -1)
    o = np.broadcast_to(np.array([0.0, 3.0, -3.0]), d.shape)
    cam = (o.reshape(-1, 3), d.reshape(-1, 3), np.full(d.shape[0] * d.shape[1], np.inf))
    for o_, d_, m_ in (cam, random_rays(rng, pos, 10_007)):
        rays = jit_rays(o_, d_, m_)
        flag = jt.Bool(rng.random(len(m_)) < 0.5)
        runs = [(tri.intersect(*rays, coherent=c), tri.occluded(*rays, coherent=c))
                for c in (False, True, flag)]
        (h0, s0), *others = [([x.numpy() for x in h], s.numpy()) for h, s in runs]
        assert h0[0].mean() > 0.1
        for h, s in others:
            for a, b in zip(h, h0):
                np.testing.assert_array_equal(a, b)
            np.testing.assert_array_equal(s, s0)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_stress_build_and_drop_scenes(seed):
    """1500 scenes built and dropped while kernels that trace them are still queued, gc at
    random points, in a child process (a crash fails this test with the child's stack); at the
    end every scene has been released."""
    import subprocess
    import sys
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "embree_stress.py")
    out = subprocess.run([sys.executable, script, "1500", str(seed)], capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, f"exit {out.returncode}\n{out.stderr[-4000:]}"
    result = dict(line.split() for line in out.stdout.splitlines())
    assert int(result["hits"]) > 0
    assert result["live"] == "0"


@pytest.mark.slow
def test_scene_count_returns_to_zero():
    """In this process too: scenes dropped (and their queued work run) are all released."""
    rng = np.random.default_rng(9)
    pos, faces = height_field(rng, 16)
    gc.collect()
    dr.sync_thread()
    before = embree.live_scenes()
    scenes = [embree.EmbreeTriangles(pos, faces) for _ in range(20)]
    assert embree.live_scenes() == before + 20
    hits = [s.intersect(*jit_rays(*random_rays(rng, pos, 100))).t for s in scenes]
    del scenes
    gc.collect()
    dr.sync_thread()
    assert embree.live_scenes() == before + 20      # the traced queries hold them
    dr.eval(hits)
    del hits
    gc.collect()
    dr.sync_thread()
    assert embree.live_scenes() == before


def test_bspline_curves_native_in_embree(tmp_path):
    """B-spline curves go to Embree as round B-splines; each hit, refined by the group's Newton
    test from Embree's (t, u), agrees with pbr's own BVH and test on 20000 rays (a tenth from
    inside the tubes, whose back walls Embree reports and pbr passes): hit or miss on >= 99.9 %,
    and on common hits the same segment, t within 1e-4 relative and u within 1e-3."""
    import pbr
    from test_curves import bspline_sets, rays, write_curves
    curves = bspline_sets(np.random.default_rng(7))["strands"] + bspline_sets(np.random.default_rng(7))["wave"]
    scene = pbr.load_dict({"type": "scene", "c": {"type": "bsplinecurve",
                                                    "filename": write_curves(tmp_path / "c.txt", curves)}})
    shape = scene.shapes[0]
    group = shape.group.of([shape])
    assert group.native().kind == "bspline_curves"
    native, ref = Accel([group], kind="embree"), Accel([group], kind="bvh")
    assert native._trees == [] and len(native._native_groups) == 1
    o, d = rays(np.random.default_rng(11), *shape.bbox(), 20000, inside_from=shape.points)
    O, D, M = jit_rays(o, d, np.full(len(o), 1e30, np.float32))
    got, want = native.intersect(Ray(O, D, M)), ref.intersect(Ray(O, D, M))
    occ_got, occ_want = native.occluded(Ray(O, D, M)), ref.occluded(Ray(O, D, M))
    dr.eval(got.valid, got.t, got.prim, got.u, want.valid, want.t, want.prim, want.u, occ_got, occ_want)
    vg, vr = got.valid.numpy(), want.valid.numpy()
    both = vg & vr
    assert both.mean() > 0.1 and (vg == vr).mean() >= 0.999
    assert (vg[:2000] == vr[:2000]).mean() >= 0.999      # from inside: back walls passed
    tg, tr = got.t.numpy()[both], want.t.numpy()[both]
    assert np.all(np.abs(tg - tr) <= 1e-4 * np.maximum(1.0, tr))
    np.testing.assert_array_equal(got.prim.numpy()[both] // 4, want.prim.numpy()[both] // 4)
    assert np.all(np.abs(got.u.numpy()[both] - want.u.numpy()[both]) <= 1e-3)
    assert (occ_got.numpy() == occ_want.numpy()).mean() >= 0.999


def _linear_curves(group):
    """The Embree round linear curves of a LinearCurveGroup's shapes."""
    from pbr.shapes.base import NativeGeometry
    points, first, offset = [], [], 0
    for sh in group.shapes:
        points.append(np.concatenate([sh.points, sh.radius[:, None]], axis=1))
        first.append(sh.segments + offset)
        offset += len(sh.points)
    return NativeGeometry("linear_curves", (np.concatenate(points), np.concatenate(first)))


def test_embree_linear_curves_from_outside_and_inside(tmp_path):
    """Embree's round linear curves against pbr's test (Mitsuba's: Embree 3.13 with back faces
    culled) on 20000 rays: from outside the tubes the same hits (segment, t within 1e-5
    relative); from inside (a tenth, from control points), Embree 4.4 misses some front faces
    of a joint's next segment that Mitsuba hits, which is why linear curves stay in pbr's BVH
    (LinearCurveGroup has no ``native``)."""
    import pbr
    from pbr.accel.embree import EmbreeScene
    from test_curves import linear_sets, rays, write_curves
    curves = linear_sets(np.random.default_rng(7))["strands"]
    scene = pbr.load_dict({"type": "scene", "c": {"type": "linearcurve",
                                                    "filename": write_curves(tmp_path / "c.txt", curves)}})
    shape = scene.shapes[0]
    group = shape.group.of([shape])
    assert group.native() is None
    o, d = rays(np.random.default_rng(11), *shape.bbox(), 20000, inside_from=shape.points)
    O, D, M = jit_rays(o, d, np.full(len(o), 1e30, np.float32))
    got = EmbreeScene([_linear_curves(group)]).intersect(O, D, M)
    want = Accel([group], kind="bvh").intersect(Ray(O, D, M))
    dr.eval(got.valid, got.t, got.prim, want.valid, want.t, want.prim)
    vg, vr = got.valid.numpy()[2000:], want.valid.numpy()[2000:]
    both = vg & vr
    assert both.mean() > 0.1 and (vg == vr).mean() >= 0.999
    tg, tr = got.t.numpy()[2000:][both], want.t.numpy()[2000:][both]
    assert np.all(np.abs(tg - tr) <= 1e-5 * np.maximum(1.0, tr))
    assert (got.prim.numpy()[2000:][both] == want.prim.numpy()[2000:][both]).mean() >= 0.999
    inside = want.valid.numpy()[:2000] & (~got.valid.numpy()[:2000] | (got.t.numpy()[:2000] > want.t.numpy()[:2000] * (1 + 1e-4)))
    assert inside.sum() > 0      # Embree's first hit lies beyond pbr's (or there is none)
