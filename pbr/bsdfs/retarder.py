"""Linear retarder / wave plate (Mitsuba's `retarder`) as Mitsuba's RGB variants render it:
a sheet light passes straight through, attenuated by ``transmittance``.

============= ======= ======= ===========================================================
Parameter     Type    Default Meaning
============= ======= ======= ===========================================================
theta         texture 0       angle of the fast axis in degrees (polarized variants
                              only: read and unused in RGB)
delta         texture 90      phase difference in degrees (90: a quarter-wave plate;
                              likewise unused in RGB)
transmittance texture 1       attenuation, >= 0
============= ======= ======= ===========================================================

    weight = eval_null_transmission = transmittance,   wo = −wi (a Null lobe)

A retarder changes only the polarization state, which RGB does not carry.
"""
from __future__ import annotations

from ..registry import register
from .filter import NullFilter


@register("bsdf", "retarder")
class Retarder(NullFilter):
    factor = 1.0

    def __init__(self, props):
        super().__init__(props)
        self.theta = props.get_texture("theta", 0.0, unbounded=True)
        self.delta = props.get_texture("delta", 90.0, unbounded=True)
