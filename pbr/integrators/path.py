"""Unidirectional path tracer with next-event estimation and MIS, as Mitsuba's `path`.

============= ======= ======= ==============================================================
Parameter     Type    Default Meaning
============= ======= ======= ==============================================================
max_depth     integer -1      longest path, in vertices (1: emitters seen directly); -1:
                              unbounded
rr_depth      integer 5       depth from which Russian roulette may end paths, >= 1
hide_emitters boolean false   emitters seen directly by the camera are black
emitter_      string  auto    how next-event estimation chooses an emitter: uniform, power,
sampler                       bvh (pbr.emitters.light_sampler; every integrator takes it)
============= ======= ======= ==============================================================
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..bsdfs.base import BSDFFlags, has_flag
from ..errors import SceneError
from ..interaction import Interaction
from ..registry import register
from ..textures import differentials
from ..spectral.wavelengths import terminate_secondary
from .base import (Integrator, disperses, hit_direction_sample, mis_weight, next_1d, next_2d,
                   ray_past_area_emitters, russian_roulette)

@dataclass
class PathState:
    """What the path loop carries from one vertex to the next."""
    ray: object              # pbr.ray.Ray to the current vertex (intersected in the loop body)
    rng: object              # the lane's random number generator
    beta: object             # β: path throughput
    L: object                # radiance gathered so far
    eta: object              # η: product of relative IORs (for Russian roulette)
    depth: object            # vertices so far (jt.UInt32)
    prev: Interaction        # the previous vertex
    prev_pdf: object         # pdf of the BSDF sample that led here
    prev_delta: object       # ...and whether it was a delta lobe
    active: object           # lanes still tracing
    guides: "Guides | None" = None   # the denoiser's, when asked for (sample_guided)
    wavelengths: object = None       # jt.Array4f, the path's wavelengths (spectral mode)
    terminated: object = None        # jt.Bool: secondary wavelengths terminated (dispersive scenes)


@dataclass
class Guides:
    """A denoiser's feature images (Open Image Denoise's): the shading normal at the first
    hit and the BSDF's albedo at the first non-delta vertex (0 where there is none)."""
    albedo: object           # jt.Spectrum
    normal: object           # jt.Array3f
    found: object            # jt.Bool: albedo recorded


