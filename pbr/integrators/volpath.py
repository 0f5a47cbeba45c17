"""Volumetric path tracer with null-scattering delta tracking, as Mitsuba's `volpath`.

============= ======= ======= ===================================================================
Parameter     Type    Default Meaning
============= ======= ======= ===================================================================
max_depth     integer -1      longest path in scattering events (surface or medium; null
                              surfaces and null collisions do not count); -1: unbounded
rr_depth      integer 5       Russian roulette from this depth on
hide_emitters boolean false   emitters seen directly by the camera (or through null surfaces)
                              are black
============= ======= ======= ===================================================================

A path lives in a medium (an index into ``scene.media``; INVALID: vacuum), set by the
sensor and changed by crossing a shape that has an interior or exterior medium
(exterior when the new direction leaves along the geometric normal). Inside a medium,
a tentative collision at t = -log(1 - ξ) / m̄_c is sampled against the majorant m̄ of
one colour channel c (drawn once per path, uniformly). With σn = m̄ - σt, a collision is
null with probability P_n = mean(σn / m̄): the ray goes on unchanged; otherwise it
scatters with throughput σs / mean(σt / m̄). Media with spectral extinction weight the
throughput by the free-flight transmittance over its pdf in channel c (the "one channel
sampled, all channels weighted" estimator of Mitsuba's RGB variants).

    L = Σ_vertices β · (Le weighted by MIS + emitter sample · f · T / p),   β ·= f / p per event

where f / p is σs / mean(σt / m̄) at a real collision, the phase or BSDF weight at a
scattering vertex, σn / P_n at a null collision and T / p_c over a free flight (spectral
extinction only). The tracking, the shadow ray and the bounce's bookkeeping are
pbr.integrators.volumetric's; ``Throughput`` says how each event changes β.

At medium and surface vertices, one emitter sample is combined with phase or BSDF
sampling by the power heuristic. The shadow ray is traced by ratio tracking through
media (weight σn / m̄ per null collision) and through null boundaries (weight
eval_null_transmission: null, mask, thindielectric), so a stencil shape with a null
BSDF bounding a medium costs nothing. On surfaces without media, volpath is path.

Differences from Mitsuba 3.9.1's loop structure, not its estimator: null collisions are
iterated in their own loop (``volumetric.track``) rather than one path-loop iteration each,
so Russian roulette is not applied at null collisions; the scattering and surface steps are
``dr.if_stmt`` branches (packets without such lanes skip them); and medium and surface lanes
share one BVH query per bounce. The initial medium is that of ``scene.sensors[0]``.

In spectral and mono mode β is of the mode's Spectrum and free flights are sampled in
channel 0, the first wavelength, with no channel drawn (Mitsuba's volpath in its spectral and
mono variants; pbr.integrators.volumetric).

Dispersion (pbr.spectral.dispersion): at the first surface vertex whose BSDF is Dispersive,
before its emitter sample, β ·= (4, 0, 0, 0) (pbr.spectral.wavelengths.terminate_secondary),
as ``path`` does. From there on λ₀ alone counts; it is the channel free flights are sampled
in, and every weight of β₀ (T₀ / p₀ per free flight, σs,₀ / mean(σt / m̄) at a real collision,
σn,₀ / P_n at a null one) is channel 0's own over the density that was actually sampled, so
β₀ stays an unbiased estimate of λ₀'s throughput.
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..spectral.wavelengths import terminate_secondary
from ..bsdfs.base import BSDFFlags, has_flag
from ..phase.base import PhaseFunctionContext
from ..registry import register
from . import volumetric as vol
from .base import Integrator, disperses, mis_weight, next_1d, next_2d
from .volumetric import MediumPathState, Tracing, channel_mean, index_spectrum


class Throughput:
    """volpath's weights policy (pbr.integrators.volumetric): the throughput β, a jt.Spectrum."""
    label = "volpath"

    @staticmethod
    def free_flight(beta, tr, pdf, channel, active):
        """β ·= T / p_c: the free flight's transmittance over its pdf in the sampled channel."""
        tr_pdf = index_spectrum(pdf, channel)
        return dr.select(active, beta * dr.select(tr_pdf > 0, tr / tr_pdf, 0.0), beta)

    @staticmethod
    def null_collision(beta, mei, null_prob, channel, spectral, grey):
        """Delta tracking: β ·= σn / P_n (spectral); grey media keep β (σn / m̄ = P_n)."""
        return dr.select(spectral, beta * mei.sigma_n / null_prob, beta)

    @staticmethod
    def tracking(beta, null):
        return null

    @staticmethod
    def shadow_null_collision(beta, mei, null_prob, channel, spectral, grey):
        """Ratio tracking: T ·= σn (spectral: the pdf is divided out already), σn / m̄ (grey)."""
        beta = dr.select(spectral, beta * mei.sigma_n, beta)
        return dr.select(grey, beta * mei.sigma_n / mei.combined_extinction, beta)

    @staticmethod
    def null_surface(beta, t_null, channel, active):
        return dr.select(active, beta * t_null, beta)

    @staticmethod
    def shadow_alive(beta):
        return dr.any(beta != 0)


