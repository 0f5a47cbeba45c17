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
from .light_bounds import LightBounds, NodeBounds, importance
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
        to_inf = active & (u < p_inf)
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
            c = self.choose_bounded(it, _remap(u, p_inf, jt.Float(1.0 - p_inf)), finite)
            light = dr.select(finite, c.light, light)
            u_out = dr.select(finite, c.u, u_out)
            pmf = dr.select(finite, (1.0 - p_inf) * c.pmf, pmf)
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
            pmf = pmf + (1.0 - t.p_infinite) * self.pmf_bounded(it, light, active)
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


@dataclass
class Descent:
    """Traversal of the light BVH while sampling."""
    node: object     # jt.UInt32
    u: object        # jt.Float, re-scaled at each node
    pmf: object      # jt.Float, product of the child probabilities so far
    level: object    # jt.UInt32, depth of node
    active: object   # jt.Bool, at an interior node with a child of nonzero importance


@dataclass
class Walk:
    """Walk from the root to a given light's leaf along its bit trail."""
    node: object     # jt.UInt32
    trail: object    # jt.UInt32, remaining bits: 1 = second child
    pmf: object      # jt.Float
    level: object    # jt.UInt32
    active: object   # jt.Bool


class BVHLightSampler(_SplitSampler):
    """Bounded lights by descending the light BVH: at each node, child c with probability
    I_c / (I_0 + I_1), I the importance of its bounds at the reference point."""

    def __init__(self, table: LightTable):
        super().__init__(table)
        if not len(table.finite):
            return
        tree = build_light_tree(table.bounds.take(table.finite))
        nodes = LightBounds.concatenate(tree.bounds)
        leaf = np.asarray(tree.leaf)
        child = np.asarray(tree.child, np.uint32)
        child[leaf] = table.finite[child[leaf]]          # leaves name lights of the table

        def vec(a):
            return jt.Array3f(*(jt.Float(a[:, k].astype(np.float32)) for k in range(3)))
        def flt(a):
            return jt.Float(a.astype(np.float32))
        self.nodes = NodeBounds(vec(nodes.lo), vec(nodes.hi), vec(nodes.w), flt(nodes.phi), flt(nodes.cos_o),
                                flt(nodes.cos_e), jt.bools(nodes.two_sided))
        self.child = jt.uints(child)
        self.leaf = jt.bools(leaf)
        self.depth = tree.depth
        self.node_count = len(leaf)
        trail = np.zeros(table.size, np.uint32)
        in_tree = np.zeros(table.size, bool)
        for i, bits in tree.trail.items():
            trail[table.finite[i]] = bits
            in_tree[table.finite[i]] = True
        self.trail = jt.uints(trail)
        self.in_tree = jt.bools(in_tree)

    def _importance(self, node, it, active):
        b = NodeBounds(*(dr.gather(type(v), v, node, active) for v in
                         (self.nodes.lo, self.nodes.hi, self.nodes.w, self.nodes.phi, self.nodes.cos_o,
                          self.nodes.cos_e, self.nodes.two_sided)))
        return importance(b, it.p, it.n)

    def _children(self, node, it, active):
        """-> (second child, I_0, I_1) of interior nodes."""
        second = dr.gather(jt.UInt32, self.child, node, active)
        return second, self._importance(node + 1, it, active), self._importance(second, it, active)

    def _root_pmf(self, it, active):
        """1 if the root is an interior node or a leaf of nonzero importance, else 0."""
        root = dr.zeros(jt.UInt32, dr.width(active))
        if self.node_count > 1:
            return dr.full(jt.Float, 1.0, dr.width(active))
        return dr.select(self._importance(root, it, active) > 0, 1.0, 0.0)

    def choose_bounded(self, it, u, active):
        n = dr.width(u)
        pmf = self._root_pmf(it, active)
        s = Descent(dr.zeros(jt.UInt32, n), jt.Float(u), pmf, dr.zeros(jt.UInt32, n),
                    jt.Bool(active) & (self.node_count > 1) & (pmf > 0))

        def step(s: Descent) -> Descent:
            second, i0, i1 = self._children(s.node, it, s.active)
            total = i0 + i1
            ok = s.active & (total > 0)
            p0 = i0 / dr.select(ok, total, 1.0)
            go1 = s.u >= p0
            p = dr.select(go1, i1, i0) / dr.select(ok, total, 1.0)
            node = dr.select(go1, second, s.node + 1)
            u = dr.select(go1, _remap(s.u, p0, 1.0 - p0), _remap(s.u, 0.0, p0))
            pmf = dr.select(ok, s.pmf * p, 0.0)
            active = ok & ~dr.gather(jt.Bool, self.leaf, node, ok)
            return Descent(dr.select(ok, node, s.node), dr.select(ok, u, s.u), dr.select(s.active, pmf, s.pmf),
                           s.level + 1, active)
        s, = dr.while_loop((s,), lambda s: s.active & (s.level < self.depth), lambda s: (step(s),),
                           label="light_bvh_sample")
        light = dr.gather(jt.UInt32, self.child, s.node, active)
        return Choice(light, s.u, dr.select(active, s.pmf, 0.0))

    def pmf_bounded(self, it, light, active):
        in_tree = active & dr.gather(jt.Bool, self.in_tree, light, active)
        n = dr.width(light)
        pmf = self._root_pmf(it, in_tree)
        s = Walk(dr.zeros(jt.UInt32, n), dr.gather(jt.UInt32, self.trail, light, in_tree), pmf,
                 dr.zeros(jt.UInt32, n), in_tree & (self.node_count > 1) & (pmf > 0))

        def step(s: Walk) -> Walk:
            second, i0, i1 = self._children(s.node, it, s.active)
            total = i0 + i1
            go1 = (s.trail & 1) == 1
            ok = s.active & (total > 0)
            p = dr.select(go1, i1, i0) / dr.select(ok, total, 1.0)
            node = dr.select(go1, second, s.node + 1)
            pmf = dr.select(ok, s.pmf * p, 0.0)
            active = ok & ~dr.gather(jt.Bool, self.leaf, node, ok)
            return Walk(dr.select(s.active, node, s.node), s.trail >> 1, dr.select(s.active, pmf, s.pmf),
                        s.level + 1, active)
        s, = dr.while_loop((s,), lambda s: s.active & (s.level < self.depth), lambda s: (step(s),),
                           label="light_bvh_pmf")
        return dr.select(in_tree, s.pmf, 0.0)