@register("integrator", "path")
class PathIntegrator(Integrator):
    modes = ALL_MODES
    follows_dispersion = True

    def __init__(self, props):
        self._read_common(props)
        self._read_depths(props)

    def sample(self, scene, rng, ray, active=True):
        n = dr.width(ray.o)
        if self.max_depth == 0:
            return dr.zeros(scene.mode.Spectrum, n), dr.zeros(jt.Bool, n)
        return self._trace(scene, rng, ray, active, None).L, dr.full(jt.Bool, True, n)

    def sample_guided(self, scene, rng, ray, active=True):
        """(radiance, Guides) along ``ray``: sample()'s radiance, bit for bit, with the
        denoiser's albedo and normal recorded on the path's own vertices."""
        if not scene.mode.is_rgb:
            raise SceneError(f"the denoiser's guides are RGB: not yet supported in {scene.mode.name} mode",
                             scene.location)
        n = dr.width(ray.o)
        guides = Guides(dr.zeros(jt.Spectrum, n), dr.zeros(jt.Array3f, n), dr.zeros(jt.Bool, n))
        if self.max_depth == 0:
            return dr.zeros(jt.Spectrum, n), guides
        state = self._trace(scene, rng, ray, active, guides)
        return state.L, state.guides

    def _trace(self, scene, rng, ray, active, guides) -> PathState:
        """The path loop's final state (``guides``: Guides to record, or None)."""
        n = dr.width(ray.o)
        active = jt.Bool(active) | dr.zeros(jt.Bool, n)
        wavelengths = ray.wavelengths          # carried by the state: a spawned ray has none
        ray = replace(ray, wavelengths=None)
        if self.hide_emitters:
            ray = ray_past_area_emitters(scene, ray, active)
        spectrum = scene.mode.Spectrum
        state = PathState(ray=ray, rng=rng, beta=dr.full(spectrum, 1.0, n), L=dr.zeros(spectrum, n),
                          eta=dr.full(jt.Float, 1.0, n), depth=dr.zeros(jt.UInt32, n),
                          prev=Interaction(dr.zeros(jt.Array3f, n), dr.zeros(jt.Array3f, n), ray.time,
                                           wavelengths),
                          prev_pdf=dr.full(jt.Float, 1.0, n), prev_delta=dr.full(jt.Bool, True, n),
                          active=active, guides=guides, wavelengths=wavelengths,
                          terminated=dr.zeros(jt.Bool, n) if disperses(scene) else None)
        footprint = differentials.camera_footprint(scene)
        state, = dr.while_loop((state,), lambda s: s.active, lambda s: (self._bounce(scene, s, footprint),),
                               label="path")
        return state

    def _bounce(self, scene, s: PathState, footprint) -> PathState:
        """One vertex of the path: its emission, an emitter sample, then the next direction."""
        rng, beta, L, eta, depth = s.rng, s.beta, s.L, s.eta, s.depth
        # One intersection per vertex, traced once in the kernel (Mitsuba's loop carries the ray)
        si = scene.ray_intersect(s.ray, s.active, coherent=depth == 0)   # camera rays: a coherent packet
        si.wavelengths = s.wavelengths
        if footprint is not None:      # the uv footprint mip-filtered bitmaps read (else never computed)
            differentials.attach(si, *footprint)

        # Emission at the vertex, MIS-weighted against emitter sampling from the previous vertex
        em_idx = scene.emitter_index(si)
        if self.hide_emitters:
            em_idx = dr.select(depth == 0, 0xFFFFFFFF, em_idx)
        ds = hit_direction_sample(scene, si, s.prev, em_idx)
        em_pdf = dr.select(s.prev_delta, 0.0, scene.pdf_emitter_direction(s.prev, ds, ~s.prev_delta))
        Le = scene.eval_emitter(em_idx, si, s.prev_pdf > 0)
        L = dr.fma(beta, Le * mis_weight(s.prev_pdf, em_pdf), L)

        # Continue from a surface while the depth allows
        active_next = (depth + 1 < self.max_depth) & si.is_valid()
        flags = scene.bsdf_flags(si)
        guides = s.guides if s.guides is None else record_guides(scene, s.guides, si, depth, flags)
        terminated = s.terminated
        if terminated is not None:     # a dispersive BSDF here: λ₀ alone from its emitter sample on
            beta, terminated = terminate_secondary(beta, si.is_valid() & has_flag(flags, BSDFFlags.Dispersive),
                                                   terminated)

        # Next-event estimation: one emitter sample, weighted against BSDF sampling
        active_em = active_next & has_flag(flags, BSDFFlags.Smooth)
        u_em = next_2d(rng)

        def emitter_sample(L):
            ds, em_w = scene.sample_emitter_direction(si.interaction(), u_em, active_em)
            ok = active_em & (ds.pdf != 0)
            f_em, pdf_bsdf = scene.bsdf_eval_pdf(si, si.to_local(ds.d), ok)
            mis_em = dr.select(ds.delta, 1.0, mis_weight(ds.pdf, pdf_bsdf))
            return dr.select(ok, dr.fma(beta, f_em * em_w * mis_em, L), L)

        L = dr.if_stmt((L,), active_em, emitter_sample, lambda L: L, label="emitter_sample")

        # BSDF sampling picks the continuation
        bs, bsdf_w = scene.bsdf_sample(si, next_1d(rng), next_2d(rng), active_next)
        ray = si.spawn_ray(si.to_world(bs.wo))
        beta = beta * bsdf_w
        eta = eta * bs.eta
        depth = dr.select(si.is_valid(), depth + 1, depth)

        # Russian roulette: survive with q = min(max β · η², 0.95), reweight by 1/q
        beta, active = russian_roulette(beta, eta, depth, self.rr_depth, rng, active_next)

        return PathState(ray=ray, rng=rng, beta=beta, L=L, eta=eta, depth=depth,
                         prev=si.interaction(), prev_pdf=bs.pdf,
                         prev_delta=has_flag(bs.sampled_type, BSDFFlags.Delta), active=active, guides=guides,
                         wavelengths=s.wavelengths, terminated=terminated)


def record_guides(scene, g: Guides, si, depth, flags) -> Guides:
    """Guides after vertex ``si``: its shading normal if it is the first, its albedo if it
    is the first with a non-delta lobe (OIDN: albedo seen through mirrors and glass)."""
    valid = si.is_valid()
    first = valid & (depth == 0)
    normal = dr.select(first, scene.bsdf_sh_normal(si, first), g.normal)
    here = valid & ~g.found & has_flag(flags, BSDFFlags.Smooth)
    albedo = dr.select(here, scene.bsdf_albedo(si, here), g.albedo)
    return Guides(albedo, normal, g.found | here)
