"""Denoising on the CPU with Intel Open Image Denoise (``pip install 'pbr[denoise]'``: pyoidn).

OIDN's ``RT`` filter takes the noisy HDR colour and two feature images rendered in the same
pass: the albedo (the BSDF's, at the first non-delta vertex, so that mirrors and glass show
what they reflect) and the shading normal at the first hit (world space, in [-1, 1]). The
path integrator records both on its own vertices (PathIntegrator.sample_guided); they draw
no random numbers and the film sums every channel on its own, so the image rendered beside
them is the plain render's, bit for bit. The guides are as noisy as the colour (antialiasing,
depth of field, glass), so OIDN prefilters them (``clean_aux`` false).
"""
from __future__ import annotations

import numpy as np

import pbr
from .image import Image
from .integrators.base import Integrator

GUIDE_CHANNELS = ["albedo.R", "albedo.G", "albedo.B", "normal.X", "normal.Y", "normal.Z"]


class GuidedIntegrator(Integrator):
    """An integrator's R, G, B followed by the denoiser's guides (GUIDE_CHANNELS)."""

    def __init__(self, nested):
        if not hasattr(nested, "sample_guided") or nested.channels() != ["R", "G", "B"]:
            raise ValueError(f"denoising needs the path integrator (its albedo and normal guides), "
                             f"not {type(nested).__name__}")
        self.id, self.nested = None, nested

    def channels(self):
        return ["R", "G", "B"] + GUIDE_CHANNELS

    def sample(self, scene, rng, ray, active=True):
        return self.nested.sample(scene, rng, ray, active)

    def sample_channels(self, scene, rng, ray, weight, active=True):
        L, g = self.nested.sample_guided(scene, rng, ray, active)
        L = L * weight     # as Integrator.sample_channels
        return [L.x, L.y, L.z, g.albedo.x, g.albedo.y, g.albedo.z, g.normal.x, g.normal.y, g.normal.z]


def denoise(color: np.ndarray, albedo: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """OIDN's RT filter (HDR, high quality) on (H, W, 3) float32 colour, albedo and normal."""
    try:
        import pyoidn  # optional dependency: the denoise extra
    except ImportError:
        raise ImportError("denoising needs Open Image Denoise: pip install 'pbr[denoise]' (pyoidn)") from None
    f32 = [np.ascontiguousarray(a, dtype=np.float32) for a in (color, albedo, normal)]
    return pyoidn.denoise(np.maximum(f32[0], 0.0), np.clip(f32[1], 0.0, 1.0), np.clip(f32[2], -1.0, 1.0),
                          hdr=True, quality="high")


def render(scene, integrator=None, **kwargs):
    """(image, denoised): ``scene`` rendered with the denoiser's guides (pbr.render's keywords,
    budgets included) and OIDN's estimate from it; the image is pbr.render's, bit for bit,
    and both carry its header (pbr_spp...)."""
    guided = GuidedIntegrator(integrator if integrator is not None else scene.integrator)
    img = pbr.render(scene, integrator=guided, **kwargs)
    a = img.array
    raw = Image(a[:, :, :3], ("R", "G", "B"), img.metadata)
    clean = Image(denoise(a[:, :, :3], a[:, :, 3:6], a[:, :, 6:9]), ("R", "G", "B"), img.metadata)
    raw.spp = clean.spp = img.spp
    raw.stats = clean.stats = img.stats
    return raw, clean
