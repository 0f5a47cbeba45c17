"""Ray queries against all of a scene's primitives: triangles, spheres and disks.

Each primitive kind gets its own BVH (built on the CPU, ``bvh.py``; binary by default,
or collapsed to 4-wide) and its data packed in the tree's leaf order; queries
traverse the trees of the kinds present (``traverse.py``) and keep the nearest hit.
Primitive indices are global: triangles [0, F), then spheres [F, F + S), then disks
[F + S, F + S + D).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt
from ..ray import Ray
from . import bvh
from .primitives import ray_disk, ray_sphere, ray_triangle, xyz
from .traverse import DeviceBVH, DeviceBVH4, TraversalRay

#: Children per BVH node when Accel is not given a width: 2 (the binary tree) or 4
#: (bvh.collapse of it). 2 because the full render of the 1 M-triangle scene measured slower
#: with 4 (median 7.3 vs 4.9 CPU-s, 4 runs each), although random-ray queries there were about
#: 35 % faster; the cbox was a tie. A module setting so that benchmarks can switch scenes' trees.
DEFAULT_WIDTH = 2

__all__ = ["Accel", "PreliminaryHit"]


@dataclass
class PreliminaryHit:
    """Closest hit along a ray, before the surface interaction is computed."""
    t: object       # jt.Float, inf where no hit
    prim: object    # jt.UInt32, global primitive index (0 where no hit)
    u: object       # jt.Float, triangle barycentrics: p = (1 - u - v) v0 + u v1 + v v2
    v: object       # jt.Float, (0 for spheres and disks)
    valid: object   # jt.Bool


class _PrimitiveSet:
    """One primitive kind: its BVH, per-slot global indices and the Dr.Jit intersection test."""

    def __init__(self, ids: np.ndarray, lo: np.ndarray, hi: np.ndarray, data: np.ndarray,
                 max_leaf: int, width: int):
        """ids, lo, hi, data: per primitive global index, box, and packed Array4f rows (k, 4)."""
        tree = bvh.build(lo, hi, max_leaf=max_leaf)
        self.size = ids.size
        self.tree = DeviceBVH4(bvh.collapse(tree)) if width == 4 else DeviceBVH(tree)
        self.ids = jt.UInt32(ids[tree.order].astype(np.uint32))
        self.data = jt.Float(np.ascontiguousarray(data[tree.order], np.float32).ravel())
        self.rows = data.shape[1]
        self.lo, self.hi = tree.lo, tree.hi

    def row(self, slot, k, active):
        return dr.gather(jt.Array4f, self.data, self.rows * slot + k, active)

    def hit(self, slot, o, d, active):
        """(hit, t, u, v) for the primitive in leaf slot ``slot``."""
        raise NotImplementedError


class _Triangles(_PrimitiveSet):
    """Rows: (v0, 0), (e1 = v1 - v0, 0), (e2 = v2 - v0, 0)."""

    def __init__(self, tris: np.ndarray, max_leaf: int, width: int):
        v = tris.astype(np.float32)
        e1, e2 = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
        # Zero-area triangles (e1 x e2 = 0, in float64) are left out: they can never be hit.
        keep = np.flatnonzero(np.any(np.cross(e1.astype(np.float64), e2.astype(np.float64)) != 0,
                                     axis=1))
        data = np.zeros((keep.size, 3, 4), np.float32)
        data[:, 0, :3], data[:, 1, :3], data[:, 2, :3] = v[keep, 0], e1[keep], e2[keep]
        super().__init__(keep, v[keep].min(axis=1), v[keep].max(axis=1), data, max_leaf, width)

    def hit(self, slot, o, d, active):
        v0, e1, e2 = (xyz(self.row(slot, k, active)) for k in range(3))
        return ray_triangle(o, d, v0, e1, e2)


class _Spheres(_PrimitiveSet):
    """Rows: (center, radius)."""

    def __init__(self, centers: np.ndarray, radii: np.ndarray, first_id: int, max_leaf: int,
                 width: int):
        c = centers.astype(np.float64)
        r = radii.astype(np.float64)[:, None]
        data = np.concatenate([c, r], axis=1).astype(np.float32)[:, None, :]
        super().__init__(first_id + np.arange(c.shape[0]), *_outward(c - r, c + r), data,
                         max_leaf, width)

    def hit(self, slot, o, d, active):
        s = self.row(slot, 0, active)
        hit, t = ray_sphere(o, d, xyz(s), s.w)
        return hit, t, 0.0, 0.0


class _Disks(_PrimitiveSet):
    """Rows: the top three rows of the world-to-local matrix."""

    def __init__(self, to_world: np.ndarray, first_id: int, max_leaf: int, width: int):
        m = to_world.astype(np.float64)
        to_local = np.linalg.inv(m)
        # The ellipse center + cos(a) X + sin(a) Y spans center_i +- sqrt(X_i^2 + Y_i^2).
        center = m[:, :3, 3]
        half = np.sqrt(m[:, :3, 0] ** 2 + m[:, :3, 1] ** 2)
        # Padding for the float32 world-to-local matrix that the test actually uses.
        half += 1e-6 * (np.abs(center).max(axis=1, keepdims=True) + half)
        super().__init__(first_id + np.arange(m.shape[0]), *_outward(center - half, center + half),
                         to_local[:, :3, :].astype(np.float32), max_leaf, width)

    def hit(self, slot, o, d, active):
        hit, t = ray_disk(o, d, *(self.row(slot, k, active) for k in range(3)))
        return hit, t, 0.0, 0.0


def _outward(lo, hi):
    """float64 box bounds rounded outwards to float32."""
    lo32, hi32 = lo.astype(np.float32), hi.astype(np.float32)
    lo32 = np.where(lo32 > lo, np.nextafter(lo32, np.float32(-np.inf)), lo32)
    hi32 = np.where(hi32 < hi, np.nextafter(hi32, np.float32(np.inf)), hi32)
    return lo32, hi32


class Accel:
    """Closest-hit and any-hit queries against a scene's triangles, spheres and disks."""

    def __init__(self, triangles: np.ndarray | None,
                 spheres: tuple[np.ndarray, np.ndarray] | None,
                 disks: np.ndarray | None, max_leaf: int = 8, width: int | None = None):
        """triangles: (F, 3, 3) world-space vertices; spheres: centers (S, 3) and radii (S,);
        disks: (D, 4, 4) to_world matrices of the unit disk (z = 0, radius 1); width: children
        per BVH node, 2 or 4 (DEFAULT_WIDTH if None)."""
        start = time.perf_counter()
        width = DEFAULT_WIDTH if width is None else width
        if width not in (2, 4):
            raise ValueError(f"Accel: BVH width must be 2 or 4, got {width}")
        tris = _check_triangles(triangles)
        centers, radii = _check_spheres(spheres)
        to_world = _check_disks(disks)
        self.n_triangles, self.n_spheres, self.n_disks = len(tris), len(radii), len(to_world)

        self._sets: list[_PrimitiveSet] = []
        if self.n_triangles:
            self._sets.append(_Triangles(tris, max_leaf, width))
        if self.n_spheres:
            self._sets.append(_Spheres(centers, radii, self.n_triangles, max_leaf, width))
        if self.n_disks:
            self._sets.append(_Disks(to_world, self.n_triangles + self.n_spheres, max_leaf,
                                     width))
        self._sets = [s for s in self._sets if s.size]    # e.g. only degenerate triangles
        dr.eval([(s.tree.nodes, s.ids, s.data) for s in self._sets])

        #: Bounds of all primitives, float32 (3,) min and max; +inf / -inf when empty.
        self.bbox_min = np.min([s.lo for s in self._sets], axis=0) if self._sets \
            else np.full(3, np.inf, np.float32)
        self.bbox_max = np.max([s.hi for s in self._sets], axis=0) if self._sets \
            else np.full(3, -np.inf, np.float32)
        self.build_seconds = time.perf_counter() - start

    def intersect(self, ray: Ray, active=True) -> PreliminaryHit:
        """Nearest hit with 0 < t < ray.maxt."""
        active, query, maxt = self._query(ray, active)
        n = dr.width(active)
        t, prim = maxt, dr.zeros(jt.UInt32, n)
        u, v, valid = dr.zeros(jt.Float, n), dr.zeros(jt.Float, n), dr.zeros(jt.Bool, n)
        for s in self._sets:
            found, t_s, slot, u_s, v_s = s.tree.closest_hit(query, t, active, s.hit)
            t = dr.select(found, t_s, t)
            prim = dr.select(found, dr.gather(jt.UInt32, s.ids, slot, found), prim)
            u, v, valid = dr.select(found, u_s, u), dr.select(found, v_s, v), valid | found
        return PreliminaryHit(dr.select(valid, t, dr.inf), prim, u, v, valid)

    def occluded(self, ray: Ray, active=True):
        """Whether anything is hit with 0 < t < ray.maxt (jt.Bool)."""
        active, query, maxt = self._query(ray, active)
        hit = dr.zeros(jt.Bool, dr.width(active))
        for s in self._sets:
            hit |= s.tree.any_hit(query, maxt, active & ~hit, s.hit)
        return hit

    def _query(self, ray: Ray, active):
        """Active mask, traversal ray and maxt, all of the query's full width."""
        n = max(dr.width(ray.o), dr.width(ray.d), dr.width(ray.maxt), dr.width(active))
        active = dr.zeros(jt.Bool, n) | active
        return active, TraversalRay.of(ray.o, ray.d), dr.zeros(jt.Float, n) + ray.maxt


