"""Groups of a few closed-form primitives tested one by one (pbr.accel.unrolled) against the
same groups in pbr's BVH and in Embree: the same ray tests, so the same hits bit for bit."""
import numpy as np
import pytest

import drjit as dr
from pbr import jit as jt
from pbr.accel import Accel, embree, unrolled
from pbr.accel.unrolled import UnrolledGroup
from pbr.ray import Ray
from pbr.shapes.cylinder import CylinderGroup
from pbr.shapes.disk import DiskGroup
from pbr.shapes.mesh import MeshGroup
from pbr.shapes.sphere import SphereGroup


def _groups(rng, n_spheres=5):
    """A few triangles, spheres and circular disks around the origin."""
    tris = (rng.uniform(-2, 2, (6, 1, 3)) + rng.normal(size=(6, 3, 3)) * 0.8).astype(np.float32)
    mesh = MeshGroup(tris.reshape(-1, 3), np.arange(18, dtype=np.uint32).reshape(-1, 3))
    spheres = SphereGroup(rng.uniform(-2, 2, (n_spheres, 3)), rng.uniform(0.1, 0.9, n_spheres))
    m = np.zeros((4, 4, 4))
    for k in range(4):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        m[k, :3, :3], m[k, :3, 3], m[k, 3, 3] = q * rng.uniform(0.3, 0.8), rng.uniform(-2, 2, 3), 1
    return [mesh, spheres, DiskGroup(m)]


def _rays(rng, n=40_000):
    """Rays from a box around the primitives towards them, half with a finite maxt (t in
    units of d: 1 at the aimed point)."""
    o = rng.uniform(-4, 4, (n, 3))
    d = (rng.uniform(-2, 2, (n, 3)) - o).astype(np.float32)
    o = o.astype(np.float32)
    maxt = np.where(rng.uniform(size=n) < 0.5, np.inf, rng.uniform(0.2, 1.5, n)).astype(np.float32)
    return Ray(jt.Array3f(*o.T.copy()), jt.Array3f(*d.T.copy()), jt.Float(maxt))


def _results(accel, ray):
    h, occ = accel.intersect(ray), accel.occluded(ray)
    out = (h.valid, h.t, h.prim, h.u, h.v, occ)
    dr.eval(*out)
    return [x.numpy() for x in out]


def _in_trees(monkeypatch, groups, kind):
    monkeypatch.setattr("pbr.accel.MAX_PRIMITIVES", 0)
    return Accel(groups, kind=kind)


def test_one_by_one_equals_the_bvh(monkeypatch):
    rng = np.random.default_rng(3)
    groups = _groups(rng)
    few = Accel(groups, kind="bvh")
    assert [type(t) for t in few._trees] == [UnrolledGroup] * 3
    trees = _in_trees(monkeypatch, groups, "bvh")
    assert not any(isinstance(t, UnrolledGroup) for t in trees._trees)
    ray = _rays(rng)
    got, want = _results(few, ray), _results(trees, ray)
    assert got[0].mean() > 0.2
    np.testing.assert_array_equal(got[5], got[0])     # shadow rays: hit where closest hits are
    hit = got[0]
    for k in (1, 2):      # hit groups: prim >= 6 spheres, >= 11 disks
        assert (hit & (got[2] >= groups[0].size + (k - 1) * groups[1].size)).mean() > 0.01
    for a, b in zip(got, want):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(few.bbox_min, trees.bbox_min)
    np.testing.assert_array_equal(few.bbox_max, trees.bbox_max)


@pytest.mark.skipif(not embree.available()[0], reason="Embree unavailable")
def test_one_by_one_after_embree_triangles(monkeypatch):
    """With Embree, the few spheres and disks are tested one by one after Embree's triangles;
    the hits are those of the spheres and disks in pbr's BVH after Embree's triangles."""
    rng = np.random.default_rng(4)
    groups = _groups(rng)
    few = Accel(groups, kind="embree")
    assert len(few._native_groups) == 1 and [type(t) for t in few._trees] == [UnrolledGroup] * 2
    monkeypatch.setattr(Accel, "_native", lambda self, g: g.native() if g is groups[0] else None)
    trees = _in_trees(monkeypatch, groups, "embree")
    assert len(trees._native_groups) == 1 and len(trees._trees) == 2
    ray = _rays(rng)
    for a, b in zip(_results(few, ray), _results(trees, ray)):
        np.testing.assert_array_equal(a, b)


def test_which_groups_are_tested_one_by_one():
    rng = np.random.default_rng(5)
    n = unrolled.MAX_PRIMITIVES
    many = SphereGroup(rng.uniform(-2, 2, (n + 1, 3)), np.full(n + 1, 0.1))
    cylinders = CylinderGroup(np.tile(np.eye(4), (2, 1, 1)), [0.5, 0.5], [1.0, 1.0])
    assert not CylinderGroup.closed_form and SphereGroup.closed_form
    accel = Accel([many, cylinders] + _groups(rng, n), kind="bvh")
    kinds = [type(t).__name__ for t in accel._trees]
    assert kinds == ["_GroupTree", "_GroupTree", "UnrolledGroup", "UnrolledGroup", "UnrolledGroup"]


def test_unhittable_primitives_are_left_out():
    """Degenerate triangles only: no group left to test, and empty bounds."""
    pos = np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2]], np.float32)
    accel = Accel([MeshGroup(pos, np.array([[0, 1, 2]], np.uint32))], kind="bvh")
    assert accel._trees == [] and np.all(accel.bbox_min == np.inf)
    h = accel.intersect(Ray(jt.Array3f(0.5, 0.5, -1), jt.Array3f(0, 0, 1), jt.Float(dr.inf)))
    assert not h.valid.numpy().any()


def test_hits_at_maxt_do_not_count():
    """t < maxt, as in the BVH: a sphere hit at exactly t = 4 is no hit for maxt = 4."""
    accel = Accel([SphereGroup([[0.0, 0.0, 5.0], [0.0, 0.0, 9.0]], [1.0, 1.0])], kind="bvh")
    assert [type(t) for t in accel._trees] == [UnrolledGroup]
    maxt = np.array([4.0, np.nextafter(np.float32(4), np.float32(5)), np.inf], np.float32)
    ray = Ray(jt.Array3f(0, 0, 0), jt.Array3f(0, 0, 1), jt.Float(maxt))
    h, occ = accel.intersect(ray), accel.occluded(ray)
    np.testing.assert_array_equal(h.valid.numpy(), [False, True, True])
    np.testing.assert_array_equal(occ.numpy(), [False, True, True])
    np.testing.assert_array_equal(h.t.numpy()[1:], [4.0, 4.0])
    np.testing.assert_array_equal(h.prim.numpy()[1:], [0, 0])
