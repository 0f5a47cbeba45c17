"""Direct illumination: emitter and BSDF samples combined by the power heuristic, as Mitsuba's `direct`.

=============== ======= =============== ====================================================
Parameter       Type    Default         Meaning
=============== ======= =============== ====================================================
shading_samples integer 1               sets both emitter_samples and bsdf_samples, >= 0
                                        (not with them)
emitter_samples integer shading_samples emitter samples per hit, >= 0
bsdf_samples    integer shading_samples BSDF samples per hit, >= 0; the two sum to > 0
hide_emitters   boolean false           emitters seen directly by the camera are black
=============== ======= =============== ====================================================
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..bsdfs.base import BSDFFlags, has_flag
from ..core.spectrum import ALL_MODES
from ..registry import register
from ..spectral.wavelengths import terminate_secondary
from .base import Integrator, disperses, hit_direction_sample, mis_weight, next_1d, next_2d, skip_area_emitters


@register("integrator", "direct")
class DirectIntegrator(Integrator):
    modes = ALL_MODES
    follows_dispersion = True

    def __init__(self, props):
        self._read_common(props)
        if props.has("shading_samples") and (props.has("emitter_samples") or props.has("bsdf_samples")):
            props.error("give either 'shading_samples' or 'emitter_samples'/'bsdf_samples', not both")
        shading = props.get_int("shading_samples", 1, min=0)
        self.emitter_samples = props.get_int("emitter_samples", shading, min=0)
        self.bsdf_samples = props.get_int("bsdf_samples", shading, min=0)
        total = self.emitter_samples + self.bsdf_samples
        if total == 0:
            props.error("emitter_samples + bsdf_samples must be > 0")
        # Each strategy's pdf is scaled by its share of the samples (balance of sample counts).
        self.frac_em = self.emitter_samples / total
        self.frac_bsdf = self.bsdf_samples / total

    def sample(self, scene, rng, ray, active=True):
        n = dr.width(ray.o)
        active = jt.Bool(active) | dr.zeros(jt.Bool, n)
        if self.hide_emitters:
            si = skip_area_emitters(scene, ray, active)
            si.wavelengths = ray.wavelengths
            L = dr.zeros(scene.mode.Spectrum, n)
        else:
            si = scene.ray_intersect(ray, active, coherent=True)     # camera rays, as Mitsuba's
            si.wavelengths = ray.wavelengths
            L = scene.eval_emitter(scene.emitter_index(si), si, active)
        active &= si.is_valid()
        flags = scene.bsdf_flags(si)
        smooth = active & has_flag(flags, BSDFFlags.Smooth)
        it = si.interaction()
        # a dispersive BSDF: its emitter and BSDF samples follow λ₀ alone (throughput 4, 0, 0, 0)
        beta = (terminate_secondary(dr.full(scene.mode.Spectrum, 1.0, n), active & has_flag(flags, BSDFFlags.Dispersive))[0]
                if disperses(scene) else None)

        for _ in range(self.emitter_samples):
            ds, em_w = scene.sample_emitter_direction(it, next_2d(rng), smooth)
            ok = smooth & (ds.pdf != 0)
            f, pdf_bsdf = scene.bsdf_eval_pdf(si, si.to_local(ds.d), ok)
            w = dr.select(ds.delta, 1.0,
                          mis_weight(ds.pdf * self.frac_em, pdf_bsdf * self.frac_bsdf) / self.emitter_samples)
            f = f if beta is None else f * beta
            L = dr.select(ok, dr.fma(f * em_w, w, L), L)

        for _ in range(self.bsdf_samples):
            bs, bsdf_w = scene.bsdf_sample(si, next_1d(rng), next_2d(rng), active)
            bsdf_w = bsdf_w if beta is None else bsdf_w * beta
            ok = active & dr.any(bsdf_w != 0)
            si_b = scene.ray_intersect(si.spawn_ray(si.to_world(bs.wo)), ok)
            si_b.wavelengths = ray.wavelengths
            em_idx = scene.emitter_index(si_b)
            ok &= em_idx != 0xFFFFFFFF
            Le = scene.eval_emitter(em_idx, si_b, ok)
            delta = has_flag(bs.sampled_type, BSDFFlags.Delta)
            ds = hit_direction_sample(scene, si_b, it, em_idx)
            em_pdf = dr.select(delta, 0.0, scene.pdf_emitter_direction(it, ds, ok & ~delta))
            w = mis_weight(bs.pdf * self.frac_bsdf, em_pdf * self.frac_em) / self.bsdf_samples
            L = dr.select(ok, dr.fma(bsdf_w * Le, w, L), L)
        return L, active
