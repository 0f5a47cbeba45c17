"""Volumetric path tracer with spectral MIS (Miller et al. 2019), as Mitsuba's `volpathmis`.

================ ======= ======= ===============================================================
Parameter        Type    Default Meaning
================ ======= ======= ===============================================================
max_depth        integer -1      longest path in scattering events; -1: unbounded
rr_depth         integer 5       Russian roulette from this depth on
hide_emitters    boolean false   emitters seen directly by the camera are black
use_spectral_mis boolean true    combine the three channels' free-flight sampling by MIS;
                                 false: the sampled channel's pdf alone (still with the
                                 unidirectional/emitter-sampling MIS)
================ ======= ======= ===============================================================

The transport is volpath's (null-scattering delta tracking, emitter and phase/BSDF sampling,
ratio-tracked shadow rays: pbr.integrators.volumetric, with ``RatioTracking`` as its weights
policy), but instead of a throughput the path carries ratios p/f of the
densities it was sampled with over its contribution. With spectral MIS, row i of the 3×3
matrix ``p_over_f`` holds p_c / f_i for every channel c, as if channel c's majorant had
been sampled; channel i's weight is then 3 / Σ_c p_c/f_i: the one-sample MIS of the three
channel strategies (balance heuristic), so a spectrally varying σt is not sampled by a
single, possibly poor, channel. ``p_over_f_nee`` is the same ratio for the path that ends
with an emitter sample at its last real vertex: emission is weighted by
3 / Σ_c (p_c/f + p_nee,c/f) over both strategies, as Mitsuba 3 does.

As in Mitsuba 3.9.1, Russian roulette multiplies p_over_f by the survival probability q
but not p_over_f_nee, so once roulette starts the two strategies' weights no longer sum
to one and the estimate is slightly low (0.9955 Le in a white furnace with rr_depth 5,
Mitsuba and pbr alike); raise rr_depth where that matters.

In spectral and mono mode the matrix is n×n over the mode's n = 4 wavelengths (1 in mono
mode), channel i's weight n / Σ_c p_c/f_i, and free flights are sampled in channel 0 with no
channel drawn, as Mitsuba's volpathmis in its spectral and mono variants (the 4 wavelengths
are exchangeable, so the first is as good as a random one).

Dispersion (pbr.spectral.dispersion): at the first surface vertex whose BSDF is Dispersive,
before its emitter sample, the path's secondary wavelengths terminate, as in ``path``. The
exchangeability argument for the channel MIS then no longer holds: the one wavelength that
goes on is the one whose majorant sampled the free flights. So from there on a contribution
is weighted by channel 0's own ratios alone, row 0 column 0 of the matrix (the density that
was actually sampled, over f₀): 4 / (p₀/f₀) for the unidirectional path, 4 / (p₀/f₀ +
p_nee,0/f₀) for the two strategies combined, 0 for λ₁…λ₃ (the 4 of
pbr.spectral.wavelengths.terminate_secondary). The ratios themselves are updated as before.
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
from .base import Integrator, disperses, next_1d, next_2d
from .volumetric import MediumPathState, Tracing, channel_mean, index_spectrum


class SpectralWeights:
    """Mitsuba's WeightMatrix with spectral MIS: a tuple of n rows, row i = (p_c / f_i)_c, for
    the n channels of ``Spectrum`` (3 colours, 4 wavelengths or 1 luminance)."""

    def __init__(self, Spectrum):
        self.Spectrum = Spectrum
        self.n = dr.size_v(Spectrum)

    def ones(self, n):
        return tuple(dr.full(self.Spectrum, 1.0, n) for _ in range(self.n))

    def update(self, w, p, f, channel, active):
        """w[i] ·= p / f_i for each row i (non-finite ratios as 0), where active."""
        p, f = self.Spectrum(p), self.Spectrum(f)
        out = []
        for i in range(self.n):
            ratio = p / f[i]
            ratio = dr.select(dr.isfinite(ratio), ratio, 0.0) * w[i]
            out.append(dr.select(active, dr.select(dr.isnan(ratio), 0.0, ratio), w[i]))
        return tuple(out)

    @staticmethod
    def select(m, a, b):
        return tuple(dr.select(m, x, y) for x, y in zip(a, b))

    def mis(self, w, w2=None):
        """Channel i: n / Σ_c w[i]_c (over both strategies when w2 is given), 0 where undefined."""
        rows = w if w2 is None else tuple(x + y for x, y in zip(w, w2))
        out = []
        for row in rows:
            s = row[0]
            for c in range(1, self.n):
                s = s + row[c]
            out.append(dr.select(s == 0, 0.0, float(self.n) / s))
        return self.Spectrum(*out)

    @staticmethod
    def primary(w):
        """Channel 0's own ratio p₀ / f₀ (row 0, column 0)."""
        return w[0][0]


