"""Area light: a shape emitting radiance L from its front side (cos θ > 0 w.r.t. its normal).

=============== ======= ========== =========================================================
Parameter       Type    Default    Meaning
=============== ======= ========== =========================================================
radiance        texture 1          radiance L in W/(m²·sr) (1: Mitsuba's default), a constant
                                   or a texture looked up at the surface's uv; with an amount
                                   (power, lumens, nits), a constant whose colour counts
power           float   --         instead of the amount: Φ = π L A in W, >= 0 (A: the
                                   shape's area)
lumens          float   --         instead of the amount: the luminous flux in lm, >= 0
nits            float   --         instead of the amount: the luminance in cd/m², >= 0
temperature     float   --         instead of the colour: a blackbody's colour, T in K, > 0
sampling_weight float   1          relative probability of choosing this emitter in emitter
                                   sampling, >= 0
(medium)        medium  none       the medium the emitter sits in (at most one)
=============== ======= ========== =========================================================

``radiance`` may instead be given as ``power`` (W) or ``lumens`` (one-sided Lambertian:
Φ = π L A, A the shape's surface area), as ``nits`` (cd/m²), and its colour as a
``temperature`` (K); see pbr.emitters.units. Power needs the shape's area, known once
the scene is built: the radiance is then resolved in set_scene.

A textured L is sampled by area, and the texel at the sampled point's uv weights it:
sample_ray's weight is L(uv) π / p_A, sample_direction's L(uv) / p_ω with p_ω = p_A r²/cos θ.
(Mitsuba importance-samples the texture's uv and maps it onto the shape instead, with
eval_parameterization; the expectation is the same.)
"""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import jit as jt
from .. import warp
from ..core.spectrum import ALL_MODES
from ..errors import SceneError
from ..frame import Frame
from ..ray import spawn_ray
from ..registry import register
from ..shapes.base import Shape
from .base import Emitter, EmitterFlags, lookup_interaction
from .units import lambertian_area_factor, read_emission


