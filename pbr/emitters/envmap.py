"""Environment map: radiance from every direction, looked up in a latitude-longitude image.

================ ========= ========== ======================================================
Parameter        Type      Default    Meaning
================ ========= ========== ======================================================
filename         string    (required) linear EXR or HDR latitude-longitude image (R, G, B or
                                      Y; no negative or non-finite texels)
scale            float     1          factor on the map's radiance, >= 0
nits             float     --         instead of scale: the mean luminance over the sphere,
                                      cd/m², >= 0
to_world         transform identity   emitter-to-world; a rotation
mis_compensation boolean   false      sample by the luminance less its mean (Karlík et al.
                                      2019), as Mitsuba
sampling_weight  float     1          relative probability of choosing this emitter in
                                      emitter sampling, >= 0
(medium)         medium    none       the medium the emitter sits in (at most one)
================ ========= ========== ======================================================

Conventions of Mitsuba's ``envmap`` (src/emitters/envmap.cpp), in the emitter's frame:

* +Y is up. Image coordinates (u, v) ∈ [0, 1]² (u to the right, v down the image) map to
  θ = π v, φ = 2π u and d = (sin φ sin θ, cos θ, −cos φ sin θ); so v = 0 is the zenith,
  and u = 0 looks along −Z.
* A W×H image is looked up bilinearly with texel centres at u = (i + ½)/W (periodic in φ)
  and rows at v = j/(H − 1) (row 0 at the zenith, row H − 1 at the nadir, clamped).
* Directions are sampled from a bilinear density on a (W + 1)×H grid whose vertex (i, j)
  carries luminance(texel (i mod W, j)) · sin θ_j, θ_j = π j/(H − 1), drawn by hierarchical
  warping (pbr.distribution2d) and shifted by half a texel in u. With the Jacobian of the
  map, dω = 2π² sin θ du dv, the solid-angle density is p(u, v) / (2π² sin θ).
* Images narrower than 2 or lower than 3 texels are padded by repeating the last column/row.

``nits`` (pbr's extension, instead of ``scale``) sets the mean luminance of the map over
the sphere of directions, (1/4π) ∫ K_m Y(L(ω)) dω, in cd/m² (RGB mode only).

Spectral mode, as Mitsuba's spectral variant: each texel c is stored as the model
coefficients of c / f beside f = 2 max(c) (pbr.textures.modal.upsample_scaled); a lookup
evaluates the four texels' spectra at the path's wavelengths, weights them bilinearly,
multiplies by the weighted f's, the scale and D65 (scale 1); directions are sampled by
f · srgb_model_mean of each texel instead of its luminance. Mono mode: each texel is its
luminance.
"""
from __future__ import annotations

import math
from pathlib import Path

import drjit as dr
import numpy as np

from .. import jit as jt
from .. import warp
from ..distribution2d import Hierarchical2D
from ..frame import Frame
from ..image import read_image
from ..interaction import DirectionSample
from ..kinds import components, scalar
from ..ray import RAY_EPSILON, Ray
from ..core.spectrum import ALL_MODES
from ..registry import register
from ..spectral import srgb_model
from ..textures import modal
from .base import Emitter, EmitterFlags
from ..color import K_M, LUMINANCE as LUMINANCE_WEIGHTS

INV_2PI2 = 1.0 / (2.0 * math.pi ** 2)     # du dv = dω / (2π² sin θ)
LINEAR_FORMATS = (".exr", ".hdr", ".rgbe", ".pic")


def direction_to_uv(d):
    """(u, v) of a local direction: u = atan2(x, −z)/2π (in [−½, ½]), v = acos(y)/π."""
    return jt.Array2f(dr.atan2(d.x, -d.z) * dr.inv_two_pi, dr.safe_acos(d.y) * dr.inv_pi)


def uv_to_direction(uv):
    """-> (local direction, 1 / max(sin θ, ε))."""
    sin_theta, cos_theta = dr.sincos(uv.y * dr.pi)
    sin_phi, cos_phi = dr.sincos(uv.x * dr.two_pi)
    inv_sin_theta = dr.rcp(dr.maximum(sin_theta, dr.epsilon(jt.Float)))
    return jt.Array3f(sin_phi * sin_theta, cos_theta, -cos_phi * sin_theta), inv_sin_theta


def rotation(props, transform):
    """(world→local, local→world) 3×3 rows of a to_world that must be a rotation."""
    r = transform.matrix[:3, :3]
    if np.abs(r @ r.T - np.eye(3)).max() > 1e-3:
        props.error(f"to_world of an envmap must be a rotation, got linear part {r.tolist()}")
    return r.T.tolist(), r.tolist()


