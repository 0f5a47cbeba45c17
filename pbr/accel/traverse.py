"""BVH traversal in Dr.Jit: closest hit and any hit, as symbolic loops with a per-lane stack.

Each lane walks the tree from the root. At an inner node all children's boxes are
tested (2 for the binary tree, 4 for the 4-wide one); the nearest hit child is visited
next and the other hit ones are pushed with their entry distances, nearest on top, so
that a closest-hit query skips them when they are popped after a closer hit was found.
Leaves are intersected primitive by primitive through a callback, so one traversal
serves every primitive kind.

The loops nest: descend (inner nodes and pops) -> leaf (primitives) -> repeat until the
stack is empty. Every loop variable has the full width of the query: a width-1 stack
index would be treated as uniform across lanes and corrupt divergent stacks. The stack
(Dr.Jit local memory) is part of the state of each loop that reads or writes it: left
out, the writes of one iteration of an enclosing loop are not seen by the next.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import drjit as dr

from .. import jit as jt
from ..shapes.base import PrimitiveHit
from .bvh import BVH, BVH4, COUNT_BITS, EMPTY, LEAF_BIT, MAX_FIRST, MAX_LEAF
from .primitives import ray_box, xyz

#: hit_prim(i, o, d, t_max, active, shadow) -> PrimitiveHit for the primitive in leaf slot i
#: (ShapeGroup.hit): t_max is the nearest hit so far, shadow is set by any-hit queries.
PrimitiveTest = Callable[..., PrimitiveHit]


@dataclass
class Traversal:
    """Where a lane's walk through the tree is: the reference to visit next and the stack
    of children deferred, nearest on top."""
    ref: object         # jt.UInt32, inner node, leaf, or EMPTY (pop next)
    sp: object          # jt.UInt32, entries on the stack
    stack_ref: object   # dr.Local of jt.UInt32, the deferred children's references
    stack_t: object     # dr.Local of jt.Float, their entry distances


@dataclass
class BestHit:
    """The nearest primitive hit so far (t is the query's t_max until one is found)."""
    t: object       # jt.Float
    slot: object    # jt.UInt32, its leaf slot
    u: object       # jt.Float, what its test returned
    v: object       # jt.Float
    sub: object     # jt.UInt32, its index below the primitive (nested groups)


@dataclass
class Query:
    """A query's loop state: the walk and what it has found, a BestHit (closest hit) or a
    jt.Bool (any hit)."""
    walk: Traversal
    hit: object     # BestHit or jt.Bool


@dataclass
class LeafScan:
    """A leaf loop's state: the next slot to test and what the query has found (as Query)."""
    i: object       # jt.UInt32
    hit: object     # BestHit or jt.Bool


@dataclass
class TreeHit:
    """closest_hit's result: the nearest primitive hit in the tree."""
    found: object   # jt.Bool
    t: object       # jt.Float
    slot: object    # jt.UInt32, leaf slot of the primitive hit
    u: object       # jt.Float, what its test returned
    v: object       # jt.Float
    sub: object     # jt.UInt32, what its test returned below it (instances)


@dataclass
class TraversalRay:
    """A ray with what the slab tests need precomputed."""
    o: object       # jt.Array3f
    d: object       # jt.Array3f
    inv_d: object   # jt.Array3f, 1 / d (inf where d_i = 0)
    neg: object     # per-axis mask inv_d < 0

    @staticmethod
    def of(o, d) -> "TraversalRay":
        o, d = jt.Array3f(o), jt.Array3f(d)
        inv_d = 1.0 / d
        return TraversalRay(o, d, inv_d, inv_d < 0)


class DeviceBVH:
    """A binary BVH uploaded for traversal: 4 Array4f per inner node (see bvh.BVH.nodes)."""

    def __init__(self, tree: BVH):
        self.nodes = jt.packet_floats(tree.nodes)   # gathered as Array4f: aligned memory
        self.stack_size = tree.depth

    def _visit(self, ray: TraversalRay, node, sp, stack_ref, stack_t, t_max, visit):
        """Test node's children; returns the next reference (EMPTY if none is hit) and sp."""
        r0 = dr.gather(jt.Array4f, self.nodes, 4 * node, visit)
        r1 = dr.gather(jt.Array4f, self.nodes, 4 * node + 1, visit)
        r2 = dr.gather(jt.Array4f, self.nodes, 4 * node + 2, visit)
        r3 = dr.gather(jt.Array4f, self.nodes, 4 * node + 3, visit)
        ref_a = dr.reinterpret_array(jt.UInt32, r0.w)
        ref_b = dr.reinterpret_array(jt.UInt32, r1.w)
        hit_a, t_a = ray_box(ray.o, ray.inv_d, ray.neg, xyz(r0), xyz(r1), t_max)
        hit_b, t_b = ray_box(ray.o, ray.inv_d, ray.neg, xyz(r2), xyz(r3), t_max)
        a_first = t_a <= t_b
        push = visit & hit_a & hit_b
        slot = self._slot(sp)
        stack_ref.write(dr.select(a_first, ref_b, ref_a), slot, push)
        stack_t.write(dr.select(a_first, t_b, t_a), slot, push)
        sp = dr.select(push, sp + 1, sp)
        near = dr.select(hit_a & (a_first | ~hit_b), ref_a, dr.select(hit_b, ref_b, EMPTY))
        return near, sp

    def _descend(self, ray, walk: Traversal, t_max, active) -> Traversal:
        """From walk.ref, visit inner nodes and pop the stack until ref is a leaf or nothing
        is left.

        Popped entries whose entry distance exceeds t_max are dropped.
        """
        def cond(w):
            return active & ((w.ref < LEAF_BIT) | ((w.ref == EMPTY) & (w.sp > 0)))

        def body(w):
            pop = w.ref == EMPTY
            sp = dr.select(pop, w.sp - 1, w.sp)
            entry_t = w.stack_t.read(self._slot(sp), pop)
            popped = w.stack_ref.read(self._slot(sp), pop)
            ref = dr.select(pop, dr.select(entry_t <= t_max, popped, EMPTY), w.ref)
            visit = ref < LEAF_BIT
            near, sp = self._visit(ray, ref, sp, w.stack_ref, w.stack_t, t_max, visit)
            return (Traversal(dr.select(visit, near, ref), sp, w.stack_ref, w.stack_t),)

        walk, = dr.while_loop((walk,), cond, body, label="bvh_descend")
        return walk

    def _slot(self, sp):
        """The stack entry for index sp, clamped into the stack: lanes that a loop masks out
        still compute their indices (sp - 1 at sp = 0 is 2^32 - 1), and local memory has no
        bounds check, so no lane may address outside the stack whatever its mask.
        Issue 18: unclamped, the segfault was this push landing 2-4 entries past stack_t, in the
        kernel's saved registers (a watchpoint caught it; why sp passed the bound: open)."""
        return dr.minimum(sp, jt.UInt32(self.stack_size - 1))

    def _start(self, n) -> Traversal:
        """Loop state for n lanes: root reference, stack index, and the stack itself."""
        ref = dr.zeros(jt.UInt32, n)              # node 0, the root, is always an inner node
        sp = dr.zeros(jt.UInt32, n)
        return Traversal(ref, sp, dr.alloc_local(jt.UInt32, self.stack_size),
                         dr.alloc_local(jt.Float, self.stack_size))

    def closest_hit(self, ray: TraversalRay, t_max, active, hit_prim: PrimitiveTest) -> TreeHit:
        """Nearest primitive hit with t < t_max (jt.Float of width n), per lane of active."""
        n = dr.width(active)
        best = BestHit(dr.zeros(jt.Float, n) + t_max, dr.zeros(jt.UInt32, n), dr.zeros(jt.Float, n),
                       dr.zeros(jt.Float, n), dr.zeros(jt.UInt32, n))

        def cond(q):
            return active & ((q.walk.ref != EMPTY) | (q.walk.sp > 0))

        def body(q):
            walk = self._descend(ray, q.walk, q.hit.t, active)
            i, end = _leaf_range(walk.ref)

            def leaf_cond(s):
                return active & (s.i < end)

            def leaf_body(s):
                b = s.hit
                h = hit_prim(s.i, ray.o, ray.d, b.t, active & (s.i < end), False)
                closer = h.found & (h.t < b.t)
                return (LeafScan(s.i + 1, BestHit(
                    dr.select(closer, h.t, b.t), dr.select(closer, s.i, b.slot),
                    dr.select(closer, h.u, b.u), dr.select(closer, h.v, b.v),
                    dr.select(closer, h.sub, b.sub))),)

            scan, = dr.while_loop((LeafScan(i, q.hit),), leaf_cond, leaf_body, label="bvh_leaf")
            return (Query(_leaf_done(walk), scan.hit),)

        q, = dr.while_loop((Query(self._start(n), best),), cond, body, label="bvh_closest_hit")
        b = q.hit
        return TreeHit(active & (b.t < t_max), b.t, b.slot, b.u, b.v, b.sub)

    def any_hit(self, ray: TraversalRay, t_max, active, hit_prim: PrimitiveTest):
        """Whether any primitive is hit with t < t_max; stops at the first one found."""
        n = dr.width(active)

        def cond(q):
            return active & ~q.hit & ((q.walk.ref != EMPTY) | (q.walk.sp > 0))

        def body(q):
            walk = self._descend(ray, q.walk, t_max, active)
            i, end = _leaf_range(walk.ref)

            def leaf_cond(s):
                return active & ~s.hit & (s.i < end)

            def leaf_body(s):
                h = hit_prim(s.i, ray.o, ray.d, t_max, active & (s.i < end), True)
                return (LeafScan(s.i + 1, s.hit | (h.found & (h.t < t_max))),)

            scan, = dr.while_loop((LeafScan(i, q.hit),), leaf_cond, leaf_body, label="bvh_leaf_any")
            return (Query(_leaf_done(walk), scan.hit),)

        q, = dr.while_loop((Query(self._start(n), dr.zeros(jt.Bool, n)),), cond, body,
                           label="bvh_any_hit")
        return q.hit


class DeviceBVH4(DeviceBVH):
    """A 4-wide BVH uploaded for traversal: 7 Array4f per node (see bvh.BVH4.nodes).

    The 4 children's slabs are tested together (one lane of Array4f per child), the hit
    ones sorted by entry distance with a 5-exchange sorting network.
    """

    def __init__(self, tree: BVH4):
        self.nodes = jt.packet_floats(tree.nodes)   # gathered as Array4f: aligned memory
        self.stack_size = 3 * tree.depth      # each node on the current path pushed <= 3

    def _visit(self, ray: TraversalRay, node, sp, stack_ref, stack_t, t_max, visit):
        """Test node's children; returns the next reference (EMPTY if none is hit) and sp."""
        r = [dr.gather(jt.Array4f, self.nodes, 7 * node + k, visit) for k in range(7)]
        hit, t = ray_box(ray.o, ray.inv_d, ray.neg, r[0:3], r[3:6], t_max)
        # Misses sort last (a hit's entry distance is finite: the slab of an axis with
        # d_i != 0 bounds it).
        key = [dr.select(hit[j], t[j], dr.inf) for j in range(4)]
        ref = [dr.select(hit[j], dr.reinterpret_array(jt.UInt32, r[6][j]), EMPTY)
               for j in range(4)]
        for a, b in ((0, 1), (2, 3), (0, 2), (1, 3), (1, 2)):    # sorting network, ascending
            swap = key[b] < key[a]
            key[a], key[b] = dr.select(swap, key[b], key[a]), dr.select(swap, key[a], key[b])
            ref[a], ref[b] = dr.select(swap, ref[b], ref[a]), dr.select(swap, ref[a], ref[b])
        n_hit = sum(dr.select(hit[j], jt.UInt32(1), jt.UInt32(0)) for j in range(4))
        # Sorted children 1 .. n_hit - 1 go to sp + n_hit - 1 - j: the farthest deepest.
        for j in range(1, 4):
            push = visit & (n_hit > j)
            slot = self._slot(sp + n_hit - 1 - j)
            stack_ref.write(ref[j], slot, push)
            stack_t.write(key[j], slot, push)
        sp = dr.select(visit & (n_hit > 1), sp + n_hit - 1, sp)
        return ref[0], sp


def _leaf_done(walk: Traversal) -> Traversal:
    """The walk after its leaf is tested: next, the stack is popped."""
    return Traversal(dr.full(jt.UInt32, EMPTY, dr.width(walk.ref)), walk.sp, walk.stack_ref,
                     walk.stack_t)


def _leaf_range(ref):
    """Leaf slots [first, first + count) of a leaf reference (count 0 for EMPTY)."""
    first = (ref >> COUNT_BITS) & (MAX_FIRST - 1)
    return first, first + (ref & MAX_LEAF)
