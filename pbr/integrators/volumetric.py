"""What the volumetric path tracers (volpath, volpathmis) share: the path's medium, delta
tracking to the next real collision, the shadow ray ratio-tracked through media and null
surfaces, and the bookkeeping of a surface bounce.

The two integrators differ only in what a path carries: volpath a throughput β, volpathmis
the ratios p/f of the densities it was sampled with over its contribution. So the tracking
loops here take the carried weights as an opaque value and a *weights policy*, an object
whose methods say how each event changes them:

- ``free_flight(w, tr, pdf, channel, active)``: a free flight of transmittance ``tr`` and
  pdf ``pdf`` (per channel; spectral media only);
- ``null_collision(w, mei, null_prob, channel, spectral, grey)``: delta tracking's null
  collision, taken with probability ``null_prob``;
- ``tracking(w, null)``: the lanes that go on tracking after a null collision;
- ``shadow_null_collision(w, mei, null_prob, channel, spectral, grey)``: ratio tracking's
  null collision on a shadow ray;
- ``null_surface(w, t_null, channel, active)``: a shadow ray crossing a null surface;
- ``shadow_alive(w)``: the shadow-ray lanes whose weights have not vanished;
- ``label``: the prefix of the loops' labels.

Each loop consumes the lane's random numbers in the same order whatever the policy, so an
integrator's image depends on its policy alone.

In spectral and mono mode (pbr.spectral.mode) the weights are of the mode's Spectrum, every
interaction carries the path's wavelengths, and free flights are sampled in channel 0, the
first of the 4 wavelengths (no random number drawn for it: Mitsuba's volpath and volpathmis
draw the channel in RGB variants only); means over channels are over the 4 wavelengths (1 in
mono mode).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import drjit as dr

from .. import jit as jt
from ..bsdfs.base import BSDFFlags, has_flag
from ..frame import Frame
from ..interaction import INVALID, Interaction, SurfaceInteraction
from ..media.interaction import MediumInteraction
from ..ray import Ray
from .base import hit_direction_sample, next_1d, next_2d, skip_area_emitters


def index_spectrum(spec, channel):
    """spec[channel] per lane in RGB; spec[0] in the other modes (Mitsuba's index_spectrum)."""
    if len(spec) != 3:
        return spec[0]
    return dr.select(channel == 1, spec[1], dr.select(channel == 2, spec[2], spec[0]))


def channel_mean(spec):
    """Mean over the channels (colours, wavelengths), per lane."""
    total = spec[0]
    for k in range(1, len(spec)):
        total = total + spec[k]
    return total * (1.0 / len(spec))


def sample_channel(rng):
    """The colour channel whose majorant free-flight distances are sampled with: uniform in {0, 1, 2}."""
    return jt.UInt32(dr.minimum(next_1d(rng) * 3.0, 2.0))


def empty_surface_interaction(scene, n: int, time=None) -> SurfaceInteraction:
    """A SurfaceInteraction with no hit (t = inf) at the rays' ``time``, as loop state before
    the first intersection (without the scene's mesh attributes: they are no loop state)."""
    def z3():
        return dr.zeros(jt.Array3f, n)
    return SurfaceInteraction(dr.full(jt.Float, dr.inf, n), z3(), z3(), Frame(z3(), z3(), z3()),
                              dr.zeros(jt.Array2f, n), z3(), z3(), dr.full(jt.UInt32, INVALID, n),
                              dr.zeros(jt.UInt32, n), dr.zeros(jt.Array2f, n), None, z3(), time)


def select_surface(m, a: SurfaceInteraction, b: SurfaceInteraction) -> SurfaceInteraction:
    """dr.select of two surface interactions, keeping the scene's mesh attributes (not loop state)."""
    out = dr.select(m, replace(a, attributes=None), replace(b, attributes=None))
    out.attributes = a.attributes if a.attributes is not None else b.attributes
    return out


def with_maxt(ray, maxt) -> Ray:
    return Ray(ray.o, ray.d, maxt, ray.time)


@dataclass(frozen=True)
class Tracing:
    """What one sample() call fixes for all of its steps."""
    scene: object
    channel: object             # jt.UInt32, the colour channel free flights are sampled in
    has_media: bool             # the scene has media (else no tracking step is recorded)
    skip_emitters: bool         # hide_emitters, and some shape carries an area emitter
    wavelengths: object = None  # jt.Array4f, the path's wavelengths (spectral mode; else None)

    @property
    def Spectrum(self) -> type:
        return self.scene.mode.Spectrum

    @staticmethod
    def start(scene, rng, hide_emitters, wavelengths=None) -> "Tracing":
        """The sample's context; in RGB draws the lane's channel (the path's first random
        number), in the other modes takes channel 0."""
        channel = sample_channel(rng) if scene.mode.is_rgb else jt.UInt32(0)
        return Tracing(scene, channel, len(scene.media) > 0,
                       hide_emitters and any(s.emitter is not None for s in scene.shapes), wavelengths)


@dataclass
class MediumPathState:
    """What every volumetric path loop carries; an integrator's subclass adds its weights."""
    active: object              # jt.Bool
    depth: object               # jt.UInt32, scattering events so far
    ray: Ray
    L: object                   # jt.Spectrum, radiance so far
    si: SurfaceInteraction      # the next surface along ray (valid while needs_intersection is off)
    medium: object              # jt.UInt32, the medium the ray travels in (INVALID: vacuum)
    eta: object                 # jt.Float, product of relative IORs (for Russian roulette)
    last_scatter: Interaction   # the last real (non-null) scattering vertex
    needs_intersection: object  # jt.Bool
    specular_chain: object      # jt.Bool, only delta / unsampled-emitter vertices since the camera
    valid_ray: object           # jt.Bool
    rng: object

    @classmethod
    def start(cls, scene, rng, ray, active, hide_emitters, **weights):
        """The state at the camera: vacuum or the sensor's medium, no surface found yet (the
        ray's wavelengths are Tracing's, not the state's)."""
        n = dr.width(ray.o)
        return cls(
            active=active, depth=dr.zeros(jt.UInt32, n),
            ray=Ray(jt.Array3f(ray.o), jt.Array3f(ray.d), jt.Float(ray.maxt) + dr.zeros(jt.Float, n), ray.time),
            L=dr.zeros(scene.mode.Spectrum, n), si=empty_surface_interaction(scene, n, ray.time),
            medium=dr.full(jt.UInt32, scene.sensor_medium(), n),
            # opaque: a literal 1 times a literal η = 1 (null BSDFs) folds back to the literal, which
            # Dr.Jit 1.5's loop recording then takes for a constant and rejects on re-recording
            eta=dr.opaque(jt.Float, 1.0, n),
            last_scatter=Interaction(dr.zeros(jt.Array3f, n), dr.zeros(jt.Array3f, n), ray.time, ray.wavelengths),
            needs_intersection=dr.full(jt.Bool, True, n),
            specular_chain=active & jt.Bool(not hide_emitters),
            valid_ray=dr.full(jt.Bool, (not hide_emitters) and scene.environment is not None, n),
            rng=rng, **weights)


@dataclass
class Flight:
    """Where a path's free flight ended (``advance``)."""
    surface: object             # jt.Bool, lanes at a surface (vacuum, or the medium segment ended)
    intersected: object         # jt.Bool, vacuum lanes whose surface was just found
    scattered: object           # jt.Bool, lanes at a real collision in a medium
    mei: object                 # MediumInteraction there (None without media)
    spectral: object            # jt.Bool, medium lanes with spectral extinction (None without media)


@dataclass
class TrackState:
    active: object              # jt.Bool, lanes still tracking
    ray: Ray
    si: SurfaceInteraction      # the surface ahead
    mei: object                 # MediumInteraction, the real collision (where scattered)
    weights: object             # the path's weights (the policy's)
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
    weights: object             # the shadow ray's weights (the policy's)
    rng: object


def advance(t: Tracing, s: MediumPathState, weights, policy, max_depth):
    """The path's free flight -> (s, weights, Flight): lanes in a medium delta-track to a real
    collision or the segment's end (``track``); lanes in vacuum find their next surface.
    Paths whose collision reached ``max_depth`` end there, before any lighting estimate."""
    medium_lanes = s.active & (s.medium != INVALID)
    surface = s.active & ~medium_lanes
    scattered, escaped, mei, spectral = dr.zeros(jt.Bool, dr.width(surface)), None, None, None
    if t.has_media:
        # Delta tracking to the next real collision or the end of the medium segment
        spectral = medium_lanes & t.scene.media.has_spectral_extinction(s.medium, medium_lanes)
        s, weights, mei, scattered, escaped = track(t, s, weights, policy, medium_lanes, spectral)

    # The next surface, for the vacuum lanes whose ray is new
    intersect = surface & s.needs_intersection
    s.si = replace(select_surface(intersect, t.scene.ray_intersect(s.ray, intersect), s.si), attributes=None)
    s.needs_intersection &= ~intersect

    if t.has_media:
        # A real collision is a scattering vertex; a segment that ended goes on at its surface
        s.depth = dr.select(scattered, s.depth + 1, s.depth)
        s.last_scatter = dr.select(scattered, mei.interaction(), s.last_scatter)
        surface = surface | escaped
    s.active &= s.depth < max_depth
    scattered &= s.active
    return s, weights, Flight(surface, intersect, scattered, mei, spectral)


def vertex(t: Tracing, s: MediumPathState, flight: Flight, scatter, surface, label):
    """The vertex the free flight reached, each kind a branch that packets without it skip:
    ``scatter(t, s, mei, spectral, active) -> s`` at real collisions, ``surface(t, s, active,
    intersected) -> (s, active)`` at surfaces (vacuum lanes, and medium segments that ended
    at one); the path goes on where either continues."""
    if t.has_media:
        s = dr.if_stmt((s, flight.mei, flight.spectral, flight.scattered), flight.scattered,
                       lambda s, mei, sp, m: scatter(t, s, mei, sp, m), lambda s, mei, sp, m: s,
                       label=label + "_scatter")
    s, on_surface = dr.if_stmt((s, flight.surface, flight.intersected), flight.surface,
                               lambda s, m, i: surface(t, s, m, i), lambda s, m, i: (s, m), label=label + "_surface")
    s.active &= on_surface | flight.scattered
    return s


def track(t: Tracing, s: MediumPathState, weights, policy, active, is_spectral):
    """Delta tracking along s.ray in s.medium for the lanes of ``active``: tentative
    collisions t = -log(1 - ξ) / m̄_c, each null with probability P_n = mean(σn / m̄)
    (the ray goes on), until a real collision or a surface (or the medium's end) comes
    first; the policy weighs free flights and null collisions.
    -> (s, weights, mei at the real collision, scattered, escaped); s.ray starts at the
    last null collision and s.si is the surface ahead.

    One loop per segment instead of one path-loop iteration per null collision (Mitsuba's
    volpath): the same collisions and weights, but lanes regroup at real events, and
    Russian roulette is not applied at null collisions (it stays unbiased)."""
    n = dr.width(active)
    homogeneous = t.scene.media.is_homogeneous(s.medium, active)
    ts = TrackState(active=jt.Bool(active), ray=s.ray, si=s.si,
                    mei=MediumInteraction.zeros(n, s.ray.time, t.Spectrum, t.wavelengths),
                    weights=weights, needs_intersection=s.needs_intersection,
                    scattered=dr.zeros(jt.Bool, n), escaped=dr.zeros(jt.Bool, n), rng=s.rng)
    ts, = dr.while_loop((ts,), lambda ts: ts.active,
                        lambda ts: (track_step(t, ts, s.medium, homogeneous, is_spectral, policy),),
                        label=policy.label + "_track")
    s.ray, s.si, s.needs_intersection, s.rng = ts.ray, ts.si, ts.needs_intersection, ts.rng
    return s, ts.weights, ts.mei, ts.scattered, ts.escaped


def track_step(t: Tracing, ts: TrackState, medium, homogeneous, is_spectral, policy) -> TrackState:
    """One tentative collision of delta tracking."""
    media, channel = t.scene.media, t.channel
    # A tentative collision; in a homogeneous medium surfaces beyond it do not matter
    mei = media.sample_interaction(medium, ts.ray, next_1d(ts.rng), channel, ts.active, t.wavelengths)
    mei.time = ts.ray.time
    shorten = ts.active & homogeneous & mei.is_valid()
    ts.ray = with_maxt(ts.ray, dr.select(shorten, mei.t, ts.ray.maxt))
    intersect = ts.active & ts.needs_intersection
    ts.si = replace(select_surface(intersect, t.scene.ray_intersect(ts.ray, intersect), ts.si), attributes=None)
    ts.needs_intersection &= ~intersect

    # A surface before the collision ends the segment there; the free flight's weight
    mei.t = dr.select(ts.active & (ts.si.t < mei.t), dr.inf, mei.t)
    spectral = is_spectral & ts.active
    tr, free_flight_pdf = media.transmittance_eval_pdf(mei, ts.si, spectral)
    ts.weights = policy.free_flight(ts.weights, tr, free_flight_pdf, channel, spectral)
    ts.escaped |= ts.active & ~mei.is_valid()
    inside = ts.active & mei.is_valid()

    # Null with probability P_n = mean(σn / m̄): weigh it, go on from the collision point
    null_prob = channel_mean(mei.sigma_n / mei.combined_extinction)
    null = inside & (next_1d(ts.rng) < null_prob)
    real = inside & ~null
    ts.weights = policy.null_collision(ts.weights, mei, null_prob, channel, spectral & null, null & ~is_spectral)
    ts.ray = Ray(dr.select(null, mei.p, ts.ray.o), ts.ray.d, ts.ray.maxt, ts.ray.time)
    ts.si.t = dr.select(null, ts.si.t - mei.t, ts.si.t)
    ts.mei = dr.select(real, mei, ts.mei)
    ts.scattered |= real
    ts.active = policy.tracking(ts.weights, null)
    return ts


def sample_emitter(t: Tracing, rng, it, active):
    """One emitter sample seen from ``it``, its visibility left to ``transmit``:
    -> (DirectionSample, emitter weight Le / pdf, the lanes with a sample)."""
    ds, emitter_weight = t.scene.sample_emitter_direction(it, next_2d(rng), active, test_visibility=False)
    return ds, emitter_weight, active & (ds.pdf != 0)


def transmit(t: Tracing, rng, it, si, medium, ds, weights, policy, active):
    """The weights of the shadow ray from ``it`` to the emitter point of ``ds``, ratio-tracked
    through media and through null surfaces (eval_null_transmission: null, mask,
    thindielectric), so a stencil shape with a null BSDF bounding a medium costs nothing.
    ``si``: the surface interaction at ``it`` (the ray may leave into the other medium),
    None in a medium."""
    n = dr.width(active)
    scene = t.scene
    ray = it.spawn_ray_to(ds.p)
    max_dist = ray.maxt
    if si is not None and t.has_media:
        # Leaving through the surface: the medium on the side the shadow ray points into
        crossing = active & scene.is_medium_transition(si)
        medium = dr.select(crossing, scene.target_medium(si, ray.d), medium)
    ss = ShadowState(active=jt.Bool(active), ray=ray, total_dist=dr.zeros(jt.Float, n),
                     needs_intersection=dr.full(jt.Bool, True, n), medium=jt.UInt32(medium),
                     si=empty_surface_interaction(scene, n, it.time), weights=weights, rng=rng)
    ss, = dr.while_loop((ss,), lambda ss: ss.active, lambda ss: (shadow_step(t, ss, max_dist, ds, policy),),
                        label=policy.label + "_shadow")
    return ss.weights


def shadow_step(t: Tracing, ss: ShadowState, max_dist, ds, policy) -> ShadowState:
    """One leg of the shadow ray: to a null collision, a surface or the emitter."""
    scene, media = t.scene, t.scene.media
    remaining = max_dist - ss.total_dist
    ss.ray = with_maxt(ss.ray, remaining)
    ss.active &= remaining > 0
    medium_lanes = ss.active & (ss.medium != INVALID)
    surface = ss.active & ~medium_lanes
    escaped = dr.zeros(jt.Bool, dr.width(remaining))

    if t.has_media:
        # A tentative collision; a homogeneous medium needs no surface beyond it
        mei = media.sample_interaction(ss.medium, ss.ray, next_1d(ss.rng), t.channel, medium_lanes, t.wavelengths)
        shorten = medium_lanes & media.is_homogeneous(ss.medium, medium_lanes) & mei.is_valid()
        ss.ray = with_maxt(ss.ray, dr.select(shorten, dr.minimum(mei.t, remaining), ss.ray.maxt))

    # The next surface, for the lanes whose ray is new
    intersect = ss.active & ss.needs_intersection
    ss.si = select_surface(intersect, scene.ray_intersect(ss.ray, intersect), ss.si)
    ss.needs_intersection &= ~intersect

    if t.has_media:
        ss, medium_lanes, escaped = shadow_collision(t, ss, mei, medium_lanes, remaining, ds, policy)

    # A surface on the way: only its Null lobe lets the shadow ray through
    surface |= escaped
    ss.total_dist = dr.select(surface, ss.total_dist + ss.si.t, ss.total_dist)
    surface &= ss.si.is_valid() & ss.active & ~medium_lanes
    t_null = scene.bsdf_eval_null_transmission(replace(ss.si, wavelengths=t.wavelengths), surface)
    ss.weights = policy.null_surface(ss.weights, t_null, t.channel, surface)
    ss.ray = dr.select(surface, ss.si.spawn_ray(ss.ray.d), ss.ray)
    ss.ray = with_maxt(ss.ray, remaining)
    ss.needs_intersection |= surface

    ss.active &= (medium_lanes | surface) & policy.shadow_alive(ss.weights)
    ss.si = replace(ss.si, attributes=None)
    if t.has_media:
        crossing = surface & scene.is_medium_transition(ss.si)
        ss.medium = dr.select(crossing, scene.target_medium(ss.si, ss.ray.d), ss.medium)
    return ss


def shadow_collision(t: Tracing, ss: ShadowState, mei, active, remaining, ds, policy):
    """The shadow ray's tentative collision ``mei`` in the lanes of ``active``: its free flight
    and, inside the segment, ratio tracking's null collision.
    -> (ss, lanes at a null collision, lanes whose segment ended at a surface or the emitter)."""
    media = t.scene.media
    mei.t = dr.select(active & (ss.si.t < mei.t), dr.inf, mei.t)
    is_spectral = active & media.has_spectral_extinction(ss.medium, active)
    not_spectral = active & ~is_spectral
    # The free flight: T = exp(-m̄ t), its pdf T (the segment ended) or T m̄ (a collision)
    t_flight = dr.minimum(remaining, dr.minimum(mei.t, ss.si.t)) - mei.mint
    tr = dr.exp(-t_flight * mei.combined_extinction)
    free_flight_pdf = dr.select((ss.si.t < mei.t) | (mei.t > remaining), tr, tr * mei.combined_extinction)
    ss.weights = policy.free_flight(ss.weights, tr, free_flight_pdf, t.channel, is_spectral)

    # A collision beyond the emitter: the segment is done
    ss.total_dist = dr.select(active & (mei.t > remaining) & mei.is_valid(), ds.dist, ss.total_dist)
    mei.t = dr.select(active & (mei.t > remaining), dr.inf, mei.t)
    escaped = active & ~mei.is_valid()
    active &= mei.is_valid()
    is_spectral &= active
    not_spectral &= active
    ss.total_dist = dr.select(active, ss.total_dist + mei.t, ss.total_dist)

    # Ratio tracking: the shadow ray goes on from the null collision, weighed by the policy
    ss.ray = Ray(dr.select(active, mei.p, ss.ray.o), ss.ray.d, ss.ray.maxt, ss.ray.time)
    ss.si.t = dr.select(active, ss.si.t - mei.t, ss.si.t)
    null_prob = channel_mean(mei.sigma_n / mei.combined_extinction)
    ss.weights = policy.shadow_null_collision(ss.weights, mei, null_prob, t.channel, is_spectral, not_spectral)
    return ss, active, escaped


def surface_hit(t: Tracing, s: MediumPathState, intersected) -> SurfaceInteraction:
    """The surface the path reached, with the scene's mesh attributes; with hide_emitters,
    the first segment skips every area emitter along it."""
    scene = t.scene
    si = replace(s.si, attributes=scene.attributes)
    if t.skip_emitters:
        skip = intersected & si.is_valid() & (scene.emitter_index(si) != INVALID) & (s.depth == 0)
        si = select_surface(skip, skip_area_emitters(scene, si.spawn_ray(s.ray.d), skip), si)
    si.wavelengths = t.wavelengths
    return si


@dataclass
class EmitterHit:
    """The emitter a path reached (``emitter_hit``)."""
    index: object               # jt.UInt32, the emitter (INVALID: none)
    active: object              # jt.Bool, lanes that count its emission
    direct: object              # jt.Bool, ends a specular chain (or is seen by the camera): no MIS
    ds: object                  # DirectionSample, as if emitter sampling at s.last_scatter had found it


def emitter_hit(t: Tracing, s: MediumPathState, si, active, hide_emitters) -> EmitterHit:
    """The emitter at surface ``si`` (or the environment, on a miss) and how its emission counts."""
    direct = (active & (s.depth == 0)) | s.specular_chain
    index = t.scene.emitter_index(si)
    seen = active & (index != INVALID)
    if hide_emitters:
        seen &= s.depth != 0
    return EmitterHit(index, seen, direct, hit_direction_sample(t.scene, si, s.last_scatter, index))


def scatter_vertex(t: Tracing, s: MediumPathState, mei, active):
    """A real collision in the lanes of ``active`` -> whether its medium samples emitters; one
    that does not keeps the specular chain (its emission is then counted without MIS)."""
    sample_emitters = t.scene.media.use_emitter_sampling(mei.medium, active)
    s.valid_ray |= active
    s.specular_chain &= ~active
    s.specular_chain |= active & ~sample_emitters
    return sample_emitters


def turn(s: MediumPathState, ray, active):
    """The path goes on along ``ray`` in the lanes of ``active`` (its surface still to find)."""
    s.ray = dr.select(active, ray, s.ray)
    s.needs_intersection |= active


def leave_surface(t: Tracing, s: MediumPathState, si, bs, active):
    """The path leaves surface ``si`` along BSDF sample ``bs`` in the lanes of ``active``
    -> the lanes where the surface was a scattering vertex (not a null, index-matched one)."""
    s.eta = dr.select(active, s.eta * bs.eta, s.eta)
    turn(s, si.spawn_ray(si.to_world(bs.wo)), active)

    # A null surface (index-matched boundary) is no scattering event
    non_null = active & ~has_flag(bs.sampled_type, BSDFFlags.Null)
    s.depth = dr.select(non_null, s.depth + 1, s.depth)
    s.last_scatter = dr.select(non_null, si.interaction(), s.last_scatter)
    s.valid_ray |= non_null
    s.specular_chain |= non_null & has_flag(bs.sampled_type, BSDFFlags.Delta)
    s.specular_chain &= ~(active & has_flag(bs.sampled_type, BSDFFlags.Smooth))

    # Crossing a medium boundary: the medium on the side the new direction points into
    if t.has_media:
        crossing = active & t.scene.is_medium_transition(si)
        s.medium = dr.select(crossing, t.scene.target_medium(si, s.ray.d), s.medium)
    s.si = replace(si, attributes=None, wavelengths=None)   # the scene's mesh attributes are no loop state
    return non_null