class ChannelWeights:
    """Without spectral MIS: one ratio per channel, the sampled channel's pdf over f."""

    def __init__(self, Spectrum):
        self.Spectrum = Spectrum

    def ones(self, n):
        return dr.full(self.Spectrum, 1.0, n)

    def update(self, w, p, f, channel, active):
        pdf = index_spectrum(self.Spectrum(p), channel)
        ratio = w * (pdf / self.Spectrum(f))
        return dr.select(active, dr.select(dr.isfinite(ratio), ratio, 0.0), w)

    @staticmethod
    def select(m, a, b):
        return dr.select(m, a, b)

    @staticmethod
    def mis(w, w2=None):
        s = w if w2 is None else w + w2
        invalid = dr.min(dr.abs(s)) == 0
        return dr.select(invalid, 0.0, 1.0 / s)

    @staticmethod
    def primary(w):
        """Channel 0's ratio p₀ / f₀."""
        return w[0]


@dataclass
class Ratios:
    """The two ratios a volpathmis path (or its shadow ray) carries."""
    uni: object                 # p/f of the path as sampled unidirectionally (p_over_f)
    nee: object                 # ...of the path ending with an emitter sample (p_over_f_nee)


class RatioTracking:
    """volpathmis's weights policy (pbr.integrators.volumetric): Ratios, updated with W
    (SpectralWeights or ChannelWeights) as Mitsuba's volpathmis does."""

    def __init__(self, W, use_spectral_mis):
        self.W, self.use_spectral_mis = W, use_spectral_mis
        self.label = "volpathmis"

    def free_flight(self, r, tr, pdf, channel, active):
        """Both ratios ·= p_ff / T."""
        W = self.W
        return Ratios(W.update(r.uni, pdf, tr, channel, active), W.update(r.nee, pdf, tr, channel, active))

    def null_collision(self, r, mei, null_prob, channel, spectral, grey):
        """Delta tracking: P_n / σn on uni and 1 / σn on nee (spectral); σn / σn and 1 / P_n (grey)."""
        W = self.W
        uni = W.update(r.uni, null_prob, mei.sigma_n, channel, spectral)
        nee = W.update(r.nee, 1.0, mei.sigma_n, channel, spectral)
        uni = W.update(uni, mei.sigma_n, mei.sigma_n, channel, grey)
        nee = W.update(nee, 1.0, null_prob, channel, grey)
        return Ratios(uni, nee)

    def tracking(self, r, null):
        """Tracking stops where the path's weights vanish."""
        return null & dr.any(self.W.mis(r.uni) != 0)

    def shadow_null_collision(self, r, mei, null_prob, channel, spectral, grey):
        """Ratio tracking on nee (1 / σn; grey 1 / (σn / m̄)), delta tracking's P_n on uni."""
        W = self.W
        nee = W.update(r.nee, 1.0, mei.sigma_n, channel, spectral)
        uni = W.update(r.uni, null_prob, mei.sigma_n, channel, spectral)
        nee = W.update(nee, 1.0, mei.sigma_n / mei.combined_extinction, channel, grey)
        uni = W.update(uni, mei.sigma_n, mei.sigma_n, channel, grey)
        return Ratios(uni, nee)

    def null_surface(self, r, t_null, channel, active):
        W = self.W
        return Ratios(W.update(r.uni, 1.0, t_null, channel, active), W.update(r.nee, 1.0, t_null, channel, active))

    def shadow_alive(self, r):
        if self.use_spectral_mis:
            return dr.any(self.W.mis(r.uni) != 0)
        return dr.any(r.uni != 0) | dr.any(r.nee != 0)


@dataclass
class VolpathMisState(MediumPathState):
    """volpathmis's loop state: the common one (volumetric.MediumPathState) and its ratios."""
    p_over_f: object            # weights of the path (SpectralWeights or ChannelWeights)
    p_over_f_nee: object        # ...of the path ending with an emitter sample at its last real vertex
    terminated: object = None   # jt.Bool: secondary wavelengths terminated (dispersive scenes)