def read_texels(props, path: str) -> np.ndarray:
    """(H, W, 3) float32 linear RGB of an EXR/HDR file; grey images are replicated."""
    if Path(path).suffix.lower() not in LINEAR_FORMATS:
        props.error(f"envmap '{path}': expected a linear EXR or HDR image")
    image = read_image(path)
    if image.channels[:3] == ("R", "G", "B"):
        rgb = image.array[:, :, :3]
    elif image.channels[0] == "Y":
        rgb = np.repeat(image.array[:, :, :1], 3, axis=2)
    else:
        props.error(f"envmap '{path}': needs R, G, B or Y channels, has {', '.join(image.channels)}")
    bad = ~np.isfinite(rgb) | (rgb < 0)
    if bad.any():
        y, x, _ = np.argwhere(bad)[0]
        props.error(f"envmap '{path}': {int(bad.any(axis=2).sum())} texel(s) are negative or not "
                    f"finite, e.g. ({x}, {y}) = {rgb[y, x].tolist()}")
    h, w = rgb.shape[:2]
    rgb = np.pad(rgb, ((0, max(3 - h, 0)), (0, max(2 - w, 0)), (0, 0)), mode="edge")
    return np.ascontiguousarray(rgb, dtype=np.float32)


@register("emitter", "envmap")
class EnvironmentMap(Emitter):
    flags = int(EmitterFlags.Infinite | EmitterFlags.SpatiallyVarying)
    modes = ALL_MODES

    def __init__(self, props):
        self._read_common(props)
        self.mode = props.mode
        if props.has("nits") and not self.mode.is_rgb:
            props.error(f"'nits' is not yet supported in {self.mode.name} mode: give 'scale'")
        #: Mitsuba's Texture::D65(1): the white point of a spectral lookup
        self.d65 = jt.floats(modal.d65_table(1.0)) if self.mode.is_spectral else None
        if props.has("bitmap"):
            props.error("'bitmap' (an in-memory Mitsuba Bitmap) is not supported: give 'filename'")
        self.filename = props.get_path("filename")
        texels = read_texels(props, self.filename)
        self.mis_compensation = props.get_bool("mis_compensation", False)
        self.to_local, self.to_world = rotation(props, props.get_transform("to_world"))
        self.set_texels(texels, f"{props.location}: envmap '{self.filename}'")

        if props.has("nits") and props.has("scale"):
            props.error("give either 'scale' or 'nits' (the mean luminance), not both")
        self.scale = 1.0
        if props.has("nits"):
            nits = props.get_float("nits", min=0.0)
            mean = self.mean_luminance()
            if not mean > 0:
                props.error(f"envmap '{self.filename}' is black: 'nits' cannot scale it")
            self.scale = nits / mean
        else:
            self.scale = props.get_float("scale", 1.0, min=0.0)
        self.bsphere = (np.zeros(3), 1.0)   # Mitsuba's default until set_scene

    def set_texels(self, texels: np.ndarray, where: str) -> None:
        """The (H, W, 3) texels, their lookup texture and sampling distribution (pbr.traverse's
        'data'). The texture has a halo column on each side (the opposite edge's texels): with
        clamped addressing, interpolation across u = 0 is then periodic. Spectral mode: RGB
        texels are upsampled (stored (H, W, 4) cells are taken as they are); mono mode: each
        texel becomes its luminance in all three channels."""
        self.height, self.width = texels.shape[:2]
        if self.mode.is_spectral and texels.shape[2] == 3:
            texels, _ = modal.upsample_scaled(texels)
        elif self.mode.is_mono:
            texels = np.repeat(self._luminance(texels)[:, :, None], 3, axis=2)
        halo = np.concatenate([texels[:, -1:], texels, texels[:, :1]], axis=1)
        self.texture = jt.Texture2f(jt.tensor(halo), use_accel=False,
                                    filter_mode=dr.FilterMode.Linear, wrap_mode=dr.WrapMode.Clamp)
        self.distribution = Hierarchical2D(self._sampling_grid(texels), where)
        self.half_texel = 0.5 / self.width

    def _sampling_grid(self, texels: np.ndarray) -> np.ndarray:
        """(H, W + 1) grid: luminance of texel (i mod W, j), less the MIS offset, times sin θ_j
        (spectral mode: f · srgb_model_mean of its cell; mono: the texel itself)."""
        if self.mode.is_spectral:
            lum = (srgb_model.srgb_model_mean(texels[:, :, :3]) * texels[:, :, 3]).astype(np.float32)
        elif self.mode.is_mono:
            lum = texels[:, :, 0]
        else:
            lum = self._luminance(texels)
        lum = np.concatenate([lum, lum[:, :1]], axis=1)
        if self.mis_compensation:
            # Karlík et al. 2019, "MIS compensation": sample max(L − mean L, 0), unless the
            # map is nearly constant (mean − min ≤ 1 % of the mean).
            mean = np.float32(np.mean(lum[:, :-1], dtype=np.float64))
            if mean - lum[:, :-1].min() > 0.01 * mean:
                lum = np.maximum(lum - mean, np.float32(0))
        theta_step = np.float32(1) / np.float32(self.height - 1) * np.float32(math.pi)
        theta = np.arange(self.height, dtype=np.float32) * theta_step
        # Dr.Jit's float32 sine, as Mitsuba's; float32 π exceeds π: the nadir's −9e-8 is kept at 0
        sin_theta = np.maximum(np.asarray(dr.sin(jt.Float(theta)), dtype=np.float32), np.float32(0))
        return lum * sin_theta[:, None]

    @staticmethod
    def _luminance(texels: np.ndarray) -> np.ndarray:
        return (texels[:, :, 0] * np.float32(LUMINANCE_WEIGHTS[0])
                + texels[:, :, 1] * np.float32(LUMINANCE_WEIGHTS[1])
                + texels[:, :, 2] * np.float32(LUMINANCE_WEIGHTS[2]))

    def mean_luminance(self) -> float:
        """(1/4π) ∫ K_m Y(L(ω)) dω in cd/m², by the midpoint rule on 8× the texel grid in (u, v)."""
        nu, nv = 8 * self.width, 8 * (self.height - 1)
        u, v = np.meshgrid((np.arange(nu) + 0.5) / nu, (np.arange(nv) + 0.5) / nv)
        rgb = self.lookup(jt.Array2f(u.ravel().astype(np.float32), v.ravel().astype(np.float32)))
        Y = np.asarray(dr.fma(rgb.x, LUMINANCE_WEIGHTS[0],
                              dr.fma(rgb.y, LUMINANCE_WEIGHTS[1], rgb.z * LUMINANCE_WEIGHTS[2])))
        # (1/4π) ∫∫ Y 2π² sin θ du dv = (π/2) mean(Y sin θ)
        return float(K_M * self.scale * 0.5 * math.pi * np.mean(Y * np.sin(math.pi * v.ravel())))

    def set_scene(self, scene) -> None:
        center, radius = scene.bounding_sphere()
        self.bsphere = (np.asarray(center, dtype=np.float64),
                        max(RAY_EPSILON, radius * (1.0 + RAY_EPSILON)))

    # ------------------------------------------------------------------ lookups
    def lookup(self, uv, active=True, scale: float = 1.0, wavelengths=None):
        """Bilinear texel value at uv: u periodic, v clamped to [0, 1] (spectral mode: the
        spectrum at ``wavelengths``; mono: the luminance)."""
        u = uv.x - dr.floor(uv.x)
        v = dr.clip(uv.y, 0.0, 1.0)
        w, h = float(self.width), float(self.height)
        # texel-centred u over the W real columns (after the leading halo), rows at v (H − 1)
        pos = jt.Array2f(dr.fma(u, w, 1.0) / (w + 2.0), dr.fma(v, h - 1.0, 0.5) / h)
        if self.mode.is_spectral:
            return self._lookup_spectrum(pos, wavelengths, active, scale)
        c = self.texture.eval(pos, active)
        if self.mode.is_mono:
            return jt.Array1f(c[0]) * scale
        return jt.Spectrum(c[0], c[1], c[2]) * scale

    def _lookup_spectrum(self, pos, wavelengths, active, scale):
        """The four texels' spectra f · s(λ) weighted bilinearly, times D65 (Mitsuba's
        eval_spectrum: the model is not linear in its coefficients)."""
        if wavelengths is None:
            raise ValueError("a spectral envmap lookup needs the path's wavelengths")
        c00, c10, c01, c11 = self.texture.eval_fetch(pos, active)
        pos_f = jt.Array2f(dr.fma(pos.x, self.width + 2.0, -0.5), dr.fma(pos.y, float(self.height), -0.5))
        w1 = pos_f - dr.floor(pos_f)
        w0 = 1.0 - w1

        def spectrum(c):
            return srgb_model.srgb_model_eval_jit(jt.Array3f(c[0], c[1], c[2]), wavelengths)
        s0 = dr.fma(w0.x, spectrum(c00), w1.x * spectrum(c10))
        s1 = dr.fma(w0.x, spectrum(c01), w1.x * spectrum(c11))
        f0 = dr.fma(w0.x, c00[3], w1.x * c10[3])
        f1 = dr.fma(w0.x, c01[3], w1.x * c11[3])
        s = dr.fma(w0.y, s0, w1.y * s1)
        f = dr.fma(w0.y, f0, w1.y * f1)
        return s * f * scale * modal.regular_eval(self.d65, wavelengths)

    def _local(self, m, v):
        return jt.Array3f(*(m[i][0] * v.x + m[i][1] * v.y + m[i][2] * v.z for i in range(3)))

    # ----------------------------------------------------------------- emitter
    def eval(self, si, active=True):
        """L arriving along the ray: looked up at its direction ray.d = −si.wi."""
        uv = direction_to_uv(self._local(self.to_local, -si.wi))
        value = self.lookup(uv, active, self.scale, getattr(si, "wavelengths", None))
        return dr.select(active, value, 0.0)

    def sample_direction(self, it, sample, active=True):
        uv, pdf_uv = self.distribution.sample(sample, active)
        uv = jt.Array2f(uv.x + self.half_texel, uv.y)
        active = active & (pdf_uv > 0)
        d_local, inv_sin_theta = uv_to_direction(uv)
        d = self._local(self.to_world, d_local)
        center, radius = self.bsphere
        # far enough to cross the scene, also from reference points outside it (the sensor)
        dist = 2.0 * dr.maximum(scalar(radius), dr.norm(it.p - jt.Array3f(*components(center))))
        pdf = dr.select(active, pdf_uv * inv_sin_theta * INV_2PI2, 0.0)
        n = dr.width(pdf)
        ds = DirectionSample(dr.fma(d, dist, it.p), -d, d, dist, pdf, dr.zeros(jt.Bool, n),
                             self.index_lanes(n))
        weight = self.lookup(uv, active, self.scale, getattr(it, "wavelengths", None)) / dr.select(active, pdf, 1.0)
        return ds, dr.select(active, weight, 0.0)

    def sample_ray(self, sample1, sample2, sample3, active=True, time=None):
        """Mitsuba's envmap sample_ray: a direction d by the map (sample3), a point on the
        disk of the bounding sphere's radius r facing it (sample2), the ray along −d (world)
        from c + (offset − (−d))·r; weight L(d)·π r² / pdf(d).

        Difference: the disk is spanned perpendicular to the world direction. Mitsuba spans it
        in the frame of the map's local d, so with a rotating to_world its disk is tilted
        against the rays (cross-section πr²|cos α|, weighted as πr²) and its ptracer is too
        bright: +8 % on emitter_envmap (to_world rotated 75°) against path."""
        offset = warp.square_to_uniform_disk_concentric(sample2)
        uv, pdf_uv = self.distribution.sample(sample3, active)
        uv = jt.Array2f(uv.x + self.half_texel, uv.y)
        active = active & (pdf_uv > 0)
        d_local, inv_sin_theta = uv_to_direction(uv)
        pdf = pdf_uv * inv_sin_theta * INV_2PI2
        d = self._local(self.to_world, -d_local)
        center, radius = self.bsphere
        perp = Frame.from_normal(-d).to_world(jt.Array3f(offset.x, offset.y, 0.0))
        origin = jt.Array3f(*components(center)) + (perp - d) * scalar(radius)
        weight = self.lookup(uv, active, self.scale) * (math.pi * scalar(radius) ** 2) / dr.select(active, pdf, 1.0)
        ray = Ray(origin, d, dr.full(jt.Float, dr.largest(jt.Float), dr.width(pdf)), time)
        return ray, jt.Spectrum(dr.select(active, weight, 0.0))

    def pdf_direction(self, it, ds, active=True):
        d = self._local(self.to_local, ds.d)
        uv = direction_to_uv(d)
        uv = jt.Array2f(uv.x - self.half_texel, uv.y)
        uv = uv - dr.floor(uv)
        inv_sin_theta = dr.rsqrt(dr.maximum(dr.square(d.x) + dr.square(d.z),
                                            dr.square(dr.epsilon(jt.Float))))
        pdf = self.distribution.eval(uv, active) * inv_sin_theta * INV_2PI2
        return dr.select(active, pdf, 0.0)

    def __repr__(self):
        return f"EnvironmentMap({self.filename!r}, {self.width}x{self.height}, scale={self.scale})"
