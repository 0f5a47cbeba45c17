"""Phase function interface, with Mitsuba 3's conventions.

Directions are in world space. ``mei.wi`` points back towards where the light goes
to (the previous path vertex), ``wo`` away from the interaction, so forward
scattering is ``wo = -wi``: dot(wo, wi) = -1. A phase function integrates to 1 over
the sphere of ``wo``.

``sample(ctx, mei, sample1, sample2, active) -> (wo, weight, pdf)``: weight is
value / pdf (1 for the perfectly importance-sampled models). ``eval_pdf(ctx, mei, wo,
active) -> (value, pdf)``: value is a jt.Spectrum, pdf a jt.Float, both per steradian.

Every phase function is colour-free (its value is grey): in spectral and mono mode its
values are the mode's Spectrum (``mode``, read from the Properties), as Mitsuba's.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass

import drjit as dr

from .. import jit as jt
from ..bsdfs.base import TransportMode
from ..core.spectrum import ALL_MODES
from ..kinds import Batchable
from ..spectral.mode import RGB

ALL_COMPONENTS = 0xFFFFFFFF


class PhaseFunctionFlags(enum.IntFlag):
    Empty = 0
    Isotropic = 1
    Anisotropic = 2
    Microflake = 4


@dataclass
class PhaseFunctionContext:
    """Mitsuba's PhaseFunctionContext: transport mode, sampler, and the component
    (index into the flattened components; ALL_COMPONENTS for the whole model)."""
    mode: TransportMode = TransportMode.Radiance
    sampler: object = None
    type_mask: int = 0x7
    component: int = ALL_COMPONENTS

    def reverse(self) -> None:
        self.mode = TransportMode(1 - int(self.mode))


class PhaseFunction(Batchable):
    modes = ALL_MODES
    #: the colour mode its values are of (pbr.spectral.mode); set from props.mode
    mode = RGB
    #: PhaseFunctionFlags of the model (a Python int).
    flags: int = 0
    #: Flags of each component (Mitsuba's m_components; rayleigh and sggx declare none).
    components: tuple[int, ...] = ()

    def sample(self, ctx: PhaseFunctionContext, mei, sample1, sample2, active=True):
        """-> (wo jt.Array3f, weight jt.Spectrum, pdf jt.Float)."""
        raise NotImplementedError

    def eval_pdf(self, ctx: PhaseFunctionContext, mei, wo, active=True):
        """-> (value jt.Spectrum, pdf jt.Float)."""
        raise NotImplementedError

    def projected_area(self, mei, active=True):
        """Projected area of the microflakes seen from mei.wi (1 for other models)."""
        return dr.full(jt.Float, 1.0, dr.width(mei.wi))

    def component_count(self) -> int:
        return len(self.components)

    def has_flag(self, flag: PhaseFunctionFlags) -> bool:
        return (self.flags & int(flag)) != 0


def unit_weight(n: int, mode=RGB):
    """The weight of an exactly importance-sampled direction, of ``mode``'s Spectrum."""
    return dr.full(mode.Spectrum, 1.0, n)


def grey(value, mode=RGB):
    """A jt.Float value as a grey Spectrum of ``mode``."""
    if mode.is_rgb:
        return jt.Spectrum(value, value, value)
    return mode.Spectrum(value)
