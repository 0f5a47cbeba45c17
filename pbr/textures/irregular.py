"""Irregularly sampled spectrum (Mitsuba's `irregular`): a spectral variants' plugin.

===========  ======  ========  ========================================================
Parameter    Type    Default   Meaning
===========  ======  ========  ========================================================
wavelengths  string  required  at least two wavelengths in nm, strictly increasing,
                               separated by commas or spaces
values       string  required  one value per wavelength, >= 0 and not all zero
===========  ======  ========  ========================================================

In spectral mode it is the values interpolated linearly at the path's wavelengths, 0 outside
[λ₀, λₙ₋₁] (pbr.textures.modal.IrregularSpectrum, as Mitsuba's ``eval``); mono mode refuses
it at load (Mitsuba's mono variants cannot evaluate it). Mitsuba's RGB variants build it and
throw when it is evaluated ('IrregularSpectrum::eval(): not implemented!'); so does pbr
(SpectralOnlyTexture). The same samples given as a property, ``<spectrum name="..."
value="λ1:v1, ..."/>``, become a colour.
"""
from __future__ import annotations

from ..registry import register
from . import modal
from .base import SpectralOnlyTexture, check_distribution, read_spectral_values


def _read(props) -> tuple[list[float], list[float]]:
    """(wavelengths, values), checked as Mitsuba's IrregularContinuousDistribution."""
    wavelengths = read_spectral_values(props, "wavelengths", "an irregular spectrum")
    values = read_spectral_values(props, "values", "an irregular spectrum", min_count=0)
    if len(values) != len(wavelengths):
        props.error(f"'wavelengths' and 'values' have incompatible sizes "
                    f"({len(wavelengths)} vs {len(values)})")
    if any(b <= a for a, b in zip(wavelengths, wavelengths[1:])):
        props.error(f"wavelengths {wavelengths} must be specified in increasing order")
    check_distribution(props, values)
    return wavelengths, values


@register("spectrum", "irregular")
class IrregularSpectrum(SpectralOnlyTexture):
    modes = ("rgb", "spectral")

    def __new__(cls, props=None):
        if props is None or not props.mode.is_spectral:
            return super().__new__(cls)
        return modal.IrregularSpectrum(props.mode, *_read(props))

    def __init__(self, props):
        super().__init__(props)
        self.wavelengths, self.values = _read(props)

    def __repr__(self):
        return f"IrregularSpectrum({list(zip(self.wavelengths, self.values))})"
