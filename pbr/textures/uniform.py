"""A constant spectrum (Mitsuba's `uniform`): in RGB variants, its value in every channel.

==============  =====  ========  ==============================================
Parameter       Type   Default   Meaning
==============  =====  ========  ==============================================
value           float  required  the value at every wavelength
wavelength_min  float  360       lower end of the range spectral variants sample
wavelength_max  float  830       upper end of that range
==============  =====  ========  ==============================================

In every mode its value at every wavelength: eval = (v, v, v) in RGB, v at the 4 wavelengths
(spectral), v (mono); eval_1 = v; neither range check nor colour conversion, as in Mitsuba's
RGB variants (the wavelength range only matters to spectral sampling; read and unused).
Unlike a ``<spectrum name="radiance" value="v"/>`` property, which Mitsuba turns into the
colour v·M_XYZ→sRGB·(1, 1, 1) for an emitter, this plugin stays (v, v, v) there too.
"""
from __future__ import annotations

from ..core.spectrum import ALL_MODES
from ..registry import register
from . import modal
from .constant import ConstantTexture


def _read_value(props) -> float:
    value = props.get_float("value")
    props.get_float("wavelength_min", 360.0)
    props.get_float("wavelength_max", 830.0)
    return value


@register("spectrum", "uniform")
class UniformSpectrum(ConstantTexture):
    modes = ALL_MODES

    def __new__(cls, props=None):
        # Spectral and mono modes: pbr.textures.modal's uniform spectrum (__init__ does not run).
        if props is None or props.mode.is_rgb:
            return super().__new__(cls)
        return modal.UniformSpectrum(props.mode, _read_value(props))

    def __init__(self, props):
        self.id = props.id
        super().__init__(_read_value(props))

    @classmethod
    def of(cls, value: float) -> "UniformSpectrum":
        self = cls.__new__(cls)
        self.id = None
        ConstantTexture.__init__(self, value)
        return self

    def __repr__(self):
        return f"{type(self).__name__}({self.value.tolist()})"
