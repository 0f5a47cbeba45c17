"""Spot light: a point light at the origin of ``to_world`` shining along its +z axis.

=============== ========= =========== ======================================================
Parameter       Type      Default     Meaning
=============== ========= =========== ======================================================
intensity       texture   1           radiant intensity I on the axis, W/sr; a constant
cutoff_angle    float     20          angle θc in degrees where the light ends, in (0, 180]
beam_width      float     0.75 cutoff angle β in degrees of full intensity, in
                                      [0, cutoff_angle]
texture         texture   none        a spatially varying texture projected along the axis
                                      (needs cutoff_angle < 90)
to_world        transform identity    the light's position (origin) and axis (+z)
power           float     --          instead of intensity's amount: Φ = I ∫ falloff dω in
                                      W, >= 0 (not with a texture)
lumens          float     --          instead of the amount: the luminous flux in lm, >= 0
candela         float     --          instead of the amount: the luminous intensity in cd,
                                      >= 0
temperature     float     --          instead of the colour: a blackbody's colour, T in K,
                                      > 0
sampling_weight float     1           relative probability of choosing this emitter in
                                      emitter sampling, >= 0
(medium)        medium    none        the medium the emitter sits in (at most one)
=============== ========= =========== ======================================================

As Mitsuba's ``spot`` (src/emitters/spot.cpp): at angle θ from the axis the intensity is
I · falloff(θ), with

    falloff = 1                      for θ ≤ β          (beam_width, default 3/4 of θc)
            = (θc − θ) / (θc − β)    for β < θ < θc     (cutoff_angle θc, default 20°)
            = 0                      beyond,

optionally times a ``texture`` projected along the axis at
uv = (½ + ½ x/(z tan θc), ½ + ½ y/(z tan θc)) of the local direction. A delta position:
sampled with pdf 1, never hit. ``intensity`` may instead be given as ``power``
(Φ = I ∫ falloff dω), ``lumens`` or ``candela`` (pbr.emitters.units).

In spectral mode the intensity is an emitter's spectrum (D65 times the upsampled colour) and
the texture a reflectance's (its colours upsampled), both at the path's wavelengths, as
Mitsuba's ``get_emissive_texture`` and ``get_texture``; the amounts are not yet supported there.
"""
from __future__ import annotations

import math

import drjit as dr
import numpy as np

from .. import jit as jt
from .. import warp
from ..core.spectrum import ALL_MODES
from ..interaction import DirectionSample
from ..kinds import components
from ..ray import Ray
from ..registry import register
from .base import (DeltaEmitter, Emitter, EmitterFlags, apply,
                   broadcast, constant_rgb, lookup_interaction, spectral_strength)
from .light_bounds import LightBounds
from .units import read_emission, spot_solid_angle


