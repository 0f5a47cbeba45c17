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
ratio-tracked shadow rays), but instead of a throughput the path carries ratios p/f of the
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
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr

from .. import jit as jt
from ..bsdfs.base import BSDFFlags, has_flag
from ..interaction import INVALID, Interaction, SurfaceInteraction
from ..media.interaction import MediumInteraction
from ..phase.base import PhaseFunctionContext
from ..ray import Ray
from ..registry import register
from .base import Integrator, depth_limit, hit_direction_sample, next_1d, next_2d, skip_area_emitters
from .volpath import (channel_mean, empty_surface_interaction, index_spectrum, replace,
                      sample_channel, select_surface, with_maxt)


class SpectralWeights:
    """Mitsuba's WeightMatrix with spectral MIS: a tuple of 3 rows, row i = (p_c / f_i)_c."""

    @staticmethod
    def ones(n):
        return tuple(dr.full(jt.Spectrum, 1.0, n) for _ in range(3))

    @staticmethod
    def update(w, p, f, channel, active):
        """w[i] ·= p / f_i for each row i (non-finite ratios as 0), where active."""
        p, f = jt.Spectrum(p), jt.Spectrum(f)
        out = []
        for i in range(3):
            ratio = p / f[i]
            ratio = dr.select(dr.isfinite(ratio), ratio, 0.0) * w[i]
            out.append(dr.select(active, dr.select(dr.isnan(ratio), 0.0, ratio), w[i]))
        return tuple(out)

    @staticmethod
    def select(m, a, b):
        return tuple(dr.select(m, x, y) for x, y in zip(a, b))

    @staticmethod
    def mis(w, w2=None):
        """Channel i: 3 / Σ_c w[i]_c (over both strategies when w2 is given), 0 where undefined."""
        rows = w if w2 is None else tuple(x + y for x, y in zip(w, w2))
        out = []
        for row in rows:
            s = row[0] + row[1] + row[2]
            out.append(dr.select(s == 0, 0.0, 3.0 / s))
        return jt.Spectrum(*out)


class ChannelWeights:
    """Without spectral MIS: one ratio per channel, the sampled channel's pdf over f."""

    @staticmethod
    def ones(n):
        return dr.full(jt.Spectrum, 1.0, n)

    @staticmethod
    def update(w, p, f, channel, active):
        pdf = index_spectrum(jt.Spectrum(p), channel)
        ratio = w * (pdf / jt.Spectrum(f))
        return dr.select(active, dr.select(dr.isfinite(ratio), ratio, 0.0), w)

    @staticmethod
    def select(m, a, b):
        return dr.select(m, a, b)

    @staticmethod
    def mis(w, w2=None):
        s = w if w2 is None else w + w2
        invalid = dr.min(dr.abs(s)) == 0
        return dr.select(invalid, 0.0, 1.0 / s)


@dataclass
class VolpathMisState:
    active: object
    depth: object
    ray: Ray
    p_over_f: object            # weights of the path (SpectralWeights or ChannelWeights)
    p_over_f_nee: object        # ...of the path ending with an emitter sample at its last real vertex
    result: object              # jt.Spectrum
    si: SurfaceInteraction
    medium: object              # jt.UInt32
    eta: object                 # jt.Float
    last_scatter: Interaction
    needs_intersection: object
    specular_chain: object
    valid_ray: object
    rng: object


@dataclass
class MisTrackState:
    active: object
    ray: Ray
    si: SurfaceInteraction
    mei: object                 # MediumInteraction, the real collision (where scattered)
    p_over_f: object
    p_over_f_nee: object
    needs_intersection: object
    scattered: object
    escaped: object
    rng: object


@dataclass
class MisShadowState:
    active: object
    ray: Ray
    total_dist: object
    needs_intersection: object
    medium: object
    si: SurfaceInteraction
    p_over_f_nee: object
    p_over_f_uni: object
    rng: object


