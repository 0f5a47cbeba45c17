"""Linear polarizer (Mitsuba's `polarizer`) as Mitsuba's RGB variants render it: a sheet
light passes straight through, attenuated to half of ``transmittance``.

============= ======= ======= ===========================================================
Parameter     Type    Default Meaning
============= ======= ======= ===========================================================
theta         texture 0       angle of the transmission axis in degrees (polarized
                              variants only: read and unused in RGB)
transmittance texture 1       attenuation of the light the polarizer passes, >= 0
polarizing    boolean true    false: an absorber of ½ transmittance (in RGB the same)
============= ======= ======= ===========================================================

    weight = eval_null_transmission = ½ · transmittance,   wo = −wi (a Null lobe)

A perfect linear polarizer passes half of unpolarized light; without polarization state
(RGB) the axis angle has no effect and every sheet behind another passes another half.
"""
from __future__ import annotations

from ..registry import register
from .filter import NullFilter


@register("bsdf", "polarizer")
class Polarizer(NullFilter):
    factor = 0.5

    def __init__(self, props):
        super().__init__(props)
        self.theta = props.get_texture("theta", 0.0, unbounded=True)
        self.polarizing = props.get_bool("polarizing", True)
