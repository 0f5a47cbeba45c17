"""Arbitrary output variables (Mitsuba's `aov`): depth, position, normals, uv, albedo, indices.

============= ========== ========== ========================================================
Parameter     Type       Default    Meaning
============= ========== ========== ========================================================
aovs          string     (required) comma-separated 'name:type' list; types depth, position,
                                    geo_normal, sh_normal, uv, albedo, dp_du, dp_dv,
                                    duv_dx, duv_dy, shape_index, prim_index
(integrators) integrator none       nested integrators: the first one's channels come first,
                                    a later one's as nestedK.*
============= ========== ========== ========================================================

dp_du, dp_dv are the hit's position partials in its uv parameterisation; duv_dx, duv_dy
the uv partials per pixel in x and y, from the camera ray's differentials scaled by
1/√spp, as Mitsuba's SurfaceInteraction::compute_uv_partials
(pbr.textures.differentials.ray_uv_partials; spp of the sensor's sampler). They need a
perspective, thinlens or orthographic first sensor (elsewhere 0: pbr has no differentials
for the others). Every AOV is 0 where nothing is hit. All of Mitsuba's AOV types are taken.

Differences from Mitsuba:

- duv_dx and duv_dy are 0 where nothing is hit, where Mitsuba 3.9.1's are 0/0 = NaN (so its
  pixels on silhouettes are NaN).
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..registry import register
from ..textures import differentials
from .base import Integrator

# AOV type -> channel suffixes
AOV_TYPES = {
    "depth": ("T",), "position": ("X", "Y", "Z"), "geo_normal": ("X", "Y", "Z"),
    "sh_normal": ("X", "Y", "Z"), "uv": ("U", "V"), "albedo": ("R", "G", "B"),
    "dp_du": ("X", "Y", "Z"), "dp_dv": ("X", "Y", "Z"), "duv_dx": ("U", "V"), "duv_dy": ("U", "V"),
    "shape_index": ("I",), "prim_index": ("I",),
}


@register("integrator", "aov")
class AOVIntegrator(Integrator):
    def __init__(self, props):
        self.id = props.id
        spec = props.get_string("aovs")
        self.aovs = []
        for item in (s.strip() for s in spec.split(",") if s.strip()):
            if ":" not in item:
                props.error(f"aovs entry {item!r} must be 'name:type'")
            name, kind = (x.strip() for x in item.split(":", 1))
            if kind not in AOV_TYPES:
                props.error(f"unknown AOV type {kind!r} in {item!r}; expected one of {', '.join(AOV_TYPES)}")
            self.aovs.append((name, kind))
        self.nested = props.get_objects("integrator")

    def channels(self):
        out = []
        for k, integ in enumerate(self.nested):
            out += integ.channels() if k == 0 else [f"nested{k}.{c}" for c in integ.channels()]
        for name, kind in self.aovs:
            out += [f"{name}.{s}" for s in AOV_TYPES[kind]]
        return out

    def sample(self, scene, rng, ray, active=True):
        if not self.nested:
            n = dr.width(ray.o)
            return dr.zeros(jt.Spectrum, n), dr.full(jt.Bool, True, n)
        return self.nested[0].sample(scene, rng, ray, active)

    def sample_channels(self, scene, rng, ray, weight, active=True):
        out = []
        for integ in self.nested:
            out += integ.sample_channels(scene, rng, ray, weight, active)
        si = scene.ray_intersect(ray, active)
        valid = si.is_valid()

        def v3(v):
            return [dr.select(valid, c, 0.0) for c in (v.x, v.y, v.z)]

        uv_partials = None
        if any(kind in ("duv_dx", "duv_dy") for _, kind in self.aovs):
            footprint = differentials.camera_footprint(scene)
            if footprint is None:
                uv_partials = (dr.zeros(jt.Array2f, dr.width(si.t)),) * 2
            else:
                uv_partials = differentials.ray_uv_partials(si, footprint[0], ray, footprint[1])

        for _, kind in self.aovs:
            if kind == "depth":
                out.append(dr.select(valid, si.t, 0.0))
            elif kind == "position":
                out += v3(si.p)
            elif kind == "geo_normal":
                out += v3(si.n)
            elif kind == "sh_normal":             # the BSDF's frame: normalmap and bumpmap perturb it
                out += v3(scene.bsdf_sh_normal(si, valid))
            elif kind == "uv":
                out += [dr.select(valid, si.uv.x, 0.0), dr.select(valid, si.uv.y, 0.0)]
            elif kind == "albedo":
                out += v3(scene.bsdf_albedo(si, valid))
            elif kind in ("dp_du", "dp_dv"):
                out += v3(si.dp_du if kind == "dp_du" else si.dp_dv)
            elif kind in ("duv_dx", "duv_dy"):
                duv = uv_partials[0 if kind == "duv_dx" else 1]
                out += [dr.select(valid, duv.x, 0.0), dr.select(valid, duv.y, 0.0)]
            elif kind == "shape_index":           # 1 + position in scene.shapes; 0: nothing hit
                out.append(dr.select(valid, jt.Float(si.shape + 1), 0.0))
            elif kind == "prim_index":
                out.append(dr.select(valid, jt.Float(si.prim), 0.0))
        return out
