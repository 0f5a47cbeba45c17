"""A constant spectrum (Mitsuba's `uniform`): in RGB variants, its value in every channel.

==============  =====  ========  ==============================================
Parameter       Type   Default   Meaning
==============  =====  ========  ==============================================
value           float  required  the value at every wavelength
wavelength_min  float  360       lower end of the range spectral variants sample
wavelength_max  float  830       upper end of that range
==============  =====  ========  ==============================================

eval = (v, v, v), eval_1 = v; neither range check nor colour conversion, as in Mitsuba's
RGB variants (the wavelength range only matters to spectral sampling; read and unused).
Unlike a ``<spectrum name="radiance" value="v"/>`` property, which Mitsuba turns into the
colour v·M_XYZ→sRGB·(1, 1, 1) for an emitter, this plugin stays (v, v, v) there too.
"""
from __future__ import annotations

from ..registry import register
from .constant import ConstantTexture


@register("spectrum", "uniform")
class UniformSpectrum(ConstantTexture):
    def __init__(self, props):
        self.id = props.id
        value = props.get_float("value")
        props.get_float("wavelength_min", 360.0)
        props.get_float("wavelength_max", 830.0)
        super().__init__(value)

    @classmethod
    def of(cls, value: float) -> "UniformSpectrum":
        self = cls.__new__(cls)
        self.id = None
        ConstantTexture.__init__(self, value)
        return self

    def __repr__(self):
        return f"{type(self).__name__}({self.value.tolist()})"
