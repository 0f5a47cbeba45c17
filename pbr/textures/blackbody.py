"""Blackbody spectrum (Mitsuba's `blackbody`): a spectral variants' plugin.

==============  =====  ========  =======================================================
Parameter       Type   Default   Meaning
==============  =====  ========  =======================================================
temperature     float  required  the black body's temperature in K (Mitsuba checks
                                 nothing more)
wavelength_min  float  360       lower end of the emitted range, in nm
wavelength_max  float  830       upper end of the emitted range, in nm
==============  =====  ========  =======================================================

In spectral mode it is B(λ, T) at the path's wavelengths (pbr.spectral.blackbody, as
Mitsuba's ``eval_impl``); mono mode refuses it at load. Mitsuba's RGB variants build it and
throw when it is evaluated ('Not implemented for
non-spectral modes'); so does pbr (SpectralOnlyTexture). An emitter's ``temperature``
parameter (pbr.emitters.units) gives a blackbody's colour instead.
"""
from __future__ import annotations

from ..registry import register
from ..core.spectrum import CIE_MAX, CIE_MIN
from . import modal
from .base import SpectralOnlyTexture


@register("spectrum", "blackbody")
class BlackBodySpectrum(SpectralOnlyTexture):
    modes = ("rgb", "spectral")

    def __new__(cls, props=None):
        # Spectral mode: Planck's law at the path's wavelengths (pbr.textures.modal).
        if props is None or not props.mode.is_spectral:
            return super().__new__(cls)
        temperature = props.get_float("temperature")
        wavelength_range = (props.get_float("wavelength_min", CIE_MIN), props.get_float("wavelength_max", CIE_MAX))
        return modal.BlackbodySpectrum(props.mode, temperature, wavelength_range)

    def __init__(self, props):
        super().__init__(props)
        self.temperature = props.get_float("temperature")
        self.range = (props.get_float("wavelength_min", CIE_MIN), props.get_float("wavelength_max", CIE_MAX))

    def __repr__(self):
        return f"BlackBodySpectrum({self.temperature} K)"
