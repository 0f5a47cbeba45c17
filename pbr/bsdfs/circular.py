"""Circular polarizer (Mitsuba's `circular`) as Mitsuba's RGB variants render it: a sheet
light passes straight through, attenuated to half of ``transmittance``.

============= ======= ======= ===========================================================
Parameter     Type    Default Meaning
============= ======= ======= ===========================================================
transmittance texture 1       attenuation of the light the polarizer passes, >= 0
left_handed   boolean false   pass left- instead of right-circular polarization
                              (polarized variants only: read and unused in RGB)
============= ======= ======= ===========================================================

    weight = eval_null_transmission = ½ · transmittance,   wo = −wi (a Null lobe)

The 'albedo' AOV is transmittance (Mitsuba's eval_diffuse_reflectance of this plugin).
"""
from __future__ import annotations

from ..registry import register
from .filter import NullFilter


@register("bsdf", "circular")
class Circular(NullFilter):
    factor = 0.5

    def __init__(self, props):
        super().__init__(props)
        self.left_handed = props.get_bool("left_handed", False)

    def albedo(self, si, active=True):
        return self.mode.Spectrum(self.transmittance.eval(si, active))
