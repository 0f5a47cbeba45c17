"""Choosing the emitter to sample from a reference point (pbrt-v4's LightSampler).

============ ====== ======= ==================================================================
Integrator   Type   Default Meaning
parameter
============ ====== ======= ==================================================================
emitter_     string auto    ``uniform``: Mitsuba's choice, P(e) ∝ sampling_weight; ``power``:
sampler                     P ∝ power (pbrt's PowerLightSampler); ``bvh``: the light BVH
                            (pbrt's BVHLightSampler); ``auto``: bvh for more than 8 emitters,
                            uniform otherwise
============ ====== ======= ==================================================================

``power`` and ``bvh`` choose among *lights*: one per triangle of an emissive mesh, one per
other emitter; the chosen light's emitter then samples a point on that light only (a
triangle uniformly by area: p_A = 1/A_tri), so that p_ω = pmf(light) · p_A · r²/|cos θ|.
A light's power is Φ = π L̄ A for a Lambertian surface (L̄ the mean of RGB), 4π Ī for a
point or spot light, times its emitter's ``sampling_weight``, so that weight 0 still
excludes it. Lights without bounds (environment, directional) are chosen apart, as pbrt
does: with probability n_inf / (n_inf + 1) one of them, ∝ sampling_weight; lights of zero
power are never chosen (their pmf is 0).

Each sampler gives ``sample(it, u, active) -> (emitter, primitive, u re-scaled, pmf)`` and
``pmf(it, emitter, primitive, active)``; primitive is INVALID for a whole emitter. The point
on the chosen light takes the re-scaled u (pbrt draws a fresh 2D sample; pbr's integrators
pass one), which keeps about 24 − log2(1/pmf) of u's bits, as Mitsuba's emitter and
triangle choices do.
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt
from ..distribution import DiscreteDistribution
from ..interaction import INVALID
from .light_bounds import LightBounds, PackedBounds, Shading, importance, pack
from .light_bvh import build_light_tree

CHOICES = ("auto", "uniform", "power", "bvh")
AUTO_BVH_ABOVE = 8


def make_light_sampler(emitters, choice: str, where: str):
    """The sampler ``choice`` names (one of CHOICES) over the scene's emitters."""
    if choice == "auto":
        choice = "bvh" if len(emitters) > AUTO_BVH_ABOVE else "uniform"
    if choice == "uniform":
        return UniformLightSampler(emitters, where)
    table = LightTable(emitters)
    return PowerLightSampler(table) if choice == "power" else BVHLightSampler(table)


def _remap(u, lo, p):
    """u ∈ [lo, lo + p) re-scaled to [0, 1)."""
    return dr.clip((u - lo) / dr.select(p > 0, p, 1.0), 0.0, dr.one_minus_epsilon(jt.Float))


class UniformLightSampler:
    """Mitsuba's choice: emitter e with P(e) = sampling_weight_e / Σ sampling_weight."""
    per_primitive = False

    def __init__(self, emitters, where: str):
        self.distr = DiscreteDistribution([e.sampling_weight for e in emitters],
                                          f"{where}: emitter sampling weights")

    def sample(self, it, u, active):
        idx, u_re, pmf = self.distr.sample_reuse(u, active)
        return idx, dr.full(jt.UInt32, INVALID, dr.width(idx)), u_re, pmf

    def pmf(self, it, emitter, prim, active):
        return self.distr.pmf(emitter, active)


