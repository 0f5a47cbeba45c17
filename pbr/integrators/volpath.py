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

At medium and surface vertices, one emitter sample is combined with phase or BSDF
sampling by the power heuristic. The shadow ray is traced by ratio tracking through
media (weight σn / m̄ per null collision) and through null boundaries (weight
eval_null_transmission: null, mask, thindielectric), so a stencil shape with a null
BSDF bounding a medium costs nothing. On surfaces without media, volpath is path.

Differences from Mitsuba 3.9.1's loop structure, not its estimator: null collisions are
iterated in their own loop (``track``) rather than one path-loop iteration each, so Russian
roulette is not applied at null collisions; the scattering and surface steps are
``dr.if_stmt`` branches (packets without such lanes skip them); and medium and surface lanes
share one BVH query per bounce. The initial medium is that of ``scene.sensors[0]``.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import drjit as dr

from .. import jit as jt
from ..bsdfs.base import BSDFFlags, has_flag
from ..frame import Frame
from ..interaction import INVALID, Interaction, SurfaceInteraction
from ..media.interaction import MediumInteraction
from ..phase.base import PhaseFunctionContext
from ..ray import Ray
from ..registry import register
from .base import Integrator, depth_limit, hit_direction_sample, mis_weight, next_1d, next_2d, skip_area_emitters


def index_spectrum(spec, channel):
    """spec[channel] per lane (Mitsuba's index_spectrum in RGB mode)."""
    return dr.select(channel == 1, spec[1], dr.select(channel == 2, spec[2], spec[0]))


def channel_mean(spec):
    """Mean over the colour channels, per lane."""
    return (spec[0] + spec[1] + spec[2]) * (1.0 / 3.0)


def sample_channel(rng):
    """The colour channel whose majorant free-flight distances are sampled with: uniform in {0, 1, 2}."""
    return jt.UInt32(dr.minimum(next_1d(rng) * 3.0, 2.0))


def empty_surface_interaction(scene, n: int) -> SurfaceInteraction:
    """A SurfaceInteraction with no hit (t = inf), as loop state before the first intersection
    (without the scene's mesh attributes: they are no loop state)."""
    def z3():
        return dr.zeros(jt.Array3f, n)
    return SurfaceInteraction(dr.full(jt.Float, dr.inf, n), z3(), z3(), Frame(z3(), z3(), z3()),
                              dr.zeros(jt.Array2f, n), z3(), z3(), dr.full(jt.UInt32, INVALID, n),
                              dr.zeros(jt.UInt32, n), dr.zeros(jt.Array2f, n), None, z3())


def select_surface(m, a: SurfaceInteraction, b: SurfaceInteraction) -> SurfaceInteraction:
    """dr.select of two surface interactions, keeping the scene's mesh attributes (not loop state)."""
    out = dr.select(m, replace(a, attributes=None), replace(b, attributes=None))
    out.attributes = a.attributes if a.attributes is not None else b.attributes
    return out


def with_maxt(ray, maxt) -> Ray:
    return Ray(ray.o, ray.d, maxt)


@dataclass
class VolpathState:
    active: object              # jt.Bool
    depth: object               # jt.UInt32, scattering events so far
    ray: Ray
    throughput: object          # jt.Spectrum, β
    result: object              # jt.Spectrum, L so far
    si: SurfaceInteraction      # the next surface along ray (valid while needs_intersection is off)
    medium: object              # jt.UInt32, the medium the ray travels in (INVALID: vacuum)
    eta: object                 # jt.Float, product of relative IORs (for Russian roulette)
    last_scatter: Interaction   # the last real (non-null) scattering vertex
    last_pdf: object            # jt.Float, pdf of the direction sampled there
    needs_intersection: object  # jt.Bool
    specular_chain: object      # jt.Bool, only delta / unsampled-emitter vertices since the camera
    valid_ray: object           # jt.Bool
    rng: object


@dataclass
class TrackState:
    active: object              # jt.Bool, lanes still tracking
    ray: Ray
    si: SurfaceInteraction      # the surface ahead
    mei: object                 # MediumInteraction, the real collision (where scattered)
    throughput: object          # jt.Spectrum
    needs_intersection: object  # jt.Bool
    scattered: object           # jt.Bool, a real collision was reached
    escaped: object             # jt.Bool, the segment reached a surface / the medium's end
    rng: object


@dataclass
class ShadowState:
    active: object              # jt.Bool
    ray: Ray
    total_dist: object          # jt.Float, distance covered towards the emitter
    needs_intersection: object  # jt.Bool
    medium: object              # jt.UInt32
    si: SurfaceInteraction
    transmittance: object       # jt.Spectrum
    rng: object


