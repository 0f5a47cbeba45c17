"""Ray queries against all of a scene's primitives, grouped by shape kind (``ShapeGroup``).

Each group gets its own BVH (built on the CPU, ``bvh.py``; binary by default, or
collapsed to 4-wide) over the group's primitive boxes, with the group's per-primitive
rows packed in the tree's leaf order; queries traverse the trees of all groups
(``traverse.py``), testing leaves with each group's own ``hit`` (its ``ray_test``, or for
instances a traversal of the instanced shapegroup's own Accel), and keep the nearest hit.
Primitive indices are global: group 0's primitives first, then group 1's, ...
(``Accel.offsets``).

With ``kind="embree"`` (LLVM backend), groups of world-space triangles (``triangles()``)
go to Embree instead, traced from inside the kernel (``embree.py``); a query asks Embree
first and then the BVHs of the other groups up to Embree's hit, so the nearer hit wins.
``kind="auto"`` is Embree where it loads, else the BVH (saying so once).
"""
from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt
from ..ray import Ray
from . import bvh
from .traverse import DeviceBVH, DeviceBVH4, TraversalRay

#: Children per BVH node when Accel is not given a width: 2 (the binary tree) or 4
#: (bvh.collapse of it). 2 because the full render of the 1 M-triangle scene measured slower
#: with 4 (median 7.3 vs 4.9 CPU-s, 4 runs each), although random-ray queries there were about
#: 35 % faster; the cbox was a tie. A module setting so that benchmarks can switch scenes' trees.
DEFAULT_WIDTH = 2

#: The accelerators a scene can be built with ("auto": Embree where available, else "bvh").
KINDS = ("auto", "bvh", "embree")

__all__ = ["Accel", "PreliminaryHit", "KINDS", "resolve_kind", "scenes_built_with", "scene_kind"]

_fallback_said = False
_scene_kind = "auto"


@contextlib.contextmanager
def scenes_built_with(kind: str):
    """Scenes loaded inside this block build their Accel of ``kind`` (one of KINDS); the
    loader's ``accel=`` argument."""
    global _scene_kind
    if kind not in KINDS:
        raise ValueError(f"unknown accelerator {kind!r}: expected one of {', '.join(KINDS)}")
    previous, _scene_kind = _scene_kind, kind
    try:
        yield
    finally:
        _scene_kind = previous


def scene_kind() -> str:
    """The accelerator kind a scene being loaded now should use."""
    return _scene_kind


def resolve_kind(kind: str) -> str:
    """"bvh" or "embree" for a requested kind; "auto" and an unavailable "embree" fall back
    to "bvh", and the fallback is reported in one line (once per process)."""
    global _fallback_said
    if kind not in KINDS:
        raise ValueError(f"unknown accelerator {kind!r}: expected one of {', '.join(KINDS)}")
    if kind == "bvh":
        return "bvh"
    from . import embree
    ok, reason = embree.available()
    if ok:
        return "embree"
    if not _fallback_said and jt.backend == "llvm":
        import sys
        print(f"pbr: Embree unavailable ({reason}); using pbr's BVH", file=sys.stderr)
        _fallback_said = True
    return "bvh"


@dataclass
class PreliminaryHit:
    """Closest hit along a ray, before the surface interaction is computed."""
    t: object       # jt.Float, inf where no hit
    prim: object    # jt.UInt32, global primitive index (0 where no hit)
    u: object       # jt.Float, what the group's ray test returned: triangle barycentrics
    v: object       # jt.Float, p = (1 - u - v) v0 + u v1 + v v2 (0 for spheres and disks)
    valid: object   # jt.Bool
    sub: object = 0  # jt.UInt32, index below the primitive (``nested`` groups: instances)


class _GroupTree:
    """One group's BVH, per-slot global primitive indices, and its rows in leaf order."""

    def __init__(self, group, first_id: int, max_leaf: int, width: int):
        keep = group.hittable()
        lo, hi = group.bounds()
        tree = bvh.build(lo[keep], hi[keep], max_leaf=max_leaf)
        order = keep[tree.order]
        self.size = keep.size
        self.test = group.hit
        self.n_rows = group.n_rows
        self.tree = DeviceBVH4(bvh.collapse(tree)) if width == 4 else DeviceBVH(tree)
        self.ids = jt.UInt32((first_id + order).astype(np.uint32))
        self.data = jt.Float(np.ascontiguousarray(group.rows()[order], np.float32).ravel())
        self.lo, self.hi = tree.lo, tree.hi

    def hit(self, slot, o, d, t_max, active, shadow):
        """(hit, t, u, v, sub) for the primitive in leaf slot ``slot`` (ShapeGroup.hit)."""
        rows = [dr.gather(jt.Array4f, self.data, self.n_rows * slot + k, active)
                for k in range(self.n_rows)]
        return self.test(rows, o, d, t_max, active, shadow)


