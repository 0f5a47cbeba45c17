"""Uniform environment: radiance L arrives from every direction; sampled uniformly on the sphere.

=============== ======= ======= ============================================================
Parameter       Type    Default Meaning
=============== ======= ======= ============================================================
radiance        texture 1       radiance L in W/(m²·sr); a constant (rgb, spectrum or float)
nits            float   --      instead of radiance's amount: the luminance in cd/m², >= 0
temperature     float   --      instead of the colour: a blackbody's colour, T in K, > 0
sampling_weight float   1       relative probability of choosing this emitter in emitter
                                sampling, >= 0
(medium)        medium  none    the medium the emitter sits in (at most one)
=============== ======= ======= ============================================================

``radiance`` may be given as ``nits`` (cd/m²) and its colour as a ``temperature`` (K); having no
finite power, it rejects ``power`` and ``lumens`` (pbr.emitters.units).
"""
from __future__ import annotations

import math

import drjit as dr
import numpy as np

from .. import jit as jt
from .. import warp
from ..core.spectrum import ALL_MODES
from ..frame import Frame
from ..interaction import DirectionSample
from ..kinds import components, scalar
from ..ray import Ray
from ..registry import register
from .base import Emitter, EmitterFlags
from .units import read_emission

NO_POWER = ("a uniform environment sends radiance from every direction through all of space "
            "and has no finite power: give 'radiance' (W/(m²·sr)) or 'nits'")


@register("emitter", "constant")
class ConstantEmitter(Emitter):
    flags = int(EmitterFlags.Infinite)
    modes = ALL_MODES

    def __init__(self, props):
        self._read_common(props)
        self.mode = props.mode
        self.radiance = read_emission(props, "radiance").resolve(None, no_flux=NO_POWER)
        if not self.radiance.is_constant:
            props.error("constant emitter radiance must be a constant (rgb, spectrum or float)")
        if (self.radiance.value < 0).any():
            props.error(f"radiance {self.radiance.value.tolist()} is negative")
        self.bsphere = (np.zeros(3), 1.0)

    def set_scene(self, scene) -> None:
        self.bsphere = scene.bounding_sphere()

    def eval(self, si, active=True):
        return self.mode.Spectrum(dr.select(active, self.radiance.eval(si, active), 0.0))

    def sample_direction(self, it, sample, active=True):
        """d uniform on S²; the point sits at twice the bounding radius so shadow rays cross the scene."""
        c, r = self.bsphere
        d = warp.square_to_uniform_sphere(sample)
        center = jt.Array3f(*components(c))
        radius = dr.maximum(jt.Float(r), dr.norm(it.p - center))
        dist = 2.0 * radius
        pdf = dr.full(jt.Float, 1.0 / (4.0 * math.pi), dr.width(d))
        ds = DirectionSample(dr.fma(d, dist, it.p), -d, d, dist, pdf, dr.zeros(jt.Bool, dr.width(d)),
                             self.index_lanes(dr.width(d)))
        return ds, self.mode.Spectrum(self.radiance.eval(it, active) * (4.0 * math.pi))

    def pdf_direction(self, it, ds, active=True):
        return dr.select(active, 1.0 / (4.0 * math.pi), 0.0)

    def sample_ray(self, sample1, sample2, sample3, active=True, time=None):
        """From a point o = c + r v uniform on the bounding sphere (v from sample2), along a
        cosine-distributed direction about −v (sample3); weight L·4π r²·π (sphere area × π)."""
        c, r = self.bsphere
        v = warp.square_to_uniform_sphere(sample2)
        center = jt.Array3f(*components(c))
        d = Frame.from_normal(-v).to_world(warp.square_to_cosine_hemisphere(sample3))
        n = dr.width(d)
        ray = Ray(dr.fma(v, scalar(r), center), d, dr.full(jt.Float, dr.largest(jt.Float), n), time)
        area = 4.0 * math.pi * (scalar(r) * scalar(r))     # (r: a kernel input under pbr.traverse)
        return ray, jt.Spectrum(dr.select(active, self.radiance.eval(None, active) * (area * math.pi), 0.0))
