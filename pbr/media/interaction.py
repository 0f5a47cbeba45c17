"""MediumInteraction: a point inside a participating medium (Mitsuba's MediumInteraction3f).

The shading frame has n = wi (the direction back towards the previous vertex), so
phase functions sample directions in the frame of the incident ray. ``t`` is +inf
for an interaction that does not exist (the ray left the medium first).
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr

from .. import jit as jt
from ..frame import Frame
from ..interaction import INVALID, Interaction
from ..ray import spawn_ray


@dataclass
class MediumInteraction:
    t: object                    # jt.Float, distance along the ray (inf: none)
    p: object                    # jt.Array3f
    wi: object                   # jt.Array3f, world direction towards the ray origin (-ray.d)
    sh_frame: Frame              # Frame.from_normal(wi)
    medium: object               # jt.UInt32, the scene's medium index (INVALID: none)
    sigma_s: object              # jt.Spectrum, scattering coefficient at p
    sigma_n: object              # jt.Spectrum, null coefficient (majorant - sigma_t)
    sigma_t: object              # jt.Spectrum, extinction coefficient at p
    combined_extinction: object  # jt.Spectrum, the majorant the distance was sampled with
    mint: object                 # jt.Float, where the sampled segment starts (the medium's entry)
    time: object = None          # jt.Float, the ray's time (None: static scene); set by the integrators
    wavelengths: object = None   # jt.Array4f, the path's wavelengths in nm (spectral mode; else None)

    @staticmethod
    def zeros(n: int = 1, time=None, spectrum=None, wavelengths=None) -> "MediumInteraction":
        """No interaction (t = inf); coefficients of type ``spectrum`` (the mode's
        Spectrum; None: jt.Spectrum, RGB)."""
        spectrum = jt.Spectrum if spectrum is None else spectrum
        z3 = dr.zeros(jt.Array3f, n)
        return MediumInteraction(
            t=dr.full(jt.Float, dr.inf, n), p=jt.Array3f(z3), wi=jt.Array3f(z3),
            sh_frame=Frame(jt.Array3f(z3), jt.Array3f(z3), jt.Array3f(z3)),
            medium=dr.full(jt.UInt32, INVALID, n), sigma_s=dr.zeros(spectrum, n),
            sigma_n=dr.zeros(spectrum, n), sigma_t=dr.zeros(spectrum, n),
            combined_extinction=dr.zeros(spectrum, n), mint=dr.zeros(jt.Float, n), time=time,
            wavelengths=wavelengths)

    @staticmethod
    def at(p, wi, t=None) -> "MediumInteraction":
        """An interaction at points ``p`` seen from direction ``wi`` (unit, world), with
        zero coefficients: what phase functions need (p, wi, sh_frame)."""
        n = max(dr.width(p), dr.width(wi))
        mei = MediumInteraction.zeros(n)
        mei.p = jt.Array3f(p) + dr.zeros(jt.Array3f, n)
        mei.wi = jt.Array3f(wi) + dr.zeros(jt.Array3f, n)
        mei.sh_frame = Frame.from_normal(mei.wi)
        mei.t = dr.zeros(jt.Float, n) if t is None else jt.Float(t)
        return mei

    @property
    def n(self):
        """Points in a medium have no normal (spawned rays are not offset)."""
        return dr.zeros(jt.Array3f, dr.width(self.p))

    def is_valid(self):
        return self.t != dr.inf

    def to_world(self, v):
        return self.sh_frame.to_world(v)

    def to_local(self, v):
        return self.sh_frame.to_local(v)

    def interaction(self) -> Interaction:
        return Interaction(jt.Array3f(self.p), self.n, self.time, self.wavelengths)

    def spawn_ray(self, d):
        return spawn_ray(self.p, self.n, d, self.time)