class Accel:
    """Closest-hit and any-hit queries against the primitives of a list of ShapeGroups."""

    def __init__(self, groups, max_leaf: int = 8, width: int | None = None, kind: str = "bvh"):
        """groups: ShapeGroup instances (pbr.shapes.base); width: children per BVH node, 2 or 4
        (DEFAULT_WIDTH if None); kind: one of KINDS."""
        start = time.perf_counter()
        width = DEFAULT_WIDTH if width is None else width
        if width not in (2, 4):
            raise ValueError(f"Accel: BVH width must be 2 or 4, got {width}")
        self.groups = list(groups)
        #: "bvh" or "embree": what the triangles are traced with.
        self.kind = resolve_kind(kind)
        #: First global primitive index of each group.
        self.offsets = np.cumsum([0] + [g.size for g in self.groups])[:-1].astype(np.int64)
        #: Embree geometries, each with the global index of its first triangle and its group.
        self._embree = []
        in_bvh = []
        for g, off in zip(self.groups, self.offsets):
            tris = g.triangles() if self.kind == "embree" and g.size else None
            if tris is not None:
                from .embree import EmbreeTriangles
                self._embree.append((EmbreeTriangles(*tris), int(off), g))
            elif g.size:
                in_bvh.append((g, int(off)))
        self._trees = [_GroupTree(g, off, max_leaf, width) for g, off in in_bvh]
        self._trees = [t for t in self._trees if t.size]    # e.g. only degenerate triangles
        dr.eval([(t.tree.nodes, t.ids, t.data) for t in self._trees])

        #: Bounds of all primitives, float32 (3,) min and max; +inf / -inf when empty.
        lo = [t.lo for t in self._trees] + [g.bounds()[0].min(axis=0) for _, _, g in self._embree]
        hi = [t.hi for t in self._trees] + [g.bounds()[1].max(axis=0) for _, _, g in self._embree]
        self.bbox_min = np.min(lo, axis=0) if lo else np.full(3, np.inf, np.float32)
        self.bbox_max = np.max(hi, axis=0) if hi else np.full(3, -np.inf, np.float32)
        self.build_seconds = time.perf_counter() - start

    def intersect(self, ray: Ray, active=True) -> PreliminaryHit:
        """Nearest hit with 0 < t < ray.maxt."""
        active, query, maxt = self._query(ray, active)
        n = dr.width(active)
        t, prim = maxt, dr.zeros(jt.UInt32, n)
        u, v, valid = dr.zeros(jt.Float, n), dr.zeros(jt.Float, n), dr.zeros(jt.Bool, n)
        sub = dr.zeros(jt.UInt32, n)
        for e, first, _ in self._embree:
            h = e.intersect(query.o, query.d, t, active)
            t = dr.select(h.valid, h.t, t)
            prim = dr.select(h.valid, h.prim + first, prim)
            u, v, valid = dr.select(h.valid, h.u, u), dr.select(h.valid, h.v, v), valid | h.valid
        for s in self._trees:
            found, t_s, slot, u_s, v_s, sub_s = s.tree.closest_hit(query, t, active, s.hit)
            t = dr.select(found, t_s, t)
            prim = dr.select(found, dr.gather(jt.UInt32, s.ids, slot, found), prim)
            u, v, valid = dr.select(found, u_s, u), dr.select(found, v_s, v), valid | found
            sub = dr.select(found, sub_s, sub)
        return PreliminaryHit(dr.select(valid, t, dr.inf), prim, u, v, valid, sub)

    def occluded(self, ray: Ray, active=True):
        """Whether anything is hit with 0 < t < ray.maxt (jt.Bool)."""
        active, query, maxt = self._query(ray, active)
        hit = dr.zeros(jt.Bool, dr.width(active))
        for e, _, _ in self._embree:
            hit |= e.occluded(query.o, query.d, maxt, active)
        for s in self._trees:
            hit |= s.tree.any_hit(query, maxt, active & ~hit, s.hit)
        return hit

    def _query(self, ray: Ray, active):
        """Active mask, traversal ray and maxt, all of the query's full width."""
        n = max(dr.width(ray.o), dr.width(ray.d), dr.width(ray.maxt), dr.width(active))
        active = dr.zeros(jt.Bool, n) | active
        return active, TraversalRay.of(ray.o, ray.d), dr.zeros(jt.Float, n) + ray.maxt