class LightTable:
    """The lights of the scene's emitters: per light its emitter and primitive, the bounds
    of the bounded ones, and the lights without bounds."""

    def __init__(self, emitters):
        bounded, emitter, prim = [], [], []
        self.infinite, self.infinite_weight = [], []
        self.first = np.zeros(len(emitters), np.uint32)
        self.per_prim = np.zeros(len(emitters), bool)
        for i, e in enumerate(emitters):
            self.first[i] = len(emitter)
            lb = e.light_bounds()
            if lb is None:
                self.infinite.append(len(emitter))
                self.infinite_weight.append(e.sampling_weight)
                emitter.append(i)
                prim.append(INVALID)
                bounded.append(LightBounds.of(np.zeros(3), np.zeros(3), (0, 0, 1), 0.0, -1.0, 0.0))
                continue
            self.per_prim[i] = e.per_primitive
            k = len(lb)
            emitter += [i] * k
            prim += list(range(k)) if e.per_primitive else [INVALID] * k
            lb.phi = lb.phi * e.sampling_weight
            bounded.append(lb)
        self.bounds = LightBounds.concatenate(bounded)
        self.size = len(emitter)
        # lights a BVH or power distribution holds: bounded, with power
        is_infinite = np.zeros(self.size, bool)
        is_infinite[self.infinite] = True
        self.finite = np.flatnonzero(~is_infinite & (self.bounds.phi > 0))
        self.emitter = jt.uints(emitter)
        self.prim = jt.uints(prim)
        self._first = jt.uints(self.first)
        self._per_prim = jt.bools(self.per_prim)
        # pbrt: P(infinite) = n_inf / (n_inf + 1 if there is anything bounded)
        live = [i for i, w in zip(self.infinite, self.infinite_weight) if w > 0]
        self.p_infinite = len(live) / (len(live) + 1) if live and len(self.finite) else float(bool(live))
        self.infinite_distr = (DiscreteDistribution([w for w in self.infinite_weight if w > 0])
                               if live else None)
        self.infinite_items = jt.uints(live or [0])
        slot = np.full(self.size, INVALID, np.uint32)
        slot[live] = np.arange(len(live), dtype=np.uint32)
        self.infinite_slot = jt.uints(slot)

    def light_of(self, emitter, prim, active):
        """Index of the light that (emitter, primitive) is."""
        first = dr.gather(jt.UInt32, self._first, emitter, active)
        per_prim = dr.gather(jt.Bool, self._per_prim, emitter, active)
        return first + dr.select(per_prim, prim, 0)


@dataclass
class Choice:
    """A light chosen in the bounded part, or not (pmf 0)."""
    light: object   # jt.UInt32, index in the LightTable
    u: object       # jt.Float, the sample re-scaled
    pmf: object     # jt.Float


class _SplitSampler:
    """Infinite lights with probability p_inf (∝ sampling_weight among them), the bounded
    ones with 1 − p_inf by the subclass's choose_bounded / pmf_bounded."""
    per_primitive = True

    def __init__(self, table: LightTable):
        self.table = table

    def sample(self, it, u, active):
        t = self.table
        n = dr.width(u)
        u = jt.Float(u)
        p_inf = t.p_infinite
        to_inf = active & (u < p_inf) if t.infinite_distr is not None else dr.zeros(jt.Bool, n)
        light = dr.zeros(jt.UInt32, n)
        u_out = jt.Float(u)
        pmf = dr.zeros(jt.Float, n)
        if t.infinite_distr is not None:
            slot, u_inf, pmf_inf = t.infinite_distr.sample_reuse(_remap(u, 0.0, jt.Float(p_inf)), to_inf)
            light = dr.select(to_inf, dr.gather(jt.UInt32, t.infinite_items, slot, to_inf), light)
            u_out = dr.select(to_inf, u_inf, u_out)
            pmf = dr.select(to_inf, p_inf * pmf_inf, pmf)
        if len(t.finite):
            finite = active & ~to_inf
            c = self.choose_bounded(it, _remap(u, p_inf, jt.Float(1.0 - p_inf)) if p_inf else u, finite)
            light = dr.select(finite, c.light, light)
            u_out = dr.select(finite, c.u, u_out)
            pmf = dr.select(finite, (1.0 - p_inf) * c.pmf if p_inf else c.pmf, pmf)
        ok = active & (pmf > 0)
        light = dr.select(ok, light, 0)
        emitter = dr.gather(jt.UInt32, t.emitter, light, ok)
        prim = dr.gather(jt.UInt32, t.prim, light, ok)
        return emitter, prim, u_out, dr.select(ok, pmf, 0.0)

    def pmf(self, it, emitter, prim, active):
        t = self.table
        light = t.light_of(emitter, prim, active)
        n = dr.width(light)
        pmf = dr.zeros(jt.Float, n)
        if t.infinite_distr is not None:
            slot = dr.gather(jt.UInt32, t.infinite_slot, light, active)
            inf = active & (slot != INVALID)
            pmf = dr.select(inf, t.p_infinite * t.infinite_distr.pmf(slot, inf), pmf)
        if len(t.finite):
            bounded = self.pmf_bounded(it, light, active)
            pmf = pmf + (1.0 - t.p_infinite) * bounded if t.p_infinite else bounded
        return dr.select(active, pmf, 0.0)


