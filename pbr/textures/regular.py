"""Regularly sampled spectrum (Mitsuba's `regular`): a spectral variants' plugin.

==============  ======  ========  ====================================================
Parameter       Type    Default   Meaning
==============  ======  ========  ====================================================
wavelength_min  float   required  wavelength of the first value, in nm
wavelength_max  float   required  wavelength of the last value, in nm (> wavelength_min)
values          string  required  at least two values, >= 0 and not all zero, separated
                                  by commas or spaces, regularly spaced over the range
==============  ======  ========  ====================================================

In spectral mode it is the values interpolated linearly at the path's wavelengths, 0 outside
the range (pbr.textures.modal.RegularSpectrum, as Mitsuba's ``eval``); mono mode refuses it
at load (Mitsuba's mono variants cannot evaluate it). Mitsuba's RGB variants build it and
throw when it is evaluated ('RegularSpectrum::eval(): not implemented!'); so does pbr
(SpectralOnlyTexture). The same samples given as a property, ``<spectrum name="..."
value="λ1:v1, ..."/>``, become a colour.
"""
from __future__ import annotations

from ..registry import register
from . import modal
from .base import SpectralOnlyTexture, check_distribution, read_spectral_values


def _read(props) -> tuple[list[float], tuple[float, float]]:
    """(values, (wavelength_min, wavelength_max)), checked as Mitsuba's ContinuousDistribution."""
    values = read_spectral_values(props, "values", "a regular spectrum")
    lo = props.get_float("wavelength_min")
    hi = props.get_float("wavelength_max")
    if not lo < hi:
        props.error(f"invalid range: wavelength_min = {lo} must be below wavelength_max = {hi}")
    check_distribution(props, values)
    return values, (lo, hi)


@register("spectrum", "regular")
class RegularSpectrum(SpectralOnlyTexture):
    modes = ("rgb", "spectral")

    def __new__(cls, props=None):
        if props is None or not props.mode.is_spectral:
            return super().__new__(cls)
        values, wavelength_range = _read(props)
        return modal.RegularSpectrum(props.mode, wavelength_range, values)

    def __init__(self, props):
        super().__init__(props)
        self.values, self.range = _read(props)

    def __repr__(self):
        return f"RegularSpectrum({self.range[0]}..{self.range[1]} nm, {self.values})"