@dataclass
class VolpathState(MediumPathState):
    """volpath's loop state: the common one (volumetric.MediumPathState) and β."""
    beta: object                # jt.Spectrum, β: path throughput
    last_pdf: object            # jt.Float, pdf of the direction sampled at last_scatter
    terminated: object = None   # jt.Bool: secondary wavelengths terminated (dispersive scenes)


@register("integrator", "volpath")
class VolumetricPathIntegrator(Integrator):
    modes = ALL_MODES
    follows_dispersion = True

    def __init__(self, props):
        self._read_common(props)
        self._read_depths(props)

    def sample(self, scene, rng, ray, active=True):
        n = dr.width(ray.o)
        active = jt.Bool(active) | dr.zeros(jt.Bool, n)
        t = Tracing.start(scene, rng, self.hide_emitters, ray.wavelengths)
        s = VolpathState.start(scene, rng, ray, active, self.hide_emitters,
                               beta=dr.full(scene.mode.Spectrum, 1.0, n), last_pdf=dr.full(jt.Float, 1.0, n),
                               terminated=dr.zeros(jt.Bool, n) if disperses(scene) else None)
        s, = dr.while_loop((s,), lambda s: s.active, lambda s: (self._bounce(t, s),), label="volpath")
        return s.L, s.valid_ray

    def _bounce(self, t: Tracing, s: VolpathState) -> VolpathState:
        """One scattering event: Russian roulette, the free flight, then the medium or surface vertex."""
        # Russian roulette past rr_depth: survive with q = min(max β · η², 0.95), reweight by 1/q
        s.active &= dr.any(s.beta != 0)
        q = dr.minimum(dr.max(s.beta) * dr.square(s.eta), 0.95)
        rr_active = s.depth > self.rr_depth
        rr_continue = next_1d(s.rng) < q
        s.beta = dr.select(rr_active, s.beta / q, s.beta)
        s.active &= ~rr_active | rr_continue
        s.active &= s.depth < self.max_depth

        # Free flight to a real collision in a medium, or to the next surface; the vertex there
        s, beta, flight = vol.advance(t, s, s.beta, Throughput, self.max_depth)
        s.beta = beta
        return vol.vertex(t, s, flight, self._scatter, self._surface, Throughput.label)

    def _scatter(self, t: Tracing, s: VolpathState, mei, spectral, active) -> VolpathState:
        """A real collision: its albedo, an emitter sample weighted against phase sampling,
        then the phase sample."""
        # β ·= σs / mean(σt / m̄) (spectral extinction), σs / σt (grey)
        s.beta = dr.select(spectral & active,
                           s.beta * mei.sigma_s / channel_mean(mei.sigma_t / mei.combined_extinction), s.beta)
        s.beta = dr.select(~spectral & active, s.beta * mei.sigma_s / mei.sigma_t, s.beta)
        ctx = PhaseFunctionContext(sampler=s.rng)
        media = t.scene.media
        sample_emitters = vol.scatter_vertex(t, s, mei, active)

        # Emitter sampling from the collision, weighted against phase sampling
        active_e = active & sample_emitters
        emitted, ds = self._next_event(t, s, mei.interaction(), None, active_e)
        phase_val, phase_pdf = media.phase_eval_pdf(ctx, mei, ds.d, active_e)
        w = mis_weight(ds.pdf, dr.select(ds.delta, 0.0, phase_pdf))
        s.L = dr.select(active_e, dr.fma(s.beta * phase_val, emitted * w, s.L), s.L)

        # Phase function sampling picks the continuation
        wo, phase_weight, phase_pdf = media.phase_sample(ctx, mei, next_1d(s.rng), next_2d(s.rng), active)
        active &= phase_pdf > 0
        vol.turn(s, mei.spawn_ray(wo), active)
        s.last_pdf = dr.select(active, phase_pdf, s.last_pdf)
        s.beta = dr.select(active, s.beta * phase_weight, s.beta)
        return s

    def _surface(self, t: Tracing, s: VolpathState, active, intersected):
        """A surface (or the environment): its emission, an emitter sample, then the BSDF sample."""
        si = vol.surface_hit(t, s, intersected)

        # Emission, MIS-weighted against emitter sampling unless it ends a specular chain
        hit = vol.emitter_hit(t, s, si, active, self.hide_emitters)
        em_pdf = t.scene.pdf_emitter_direction(s.last_scatter, hit.ds, hit.active & ~hit.direct)
        Le = t.scene.eval_emitter(hit.index, si, hit.active)
        Le = dr.select(hit.direct, Le, Le * mis_weight(s.last_pdf, em_pdf))
        s.L = dr.select(hit.active, dr.fma(s.beta, Le, s.L), s.L)

        active &= si.is_valid()
        flags = t.scene.bsdf_flags(si)
        if s.terminated is not None:      # a dispersive BSDF here: λ₀ alone from its emitter sample on
            s.beta, s.terminated = terminate_secondary(s.beta, active & has_flag(flags, BSDFFlags.Dispersive),
                                                       s.terminated)

        # Emitter sampling at the surface, weighted against BSDF sampling
        active_e = active & has_flag(flags, BSDFFlags.Smooth) & (s.depth + 1 < self.max_depth)
        emitted, ds = self._next_event(t, s, si.interaction(), si, active_e)
        f, bsdf_pdf = t.scene.bsdf_eval_pdf(si, si.to_local(ds.d), active_e)
        w = mis_weight(ds.pdf, dr.select(ds.delta, 0.0, bsdf_pdf))
        s.L = dr.select(active_e, dr.fma(s.beta * f, emitted * w, s.L), s.L)

        # BSDF sampling picks the continuation
        bs, bsdf_w = t.scene.bsdf_sample(si, next_1d(s.rng), next_2d(s.rng), active)
        s.beta = dr.select(active, s.beta * bsdf_w, s.beta)
        non_null = vol.leave_surface(t, s, si, bs, active)
        s.last_pdf = dr.select(non_null, bs.pdf, s.last_pdf)
        return s, active

    def _next_event(self, t: Tracing, s: VolpathState, it, si, active):
        """(Le · T / pdf, DirectionSample) of one emitter sample from ``it``, its shadow ray
        ratio-tracked (``si``: the surface at ``it``, None in a medium)."""
        ds, emitter_weight, active = vol.sample_emitter(t, s.rng, it, active)
        tr = vol.transmit(t, s.rng, it, si, s.medium, ds, dr.full(t.Spectrum, 1.0, dr.width(active)),
                          Throughput, active)
        return tr * emitter_weight, ds