class PowerLightSampler(_SplitSampler):
    """Bounded lights ∝ power Φ (pbrt's PowerLightSampler), independent of the reference point."""

    def __init__(self, table: LightTable):
        super().__init__(table)
        if len(table.finite):
            self.distr = DiscreteDistribution(table.bounds.phi[table.finite], "light powers")
            slot = np.full(table.size, INVALID, np.uint32)
            slot[table.finite] = np.arange(len(table.finite), dtype=np.uint32)
            self.slot = jt.uints(slot)
            self.lights = jt.uints(table.finite)

    def choose_bounded(self, it, u, active):
        slot, u_re, pmf = self.distr.sample_reuse(u, active)
        return Choice(dr.gather(jt.UInt32, self.lights, slot, active), u_re, pmf)

    def pmf_bounded(self, it, light, active):
        slot = dr.gather(jt.UInt32, self.slot, light, active)
        ok = active & (slot != INVALID)
        return dr.select(ok, self.distr.pmf(dr.select(ok, slot, 0), ok), 0.0)


LEAF = np.uint32(1 << 31)   # link bit: the link names a light of the table, not a record


@dataclass
class Descent:
    """Traversal of the light BVH while sampling."""
    record: object   # jt.UInt32, the children of the current interior node; at the end the
                     # link to the light reached (pmf 0: none)
    u: object        # jt.Float, re-scaled at each node
    pmf: object      # jt.Float, product of the child probabilities so far
    active: object   # jt.Bool, at an interior node with a child of nonzero importance


@dataclass
class Walk:
    """Walk from the root to a given light's leaf along its bit trail."""
    record: object   # jt.UInt32
    trail: object    # jt.UInt32, remaining bits: 1 = second child
    pmf: object      # jt.Float
    active: object   # jt.Bool


@dataclass
class Children:
    """The two children of interior nodes: their importance and links."""
    i0: object      # jt.Float
    i1: object
    link0: object   # jt.UInt32, the child's record, or its light | LEAF
    link1: object

    def probabilities(self, active):
        """-> (whether a child has importance, P(first), P(second)): I_c / (I_0 + I_1)."""
        total = self.i0 + self.i1
        ok = active & (total > 0)
        inv_total = dr.rcp(dr.select(ok, total, 1.0))
        return ok, self.i0 * inv_total, self.i1 * inv_total


