"""A readable reference volumetric path tracer: analog delta tracking in one colour channel,
phase and BSDF sampling only, as pbrt-v4's SimpleVolPathIntegrator.

============= ======= ======= ===================================================================
Parameter     Type    Default Meaning
============= ======= ======= ===================================================================
max_depth     integer -1      longest path in scattering events (surface or medium; null
                              surfaces and null collisions do not count); -1: unbounded
rr_depth      integer 5       Russian roulette after real events from this depth on
hide_emitters boolean false   emitters seen directly by the camera (or through null surfaces)
                              are black
============= ======= ======= ===================================================================

It estimates what volpath estimates, with none of its variance reduction, so that volpath
can be checked against it. Each path follows one colour channel c, drawn uniformly (pbrt's
"terminate secondary wavelengths"), and returns 3 L_c in channel c and 0 elsewhere. In a
medium, a tentative collision at t = -log(1 - ξ) / m̄_c ahead of the next surface is, with
the probabilities of channel c,

    absorption  P_a = σa_c / m̄_c   the path ends (pbr's media emit nothing),
    scattering  P_s = σs_c / m̄_c   the phase function picks the new direction (β ·= its weight),
    null        P_n = σn_c / m̄_c   the path goes on unchanged,

so that β stays the product of the phase and BSDF weights: the estimator is analog in
channel c. A surface adds β Le of the emitter it carries (or the environment, on a miss),
without emitter sampling or MIS, and BSDF sampling continues the path; crossing a shape with
media changes the path's medium as in volpath. Differences from pbrt-v4: surfaces scatter by
their BSDFs (pbrt's refuses all but null interfaces), and Russian roulette (q = min(max β,
0.95)) follows real events past rr_depth.

Without emitter sampling it sees only the light a path can reach: no point, spot or
directional lights, and no environment behind an unbounded medium (a path in it always
collides; volpath reaches that environment by emitter sampling alone). Elsewhere its image
is volpath's, with more noise (tests/test_simplevolpath.py).
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr

from .. import jit as jt
from ..bsdfs.base import BSDFFlags, has_flag
from ..interaction import INVALID
from ..phase.base import PhaseFunctionContext
from ..ray import Ray
from ..registry import register
from .base import Integrator, next_1d, next_2d
from .volumetric import index_spectrum, sample_channel, with_maxt


@dataclass
class SimpleVolState:
    """What the path loop carries from one event to the next."""
    active: object              # jt.Bool, lanes still tracing
    ray: Ray
    medium: object              # jt.UInt32, the medium the ray travels in (INVALID: vacuum)
    beta: object                # jt.Spectrum, β: product of the phase and BSDF weights
    L: object                   # jt.Spectrum, radiance so far
    depth: object               # jt.UInt32, scattering events so far
    valid_ray: object           # jt.Bool, the path met something (for the film's alpha)
    rng: object


@register("integrator", "simplevolpath")
class SimpleVolPathIntegrator(Integrator):
    def __init__(self, props):
        self._read_common(props)
        self._read_depths(props)

    def sample(self, scene, rng, ray, active=True):
        n = dr.width(ray.o)
        active = jt.Bool(active) | dr.zeros(jt.Bool, n)
        channel = sample_channel(rng)
        s = SimpleVolState(
            active=active & (self.max_depth > 0),
            ray=Ray(jt.Array3f(ray.o), jt.Array3f(ray.d), jt.Float(ray.maxt) + dr.zeros(jt.Float, n), ray.time),
            medium=dr.full(jt.UInt32, scene.sensor_medium(), n), beta=dr.full(jt.Spectrum, 1.0, n),
            L=dr.zeros(jt.Spectrum, n), depth=dr.zeros(jt.UInt32, n),
            valid_ray=dr.full(jt.Bool, (not self.hide_emitters) and scene.environment is not None, n), rng=rng)
        s, = dr.while_loop((s,), lambda s: s.active, lambda s: (self._event(scene, channel, s),),
                           label="simplevolpath")
        # Channel c's estimate, over its probability 1/3
        one_hot = jt.Spectrum(dr.select(channel == 0, 3.0, 0.0), dr.select(channel == 1, 3.0, 0.0),
                              dr.select(channel == 2, 3.0, 0.0))
        return s.L * one_hot, s.valid_ray

    def _event(self, scene, channel, s: SimpleVolState) -> SimpleVolState:
        """The next event along the path: a collision in its medium, or the surface ahead."""
        media = scene.media
        si = scene.ray_intersect(s.ray, s.active)
        collided = dr.zeros(jt.Bool, dr.width(s.active))
        if len(media) > 0:
            # A tentative collision before the surface, against channel c's majorant
            in_medium = s.active & (s.medium != INVALID)
            mei = media.sample_interaction(s.medium, with_maxt(s.ray, si.t), next_1d(s.rng), channel, in_medium)
            mei.time = s.ray.time
            collided = in_medium & mei.is_valid()
            s = self._collision(scene, channel, s, mei, collided)
        return self._surface(scene, s, si, s.active & ~collided)

    def _collision(self, scene, channel, s: SimpleVolState, mei, collided) -> SimpleVolState:
        """Absorption, scattering or a null collision, drawn with channel c's probabilities."""
        media = scene.media
        m = index_spectrum(mei.combined_extinction, channel)
        p_absorb = index_spectrum(mei.sigma_t - mei.sigma_s, channel) / m
        p_scatter = index_spectrum(mei.sigma_s, channel) / m
        u = next_1d(s.rng)
        absorbed = collided & (u < p_absorb)
        scattered = collided & ~absorbed & (u < p_absorb + p_scatter)
        null = collided & ~absorbed & ~scattered

        # Scattering: a new direction from the phase function, β ·= its weight f / p
        ctx = PhaseFunctionContext(sampler=s.rng)
        wo, phase_weight, phase_pdf = media.phase_sample(ctx, mei, next_1d(s.rng), next_2d(s.rng), scattered)
        scattered &= phase_pdf > 0
        s.beta = dr.select(scattered, s.beta * phase_weight, s.beta)
        s.depth = dr.select(scattered, s.depth + 1, s.depth)
        s.valid_ray |= scattered

        # A null collision goes on along the same ray from the collision point
        s.ray = dr.select(scattered, mei.spawn_ray(wo), dr.select(null, Ray(mei.p, s.ray.d, s.ray.maxt, s.ray.time), s.ray))
        s.active &= ~collided | ((scattered & (s.depth < self.max_depth)) | null)
        s.active &= self._roulette(s, scattered)
        return s

    def _surface(self, scene, s: SimpleVolState, si, at_surface) -> SimpleVolState:
        """A surface (or the environment): its emission, then the BSDF sample."""
        # Emission of the emitter the path reached, counted in full (no emitter sampling)
        em_idx = scene.emitter_index(si)
        seen = at_surface & (em_idx != INVALID)
        if self.hide_emitters:
            seen &= s.depth != 0
        s.L = dr.select(seen, dr.fma(s.beta, scene.eval_emitter(em_idx, si, seen), s.L), s.L)

        # BSDF sampling continues the path; a null surface is no scattering event
        on = at_surface & si.is_valid()
        bs, bsdf_w = scene.bsdf_sample(si, next_1d(s.rng), next_2d(s.rng), on)
        on &= bs.pdf > 0
        s.beta = dr.select(on, s.beta * bsdf_w, s.beta)
        s.ray = dr.select(on, si.spawn_ray(si.to_world(bs.wo)), s.ray)
        real = on & ~has_flag(bs.sampled_type, BSDFFlags.Null)
        s.depth = dr.select(real, s.depth + 1, s.depth)
        s.valid_ray |= real

        # Crossing a shape with media: the medium on the side the new direction points into
        if len(scene.media) > 0:
            crossing = on & scene.is_medium_transition(si)
            s.medium = dr.select(crossing, scene.target_medium(si, s.ray.d), s.medium)
        s.active &= ~at_surface | (on & (s.depth < self.max_depth))
        s.active &= self._roulette(s, real)
        return s

    def _roulette(self, s: SimpleVolState, active):
        """Russian roulette after a real event in the lanes of ``active``, past rr_depth: survive
        with q = min(max β, 0.95), β /= q -> the lanes that go on."""
        q = dr.minimum(dr.max(s.beta), 0.95)
        rr_active = active & (s.depth >= self.rr_depth)
        survive = ~rr_active | (next_1d(s.rng) < q)
        s.beta = dr.select(rr_active & survive, s.beta / q, s.beta)
        return survive
