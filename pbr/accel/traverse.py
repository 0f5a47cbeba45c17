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
import numpy as np

from .. import jit as jt
from .bvh import BVH, BVH4, COUNT_BITS, EMPTY, LEAF_BIT, MAX_FIRST, MAX_LEAF
from .primitives import ray_box, xyz

#: hit_prim(i, o, d, t_max, active, shadow) -> (hit, t, u, v, sub) for the primitive in leaf
#: slot i (ShapeGroup.hit): t_max is the nearest hit so far, shadow is set by any-hit queries.
PrimitiveTest = Callable[..., tuple]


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
        self.nodes = jt.Float(np.ascontiguousarray(tree.nodes, np.float32).ravel())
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

    def _descend(self, ray, ref, sp, stack_ref, stack_t, t_max, active):
        """From ref, visit inner nodes and pop the stack until ref is a leaf or nothing is left.

        Popped entries whose entry distance exceeds t_max are dropped.
        """
        def cond(ref, sp, stack_ref, stack_t):
            return active & ((ref < LEAF_BIT) | ((ref == EMPTY) & (sp > 0)))

        def body(ref, sp, stack_ref, stack_t):
            pop = ref == EMPTY
            sp = dr.select(pop, sp - 1, sp)
            entry_t = stack_t.read(self._slot(sp), pop)
            popped = stack_ref.read(self._slot(sp), pop)
            ref = dr.select(pop, dr.select(entry_t <= t_max, popped, EMPTY), ref)
            visit = ref < LEAF_BIT
            near, sp = self._visit(ray, ref, sp, stack_ref, stack_t, t_max, visit)
            return dr.select(visit, near, ref), sp, stack_ref, stack_t

        return dr.while_loop((ref, sp, stack_ref, stack_t), cond, body, label="bvh_descend")

    def _slot(self, sp):
        """The stack entry for index sp, clamped into the stack: lanes that a loop masks out
        still compute their indices (sp - 1 at sp = 0 is 2^32 - 1), and local memory has no
        bounds check, so no lane may address outside the stack whatever its mask.
        Issue 18: unclamped, the segfault was this push landing 2-4 entries past stack_t, in the
        kernel's saved registers (a watchpoint caught it; why sp passed the bound: open)."""
        return dr.minimum(sp, jt.UInt32(self.stack_size - 1))

    def _start(self, n):
        """Loop state for n lanes: root reference, stack index, and the stack itself."""
        ref = dr.zeros(jt.UInt32, n)              # node 0, the root, is always an inner node
        sp = dr.zeros(jt.UInt32, n)
        return (ref, sp, dr.alloc_local(jt.UInt32, self.stack_size),
                dr.alloc_local(jt.Float, self.stack_size))

    def closest_hit(self, ray: TraversalRay, t_max, active, hit_prim: PrimitiveTest):
        """Nearest primitive hit with t < t_max (jt.Float of width n), per lane of active.

        Returns (found, t, slot, u, v, sub): slot is the leaf slot of the primitive hit, sub
        what its test returned below it (instances).
        """
        n = dr.width(active)
        ref, sp, stack_ref, stack_t = self._start(n)
        t_best = dr.zeros(jt.Float, n) + t_max
        slot, u, v = dr.zeros(jt.UInt32, n), dr.zeros(jt.Float, n), dr.zeros(jt.Float, n)
        sub = dr.zeros(jt.UInt32, n)

        def cond(ref, sp, stack_ref, stack_t, t_best, slot, u, v, sub):
            return active & ((ref != EMPTY) | (sp > 0))

        def body(ref, sp, stack_ref, stack_t, t_best, slot, u, v, sub):
            ref, sp, stack_ref, stack_t = self._descend(ray, ref, sp, stack_ref, stack_t,
                                                        t_best, active)
            i, end = _leaf_range(ref)

            def leaf_cond(i, t_best, slot, u, v, sub):
                return active & (i < end)

            def leaf_body(i, t_best, slot, u, v, sub):
                hit, t, hu, hv, hs = hit_prim(i, ray.o, ray.d, t_best, active & (i < end), False)
                closer = hit & (t < t_best)
                return (i + 1, dr.select(closer, t, t_best), dr.select(closer, i, slot),
                        dr.select(closer, hu, u), dr.select(closer, hv, v), dr.select(closer, hs, sub))

            _, t_best, slot, u, v, sub = dr.while_loop((i, t_best, slot, u, v, sub), leaf_cond,
                                                       leaf_body, label="bvh_leaf")
            return dr.full(jt.UInt32, EMPTY, n), sp, stack_ref, stack_t, t_best, slot, u, v, sub

        state = (ref, sp, stack_ref, stack_t, t_best, slot, u, v, sub)
        *_, t_best, slot, u, v, sub = dr.while_loop(state, cond, body, label="bvh_closest_hit")
        found = active & (t_best < t_max)
        return found, t_best, slot, u, v, sub

    def any_hit(self, ray: TraversalRay, t_max, active, hit_prim: PrimitiveTest):
        """Whether any primitive is hit with t < t_max; stops at the first one found."""
        n = dr.width(active)
        ref, sp, stack_ref, stack_t = self._start(n)
        found = dr.zeros(jt.Bool, n)

        def cond(ref, sp, stack_ref, stack_t, found):
            return active & ~found & ((ref != EMPTY) | (sp > 0))

        def body(ref, sp, stack_ref, stack_t, found):
            ref, sp, stack_ref, stack_t = self._descend(ray, ref, sp, stack_ref, stack_t,
                                                        t_max, active)
            i, end = _leaf_range(ref)

            def leaf_cond(i, found):
                return active & ~found & (i < end)

            def leaf_body(i, found):
                hit, t, *_ = hit_prim(i, ray.o, ray.d, t_max, active & (i < end), True)
                return i + 1, found | (hit & (t < t_max))

            _, found = dr.while_loop((i, found), leaf_cond, leaf_body, label="bvh_leaf_any")
            return dr.full(jt.UInt32, EMPTY, n), sp, stack_ref, stack_t, found

        state = (ref, sp, stack_ref, stack_t, found)
        *_, found = dr.while_loop(state, cond, body, label="bvh_any_hit")
        return found


class DeviceBVH4(DeviceBVH):
    """A 4-wide BVH uploaded for traversal: 7 Array4f per node (see bvh.BVH4.nodes).

    The 4 children's slabs are tested together (one lane of Array4f per child), the hit
    ones sorted by entry distance with a 5-exchange sorting network.
    """

    def __init__(self, tree: BVH4):
        self.nodes = jt.Float(np.ascontiguousarray(tree.nodes, np.float32).ravel())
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


def _leaf_range(ref):
    """Leaf slots [first, first + count) of a leaf reference (count 0 for EMPTY)."""
    first = (ref >> COUNT_BITS) & (MAX_FIRST - 1)
    return first, first + (ref & MAX_LEAF)