@register("integrator", "volpathmis")
class VolumetricMisPathIntegrator(Integrator):
    def __init__(self, props):
        self._read_common(props)
        self.max_depth = depth_limit(props)
        self.rr_depth = props.get_int("rr_depth", 5, min=1)
        self.use_spectral_mis = props.get_bool("use_spectral_mis", True)
        self.W = SpectralWeights if self.use_spectral_mis else ChannelWeights

    def sample(self, scene, rng, ray, active=True):
        n = dr.width(ray.o)
        W = self.W
        active = jt.Bool(active) | dr.zeros(jt.Bool, n)
        media = scene.media
        has_media = len(media) > 0
        skip_emitters = self.hide_emitters and any(s.emitter is not None for s in scene.shapes)
        channel = sample_channel(rng)
        ls = VolpathMisState(
            active=active, depth=dr.zeros(jt.UInt32, n),
            ray=Ray(jt.Array3f(ray.o), jt.Array3f(ray.d), jt.Float(ray.maxt) + dr.zeros(jt.Float, n)),
            p_over_f=W.ones(n), p_over_f_nee=W.ones(n), result=dr.zeros(jt.Spectrum, n),
            si=empty_surface_interaction(scene, n),
            medium=dr.full(jt.UInt32, scene.sensor_medium(), n),
            eta=dr.opaque(jt.Float, 1.0, n),       # opaque: see volpath
            last_scatter=Interaction(dr.zeros(jt.Array3f, n), dr.zeros(jt.Array3f, n)),
            needs_intersection=dr.full(jt.Bool, True, n),
            specular_chain=active & jt.Bool(not self.hide_emitters),
            valid_ray=dr.full(jt.Bool, (not self.hide_emitters) and scene.environment is not None, n),
            rng=rng)

        def body(ls):
            rng = ls.rng
            # Russian roulette past rr_depth: q = min(max w · η², 0.95), survivors' ratios ·= q.
            # (Mitsuba skips it right after a null collision; here null collisions stay inside
            # ``track``, so every iteration starts after a real event, a surface or the camera.)
            q = dr.minimum(dr.max(W.mis(ls.p_over_f)) * dr.square(ls.eta), 0.95)
            rr_active = ls.active & (ls.depth > self.rr_depth)
            ls.active &= ~((next_1d(rng) >= q) & rr_active)
            ls.p_over_f = W.update(ls.p_over_f, q, 1.0, channel, rr_active)
            ls.active &= ls.depth < self.max_depth
            ls.active &= dr.any(W.mis(ls.p_over_f) != 0)

            active_medium = ls.active & (ls.medium != INVALID)
            active_surface = ls.active & ~active_medium
            escaped_medium = dr.zeros(jt.Bool, n)

            if has_media:
                # Delta tracking to the next real collision or the end of the medium segment
                is_spectral = active_medium & media.has_spectral_extinction(ls.medium, active_medium)
                not_spectral = active_medium & ~is_spectral
                ls, mei, act_scatter, escaped_medium = self.track(scene, ls, active_medium, is_spectral, channel)
                active_medium = act_scatter

            # The next surface, for the vacuum lanes whose ray is new
            intersect = active_surface & ls.needs_intersection
            ls.si = replace(select_surface(intersect, scene.ray_intersect(ls.ray, intersect), ls.si), attributes=None)
            intersect_surface = intersect
            ls.needs_intersection &= ~intersect

            if has_media:
                ls.depth = dr.select(act_scatter, ls.depth + 1, ls.depth)
                ls.last_scatter = dr.select(act_scatter, mei.interaction(), ls.last_scatter)
                sample_emitters = media.use_emitter_sampling(mei.medium, act_scatter)
                ls.active &= ls.depth < self.max_depth
                act_scatter &= ls.active
                ls.specular_chain &= ~act_scatter
                ls.specular_chain |= act_scatter & ~sample_emitters

                # Real scattering: (1 - P_n) / σs (spectral), σt / σs (grey)
                null_prob = channel_mean(mei.sigma_n / mei.combined_extinction)
                ls.p_over_f = W.update(ls.p_over_f, 1.0 - null_prob, mei.sigma_s, channel, is_spectral & act_scatter)
                ls.p_over_f = W.update(ls.p_over_f, mei.sigma_t, mei.sigma_s, channel, not_spectral & act_scatter)

                # Real scattering events: emitter and phase sampling (a branch: skipped by packets without one)
                ls = dr.if_stmt((ls, mei, act_scatter, sample_emitters), act_scatter, scatter,
                                lambda ls, mei, m, e: ls, label="volpathmis_scatter")

            # Surfaces: lanes in vacuum, and lanes whose medium segment reached a surface
            active_surface |= escaped_medium
            ls, active_surface = dr.if_stmt((ls, active_surface, intersect_surface), active_surface, surface,
                                            lambda ls, m, i: (ls, m), label="volpathmis_surface")
            ls.active &= active_surface | active_medium
            return (ls,)

        def scatter(ls, mei, act_scatter, sample_emitters):
            rng = ls.rng
            ctx = PhaseFunctionContext(sampler=rng)
            ls.valid_ray |= act_scatter

            # Emitter sampling from the collision, MIS against phase sampling and the channels
            active_e = act_scatter & sample_emitters
            nee_end, uni_end, emitted, ds = self.sample_emitter(scene, rng, mei.interaction(), None,
                                                                ls.medium, ls.p_over_f, channel, active_e)
            phase_val, phase_pdf = media.phase_eval_pdf(ctx, mei, ds.d, active_e)
            nee_end = W.update(nee_end, 1.0, phase_val, channel, active_e)
            uni_end = W.update(uni_end, dr.select(ds.delta, 0.0, phase_pdf), phase_val, channel, active_e)
            ls.result = dr.select(active_e, dr.fma(W.mis(nee_end, uni_end), emitted, ls.result), ls.result)

            # A real vertex: the NEE path restarts from here
            ls.p_over_f_nee = W.select(act_scatter, ls.p_over_f, ls.p_over_f_nee)

            # Phase function sampling picks the continuation
            wo, phase_weight, phase_pdf = media.phase_sample(ctx, mei, next_1d(rng), next_2d(rng), act_scatter)
            ls.ray = dr.select(act_scatter, mei.spawn_ray(wo), ls.ray)
            ls.needs_intersection |= act_scatter
            ls.p_over_f = W.update(ls.p_over_f, phase_pdf, phase_weight * phase_pdf, channel, act_scatter)
            ls.p_over_f_nee = W.update(ls.p_over_f_nee, 1.0, phase_weight * phase_pdf, channel, act_scatter)
            return ls

        def surface(ls, active_surface, intersect_surface):
            rng = ls.rng
            si = replace(ls.si, attributes=scene.attributes)
            if skip_emitters:
                skip = intersect_surface & si.is_valid() & (scene.emitter_index(si) != INVALID) & (ls.depth == 0)
                si = select_surface(skip, skip_area_emitters(scene, si.spawn_ray(ls.ray.d), skip), si)

            # Emission at the surface: MIS over both strategies unless it ends a specular chain
            count_direct = (active_surface & (ls.depth == 0)) | ls.specular_chain
            em_idx = scene.emitter_index(si)
            active_e = active_surface & (em_idx != INVALID)
            if self.hide_emitters:
                active_e &= ls.depth != 0
            ds = hit_direction_sample(scene, si, ls.last_scatter, em_idx)
            em_pdf = scene.pdf_emitter_direction(ls.last_scatter, ds, active_e)
            ls.p_over_f_nee = W.update(ls.p_over_f_nee, em_pdf, 1.0, channel, active_e)
            Le = scene.eval_emitter(em_idx, si, active_e)
            w = dr.select(count_direct, W.mis(ls.p_over_f), W.mis(ls.p_over_f, ls.p_over_f_nee))
            ls.result = dr.select(active_e, dr.fma(w, Le, ls.result), ls.result)

            active_surface &= si.is_valid()
            flags = scene.bsdf_flags(si)

            # Emitter sampling at the surface
            active_e = active_surface & has_flag(flags, BSDFFlags.Smooth) & (ls.depth + 1 < self.max_depth)
            nee_end, uni_end, emitted, ds = self.sample_emitter(scene, rng, si.interaction(), si, ls.medium,
                                                                ls.p_over_f, channel, active_e)
            f, bsdf_pdf = scene.bsdf_eval_pdf(si, si.to_local(ds.d), active_e)
            nee_end = W.update(nee_end, 1.0, f, channel, active_e)
            uni_end = W.update(uni_end, dr.select(ds.delta, 0.0, bsdf_pdf), f, channel, active_e)
            ls.result = dr.select(active_e, dr.fma(W.mis(nee_end, uni_end), emitted, ls.result), ls.result)

            # BSDF sampling picks the continuation
            bs, bsdf_weight = scene.bsdf_sample(si, next_1d(rng), next_2d(rng), active_surface)
            invalid_sample = active_surface & (bs.pdf == 0)
            active_surface &= bs.pdf > 0
            ls.eta = dr.select(active_surface, ls.eta * bs.eta, ls.eta)
            ls.ray = dr.select(active_surface, si.spawn_ray(si.to_world(bs.wo)), ls.ray)
            ls.needs_intersection |= active_surface

            # A null surface is no scattering event; a real one restarts the NEE path
            non_null = active_surface & ~has_flag(bs.sampled_type, BSDFFlags.Null)
            ls.valid_ray |= non_null | invalid_sample
            ls.specular_chain |= non_null & has_flag(bs.sampled_type, BSDFFlags.Delta)
            ls.specular_chain &= ~(active_surface & has_flag(bs.sampled_type, BSDFFlags.Smooth))
            ls.depth = dr.select(non_null, ls.depth + 1, ls.depth)
            ls.last_scatter = dr.select(non_null, si.interaction(), ls.last_scatter)
            ls.p_over_f_nee = W.select(non_null, ls.p_over_f, ls.p_over_f_nee)
            f_sampled = bsdf_weight * bs.pdf
            ls.p_over_f = W.update(ls.p_over_f, bs.pdf, f_sampled, channel, active_surface)
            ls.p_over_f_nee = W.update(ls.p_over_f_nee, 1.0, f_sampled, channel, non_null)

            # Crossing a medium boundary
            if has_media:
                crossing = active_surface & scene.is_medium_transition(si)
                ls.medium = dr.select(crossing, scene.target_medium(si, ls.ray.d), ls.medium)
            ls.si = replace(si, attributes=None)      # the scene's mesh attributes are no loop state
            return ls, active_surface

        (ls,) = dr.while_loop((ls,), lambda ls: ls.active, body, label="volpathmis")
        return ls.result, ls.valid_ray

    def track(self, scene, ls, active, is_spectral, channel):
        """Delta tracking along ls.ray in ls.medium for the lanes of ``active``, as volpath's
        ``track``, with Mitsuba's ratio updates: free flight p_ff / T on both ratios; a null
        collision P_n / σn on p_over_f and 1 / σn on p_over_f_nee (grey media: σn / σn and
        1 / P_n). Stops at a real collision, a surface (or the medium's end), or where the
        path's weights vanish. -> (ls, mei at the real collision, scattered, escaped). The
        same estimator as Mitsuba's one-iteration-per-collision loop, which never applies
        Russian roulette right after a null collision."""
        n = dr.width(active)
        W = self.W
        media = scene.media
        homogeneous = media.is_homogeneous(ls.medium, active)
        not_spectral = active & ~is_spectral
        ts = MisTrackState(active=jt.Bool(active), ray=ls.ray, si=ls.si, mei=MediumInteraction.zeros(n),
                           p_over_f=ls.p_over_f, p_over_f_nee=ls.p_over_f_nee,
                           needs_intersection=ls.needs_intersection, scattered=dr.zeros(jt.Bool, n),
                           escaped=dr.zeros(jt.Bool, n), rng=ls.rng)

        def body(ts):
            # A tentative collision; in a homogeneous medium surfaces beyond it do not matter
            mei = media.sample_interaction(ls.medium, ts.ray, next_1d(ts.rng), channel, ts.active)
            shorten = ts.active & homogeneous & mei.is_valid()
            ts.ray = with_maxt(ts.ray, dr.select(shorten, mei.t, ts.ray.maxt))
            intersect = ts.active & ts.needs_intersection
            ts.si = replace(select_surface(intersect, scene.ray_intersect(ts.ray, intersect), ts.si), attributes=None)
            ts.needs_intersection &= ~intersect

            # A surface before the collision ends the segment; free flight: both ratios ·= p_ff / T
            mei.t = dr.select(ts.active & (ts.si.t < mei.t), dr.inf, mei.t)
            spectral = is_spectral & ts.active
            tr, free_flight_pdf = media.transmittance_eval_pdf(mei, ts.si, spectral)
            ts.p_over_f = W.update(ts.p_over_f, free_flight_pdf, tr, channel, spectral)
            ts.p_over_f_nee = W.update(ts.p_over_f_nee, free_flight_pdf, tr, channel, spectral)
            ts.escaped |= ts.active & ~mei.is_valid()
            inside = ts.active & mei.is_valid()

            # Null with probability P_n = mean(σn / m̄): ratio tracking's weights, go on from there
            null_prob = channel_mean(mei.sigma_n / mei.combined_extinction)
            null = inside & (next_1d(ts.rng) < null_prob)
            real = inside & ~null
            m = is_spectral & null
            ts.p_over_f = W.update(ts.p_over_f, null_prob, mei.sigma_n, channel, m)
            ts.p_over_f_nee = W.update(ts.p_over_f_nee, 1.0, mei.sigma_n, channel, m)
            m = not_spectral & null
            ts.p_over_f = W.update(ts.p_over_f, mei.sigma_n, mei.sigma_n, channel, m)
            ts.p_over_f_nee = W.update(ts.p_over_f_nee, 1.0, null_prob, channel, m)
            ts.ray = Ray(dr.select(null, mei.p, ts.ray.o), ts.ray.d, ts.ray.maxt)
            ts.si.t = dr.select(null, ts.si.t - mei.t, ts.si.t)
            ts.mei = dr.select(real, mei, ts.mei)
            ts.scattered |= real
            ts.active = null & dr.any(W.mis(ts.p_over_f) != 0)
            return (ts,)

        (ts,) = dr.while_loop((ts,), lambda ts: ts.active, body, label="volpathmis_track")
        ls.ray, ls.si, ls.p_over_f, ls.p_over_f_nee = ts.ray, ts.si, ts.p_over_f, ts.p_over_f_nee
        ls.needs_intersection, ls.rng = ts.needs_intersection, ts.rng
        return ls, ts.mei, ts.scattered, ts.escaped

    def sample_emitter(self, scene, rng, it, si, medium, p_over_f, channel, active):
        """(p_over_f_nee, p_over_f_uni, Le, DirectionSample) of one emitter sample from ``it``:
        the ratios of the path ending with it (as emitter sample, and as if it had been
        sampled unidirectionally), the shadow ray ratio-tracked through media and null
        surfaces; Le is the emitted radiance (its pdf is in p_over_f_nee)."""
        n = dr.width(active)
        W = self.W
        ds, emitter_weight = scene.sample_emitter_direction(it, next_2d(rng), active, test_visibility=False)
        emitter_val = dr.select(ds.pdf == 0, 0.0, emitter_weight * ds.pdf)
        active = active & (ds.pdf != 0)
        nee = W.update(p_over_f, ds.pdf, 1.0, channel, active)
        uni = p_over_f
        ray = it.spawn_ray_to(ds.p)
        max_dist = ray.maxt
        media = scene.media
        if si is not None and len(media) > 0:
            crossing = active & scene.is_medium_transition(si)
            medium = dr.select(crossing, scene.target_medium(si, ray.d), medium)

        ls = MisShadowState(active=jt.Bool(active), ray=ray, total_dist=dr.zeros(jt.Float, n),
                            needs_intersection=dr.full(jt.Bool, True, n), medium=jt.UInt32(medium),
                            si=empty_surface_interaction(scene, n), p_over_f_nee=nee, p_over_f_uni=uni, rng=rng)

        def body(ls):
            remaining = max_dist - ls.total_dist
            ls.ray = with_maxt(ls.ray, remaining)
            ls.active &= remaining > 0
            active_medium = ls.active & (ls.medium != INVALID)
            active_surface = ls.active & ~active_medium
            escaped_medium = dr.zeros(jt.Bool, n)

            if len(media) > 0:
                mei = media.sample_interaction(ls.medium, ls.ray, next_1d(ls.rng), channel, active_medium)
                shorten = active_medium & media.is_homogeneous(ls.medium, active_medium) & mei.is_valid()
                ls.ray = with_maxt(ls.ray, dr.select(shorten, dr.minimum(mei.t, remaining), ls.ray.maxt))

            intersect = ls.active & ls.needs_intersection
            ls.si = select_surface(intersect, scene.ray_intersect(ls.ray, intersect), ls.si)
            ls.needs_intersection &= ~intersect

            if len(media) > 0:
                mei.t = dr.select(active_medium & (ls.si.t < mei.t), dr.inf, mei.t)
                is_spectral = active_medium & media.has_spectral_extinction(ls.medium, active_medium)
                not_spectral = active_medium & ~is_spectral
                t = dr.minimum(remaining, dr.minimum(mei.t, ls.si.t)) - mei.mint
                tr = dr.exp(-t * mei.combined_extinction)
                free_flight_pdf = dr.select((ls.si.t < mei.t) | (mei.t > remaining), tr, tr * mei.combined_extinction)
                ls.p_over_f_nee = W.update(ls.p_over_f_nee, free_flight_pdf, tr, channel, is_spectral)
                ls.p_over_f_uni = W.update(ls.p_over_f_uni, free_flight_pdf, tr, channel, is_spectral)
                ls.total_dist = dr.select(active_medium & (mei.t > remaining) & mei.is_valid(), ds.dist, ls.total_dist)
                mei.t = dr.select(active_medium & (mei.t > remaining), dr.inf, mei.t)
                escaped_medium = active_medium & ~mei.is_valid()
                active_medium &= mei.is_valid()
                is_spectral &= active_medium
                not_spectral &= active_medium
                ls.total_dist = dr.select(active_medium, ls.total_dist + mei.t, ls.total_dist)

                # Null collision: ratio tracking (NEE) or delta tracking's null probability (uni)
                ls.ray = Ray(dr.select(active_medium, mei.p, ls.ray.o), ls.ray.d, ls.ray.maxt)
                ls.si.t = dr.select(active_medium, ls.si.t - mei.t, ls.si.t)
                null_prob = channel_mean(mei.sigma_n / mei.combined_extinction)
                ls.p_over_f_nee = W.update(ls.p_over_f_nee, 1.0, mei.sigma_n, channel, is_spectral)
                ls.p_over_f_uni = W.update(ls.p_over_f_uni, null_prob, mei.sigma_n, channel, is_spectral)
                ls.p_over_f_nee = W.update(ls.p_over_f_nee, 1.0, mei.sigma_n / mei.combined_extinction, channel,
                                           not_spectral)
                ls.p_over_f_uni = W.update(ls.p_over_f_uni, mei.sigma_n, mei.sigma_n, channel, not_spectral)

            # A surface on the way: only its Null lobe lets the shadow ray through
            active_surface |= escaped_medium
            ls.total_dist = dr.select(active_surface, ls.total_dist + ls.si.t, ls.total_dist)
            active_surface &= ls.si.is_valid() & ls.active & ~active_medium
            t_null = scene.bsdf_eval_null_transmission(ls.si, active_surface)
            ls.p_over_f_nee = W.update(ls.p_over_f_nee, 1.0, t_null, channel, active_surface)
            ls.p_over_f_uni = W.update(ls.p_over_f_uni, 1.0, t_null, channel, active_surface)
            ls.ray = dr.select(active_surface, ls.si.spawn_ray(ls.ray.d), ls.ray)
            ls.ray = with_maxt(ls.ray, remaining)
            ls.needs_intersection |= active_surface

            if self.use_spectral_mis:
                alive = dr.any(W.mis(ls.p_over_f_uni) != 0)
            else:
                alive = dr.any(ls.p_over_f_uni != 0) | dr.any(ls.p_over_f_nee != 0)
            ls.active &= (active_medium | active_surface) & alive
            if len(media) > 0:
                crossing = active_surface & scene.is_medium_transition(ls.si)
                ls.medium = dr.select(crossing, scene.target_medium(ls.si, ls.ray.d), ls.medium)
            ls.si = replace(ls.si, attributes=None)
            return (ls,)

        (ls,) = dr.while_loop((ls,), lambda ls: ls.active, body, label="volpathmis_shadow")
        return ls.p_over_f_nee, ls.p_over_f_uni, emitter_val, ds