@register("emitter", "area")
class AreaEmitter(Emitter):
    modes = ALL_MODES
    is_area = True
    flags = int(EmitterFlags.Surface)

    def __init__(self, props):
        self._read_common(props)
        self.mode = props.mode
        self._emission = read_emission(props, "radiance", default=1.0)
        tex = self._emission.texture
        if tex is not None:
            if tex.is_constant and (tex.value < 0).any():
                props.error(f"radiance {tex.value.tolist()} is negative")
            if not tex.is_constant:
                self.flags = int(self.flags | EmitterFlags.SpatiallyVarying)
        # None until set_scene where 'power' or 'lumens' need the shape's area
        self.radiance = self._emission.resolve(None) if self._emission.unit not in ("W", "lm") else None
        self.shape = None
        self._location = props.location

    def set_shape(self, shape) -> None:
        if self.shape is not None and self.shape is not shape:
            raise SceneError("an area emitter can be attached to one shape only (as in Mitsuba: "
                             "give each shape its own <emitter>)", self._location)
        self.shape = shape

    def set_scene(self, scene) -> None:
        area = self.shape.surface_area()
        if not area > 0:      # nothing to sample (Mitsuba: "no probability mass found")
            name = getattr(self.shape, "name", None) or type(self.shape).__name__
            raise SceneError(f"the shape {name} has zero surface area (all its triangles are "
                             f"degenerate), so it cannot emit", self._location)
        if self.radiance is None:
            self.radiance = self._emission.resolve(lambertian_area_factor(self.shape.surface_area()))

    def eval(self, si, active=True):
        """L where the ray arrives at the front side (local cos θi > 0)."""
        front = active & (si.wi.z > 0)
        return self.mode.Spectrum(dr.select(front, self.radiance.eval(si, front), 0.0))

    @property
    def textured(self) -> bool:
        return not self.radiance.is_constant

    def radiance_at(self, ps, active=True, it=None):
        """L at a position sample: the texel at its uv (a constant radiance needs none), at the
        wavelengths of the interaction ``it`` that samples it (spectral mode)."""
        if not self.textured:
            return self.radiance.eval(it, active)
        si = lookup_interaction(ps.p, ps.uv)
        si.wavelengths = None if it is None else it.wavelengths
        return self.radiance.eval(si, active)

    @property
    def per_primitive(self):
        return self.shape.per_primitive

    def light_bounds(self):
        """pbrt's DiffuseAreaLight::Bounds per primitive: its box and normal cone, θ_e = π/2,
        Φ = π L̄ A (one-sided)."""
        lb = self.shape.emission_bounds()
        lb.phi = lb.phi * (np.pi * self.radiance.mean())
        return lb

    def sample_direction(self, it, sample, active=True):
        """The shape's own strategy (e.g. a sphere's cone) for a constant L; a point by area
        for a textured one, whose texel needs the point's uv: p_ω = p_A r² / cos θ."""
        if self.textured:
            ps = self.shape.sample_position(sample, active)
            return self._front(Shape.direction_to(it, ps), ps, active, it)
        return self._front(self.shape.sample_direction(it, sample, active), None, active, it)

    def sample_direction_prim(self, it, sample, prim, active=True):
        """As sample_direction, on primitive ``prim`` of a per-primitive shape (the light
        sampler chose it); other shapes ignore prim."""
        if not self.textured:
            return self._front(self.shape.sample_direction_prim(it, sample, prim, active), None,
                               active, it)
        ps = (self.shape.sample_position_prim(prim, sample, active) if self.shape.per_primitive
              else self.shape.sample_position(sample, active))
        return self._front(Shape.direction_to(it, ps), ps, active, it)

    def pdf_direction_prim(self, it, ds, prim, active=True):
        if not self.shape.per_primitive:
            return self.pdf_direction(it, ds, active)
        ok = active & (dr.dot(ds.d, ds.n) < 0)
        return dr.select(ok, self.shape.pdf_direction_prim(it, ds, prim, ok), 0.0)

    def _front(self, ds, ps, active, it):
        """ds where it leaves the front side, with weight L / pdf (L the texel at ps where the
        radiance is a texture), at the wavelengths of ``it``."""
        ok = active & (dr.dot(ds.d, ds.n) < 0) & (ds.pdf != 0)
        ds.pdf = dr.select(ok, ds.pdf, 0.0)
        ds.emitter = self.index_lanes(dr.width(ds.pdf))
        weight = dr.select(ok, self.radiance_at(ps, ok, it) / dr.select(ok, ds.pdf, 1.0), 0.0)
        return ds, self.mode.Spectrum(weight)

    def pdf_direction(self, it, ds, active=True):
        ok = active & (dr.dot(ds.d, ds.n) < 0)
        if self.textured:                       # by area, as sample_direction
            cos = -dr.dot(ds.d, ds.n)
            return dr.select(ok, self.shape.pdf_position(ok) * dr.square(ds.dist) / cos, 0.0)
        return dr.select(ok, self.shape.pdf_direction(it, ds, ok), 0.0)

    def sample_position(self, sample, active=True):
        """A point by the shape's area density p_A; weight 1/p_A."""
        ps = self.shape.sample_position(sample, active)
        ok = active & (ps.pdf > 0)
        return ps, dr.select(ok, dr.rcp(dr.select(ok, ps.pdf, 1.0)), 0.0)

    def sample_ray(self, sample1, sample2, sample3, active=True, time=None):
        """A point by area (sample2), a cosine-distributed direction about its normal (sample3):
        weight L(uv) cos θ / (p_A · cos θ/π) = L(uv) π / p_A, L(uv) the texel at the point."""
        ps, pos_weight = self.sample_position(sample2, active)
        d = Frame.from_normal(ps.n).to_world(warp.square_to_cosine_hemisphere(sample3))
        weight = self.radiance_at(ps, active) * (pos_weight * dr.pi)
        return spawn_ray(ps.p, ps.n, d, time), jt.Spectrum(dr.select(active, weight, 0.0))