def _check_triangles(triangles):
    if triangles is None:
        return np.zeros((0, 3, 3))
    tris = np.asarray(triangles)
    if tris.ndim != 3 or tris.shape[1:] != (3, 3):
        raise ValueError(f"Accel: triangles must have shape (F, 3, 3), got {tris.shape}")
    bad = np.flatnonzero(~np.isfinite(tris).all(axis=(1, 2)))
    if bad.size:
        raise ValueError(f"Accel: triangle {bad[0]} has a non-finite vertex: {tris[bad[0]].tolist()}")
    return tris


def _check_spheres(spheres):
    if spheres is None:
        return np.zeros((0, 3)), np.zeros(0)
    centers, radii = np.asarray(spheres[0]), np.asarray(spheres[1])
    if centers.ndim != 2 or centers.shape[1] != 3 or radii.shape != (centers.shape[0],):
        raise ValueError(f"Accel: spheres need centers (S, 3) and radii (S,), got "
                         f"{centers.shape} and {radii.shape}")
    bad = np.flatnonzero(~np.isfinite(centers).all(axis=1))
    if bad.size:
        raise ValueError(f"Accel: sphere {bad[0]} has a non-finite center {centers[bad[0]].tolist()}")
    bad = np.flatnonzero(~(np.isfinite(radii) & (radii > 0)))
    if bad.size:
        raise ValueError(f"Accel: sphere {bad[0]} has radius {radii[bad[0]]} (must be finite and > 0)")
    return centers, radii


def _check_disks(disks):
    if disks is None:
        return np.zeros((0, 4, 4))
    m = np.asarray(disks)
    if m.ndim != 3 or m.shape[1:] != (4, 4):
        raise ValueError(f"Accel: disks must be (D, 4, 4) to_world matrices, got {m.shape}")
    affine = np.isfinite(m).all(axis=(1, 2)) & (m[:, 3] == [0, 0, 0, 1]).all(axis=1)
    bad = np.flatnonzero(~affine)
    if bad.size:
        raise ValueError(f"Accel: disk {bad[0]} to_world must be a finite affine matrix "
                         f"(last row 0 0 0 1), got {m[bad[0]].tolist()}")
    bad = np.flatnonzero(np.linalg.det(m[:, :3, :3]) == 0)
    if bad.size:
        raise ValueError(f"Accel: disk {bad[0]} to_world is singular: {m[bad[0]].tolist()}")
    return m