@register("integrator", "volpath")
class VolumetricPathIntegrator(Integrator):
    def __init__(self, props):
        self._read_common(props)
        self.max_depth = depth_limit(props)
        self.rr_depth = props.get_int("rr_depth", 5, min=1)

    def sample(self, scene, rng, ray, active=True):
        n = dr.width(ray.o)
        active = jt.Bool(active) | dr.zeros(jt.Bool, n)
        media = scene.media
        has_media = len(media) > 0
        skip_emitters = self.hide_emitters and any(s.emitter is not None for s in scene.shapes)
        channel = sample_channel(rng)
        ls = VolpathState(
            active=active, depth=dr.zeros(jt.UInt32, n),
            ray=Ray(jt.Array3f(ray.o), jt.Array3f(ray.d), jt.Float(ray.maxt) + dr.zeros(jt.Float, n)),
            throughput=dr.full(jt.Spectrum, 1.0, n), result=dr.zeros(jt.Spectrum, n),
            si=empty_surface_interaction(scene, n),
            medium=dr.full(jt.UInt32, scene.sensor_medium(), n),
            # opaque: a literal 1 times a literal η = 1 (null BSDFs) folds back to the literal, which
            # Dr.Jit 1.5's loop recording then takes for a constant and rejects on re-recording
            eta=dr.opaque(jt.Float, 1.0, n),
            last_scatter=Interaction(dr.zeros(jt.Array3f, n), dr.zeros(jt.Array3f, n)),
            last_pdf=dr.full(jt.Float, 1.0, n),
            needs_intersection=dr.full(jt.Bool, True, n),
            specular_chain=active & jt.Bool(not self.hide_emitters),
            valid_ray=dr.full(jt.Bool, (not self.hide_emitters) and scene.environment is not None, n),
            rng=rng)

        def cond(ls):
            return ls.active

        def body(ls):
            rng = ls.rng
            # Russian roulette past rr_depth: survive with q = min(max β · η², 0.95), reweight by 1/q
            ls.active &= dr.any(ls.throughput != 0)
            q = dr.minimum(dr.max(ls.throughput) * dr.square(ls.eta), 0.95)
            rr_active = ls.depth > self.rr_depth
            rr_continue = next_1d(rng) < q
            ls.throughput = dr.select(rr_active, ls.throughput / q, ls.throughput)
            ls.active &= ~rr_active | rr_continue
            ls.active &= ls.depth < self.max_depth

            active_medium = ls.active & (ls.medium != INVALID)
            active_surface = ls.active & ~active_medium
            act_scatter = dr.zeros(jt.Bool, n)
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

            # No lighting estimate beyond the depth limit
            ls.active &= ls.depth < self.max_depth
            act_scatter &= ls.active

            if has_media:
                # Real scattering: β ·= σs / mean(σt / m̄) (spectral), σs / σt (grey)
                ls.throughput = dr.select(is_spectral & act_scatter,
                                          ls.throughput * mei.sigma_s / channel_mean(mei.sigma_t / mei.combined_extinction),
                                          ls.throughput)
                ls.throughput = dr.select(not_spectral & act_scatter, ls.throughput * mei.sigma_s / mei.sigma_t,
                                          ls.throughput)

                # Real scattering events: emitter and phase sampling (a branch: skipped by packets without one)
                ls = dr.if_stmt((ls, mei, act_scatter), act_scatter, scatter, lambda ls, mei, m: ls,
                                label="volpath_scatter")

            # Surfaces: lanes in vacuum, and lanes whose medium segment reached a surface
            active_surface |= escaped_medium
            ls, active_surface = dr.if_stmt((ls, active_surface, intersect_surface), active_surface, surface,
                                            lambda ls, m, i: (ls, m), label="volpath_surface")
            ls.active &= active_surface | active_medium
            return (ls,)

        def scatter(ls, mei, act_scatter):
            rng = ls.rng
            ctx = PhaseFunctionContext(sampler=rng)
            sample_emitters = media.use_emitter_sampling(mei.medium, act_scatter)
            ls.valid_ray |= act_scatter
            ls.specular_chain &= ~act_scatter
            ls.specular_chain |= act_scatter & ~sample_emitters

            # Emitter sampling from the collision, weighted against phase sampling
            active_e = act_scatter & sample_emitters
            emitted, ds = self.sample_emitter(scene, rng, mei.interaction(), None, ls.medium, channel, active_e)
            phase_val, phase_pdf = media.phase_eval_pdf(ctx, mei, ds.d, active_e)
            w = mis_weight(ds.pdf, dr.select(ds.delta, 0.0, phase_pdf))
            ls.result = dr.select(active_e, dr.fma(ls.throughput * phase_val, emitted * w, ls.result), ls.result)

            # Phase function sampling picks the continuation
            wo, phase_weight, phase_pdf = media.phase_sample(ctx, mei, next_1d(rng), next_2d(rng), act_scatter)
            act_scatter &= phase_pdf > 0
            ls.ray = dr.select(act_scatter, mei.spawn_ray(wo), ls.ray)
            ls.needs_intersection |= act_scatter
            ls.last_pdf = dr.select(act_scatter, phase_pdf, ls.last_pdf)
            ls.throughput = dr.select(act_scatter, ls.throughput * phase_weight, ls.throughput)
            return ls

        def surface(ls, active_surface, intersect_surface):
            rng = ls.rng
            si = replace(ls.si, attributes=scene.attributes)
            if skip_emitters:
                # hide_emitters: the first segment skips every area emitter along it
                skip = intersect_surface & si.is_valid() & (scene.emitter_index(si) != INVALID) & (ls.depth == 0)
                si = select_surface(skip, skip_area_emitters(scene, si.spawn_ray(ls.ray.d), skip), si)

            # Emission at the surface (or the environment), MIS-weighted unless it ends a specular chain
            count_direct = (active_surface & (ls.depth == 0)) | ls.specular_chain
            em_idx = scene.emitter_index(si)
            active_e = active_surface & (em_idx != INVALID)
            if self.hide_emitters:
                active_e &= ls.depth != 0
            ds = hit_direction_sample(scene, si, ls.last_scatter, em_idx)
            em_pdf = scene.pdf_emitter_direction(ls.last_scatter, ds, active_e & ~count_direct)
            Le = scene.eval_emitter(em_idx, si, active_e)
            Le = dr.select(count_direct, Le, Le * mis_weight(ls.last_pdf, em_pdf))
            ls.result = dr.select(active_e, dr.fma(ls.throughput, Le, ls.result), ls.result)

            active_surface &= si.is_valid()
            flags = scene.bsdf_flags(si)

            # Emitter sampling at the surface, weighted against BSDF sampling
            active_e = active_surface & has_flag(flags, BSDFFlags.Smooth) & (ls.depth + 1 < self.max_depth)
            emitted, ds = self.sample_emitter(scene, rng, si.interaction(), si, ls.medium, channel, active_e)
            f, bsdf_pdf = scene.bsdf_eval_pdf(si, si.to_local(ds.d), active_e)
            w = mis_weight(ds.pdf, dr.select(ds.delta, 0.0, bsdf_pdf))
            ls.result = dr.select(active_e, dr.fma(ls.throughput * f, emitted * w, ls.result), ls.result)

            # BSDF sampling picks the continuation
            bs, bsdf_w = scene.bsdf_sample(si, next_1d(rng), next_2d(rng), active_surface)
            ls.throughput = dr.select(active_surface, ls.throughput * bsdf_w, ls.throughput)
            ls.eta = dr.select(active_surface, ls.eta * bs.eta, ls.eta)
            ls.ray = dr.select(active_surface, si.spawn_ray(si.to_world(bs.wo)), ls.ray)
            ls.needs_intersection |= active_surface

            # A null surface (index-matched boundary) is no scattering event
            non_null = active_surface & ~has_flag(bs.sampled_type, BSDFFlags.Null)
            ls.depth = dr.select(non_null, ls.depth + 1, ls.depth)
            ls.last_scatter = dr.select(non_null, si.interaction(), ls.last_scatter)
            ls.last_pdf = dr.select(non_null, bs.pdf, ls.last_pdf)
            ls.valid_ray |= non_null
            ls.specular_chain |= non_null & has_flag(bs.sampled_type, BSDFFlags.Delta)
            ls.specular_chain &= ~(active_surface & has_flag(bs.sampled_type, BSDFFlags.Smooth))

            # Crossing a medium boundary: the medium on the side the new direction points into
            if has_media:
                crossing = active_surface & scene.is_medium_transition(si)
                ls.medium = dr.select(crossing, scene.target_medium(si, ls.ray.d), ls.medium)
            ls.si = replace(si, attributes=None)      # the scene's mesh attributes are no loop state
            return ls, active_surface

        (ls,) = dr.while_loop((ls,), lambda ls: cond(ls), body, label="volpath")
        return ls.result, ls.valid_ray

    def track(self, scene, ls, active, is_spectral, channel):
        """Delta tracking along ls.ray in ls.medium for the lanes of ``active``: tentative
        collisions t = -log(1 - ξ) / m̄_c, each null with probability P_n = mean(σn / m̄)
        (the ray goes on: β ·= σn / P_n with spectral extinction), until a real collision
        or a surface (or the medium's end) comes first. The free flight to each tentative
        collision weighs β by the transmittance over its pdf in channel c (spectral media).
        -> (ls, mei at the real collision, scattered, escaped); ls.ray starts at the last
        null collision and ls.si is the surface ahead.

        One loop per segment instead of one path-loop iteration per null collision (Mitsuba's
        volpath): the same collisions and weights, but lanes regroup at real events, and
        Russian roulette is not applied at null collisions (it stays unbiased)."""
        n = dr.width(active)
        media = scene.media
        homogeneous = media.is_homogeneous(ls.medium, active)
        ts = TrackState(active=jt.Bool(active), ray=ls.ray, si=ls.si, mei=MediumInteraction.zeros(n),
                        throughput=ls.throughput, needs_intersection=ls.needs_intersection,
                        scattered=dr.zeros(jt.Bool, n), escaped=dr.zeros(jt.Bool, n), rng=ls.rng)

        def body(ts):
            # A tentative collision; in a homogeneous medium surfaces beyond it do not matter
            mei = media.sample_interaction(ls.medium, ts.ray, next_1d(ts.rng), channel, ts.active)
            shorten = ts.active & homogeneous & mei.is_valid()
            ts.ray = with_maxt(ts.ray, dr.select(shorten, mei.t, ts.ray.maxt))
            intersect = ts.active & ts.needs_intersection
            ts.si = replace(select_surface(intersect, scene.ray_intersect(ts.ray, intersect), ts.si), attributes=None)
            ts.needs_intersection &= ~intersect

            # A surface before the collision ends the segment there
            mei.t = dr.select(ts.active & (ts.si.t < mei.t), dr.inf, mei.t)
            spectral = is_spectral & ts.active
            tr, free_flight_pdf = media.transmittance_eval_pdf(mei, ts.si, spectral)
            tr_pdf = index_spectrum(free_flight_pdf, channel)
            ts.throughput = dr.select(spectral, ts.throughput * dr.select(tr_pdf > 0, tr / tr_pdf, 0.0),
                                      ts.throughput)
            ts.escaped |= ts.active & ~mei.is_valid()
            inside = ts.active & mei.is_valid()

            # Null with probability P_n = mean(σn / m̄): go on from the collision point
            null_prob = channel_mean(mei.sigma_n / mei.combined_extinction)
            null = inside & (next_1d(ts.rng) < null_prob)
            real = inside & ~null
            ts.throughput = dr.select(spectral & null, ts.throughput * mei.sigma_n / null_prob, ts.throughput)
            ts.ray = Ray(dr.select(null, mei.p, ts.ray.o), ts.ray.d, ts.ray.maxt)
            ts.si.t = dr.select(null, ts.si.t - mei.t, ts.si.t)
            ts.mei = dr.select(real, mei, ts.mei)
            ts.scattered |= real
            ts.active = null
            return (ts,)

        (ts,) = dr.while_loop((ts,), lambda ts: ts.active, body, label="volpath_track")
        ls.ray, ls.si, ls.throughput = ts.ray, ts.si, ts.throughput
        ls.needs_intersection, ls.rng = ts.needs_intersection, ts.rng
        return ls, ts.mei, ts.scattered, ts.escaped

    def sample_emitter(self, scene, rng, it, si, medium, channel, active):
        """(Le · transmittance / pdf, DirectionSample) of one emitter sample seen from ``it``:
        the shadow ray is ratio-tracked through media and null surfaces. ``si``: the surface
        interaction at ``it`` (the ray may leave into the other medium), None in a medium."""
        n = dr.width(active)
        ds, emitter_val = scene.sample_emitter_direction(it, next_2d(rng), active, test_visibility=False)
        active = active & (ds.pdf != 0)
        ray = it.spawn_ray_to(ds.p)
        max_dist = ray.maxt
        media = scene.media
        if si is not None and len(media) > 0:
            # Leaving through the surface: the medium on the side the shadow ray points into
            crossing = active & scene.is_medium_transition(si)
            medium = dr.select(crossing, scene.target_medium(si, ray.d), medium)

        ls = ShadowState(active=jt.Bool(active), ray=ray, total_dist=dr.zeros(jt.Float, n),
                         needs_intersection=dr.full(jt.Bool, True, n), medium=jt.UInt32(medium),
                         si=empty_surface_interaction(scene, n), transmittance=dr.full(jt.Spectrum, 1.0, n),
                         rng=rng)

        def body(ls):
            remaining = max_dist - ls.total_dist
            ls.ray = with_maxt(ls.ray, remaining)
            ls.active &= remaining > 0
            active_medium = ls.active & (ls.medium != INVALID)
            active_surface = ls.active & ~active_medium
            escaped_medium = dr.zeros(jt.Bool, n)

            if len(media) > 0:
                # A tentative collision; a homogeneous medium needs no surface beyond it
                mei = media.sample_interaction(ls.medium, ls.ray, next_1d(ls.rng), channel, active_medium)
                shorten = active_medium & media.is_homogeneous(ls.medium, active_medium) & mei.is_valid()
                ls.ray = with_maxt(ls.ray, dr.select(shorten, dr.minimum(mei.t, remaining), ls.ray.maxt))

            # The next surface, for the lanes whose ray is new
            intersect = ls.active & ls.needs_intersection
            ls.si = select_surface(intersect, scene.ray_intersect(ls.ray, intersect), ls.si)
            ls.needs_intersection &= ~intersect

            if len(media) > 0:
                mei.t = dr.select(active_medium & (ls.si.t < mei.t), dr.inf, mei.t)
                is_spectral = active_medium & media.has_spectral_extinction(ls.medium, active_medium)
                not_spectral = active_medium & ~is_spectral
                # Spectral extinction: transmittance over its pdf in the sampled channel
                t = dr.minimum(remaining, dr.minimum(mei.t, ls.si.t)) - mei.mint
                tr = dr.exp(-t * mei.combined_extinction)
                free_flight_pdf = dr.select((ls.si.t < mei.t) | (mei.t > remaining), tr, tr * mei.combined_extinction)
                tr_pdf = index_spectrum(free_flight_pdf, channel)
                ls.transmittance = dr.select(is_spectral, ls.transmittance * dr.select(tr_pdf > 0, tr / tr_pdf, 0.0),
                                             ls.transmittance)
                # A collision beyond the emitter: the segment is done
                ls.total_dist = dr.select(active_medium & (mei.t > remaining) & mei.is_valid(), ds.dist, ls.total_dist)
                mei.t = dr.select(active_medium & (mei.t > remaining), dr.inf, mei.t)
                escaped_medium = active_medium & ~mei.is_valid()
                active_medium &= mei.is_valid()
                is_spectral &= active_medium
                not_spectral &= active_medium
                ls.total_dist = dr.select(active_medium, ls.total_dist + mei.t, ls.total_dist)

                # Ratio tracking: a null collision weighs σn (spectral: pdf already divided out) or σn / m̄
                ls.ray = Ray(dr.select(active_medium, mei.p, ls.ray.o), ls.ray.d, ls.ray.maxt)
                ls.si.t = dr.select(active_medium, ls.si.t - mei.t, ls.si.t)
                ls.transmittance = dr.select(is_spectral, ls.transmittance * mei.sigma_n, ls.transmittance)
                ls.transmittance = dr.select(not_spectral, ls.transmittance * mei.sigma_n / mei.combined_extinction,
                                             ls.transmittance)

            # A surface on the way: only its Null lobe lets the shadow ray through
            active_surface |= escaped_medium
            ls.total_dist = dr.select(active_surface, ls.total_dist + ls.si.t, ls.total_dist)
            active_surface &= ls.si.is_valid() & ls.active & ~active_medium
            t_null = scene.bsdf_eval_null_transmission(ls.si, active_surface)
            ls.transmittance = dr.select(active_surface, ls.transmittance * t_null, ls.transmittance)
            ls.ray = dr.select(active_surface, ls.si.spawn_ray(ls.ray.d), ls.ray)
            ls.ray = with_maxt(ls.ray, remaining)
            ls.needs_intersection |= active_surface

            ls.active &= (active_medium | active_surface) & dr.any(ls.transmittance != 0)
            ls.si = replace(ls.si, attributes=None)
            if len(media) > 0:
                crossing = active_surface & scene.is_medium_transition(ls.si)
                ls.medium = dr.select(crossing, scene.target_medium(ls.si, ls.ray.d), ls.medium)
            return (ls,)

        (ls,) = dr.while_loop((ls,), lambda ls: ls.active, body, label="volpath_shadow")
        return ls.transmittance * emitter_val, ds
