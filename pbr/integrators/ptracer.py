"""Particle tracer: light paths traced from the emitters, each vertex connected to the sensor
and splatted where it lands on the film, as Mitsuba's `ptracer` (src/integrators/ptracer.cpp).

================  =======  =======  ==============================================================
Parameter         Type     Default  Meaning
================  =======  =======  ==============================================================
max_depth         integer  -1       longest path, in segments (-1: unbounded). 1: only emitters
                                    seen directly, 2: direct illumination, ...
rr_depth          integer  5        Russian roulette once a light path has more vertices than this
hide_emitters     boolean  false    leave out the emitters seen directly (the emitter–sensor
                                    connection)
samples_per_pass  integer  -1       Mitsuba's pass size (spp must be a multiple of it); pbr's
                                    renderer sizes its passes itself and the image does not
                                    depend on them
================  =======  =======  ==============================================================

A render of spp samples per pixel traces N = spp × (pixels sampled) particles. Each splats

    Le · β · f(ωi, ωs) · |correction| · W(ωs)/d² · (crop pixels)/N

at the film position of every vertex it can see the sensor from, through the filter normalised
to unit sum (pbr.film.HDRFilm.splat): β the throughput of the light path (first segment from
Emitter.sample_ray), f the BSDF in importance transport (TransportMode.Importance), W/d² the
sensor's importance (Sensor.sample_direction) and the correction |cos θi·⟨ωs, n_g⟩ /
(cos θs·⟨ωi, n_g⟩)| the adjoint of shading normals [Veach 1997, §5.3]. Emitters seen directly
are connected on their own: one point per particle on a non-delta emitter (by area, or for an
environment by direction from the sensor), weighted Le cos θ / pdf. Delta emitters (point,
spot, directional) are never seen directly, as in Mitsuba, nor are specular surfaces through
the camera. Media are ignored, as Mitsuba's ptracer ignores them. Emitters ``area``, ``point``,
``spot``, ``directional``, ``constant``, ``envmap``, ``directionalarea``, ``sunsky`` and
``timed_sunsky`` sample rays (``directionalarea`` lights a scene only here, as in Mitsuba).

Differences from Mitsuba:

- ``projector`` and sensors other than ``perspective`` and ``thinlens`` are refused with a
  message (no Emitter.sample_ray / Sensor.sample_direction yet).
- ``envmap``'s rays start on a disk perpendicular to their world direction, where Mitsuba
  tilts the disk by ``to_world`` and its ptracer comes out 8 % too bright on emitter_envmap.
- ``samples_per_pass`` is only checked: pbr sizes its passes itself.
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr

from .. import jit as jt
from ..bsdfs.base import BSDFContext, TransportMode
from ..emitters.base import Emitter, EmitterFlags
from ..errors import SceneError
from ..interaction import Interaction, SurfaceInteraction
from ..registry import register
from ..sensors.base import Sensor
from .base import Integrator, next_1d, next_2d

IMPORTANCE = BSDFContext(TransportMode.Importance)


@dataclass
class LightState:
    """What the light-path loop carries from one vertex to the next."""
    si: SurfaceInteraction   # the current vertex
    rng: object              # the lane's random number generator
    beta: object             # β: throughput of the light path (emitted radiance / pdfs so far)
    eta: object              # η: product of relative IORs (for Russian roulette)
    depth: object            # segments so far (jt.UInt32)
    active: object           # lanes still tracing


@register("integrator", "ptracer")
class ParticleTracer(Integrator):
    is_adjoint = True        # the renderer hands it particles, not camera rays

    def __init__(self, props):
        self._read_common(props)
        self._read_depths(props)
        spp_pass = props.get_int("samples_per_pass", -1, min=-1)
        if spp_pass == 0:
            props.error("samples_per_pass must be positive (or -1: all samples in one pass)")
        self.samples_per_pass = spp_pass
        self._scale = 1.0
        self._location = props.location

    def sample(self, scene, rng, ray, active=True):
        raise TypeError("ptracer traces light paths from the emitters, not camera rays: "
                        "render it with pbr.render")

    def prepare(self, scene, sensor, spp: int, n_particles: int) -> None:
        """Before the passes: check the scene (SceneError at the integrator's element), and fix
        the splat scale (crop pixels)/N."""
        if self.samples_per_pass > 0 and spp % min(self.samples_per_pass, spp) != 0:
            raise SceneError(f"sample_count ({spp}) must be a multiple of samples_per_pass "
                             f"({self.samples_per_pass})", self._location)
        if type(sensor).sample_direction is Sensor.sample_direction:
            raise SceneError(f"ptracer cannot connect light paths to the '{sensor.plugin_name}' "
                             "sensor (it has no sample_direction; use perspective or thinlens)", self._location)
        for e in scene.emitters:
            if type(e).sample_ray is Emitter.sample_ray:
                name = f" {e.id!r}" if e.id else ""
                raise SceneError(f"ptracer cannot trace light from the '{e.plugin_name}' emitter{name} "
                                 "(it has no sample_ray)", self._location)
        w, h = sensor.film.size
        self._scale = w * h / float(n_particles)

    def trace(self, scene, sensor, rng, film, n: int) -> None:
        """Trace and splat n particles (queued: they run at the next dr.eval())."""
        if not scene.emitters:
            return
        if self.max_depth != 0 and not self.hide_emitters:
            self._visible_emitters(scene, sensor, rng, film, n)
        # The first segment: at a time in the shutter (as Mitsuba's prepare_ray, before the
        # emitter), an emitter chosen by its weight, a ray from it
        time = sensor.sample_time(rng)
        idx, x_re, pmf = scene.emitter_distr.sample_reuse(next_1d(rng))
        sample2, sample3 = next_2d(rng), next_2d(rng)
        ray, beta = scene.emitter_dispatch(idx, lambda e, *a: e.sample_ray(*a), x_re, sample2, sample3,
                                           dr.full(jt.Bool, True, n), time)
        beta = beta / pmf
        active = dr.max(beta) != 0
        si = scene.ray_intersect(ray, active)
        active &= si.is_valid() & (1 < self.max_depth)
        state = LightState(si=si, rng=rng, beta=beta, eta=dr.full(jt.Float, 1.0, n),
                           depth=dr.full(jt.UInt32, 1, n), active=active)
        dr.while_loop((state,), lambda s: s.active,
                      lambda s: (self._vertex(scene, sensor, film, s),), label="ptracer")

    def _vertex(self, scene, sensor, film, s: LightState) -> LightState:
        """One vertex of the light path: its connection to the sensor, then the next segment."""
        si, rng, beta, eta, depth, active = s.si, s.rng, s.beta, s.eta, s.depth, s.active

        # Connect to the sensor: β · f(ωi, ωs) · correction · W/d²
        sds, importance = sensor.sample_direction(si.interaction(), next_2d(rng), active)
        self._connect(scene, film, si, sds, beta * importance, active)

        # BSDF sampling (importance transport) picks the next segment
        bs, bsdf_w = scene.bsdf_sample(si, next_1d(rng), next_2d(rng), active, IMPORTANCE)
        wo = si.to_world(bs.wo)
        wi_n, wo_n = dr.dot(si.n, si.to_world(si.wi)), dr.dot(si.n, wo)
        # No light through a shading normal's wrong side; the adjoint correction for the rest
        active &= (wi_n * si.wi.z > 0) & (wo_n * bs.wo.z > 0)
        beta = beta * bsdf_w * dr.abs((si.wi.z * wo_n) / (bs.wo.z * wi_n))
        eta = eta * bs.eta
        active &= dr.any(beta != 0)
        depth = depth + 1
        active &= depth < self.max_depth

        # Russian roulette beyond rr_depth: survive with q = min(max β · η², 0.95), reweight by 1/q
        q = dr.minimum(dr.max(beta) * dr.square(eta), 0.95)
        rr = depth > self.rr_depth
        active &= ~rr | (next_1d(rng) < q)
        beta = dr.select(rr & active, beta / q, beta)

        si = scene.ray_intersect(si.spawn_ray(wo), active)
        return LightState(si=si, rng=rng, beta=beta, eta=eta, depth=depth, active=active & si.is_valid())

    def _connect(self, scene, film, si, sds, weight, active) -> None:
        """Splat weight · f · correction at si's film position if si sees the sensor."""
        active = active & (sds.pdf > 0) & dr.any(weight != 0)
        ray = si.spawn_ray_to(sds.p)
        active &= ~scene.ray_test(ray, active)
        local = si.to_local(ray.d)
        wi_n, wo_n = dr.dot(si.n, si.to_world(si.wi)), dr.dot(si.n, ray.d)
        valid = (wi_n * si.wi.z > 0) & (wo_n * local.z > 0)
        correction = dr.select(valid, dr.abs((si.wi.z * wo_n) / (local.z * wi_n)), 0.0)
        f, _ = scene.bsdf_eval_pdf(si, local, active, IMPORTANCE)
        value = weight * f * (correction * self._scale)
        film.splat(sds.uv, [value.x, value.y, value.z], active)

    def _visible_emitters(self, scene, sensor, rng, film, n: int) -> None:
        """Emitters seen directly: a point on one (chosen by weight), connected to the sensor."""
        time = sensor.sample_time(rng)      # first, as Mitsuba's sample_visible_emitters
        idx, _, pmf = scene.emitter_distr.sample_reuse(next_1d(rng))
        origin = jt.Array3f(*(dr.full(jt.Float, float(c), n) for c in sensor.to_world_matrix[:3, 3]))
        p, normal, weight, surface = scene.emitter_dispatch(
            idx, _point_seen, origin, next_2d(rng), dr.full(jt.Bool, True, n), time)
        it = Interaction(p, normal, time)
        sds, importance = sensor.sample_direction(it, next_2d(rng))
        active = (sds.pdf > 0) & dr.any(weight != 0)
        ray = it.spawn_ray_to(sds.p)
        active &= ~scene.ray_test(ray, active)
        # Le cos θ toward the sensor; nothing from behind the emitter
        cos = dr.dot(normal, ray.d)
        active &= cos > 0
        value = weight * importance * (dr.select(surface, cos, 1.0) * self._scale / pmf)
        film.splat(sds.uv, [value.x, value.y, value.z], active)


def _point_seen(emitter, origin, sample, active, time=None):
    """(p, n, Le/pdf of p by area, on a surface?) of a point on the emitter for the sensor at
    origin, at ``time``: by area on a shape; by direction from the sensor for an environment
    (weight Le·d²/pdf, its solid-angle density turned into area at the point ds.p, d away); 0
    for delta emitters."""
    n = dr.width(origin)
    if emitter.flags & EmitterFlags.Delta:
        z = dr.zeros(jt.Array3f, n)
        return z, jt.Array3f(z), dr.zeros(jt.Spectrum, n), dr.zeros(jt.Bool, n)
    if emitter.flags & EmitterFlags.Infinite:
        ds, w = emitter.sample_direction(Interaction(origin, dr.zeros(jt.Array3f, n), time), sample, active)
        w = dr.select(ds.pdf > 0, w * dr.square(ds.dist), 0.0)
        return ds.p, ds.n, jt.Spectrum(w), dr.zeros(jt.Bool, n)
    ps, pos_w = emitter.sample_position(sample, active)
    return ps.p, ps.n, jt.Spectrum(emitter.radiance_at(ps, active) * pos_w), dr.full(jt.Bool, True, n)
