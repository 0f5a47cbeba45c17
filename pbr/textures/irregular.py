"""Irregularly sampled spectrum (Mitsuba's `irregular`): a spectral variants' plugin.

===========  ======  ========  ========================================================
Parameter    Type    Default   Meaning
===========  ======  ========  ========================================================
wavelengths  string  required  at least two wavelengths in nm, strictly increasing,
                               separated by commas or spaces
values       string  required  one value per wavelength, >= 0 and not all zero
===========  ======  ========  ========================================================

Mitsuba's RGB variants build it and throw when it is evaluated
('IrregularSpectrum::eval(): not implemented!'); so does pbr (SpectralOnlyTexture). The
same samples given as a property, ``<spectrum name="..." value="λ1:v1, ..."/>``, become a
colour.
"""
from __future__ import annotations

from ..registry import register
from .base import SpectralOnlyTexture, check_distribution, read_spectral_values


@register("spectrum", "irregular")
class IrregularSpectrum(SpectralOnlyTexture):
    def __init__(self, props):
        super().__init__(props)
        self.wavelengths = read_spectral_values(props, "wavelengths", "an irregular spectrum")
        self.values = read_spectral_values(props, "values", "an irregular spectrum", min_count=0)
        if len(self.values) != len(self.wavelengths):
            props.error(f"'wavelengths' and 'values' have incompatible sizes "
                        f"({len(self.wavelengths)} vs {len(self.values)})")
        if any(b <= a for a, b in zip(self.wavelengths, self.wavelengths[1:])):
            props.error(f"wavelengths {self.wavelengths} must be specified in increasing order")
        check_distribution(props, self.values)

    def __repr__(self):
        return f"IrregularSpectrum({list(zip(self.wavelengths, self.values))})"