class BVHLightSampler(_SplitSampler):
    """Bounded lights by descending the light BVH: at each node, child c with probability
    I_c / (I_0 + I_1), I the importance of its bounds at the reference point.

    Interior node r (depth-first numbering of the interior nodes) is the record of its two
    children's packed bounds (light_bounds.pack, rows 2r and 2r + 1), whose link is the
    child's record or, with the LEAF bit, its light: one step fetches six Array4f from one
    index, with no dependent gather. A tree of one light keeps that light's row alone."""

    def __init__(self, table: LightTable):
        super().__init__(table)
        if not len(table.finite):
            return
        tree = build_light_tree(table.bounds.take(table.finite))
        leaf = np.asarray(tree.leaf)
        child = np.asarray(tree.child, np.int64)
        nodes = tree.bounds
        record = np.cumsum(~leaf) - 1                    # interior node -> its record
        rows = pack(nodes, np.where(leaf, table.finite[np.where(leaf, child, 0)] | LEAF, record))
        inner = np.flatnonzero(~leaf)
        if len(inner):
            rows = np.stack([rows[inner + 1], rows[child[inner]]], axis=1)   # first, second child
        self.records = jt.packet_floats(rows)
        self.single = not len(inner)
        self.depth = tree.depth
        trail = np.zeros(table.size, np.uint32)
        in_tree = np.zeros(table.size, bool)
        trail[table.finite] = tree.trail
        in_tree[table.finite] = True
        self.trail = jt.uints(trail)
        self.in_tree = jt.bools(in_tree)
        self.all_in_tree = bool(in_tree.all())
        self.two_sided = bool(nodes.two_sided.any())     # else importance skips |cos θ_w|

    def _children(self, record, x: Shading, active) -> Children:
        b0 = PackedBounds.gather(self.records, 2 * record, active)
        b1 = PackedBounds.gather(self.records, 2 * record + 1, active)
        return Children(importance(b0, x, self.two_sided), importance(b1, x, self.two_sided), b0.link, b1.link)

    def _single(self, x: Shading, active, n):
        """The one light's pmf (1 or 0) and light, for n lanes."""
        b = PackedBounds.gather(self.records, dr.zeros(jt.UInt32, n), active)
        return dr.select(active & (importance(b, x, self.two_sided) > 0), 1.0, 0.0), b.link & ~LEAF

    def choose_bounded(self, it, u, active):
        x = Shading.of(it)
        n = dr.width(u)
        if self.single:
            pmf, light = self._single(x, active, n)
            return Choice(light, jt.Float(u), pmf)
        s = Descent(dr.zeros(jt.UInt32, n), jt.Float(u), dr.full(jt.Float, 1.0, n), jt.Bool(active))

        def step(s: Descent) -> Descent:
            c = self._children(s.record, x, s.active)
            ok, p0, p1 = c.probabilities(s.active)
            go1 = s.u >= p0
            p = dr.select(go1, p1, p0)                    # > 0 unless ok is false
            link = dr.select(go1, c.link1, c.link0)
            # a failed lane (p0 = p1 = 0) leaves with pmf 0; its other fields do not matter
            return Descent(link, _remap(s.u, dr.select(go1, p0, 0.0), p), s.pmf * p, ok & ((link & LEAF) == 0))
        s, = dr.while_loop((s,), lambda s: s.active, lambda s: (step(s),), label="light_bvh_sample")
        return Choice(s.record & ~LEAF, s.u, dr.select(active, s.pmf, 0.0))

    def pmf_bounded(self, it, light, active):
        x = Shading.of(it)
        n = dr.width(light)
        in_tree = active & (dr.full(jt.Bool, True, n) if self.all_in_tree
                            else dr.gather(jt.Bool, self.in_tree, light, active))
        if self.single:
            return self._single(x, in_tree, n)[0]
        s = Walk(dr.zeros(jt.UInt32, n), dr.gather(jt.UInt32, self.trail, light, in_tree),
                 dr.full(jt.Float, 1.0, n), jt.Bool(in_tree))

        def step(s: Walk) -> Walk:
            c = self._children(s.record, x, s.active)
            ok, p0, p1 = c.probabilities(s.active)
            go1 = (s.trail & 1) == 1
            p = dr.select(go1, p1, p0)
            link = dr.select(go1, c.link1, c.link0)
            return Walk(link, s.trail >> 1, s.pmf * p, ok & ((link & LEAF) == 0))
        s, = dr.while_loop((s,), lambda s: s.active, lambda s: (step(s),), label="light_bvh_pmf")
        return dr.select(in_tree, s.pmf, 0.0)
