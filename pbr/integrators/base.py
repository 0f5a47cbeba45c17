"""Integrator interface: estimate what one camera ray sees, as a list of film channels."""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..bsdfs.base import BSDFFlags, has_flag
from ..errors import SceneError
from ..emitters.light_sampler import CHOICES
from ..interaction import INVALID, DirectionSample

UNBOUNDED = 0xFFFFFFFF      # max_depth -1: no depth limit


def depth_limit(props, name="max_depth"):
    """A depth parameter (-1: UNBOUNDED), >= -1."""
    d = props.get_int(name, -1, min=-1)
    return UNBOUNDED if d < 0 else d


def next_1d(rng, active=True):
    return rng.next_float32(active) if active is not True else rng.next_float32()


def russian_roulette(beta, eta, depth, rr_depth: int, rng, active):
    """Mitsuba's path roulette: from ``rr_depth`` vertices on a path survives with
    q = min(max β · η², 0.95) and is reweighted by 1/q; one that carries nothing (max β = 0)
    ends. -> (β, whether the path goes on)."""
    beta_max = dr.max(beta)
    q = dr.minimum(beta_max * dr.square(eta), 0.95)
    rr_active = depth >= rr_depth
    rr_continue = next_1d(rng) < q
    beta = dr.select(rr_active, beta / q, beta)
    return beta, active & (~rr_active | rr_continue) & (beta_max != 0)


def next_2d(rng, active=True):
    """Two uniform numbers: the sampler's 2D point where it has one (stratified in 2D), else
    two 1D draws (jt.PCG32)."""
    if hasattr(rng, "next_2d"):
        return rng.next_2d(active)
    return jt.Array2f(next_1d(rng, active), next_1d(rng, active))


def mis_weight(pdf_a, pdf_b):
    """Power heuristic (β = 2): pa² / (pa² + pb²), 0 where undefined."""
    a2, b2 = dr.square(pdf_a), dr.square(pdf_b)
    w = a2 / (a2 + b2)
    return dr.select(dr.isfinite(w), w, 0.0)


def hit_direction_sample(scene, si, prev, emitter):
    """The emitter point that BSDF sampling reached, as if emitter sampling had produced it."""
    d = si.p - prev.p
    dist = dr.norm(d)
    valid = si.is_valid()
    d = dr.select(valid, d / dist, -si.wi)          # on a miss, si.wi is the world direction
    dist = dr.select(valid, dist, dr.inf)
    n = dr.width(dist)
    return DirectionSample(si.p, si.sh_frame.n, d, dist, dr.zeros(jt.Float, n), dr.zeros(jt.Bool, n), emitter,
                           jt.UInt32(si.prim))


class Integrator:
    hide_emitters: bool = False
    emitter_sampler: str = "auto"   # pbr.emitters.light_sampler: auto, uniform, power, bvh
    #: terminates the secondary wavelengths at Dispersive BSDFs (wavelengths.terminate_secondary)
    follows_dispersion: bool = False

    def _read_common(self, props):
        self.id = props.id
        self.hide_emitters = props.get_bool("hide_emitters", False)
        self.emitter_sampler = props.get_string("emitter_sampler", "auto", choices=CHOICES)

    def _read_depths(self, props):
        """max_depth (-1: UNBOUNDED) and rr_depth (>= 1, default 5) of the path integrators."""
        self.max_depth = depth_limit(props)
        self.rr_depth = props.get_int("rr_depth", 5, min=1)

    def channels(self) -> list[str]:
        """Names of the film channels that sample_channels returns."""
        return ["R", "G", "B"]

    def sample(self, scene, rng, ray, active=True):
        """-> (radiance jt.Spectrum, valid jt.Bool) along ``ray``."""
        raise NotImplementedError

    def sample_channels(self, scene, rng, ray, weight, active=True) -> list:
        if not self.follows_dispersion and disperses(scene):
            raise SceneError(f"integrator '{type(self).__name__}' does not terminate the secondary "
                             f"wavelengths of dispersive BSDFs: use 'path', 'direct', 'volpath' or 'volpathmis' "
                             f"(docs/spectral.md)",
                             scene.location)
        L, _ = self.sample(scene, rng, ray, active)
        return scene.mode.film_rgb(L * weight, ray.wavelengths)

    def __repr__(self):
        return f"{type(self).__name__}({', '.join(f'{k}={v!r}' for k, v in vars(self).items() if not k.startswith('_'))})"


def disperses(scene) -> bool:
    """Whether a BSDF of the scene is flagged Dispersive (spectral mode, pbr.spectral.dispersion)."""
    return any(has_flag(b.flags, BSDFFlags.Dispersive) for b in scene.bsdfs)


def skip_area_emitters(scene, ray, active):
    """First surface along ray that carries no area emitter (for hide_emitters)."""
    return _past_area_emitters(scene, ray, active)[0]


def ray_past_area_emitters(scene, ray, active):
    """The ray whose first hit is the first surface along ``ray`` that carries no area
    emitter (for hide_emitters): ``ray`` itself, or one spawned from the last emitter."""
    return _past_area_emitters(scene, ray, active)[1]


def _past_area_emitters(scene, ray, active):
    """(first surface along ray that carries no area emitter, the ray that reaches it)."""
    si = scene.ray_intersect(ray, active)
    if not any(s.emitter is not None for s in scene.shapes):
        return si, ray

    def cond(si, ray, active):
        return active & si.is_valid() & (scene.emitter_index(si) != INVALID)

    def body(si, ray, active):
        ray = si.spawn_ray(ray.d)
        si = scene.ray_intersect(ray, True)
        return si, ray, active

    si, ray, active = dr.while_loop((si, ray, jt.Bool(active)), cond, body, label="skip_area_emitters")
    return si, ray
