"""Basic path replay backpropagation, as Mitsuba's `prb_basic`: BSDF sampling only.

============= ======= ======= ==============================================================
Parameter     Type    Default Meaning
============= ======= ======= ==============================================================
max_depth     integer 6       longest path, in vertices (1: emitters seen directly); -1:
                              unbounded
rr_depth      integer 5       accepted (Mitsuba's ADIntegrator reads it), >= 1; unused: no
                              Russian roulette
hide_emitters boolean false   emitters seen directly by the camera are black
============= ======= ======= ==============================================================

No next-event estimation, no MIS, no Russian roulette: a path gathers the emission of the
surfaces and environment its BSDF samples reach, Σ_k β_k·Le_k, the same expectation as
`path`'s with more noise. Its forward and backward passes replay the path as `prb`'s
(pbr.integrators.ad): at vertex k, ∂(β_k·Le_k) and L·∂f_k/f_k for the light beyond it. RGB
mode only; no boundary terms (geometry gradients are interior ones).
"""
from __future__ import annotations

import drjit as dr

from ..bsdfs.base import BSDFFlags, has_flag
from ..registry import register
from .ad import propagate, relative_grad
from .base import next_1d, next_2d
from .replay import ReplayIntegrator, ReplayState, intersect


@register("integrator", "prb_basic")
class BasicPRBIntegrator(ReplayIntegrator):
    label = "prb_basic"

    def _bounce(self, scene, s: ReplayState, mode, footprint) -> ReplayState:
        """One vertex: its emission, then the BSDF-sampled direction; in the replay the
        vertex's part of the derivative."""
        primal = mode == dr.ADMode.Primal
        rng, beta, L, depth, dL = s.rng, s.beta, s.L, s.depth, s.dL
        si = intersect(scene, s, footprint)
        em_idx = scene.emitter_index(si)
        if self.hide_emitters:
            em_idx = dr.select(depth == 0, 0xFFFFFFFF, em_idx)
        with dr.resume_grad(when=not primal):
            Le = beta * scene.eval_emitter(em_idx, si, s.active)
        active_next = (depth + 1 < self.max_depth) & si.is_valid()
        bs, bsdf_w = scene.bsdf_sample(si, next_1d(rng), next_2d(rng), active_next)
        if primal:
            L = L + Le
        else:
            with dr.resume_grad():
                dL = propagate(mode, dL, Le)
            L = L - dr.detach(Le)
        beta = beta * bsdf_w
        depth = dr.select(si.is_valid(), depth + 1, depth)
        active = active_next & (dr.max(beta) != 0)
        if not primal:          # the light beyond the vertex, L·∂f/f
            with dr.resume_grad():
                f, _ = scene.bsdf_eval_pdf(si, bs.wo, active_next & (bs.pdf > 0))
                dL = propagate(mode, dL, L * relative_grad(f))
        return ReplayState(ray=si.spawn_ray(si.to_world(bs.wo)), rng=rng, beta=beta, L=L, dL=dL,
                           eta=s.eta * bs.eta, depth=depth, prev=si.interaction(), prev_pdf=bs.pdf,
                           prev_delta=has_flag(bs.sampled_type, BSDFFlags.Delta), active=active)