@register("integrator", "volpathmis")
class VolumetricMisPathIntegrator(Integrator):
    modes = ALL_MODES
    follows_dispersion = True

    def __init__(self, props):
        self._read_common(props)
        self._read_depths(props)
        self.use_spectral_mis = props.get_bool("use_spectral_mis", True)
        self.W = (SpectralWeights if self.use_spectral_mis else ChannelWeights)(props.mode.Spectrum)
        self._policy = RatioTracking(self.W, self.use_spectral_mis)

    def sample(self, scene, rng, ray, active=True):
        n = dr.width(ray.o)
        active = jt.Bool(active) | dr.zeros(jt.Bool, n)
        t = Tracing.start(scene, rng, self.hide_emitters, ray.wavelengths)
        s = VolpathMisState.start(scene, rng, ray, active, self.hide_emitters,
                                  p_over_f=self.W.ones(n), p_over_f_nee=self.W.ones(n),
                                  terminated=dr.zeros(jt.Bool, n) if disperses(scene) else None)
        s, = dr.while_loop((s,), lambda s: s.active, lambda s: (self._bounce(t, s),), label="volpathmis")
        return s.L, s.valid_ray

    def _bounce(self, t: Tracing, s: VolpathMisState) -> VolpathMisState:
        """One scattering event: Russian roulette, the free flight, then the medium or surface vertex."""
        W = self.W
        # Russian roulette past rr_depth: q = min(max w · η², 0.95), survivors' ratios ·= q.
        # (Mitsuba skips it right after a null collision; here null collisions stay inside
        # ``track``, so every iteration starts after a real event, a surface or the camera.)
        q = dr.minimum(dr.max(self._mis(s, s.p_over_f)) * dr.square(s.eta), 0.95)
        rr_active = s.active & (s.depth > self.rr_depth)
        s.active &= ~((next_1d(s.rng) >= q) & rr_active)
        s.p_over_f = W.update(s.p_over_f, q, 1.0, t.channel, rr_active)
        s.active &= s.depth < self.max_depth
        s.active &= dr.any(self._mis(s, s.p_over_f) != 0)

        # Free flight to a real collision in a medium, or to the next surface; the vertex there
        s, r, flight = vol.advance(t, s, Ratios(s.p_over_f, s.p_over_f_nee), self._policy, self.max_depth)
        s.p_over_f, s.p_over_f_nee = r.uni, r.nee
        return vol.vertex(t, s, flight, self._scatter, self._surface, self._policy.label)

    def _scatter(self, t: Tracing, s: VolpathMisState, mei, spectral, active) -> VolpathMisState:
        """A real collision: its albedo, an emitter sample with MIS over phase sampling and the
        channels, then the phase sample."""
        W, channel = self.W, t.channel
        # Real scattering: (1 - P_n) / σs (spectral extinction), σt / σs (grey)
        null_prob = channel_mean(mei.sigma_n / mei.combined_extinction)
        s.p_over_f = W.update(s.p_over_f, 1.0 - null_prob, mei.sigma_s, channel, spectral & active)
        s.p_over_f = W.update(s.p_over_f, mei.sigma_t, mei.sigma_s, channel, ~spectral & active)
        ctx = PhaseFunctionContext(sampler=s.rng)
        media = t.scene.media
        sample_emitters = vol.scatter_vertex(t, s, mei, active)

        # Emitter sampling from the collision, MIS against phase sampling and the channels
        active_e = active & sample_emitters
        end, emitted, ds = self._next_event(t, s, mei.interaction(), None, active_e)
        phase_val, phase_pdf = media.phase_eval_pdf(ctx, mei, ds.d, active_e)
        nee_end = W.update(end.nee, 1.0, phase_val, channel, active_e)
        uni_end = W.update(end.uni, dr.select(ds.delta, 0.0, phase_pdf), phase_val, channel, active_e)
        s.L = dr.select(active_e, dr.fma(self._mis(s, nee_end, uni_end), emitted, s.L), s.L)

        # A real vertex: the NEE path restarts from here
        s.p_over_f_nee = W.select(active, s.p_over_f, s.p_over_f_nee)

        # Phase function sampling picks the continuation
        wo, phase_weight, phase_pdf = media.phase_sample(ctx, mei, next_1d(s.rng), next_2d(s.rng), active)
        vol.turn(s, mei.spawn_ray(wo), active)
        s.p_over_f = W.update(s.p_over_f, phase_pdf, phase_weight * phase_pdf, channel, active)
        s.p_over_f_nee = W.update(s.p_over_f_nee, 1.0, phase_weight * phase_pdf, channel, active)
        return s

    def _surface(self, t: Tracing, s: VolpathMisState, active, intersected):
        """A surface (or the environment): its emission, an emitter sample, then the BSDF sample."""
        W, channel, scene = self.W, t.channel, t.scene
        si = vol.surface_hit(t, s, intersected)

        # Emission: MIS over both strategies unless it ends a specular chain
        hit = vol.emitter_hit(t, s, si, active, self.hide_emitters)
        em_pdf = scene.pdf_emitter_direction(s.last_scatter, hit.ds, hit.active)
        s.p_over_f_nee = W.update(s.p_over_f_nee, em_pdf, 1.0, channel, hit.active)
        Le = scene.eval_emitter(hit.index, si, hit.active)
        w = dr.select(hit.direct, self._mis(s, s.p_over_f), self._mis(s, s.p_over_f, s.p_over_f_nee))
        s.L = dr.select(hit.active, dr.fma(w, Le, s.L), s.L)

        active &= si.is_valid()
        flags = scene.bsdf_flags(si)
        if s.terminated is not None:      # a dispersive BSDF here: λ₀ alone from its emitter sample on
            s.terminated |= active & has_flag(flags, BSDFFlags.Dispersive)

        # Emitter sampling at the surface
        active_e = active & has_flag(flags, BSDFFlags.Smooth) & (s.depth + 1 < self.max_depth)
        end, emitted, ds = self._next_event(t, s, si.interaction(), si, active_e)
        f, bsdf_pdf = scene.bsdf_eval_pdf(si, si.to_local(ds.d), active_e)
        nee_end = W.update(end.nee, 1.0, f, channel, active_e)
        uni_end = W.update(end.uni, dr.select(ds.delta, 0.0, bsdf_pdf), f, channel, active_e)
        s.L = dr.select(active_e, dr.fma(self._mis(s, nee_end, uni_end), emitted, s.L), s.L)

        # BSDF sampling picks the continuation; a real surface restarts the NEE path
        bs, bsdf_weight = scene.bsdf_sample(si, next_1d(s.rng), next_2d(s.rng), active)
        invalid_sample = active & (bs.pdf == 0)
        active &= bs.pdf > 0
        non_null = vol.leave_surface(t, s, si, bs, active)
        s.valid_ray |= invalid_sample
        s.p_over_f_nee = W.select(non_null, s.p_over_f, s.p_over_f_nee)
        f_sampled = bsdf_weight * bs.pdf
        s.p_over_f = W.update(s.p_over_f, bs.pdf, f_sampled, channel, active)
        s.p_over_f_nee = W.update(s.p_over_f_nee, 1.0, f_sampled, channel, non_null)
        return s, active

    def _mis(self, s: VolpathMisState, w, w2=None):
        """The channels' weights W.mis(w, w2); on paths whose secondary wavelengths terminated,
        channel 0's alone: (4 / (p₀/f₀ of w, plus w2's), 0, 0, 0), 0 where undefined."""
        out = self.W.mis(w, w2)
        if s.terminated is None:
            return out
        ratio = self.W.primary(w) if w2 is None else self.W.primary(w) + self.W.primary(w2)
        lone = dr.full(self.W.Spectrum, 1.0, dr.width(ratio)) * dr.select(ratio == 0, 0.0, dr.rcp(ratio))
        return dr.select(s.terminated, terminate_secondary(lone, s.terminated)[0], out)

    def _next_event(self, t: Tracing, s: VolpathMisState, it, si, active):
        """(Ratios of the path ending with one emitter sample from ``it``: as emitter sample
        and as if sampled unidirectionally, Le, DirectionSample); the shadow ray is
        ratio-tracked (``si``: the surface at ``it``, None in a medium); Le's pdf is in nee."""
        ds, emitter_weight, active = vol.sample_emitter(t, s.rng, it, active)
        emitter_val = dr.select(ds.pdf == 0, 0.0, emitter_weight * ds.pdf)
        start = Ratios(s.p_over_f, self.W.update(s.p_over_f, ds.pdf, 1.0, t.channel, active))
        end = vol.transmit(t, s.rng, it, si, s.medium, ds, start, self._policy, active)
        return end, emitter_val, ds
