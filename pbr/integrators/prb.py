"""Path replay backpropagation with next-event estimation and MIS, as Mitsuba's `prb`.

============= ======= ======= ==============================================================
Parameter     Type    Default Meaning
============= ======= ======= ==============================================================
max_depth     integer 6       longest path, in vertices (1: emitters seen directly); -1:
                              unbounded
rr_depth      integer 5       depth from which Russian roulette may end paths, >= 1
hide_emitters boolean false   emitters seen directly by the camera are black
emitter_      string  auto    how next-event estimation chooses an emitter (as `path`'s)
sampler
============= ======= ======= ==============================================================

Its primal pass is `path`'s estimator, vertex by vertex and random number by random number
(the same image for the same max_depth); its forward and backward passes replay the path
(pbr.integrators.ad, Vicini et al. 2021) for pbr.render(scene, params=...). Detached
sampling, no projective terms: derivatives with respect to geometry (vertex positions,
transforms) miss the boundary terms of silhouettes and shadows; RGB mode only.
"""
from __future__ import annotations

import drjit as dr

from ..bsdfs.base import BSDFFlags, has_flag
from ..registry import register
from .ad import propagate, relative_grad
from .base import hit_direction_sample, mis_weight, next_1d, next_2d, russian_roulette
from .replay import ReplayIntegrator, ReplayState, intersect


@register("integrator", "prb")
class PRBIntegrator(ReplayIntegrator):
    label = "prb"

    def _bounce(self, scene, s: ReplayState, mode, footprint) -> ReplayState:
        """One vertex: its emission, an emitter sample, the next direction (as `path`'s), and
        in the replay the vertex's part of the derivative."""
        primal = mode == dr.ADMode.Primal
        rng, beta, L, depth = s.rng, s.beta, s.L, s.depth
        si = intersect(scene, s, footprint)

        # Emission at the vertex, MIS-weighted against emitter sampling from the previous vertex
        em_idx = scene.emitter_index(si)
        if self.hide_emitters:
            em_idx = dr.select(depth == 0, 0xFFFFFFFF, em_idx)
        ds = hit_direction_sample(scene, si, s.prev, em_idx)
        em_pdf = dr.select(s.prev_delta, 0.0, scene.pdf_emitter_direction(s.prev, ds, ~s.prev_delta))
        dL = s.dL
        with dr.resume_grad(when=not primal):
            Le = scene.eval_emitter(em_idx, si, s.prev_pdf > 0) * mis_weight(s.prev_pdf, em_pdf)
            if not primal:      # each term's derivative right after its dispatch (ad.propagate)
                Le_c = beta * Le
                dL = propagate(mode, dL, Le_c)

        active_next = (depth + 1 < self.max_depth) & si.is_valid()
        active_em = active_next & has_flag(scene.bsdf_flags(si), BSDFFlags.Smooth)

        # Next-event estimation: one emitter sample, weighted against BSDF sampling
        u_em = next_2d(rng)
        with dr.resume_grad(when=not primal):     # radiance/pdf attached to the emitters' parameters
            ds_em, em_w = scene.sample_emitter_direction(si.interaction(), u_em, active_em)
            ok = active_em & (ds_em.pdf != 0)
            f_em, pdf_bsdf = scene.bsdf_eval_pdf(si, si.to_local(ds_em.d), ok)
            # detached, as the BSDF-sampled hit's weight: their sum stays 1 under ∂
            mis_em = dr.select(ds_em.delta, 1.0, mis_weight(ds_em.pdf, dr.detach(pdf_bsdf)))
            Ld = f_em * em_w * mis_em
            if not primal:
                Ld_c = dr.select(ok, beta * Ld, 0.0)
                dL = propagate(mode, dL, Ld_c)

        # BSDF sampling picks the continuation (detached)
        bs, bsdf_w = scene.bsdf_sample(si, next_1d(rng), next_2d(rng), active_next)
        if primal:              # `path`'s operations, in its order
            L = dr.fma(beta, Le, L)
            L = dr.select(ok, dr.fma(beta, Ld, L), L)
        else:
            L = L - dr.detach(Le_c) - dr.detach(Ld_c)
        beta_next = beta * bsdf_w
        eta = s.eta * bs.eta
        depth = dr.select(si.is_valid(), depth + 1, depth)

        # Russian roulette: survive with q = min(max β · η², 0.95), reweight by 1/q
        beta_next, active = russian_roulette(beta_next, eta, depth, self.rr_depth, rng, active_next)

        if not primal:          # the light beyond the vertex, L·∂f/f, as the third term
            with dr.resume_grad():
                f, _ = scene.bsdf_eval_pdf(si, bs.wo, active_next & (bs.pdf > 0))
                dL = propagate(mode, dL, L * relative_grad(f))
        return ReplayState(ray=si.spawn_ray(si.to_world(bs.wo)), rng=rng, beta=beta_next, L=L, dL=dL,
                           eta=eta, depth=depth, prev=si.interaction(), prev_pdf=bs.pdf,
                           prev_delta=has_flag(bs.sampled_type, BSDFFlags.Delta), active=active)
