"""Shading models for the rasterizer: ambient + Lambert + Blinn–Phong, flat, Gouraud or Phong.

The reflectance is the `phong` BSDF's (pbr.bsdfs.phong), evaluated for each delta light
with its irradiance E_l (I/r² times the spot profile, or a directional light's E):

    L = k_a·L_ambient + Σ_l [k_d/π + k_s·c(n)·(n·h)ⁿ] · (n·l) · E_l · V_l,   h = normalize(v + l),

one-sided as the BSDF (n·v > 0 and n·l > 0), V_l the shadow-map visibility (1 without
shadows). A `phong` BSDF gives k_d, k_s and n; `diffuse` its reflectance; any other BSDF
its albedo as k_d (k_s = 0). Area lights are not lights here; their shapes show their
radiance. A `twosided` BSDF is shaded from either side with its front BSDF's parameters (the
normals turned towards the viewer). The three models differ in where this is evaluated:

* flat: once per triangle, at its centroid, with the face normal;
* Gouraud: at the three vertices with the vertex normals, the per-light terms interpolated
  (perspective-correct) and multiplied by k_d of the pixel and V_l;
* Phong: per pixel, with the interpolated normal (as a ray tracer's shading normal).
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..bsdfs.diffuse import Diffuse
from ..bsdfs.phong import Phong, lobe_normalization
from ..bsdfs.twosided import TwoSided
from ..emitters.directional import DirectionalLight
from ..emitters.point import PointLight
from ..emitters.spot import SpotLight
from ..interaction import Interaction

SHADING_MODELS = ("flat", "gouraud", "phong")


def supported_lights(scene) -> list:
    return [e for e in scene.emitters if isinstance(e, (PointLight, SpotLight, DirectionalLight))]


def light_sample(light, p):
    """(unit direction to the light, irradiance E_l at normal incidence, distance) at points p."""
    n = dr.width(p.x)
    ds, e = light.sample_direction(Interaction(p, dr.zeros(jt.Array3f, n)), dr.zeros(jt.Array2f, n), True)
    return ds.d, e, ds.dist


def blinn_phong(n, v, l, exponent):
    """(Lambert factor (n·l)/π, Blinn–Phong factor c(n)(n·h)ⁿ(n·l)), zero off the front side."""
    cos_l = dr.dot(n, l)
    front = (cos_l > 0) & (dr.dot(n, v) > 0)
    h = dr.normalize(v + l)
    spec = lobe_normalization(exponent) * dr.power(dr.maximum(dr.dot(n, h), 0.0), exponent) * cos_l
    return dr.select(front, cos_l * dr.inv_pi, 0.0), dr.select(front, spec, 0.0)


class MaterialTable:
    """k_d, k_s and exponent of every shape's BSDF, per lane (a Python loop over the scene's
    few BSDFs, each evaluated on its own lanes)."""

    def __init__(self, scene):
        # the scene's BSDF table (its default BSDFs included) and each shape's entry in it
        bsdfs = scene.bsdfs
        self.shape_bsdf = [s.bsdf_index for s in scene.shapes]
        self.two_sided = [isinstance(b, TwoSided) for b in bsdfs]
        self.bsdfs = [b.front if isinstance(b, TwoSided) else b for b in bsdfs]
        self.kinds = ["phong" if isinstance(b, Phong) else "diffuse" if isinstance(b, Diffuse) else "other"
                      for b in self.bsdfs]
        self._shape_bsdf = jt.UInt32(self.shape_bsdf or [0])
        self._shape_two_sided = jt.Bool([self.two_sided[k] for k in self.shape_bsdf] or [False])

    def is_two_sided(self, shape, active=True):
        return dr.gather(jt.Bool, self._shape_two_sided, shape, active)

    def kd_texture(self, k):
        b, kind = self.bsdfs[k], self.kinds[k]
        return b.kd if kind == "phong" else b.reflectance if kind == "diffuse" else None

    def eval(self, si, shape, active, kd_lookup=None):
        """(k_d, k_s, exponent) per lane; ``kd_lookup(texture, si, mask)`` may replace texture
        lookups (the mipmapped path)."""
        n = dr.width(shape)
        kd, ks = dr.zeros(jt.Spectrum, n), dr.zeros(jt.Spectrum, n)
        ex = dr.zeros(jt.Float, n)
        b_idx = dr.gather(jt.UInt32, self._shape_bsdf, shape, active)
        for k, b in enumerate(self.bsdfs):
            m = active & (b_idx == k) if len(self.bsdfs) > 1 else jt.Bool(active)
            tex = self.kd_texture(k)
            if tex is not None:
                v = kd_lookup(tex, si, m) if kd_lookup is not None else None
                v = jt.Spectrum(tex.eval(si, m)) if v is None else v
            else:
                v = jt.Spectrum(b.albedo(si, m))
            kd = dr.select(m, v, kd)
            if self.kinds[k] == "phong":
                ks = dr.select(m, jt.Spectrum(b.ks.eval(si, m)), ks)
                ex = dr.select(m, b.exponent.eval_1(si, m), ex)
        return kd, ks, ex
