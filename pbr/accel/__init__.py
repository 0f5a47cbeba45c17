"""Ray queries against all of a scene's primitives, grouped by shape kind (``ShapeGroup``).

Each group gets its own BVH (built on the CPU, ``bvh.py``; binary by default, or
collapsed to 4-wide) over the group's primitive boxes, with the group's per-primitive
rows packed in the tree's leaf order; queries traverse the trees of all groups
(``traverse.py``), testing leaves with each group's own ``hit`` (its ``ray_test``, or for
instances a traversal of the instanced shapegroup's own Accel), and keep the nearest hit.
Primitive indices are global: group 0's primitives first, then group 1's, ...
(``Accel.offsets``). A group of at most ``unrolled.MAX_PRIMITIVES`` primitives with a
closed-form test (``ShapeGroup.closed_form``: triangles, spheres, discs) gets no tree: each
primitive is tested in turn (``unrolled.py``), cheaper than a traversal for so few.

With ``kind="embree"`` (LLVM backend), the groups that describe themselves as Embree's
built-in primitives (``ShapeGroup.native``: triangles, spheres, circular discs) go to one
Embree scene instead (B-spline curves as well: Embree's round B-splines, their hits refined by
the group's Newton test and back faces passed), traced from inside the kernel (``embree.py``),
except groups of a few
spheres or discs, which are tested one by one as above (Embree's built-in points cost more);
hits on spheres and discs are re-solved by the group's own analytic test on the primitive
Embree found, as Mitsuba's Embree callbacks compute them. Instances of shapegroups of
meshes are Embree's instances (``embree_instances.py``); a geometry that holds only some of
its group's primitives (``NativeGeometry.held``: instances of groups with other shapes)
leaves the rest to a BVH over them. A query asks Embree first and then the other groups
(trees or one by one) up to Embree's hit, so the nearer hit wins.
``kind="auto"`` is Embree where it loads, else the BVH (saying so once).
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import heap
from .. import jit as jt
from ..ray import Ray
from ..shapes.base import PrimitiveHit
from . import bvh
from .traverse import DeviceBVH, DeviceBVH4, TraversalRay, TreeHit
from .unrolled import MAX_PRIMITIVES, UnrolledGroup

#: Children per BVH node when Accel is not given a width: 2 (the binary tree) or 4
#: (bvh.collapse of it). 2 because the full render of the 1 M-triangle scene measured slower
#: with 4 (median 7.3 vs 4.9 CPU-s, 4 runs each), although random-ray queries there were about
#: 35 % faster; the cbox was a tie. A scene's loader chooses with ``bvh_width=``.
DEFAULT_WIDTH = 2

#: The accelerators a scene can be built with ("auto": Embree where available, else "bvh").
KINDS = ("auto", "bvh", "embree")

__all__ = ["Accel", "PreliminaryHit", "KINDS", "resolve_kind"]

_fallback_said = False
_said: set[str] = set()


def _say_once(line: str) -> None:
    """One line on stderr, once per process."""
    if line not in _said:
        print(line, file=sys.stderr)
        _said.add(line)


def resolve_kind(kind: str) -> str:
    """"bvh" or "embree" for a requested kind; "auto" and an unavailable "embree" fall back
    to "bvh", and the fallback is reported in one line (once per process)."""
    global _fallback_said
    if kind not in KINDS:
        raise ValueError(f"unknown accelerator {kind!r}: expected one of {', '.join(KINDS)}")
    if kind == "bvh":
        return "bvh"
    from . import embree                    # lazy: Embree loads only when asked for
    ok, reason = embree.available()
    if ok:
        return "embree"
    if not _fallback_said and jt.backend == "llvm":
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

    def __init__(self, group, first_id: int, max_leaf: int, width: int, keep=None):
        """keep: the primitives the tree holds (default: the group's hittable ones)."""
        keep = group.hittable() if keep is None else keep
        lo, hi = group.bounds()
        tree = bvh.build(lo[keep], hi[keep], max_leaf=max_leaf)
        order = keep[tree.order]
        self.size = keep.size
        self.test = group.hit
        self.n_rows = group.n_rows
        self.tree = DeviceBVH4(bvh.collapse(tree)) if width == 4 else DeviceBVH(tree)
        self.ids = jt.uints(first_id + order)
        self.data = jt.packet_floats(group.rows()[order])   # gathered as Array4f
        self.lo, self.hi = tree.lo, tree.hi

    def hit(self, slot, o, d, t_max, active, shadow) -> PrimitiveHit:
        """The primitive in leaf slot ``slot`` against the ray (ShapeGroup.hit)."""
        rows = [dr.gather(jt.Array4f, self.data, self.n_rows * slot + k, active)
                for k in range(self.n_rows)]
        return self.test(rows, o, d, t_max, active, shadow)

    def closest_hit(self, ray, t_max, active) -> TreeHit:
        """Nearest primitive hit with t < t_max; ``slot`` is the global primitive id."""
        h = self.tree.closest_hit(ray, t_max, active, self.hit)
        return TreeHit(h.found, h.t, dr.gather(jt.UInt32, self.ids, h.slot, h.found), h.u, h.v, h.sub)

    def any_hit(self, ray, t_max, active):
        """Whether any primitive is hit with t < t_max."""
        return self.tree.any_hit(ray, t_max, active, self.hit)


#: Embree queries at most per closest hit when it may return curves' back faces (pbr's and
#: Mitsuba's curves are hit from the front only): each next one starts past a passed hit. A ray
#: from inside a fibre (a hair BSDF's transmission) passes its back wall, then meets the next.
NATIVE_PASSES = 3


@dataclass
class _Resolved:
    """Embree's hit re-solved: valid where it stands; passed where it was a back face."""
    t: object
    prim: object
    u: object
    v: object
    valid: object
    passed: object


class _NativeGroup:
    """A group traced by Embree: its first global id, geometry and (for re-solving hits) rows
    in primitive order."""

    def __init__(self, group, first: int, geometry):
        self.group, self.first, self.geometry = group, first, geometry
        self.rows = None if geometry.exact else \
            jt.packet_floats(group.rows())

    def rest(self) -> np.ndarray:
        """The group's hittable primitives that the geometry does not hold (for pbr's BVH)."""
        if self.geometry.held is None:
            return np.zeros(0, np.int64)
        keep = self.group.hittable()
        return keep[~np.isin(keep, self.geometry.held)]

    def bounds(self):
        """float32 (3,) min and max over the primitives the geometry holds."""
        if self.geometry.held is None:
            return self.group.bbox()            # a mesh's without (F, 3, 3) temporaries
        lo, hi = self.group.bounds()
        lo, hi = lo[self.geometry.held], hi[self.geometry.held]
        return lo.min(axis=0), hi.max(axis=0)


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
        tested, native = [], []       # groups pbr tests (in group order), groups Embree traces
        for g, off in zip(self.groups, self.offsets):
            if not g.size:
                continue
            geometry = self._native(g)
            few = g.closed_form and g.size <= MAX_PRIMITIVES
            if geometry is not None and (geometry.exact or not few):
                native.append(_NativeGroup(g, int(off), geometry))
                rest = native[-1].rest()            # e.g. instances of groups of spheres
                if rest.size:
                    tested.append(_GroupTree(g, int(off), max_leaf, width, keep=rest))
            elif few:
                tested.append(UnrolledGroup(g, int(off)))
            else:
                tested.append(_GroupTree(g, int(off), max_leaf, width))
        #: Groups traced by Embree, in the order of their geometry ids, and their one scene.
        self._native_groups = native
        self._embree = None
        if native:
            from .embree import EmbreeScene     # lazy: Embree loads when a scene uses it
            heap.release_free_memory()          # before the build's peak adds to what is held
            self._embree = EmbreeScene([n.geometry for n in native])
            heap.release_free_memory()          # the build's own temporaries
            self._first = jt.uints([n.first for n in native])
        #: Embree queries per closest hit (_native_hit).
        self._passes = NATIVE_PASSES if any(n.geometry.front_only for n in native) else 1
        #: Groups pbr tests after Embree: _GroupTree (a BVH) or UnrolledGroup (a few primitives).
        self._trees = [t for t in tested if t.size]    # e.g. only degenerate triangles
        dr.eval([(t.tree.nodes, t.ids, t.data) for t in self._trees if isinstance(t, _GroupTree)])

        #: Bounds of all primitives, float32 (3,) min and max; +inf / -inf when empty.
        boxes = [n.bounds() for n in native]          # once each: a group's bounds() is O(n)
        lo = [t.lo for t in self._trees] + [b[0] for b in boxes]
        hi = [t.hi for t in self._trees] + [b[1] for b in boxes]
        self.bbox_min = np.min(lo, axis=0) if lo else np.full(3, np.inf, np.float32)
        self.bbox_max = np.max(hi, axis=0) if hi else np.full(3, -np.inf, np.float32)
        self.build_seconds = time.perf_counter() - start

    def intersect(self, ray: Ray, active=True, coherent=False) -> PreliminaryHit:
        """Nearest hit with 0 < t < ray.maxt. coherent (jt.Bool or bool): the rays are a
        camera's, neighbours in the image; Embree then traverses a packet of such rays
        together (as Mitsuba asks for at depth 0)."""
        active, query, maxt = self._query(ray, active)
        n = dr.width(active)
        t, prim = maxt, dr.zeros(jt.UInt32, n)
        u, v, valid = dr.zeros(jt.Float, n), dr.zeros(jt.Float, n), dr.zeros(jt.Bool, n)
        sub = dr.zeros(jt.UInt32, n)
        if self._embree is not None:
            t, prim, u, v, valid, sub = self._native_hit(query, maxt, active, coherent)
        for s in self._trees:
            h = s.closest_hit(query, t, active)
            t = dr.select(h.found, h.t, t)
            prim = dr.select(h.found, h.slot, prim)
            u, v, valid = dr.select(h.found, h.u, u), dr.select(h.found, h.v, v), valid | h.found
            sub = dr.select(h.found, h.sub, sub)
        return PreliminaryHit(dr.select(valid, t, dr.inf), prim, u, v, valid, sub)

    def occluded(self, ray: Ray, active=True):
        """Whether anything is hit with 0 < t < ray.maxt (jt.Bool)."""
        active, query, maxt = self._query(ray, active)
        hit = dr.zeros(jt.Bool, dr.width(active))
        if self._embree is not None and self._passes > 1:
            hit |= self._native_hit(query, maxt, active)[4]     # back faces are passed
        elif self._embree is not None:
            hit |= self._embree.occluded(query.o, query.d, maxt, active)
        for s in self._trees:
            hit |= s.any_hit(query, maxt, active & ~hit)
        return hit

    def _native(self, group):
        """The group's NativeGeometry if Embree is to trace it, else None."""
        if self.kind != "embree":
            return None
        geometry = group.native()
        if geometry is not None and geometry.kind in ("spheres", "discs"):
            from . import embree                # lazy: as above
            if not embree._require().embree.two_sided_points:
                return None
        if geometry is not None and geometry.kind == "instances":
            from . import embree                # lazy: as above
            refused = embree._require().instances_refused
            if refused:
                _say_once(f"pbr: Embree's instances unavailable ({refused}); instances are "
                          f"traced by pbr's BVH")
                return None
        return geometry

    def _native_hit(self, query, maxt, active, coherent=False):
        """(t, global prim, u, v, valid, sub) of Embree's nearest hit; hits on inexact geometries
        (spheres, discs, curves) re-solved by their group's own test on the primitive found.
        A back-face hit on a curve, which the group's test rejects, is passed: Embree is asked
        again beyond it, up to NATIVE_PASSES times in all."""
        n = dr.width(active)
        t, prim = jt.Float(maxt), dr.zeros(jt.UInt32, n)
        u, v, valid = dr.zeros(jt.Float, n), dr.zeros(jt.Float, n), dr.zeros(jt.Bool, n)
        sub = dr.zeros(jt.UInt32, n)
        pending, mint = jt.Bool(active), jt.Float(0.0)
        for _ in range(self._passes):
            h = self._embree.intersect(query.o, query.d, maxt, pending, coherent, mint=mint)
            r = self._resolve(h, query, maxt)
            take = pending & r.valid
            t, prim = dr.select(take, r.t, t), dr.select(take, r.prim, prim)
            u, v, valid = dr.select(take, r.u, u), dr.select(take, r.v, v), valid | take
            sub = dr.select(take, h.sub, sub)
            pending &= r.passed
            # Past the passed hit: Embree's tnear is inclusive.
            mint = h.t * (1.0 + 2.0 ** -20)
        return dr.select(valid, t, maxt), prim, u, v, valid, sub

    def _resolve(self, h, query, maxt) -> "_Resolved":
        """One Embree answer h with each hit on an inexact geometry re-solved by its group."""
        t, u, v, valid = dr.select(h.valid, h.t, maxt), h.u, h.v, h.valid
        local, passed = jt.UInt32(h.prim), dr.zeros(jt.Bool, dr.width(h.valid))
        for k, n in enumerate(self._native_groups):
            geometry = n.geometry
            if geometry.exact:
                continue
            on = h.valid & (h.geom == k)
            m = geometry.pieces
            piece = dr.minimum(jt.UInt32(dr.maximum(h.u * m, 0.0)), m - 1) if m > 1 else 0
            at = h.prim * m + piece
            rows = [dr.gather(jt.Array4f, n.rows, n.group.n_rows * at + r, on)
                    for r in range(n.group.n_rows)]
            g = n.group.refine(rows, query.o, query.d, h.t, h.u, h.v, maxt, on)
            hit = g.found & (g.t < maxt)
            if m > 1:       # the piece the group's u falls in
                at = h.prim * m + dr.minimum(jt.UInt32(dr.maximum(g.u * m, 0.0)), m - 1)
            local = dr.select(on, at, local)
            if geometry.front_only:
                passed |= on & ~hit
                t = dr.select(on & hit, g.t, t)
            else:
                # Where the analytic test misses what Embree's float32 test hit (a graze),
                # Embree's t stands; where it puts the hit at or past maxt, there is none.
                t = dr.select(on & g.found, g.t, t)
            u = dr.select(on, dr.select(g.found, g.u, 0.0), u)
            v = dr.select(on, dr.select(g.found, g.v, 0.0), v)
            valid &= ~(on & g.found & (g.t >= maxt)) & ~passed
        prim = local + dr.gather(jt.UInt32, self._first, h.geom, valid)
        return _Resolved(t, dr.select(valid, prim, 0), u, v, valid, passed)

    def _query(self, ray: Ray, active):
        """Active mask, traversal ray and maxt, all of the query's full width."""
        n = max(dr.width(ray.o), dr.width(ray.d), dr.width(ray.maxt), dr.width(active))
        active = dr.zeros(jt.Bool, n) | active
        return active, TraversalRay.of(ray.o, ray.d), dr.zeros(jt.Float, n) + ray.maxt
