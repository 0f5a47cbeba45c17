"""A group of a few primitives, each tested in turn by straight-line code: no tree to traverse.

For a handful of analytic primitives (a scene's spherical lights, say) a BVH's traversal
loop and stack, or Embree's built-in points (about as costly for one sphere as for 32),
take more time per ray than testing every primitive. Veach's MIS scene (4 rectangles, a
floor, 5 spheres), 1 M random rays, time relative to the scene without the spheres: closest
hits 2.4x with the spheres as Embree points, 1.6x in pbr's BVH, 1.1x tested one by one;
shadow rays 2.8x, 2.8x, 1.3x. Each primitive's rows are width-1 opaque arrays (a kernel
reads them as scalars: no gather), and the group's own ``hit`` runs once per primitive, in
primitive order: the nearest hit wins, the first one on a tie, as in the leaf loop of
``traverse.DeviceBVH``.
"""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import jit as jt
from .traverse import TraversalRay, TreeHit

#: The most primitives a group may have to be tested one by one (``Accel`` builds a tree or
#: an Embree geometry for larger ones). Each costs ~60 IR operations per query in the kernel;
#: with 16 random spheres, 1 M random rays took 52 ms (closest) and 13 ms (shadow) one by one,
#: 109 and 29 ms with Embree's points, 100 and 56 ms in pbr's BVH.
MAX_PRIMITIVES = 16


class UnrolledGroup:
    """A group's primitives (those ``hittable``) with their global ids, tested one by one."""

    def __init__(self, group, first_id: int):
        keep = group.hittable()
        rows = np.ascontiguousarray(group.rows()[keep], np.float32)    # (S, n_rows, 4)
        self.size = keep.size
        self.test = group.hit
        self.ids = [int(first_id + k) for k in keep]
        self.rows = [[jt.Array4f(*(dr.opaque(jt.Float, float(x)) for x in row)) for row in prim]
                     for prim in rows]
        lo, hi = group.bounds()
        #: Bounds of the primitives, float32 (3,) min and max (+inf / -inf when none is hittable).
        self.lo = lo[keep].min(axis=0, initial=np.inf).astype(np.float32)
        self.hi = hi[keep].max(axis=0, initial=-np.inf).astype(np.float32)

    def closest_hit(self, ray: TraversalRay, t_max, active) -> TreeHit:
        """Nearest primitive hit with t < t_max (jt.Float of width n); ``slot`` is the global
        primitive id."""
        n = dr.width(active)
        t = dr.zeros(jt.Float, n) + t_max
        prim, u, v, sub = (dr.zeros(jt.UInt32, n), dr.zeros(jt.Float, n),
                           dr.zeros(jt.Float, n), dr.zeros(jt.UInt32, n))
        found = dr.zeros(jt.Bool, n)
        for rows, pid in zip(self.rows, self.ids):
            h = self.test(rows, ray.o, ray.d, t, active, False)
            closer = active & h.found & (h.t < t)
            t = dr.select(closer, h.t, t)
            prim = dr.select(closer, pid, prim)
            u, v = dr.select(closer, h.u, u), dr.select(closer, h.v, v)
            sub = dr.select(closer, h.sub, sub)
            found |= closer
        return TreeHit(found, t, prim, u, v, sub)

    def any_hit(self, ray: TraversalRay, t_max, active):
        """Whether any primitive is hit with t < t_max."""
        hit = dr.zeros(jt.Bool, dr.width(active))
        for rows in self.rows:
            h = self.test(rows, ray.o, ray.d, t_max, active & ~hit, True)
            hit |= active & h.found & (h.t < t_max)
        return hit