@register("emitter", "spot")
class SpotLight(DeltaEmitter):
    flags = int(EmitterFlags.DeltaPosition)
    # spots of one kind (one cone and beam, one texture or none) gather their placement and
    # intensity; the matrices' rows are (3,) vectors for that
    kind_params = Emitter.kind_params + ("position", "intensity",
                                         "_l0", "_l1", "_l2", "_w0", "_w1", "_w2",
                                         "_cutoff_rad", "_cos_cutoff", "_cos_beam", "_inv_transition",
                                         "_uv_factor")
    kind_ignore = Emitter.kind_ignore + ("to_local", "to_world_linear", "to_world", "cutoff_angle", "beam_width")
    modes = ALL_MODES

    def __init__(self, props):
        self._read_common(props)
        self.mode = props.mode
        self.place(props.get_transform("to_world"))

        self.cutoff_angle = props.get_float("cutoff_angle", 20.0, min=0.0, max=180.0, min_exclusive=True)
        self.beam_width = props.get_float("beam_width", float(np.float32(self.cutoff_angle) * 3 / 4), min=0.0)
        if self.beam_width > self.cutoff_angle:
            props.error(f"beam_width {self.beam_width} exceeds cutoff_angle {self.cutoff_angle}")
        self.texture = props.get_texture("texture", None)
        if self.texture is not None:
            if self.texture.is_constant:
                props.error("'texture' must vary spatially (e.g. a bitmap); fold a constant into 'intensity'")
            if self.cutoff_angle >= 90.0:
                props.error(f"a textured spot needs cutoff_angle < 90, got {self.cutoff_angle}")
            self.flags = int(EmitterFlags.DeltaPosition | EmitterFlags.SpatiallyVarying)

        emission = read_emission(props, "intensity")
        why = "the power of a textured spot depends on its texture: give 'intensity' or 'candela'"
        power_factor = None if self.texture is not None else spot_solid_angle(self.cutoff_angle,
                                                                               self.beam_width)
        emission = emission.resolve(power_factor, no_flux=why)
        self.spectrum, self.intensity = spectral_strength(props, emission, constant_rgb(props, emission, "intensity"))

        self.set_cone()

    def set_cone(self) -> None:
        """The cone's terms from cutoff_angle and beam_width (also pbr.traverse's)."""
        # In float32, as Mitsuba: θc − θ near the cutoff is sensitive to the rounding of θc.
        f32 = np.float32
        cutoff = f32(self.cutoff_angle) * f32(math.pi / 180.0)
        beam = f32(self.beam_width) * f32(math.pi / 180.0)
        self._cutoff_rad = float(cutoff)
        self._cos_cutoff = float(np.cos(cutoff))
        self._cos_beam = float(np.cos(beam))
        self._inv_transition = float(f32(1.0) / (cutoff - beam)) if cutoff > beam else math.inf
        self._uv_factor = float(np.tan(cutoff))

    def falloff(self, local_d):
        """Beam profile in [0, 1] of a local direction (any length)."""
        cos_theta = dr.normalize(local_d).z
        ramp = (self._cutoff_rad - dr.acos(cos_theta)) * self._inv_transition
        beam = dr.select(cos_theta >= self._cos_beam, 1.0, ramp)
        return dr.select(cos_theta > self._cos_cutoff, beam, 0.0)

    def direction_to_uv(self, local_d):
        k = 0.5 / self._uv_factor
        return jt.Array2f(0.5 + k * local_d.x / local_d.z, 0.5 + k * local_d.y / local_d.z)

    def place(self, to_world) -> None:
        """Position and frame from to_world (also pbr.traverse's 'to_world')."""
        self.to_world = to_world
        self.position = to_world.translation
        self.to_local = to_world.inverse[:3, :3].tolist()
        self.to_world_linear = np.asarray(to_world.matrix, dtype=np.float64)[:3, :3].tolist()
        self._l0, self._l1, self._l2 = (np.array(r, dtype=np.float64) for r in self.to_local)
        self._w0, self._w1, self._w2 = (np.array(r, dtype=np.float64) for r in self.to_world_linear)

    def sample_direction(self, it, sample, active=True):
        n = dr.width(it.p)
        p = broadcast(self.position, n)
        d = p - it.p
        dist = dr.norm(d)
        inv_dist = dr.rcp(dist)
        d = d * inv_dist
        ds = DirectionSample(p, dr.zeros(jt.Array3f, n), d, dist, dr.full(jt.Float, 1.0, n),
                             dr.full(jt.Bool, True, n), self.index_lanes(n))
        local_d = apply((self._l0, self._l1, self._l2), -d)
        falloff = self.falloff(local_d)
        lit = active & (falloff > 0)
        radiance = (jt.Spectrum(*components(self.intensity)) if self.spectrum is None
                    else self.spectrum.eval(it, lit))
        if self.texture is not None:
            uv = self.direction_to_uv(local_d)
            radiance = radiance * self.texture.eval(lookup_interaction(p, uv, it.wavelengths), lit)
        weight = radiance * (falloff * dr.square(inv_dist))
        return ds, self.mode.Spectrum(dr.select(lit, weight, 0.0))

    def light_bounds(self):
        """pbrt's SpotLight::Bounds: Φ = 4π Ī, full intensity within the beam (θ_o = β),
        falling to 0 at the cutoff (θ_e = θ_c − β)."""
        p = np.asarray(self.position, np.float64)
        axis = np.asarray(self.to_world_linear, np.float64)[:, 2]
        beam, cutoff = math.acos(self._cos_beam), self._cutoff_rad
        cos_e = math.cos(max(cutoff - beam, 0.0))
        if cos_e == 1.0 and cutoff != beam:     # pbrt's slop for round-off in cos θ'
            cos_e = 0.999
        return LightBounds.of(p, p, axis, 4 * np.pi * float(np.mean(self.intensity)), self._cos_beam, cos_e)

    def sample_ray(self, sample1, sample2, sample3, active=True, time=None):
        """From the light's position along a local direction uniform in the cutoff cone (from
        sample2, as Mitsuba), weight I·falloff(θ)·texture / pdf_cone."""
        local_d = warp.square_to_uniform_cone(sample2, self._cos_cutoff)
        pdf = warp.square_to_uniform_cone_pdf(local_d, self._cos_cutoff)
        n = dr.width(local_d)
        p = broadcast(self.position, n)
        radiance = jt.Spectrum(*components(self.intensity))
        falloff = self.falloff(local_d)
        if self.texture is not None:
            lit = active & (falloff > 0)
            radiance = radiance * self.texture.eval(lookup_interaction(p, self.direction_to_uv(local_d)), lit)
        ray = Ray(p, apply((self._w0, self._w1, self._w2), local_d), dr.full(jt.Float, dr.largest(jt.Float), n),
                  time)
        weight = radiance * (falloff / pdf)
        return ray, jt.Spectrum(dr.select(active & (pdf > 0), weight, 0.0))

    def __repr__(self):
        return (f"SpotLight(position={self.position.tolist()}, intensity={self.intensity.tolist()}, "
                f"cutoff_angle={self.cutoff_angle}, beam_width={self.beam_width})")
