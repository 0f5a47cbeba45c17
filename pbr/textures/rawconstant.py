"""A constant value with no colour handling (Mitsuba's `rawconstant`).

=========  ===============  ========  ==================================================
Parameter  Type             Default   Meaning
=========  ===============  ========  ==================================================
value      float or vector  required  one value (broadcast to 3 channels) or 3 values
=========  ===============  ========  ==================================================

Returned as it is in every colour mode, with no conversion or range check. A 3-vector has
no scalar value: eval_1 (what a roughness or an opacity reads) raises, as Mitsuba's does
("eval_1() is not defined for 3D-valued textures"); pbr raises it while the kernel is
traced, with the plugin's location.

In spectral and mono mode, as Mitsuba's variants there: one value is the same at every
wavelength; a 3-vector has no spectrum (eval raises: the Spectrum has 4 or 1 entries, not 3)
and is read only by eval_3 (a normal map).
"""
from __future__ import annotations

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..errors import SceneError
from ..registry import register
from .constant import ConstantTexture


@register("texture", "rawconstant")
class RawConstantTexture(ConstantTexture):
    modes = ALL_MODES

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.location = props.location
        kind = props.kind("value")
        if kind is None:
            props.error("missing required parameter 'value' (1D float or 3D vector expected)")
        if kind in ("float", "integer"):
            value, self.channels = props.get_float("value"), 1
        elif kind == "vector":
            value, self.channels = props.get_vector("value"), 3
        else:
            props.error(f"parameter 'value' has incorrect type ({kind}), expected float or 3D vector")
        super().__init__(value)

    def eval(self, si=None, active=True):
        if self.mode.is_rgb:
            return super().eval(si, active)
        if self.channels == 3:
            raise SceneError(f"rawconstant: eval() is not defined for 3 channels in {self.mode.name} mode, "
                             f"whose Spectrum has {len(self.mode.Spectrum(0.0))} entries (value "
                             f"{self.value.tolist()}); eval_3 (a normal map) reads it", self.location)
        return self.mode.Spectrum(float(self.value[0]))

    def eval_3(self, si=None, active=True):
        return jt.Array3f(*(float(c) for c in self.value))

    def eval_1(self, si=None, active=True):
        if self.channels == 3:
            raise SceneError(f"rawconstant: eval_1() is not defined for 3D-valued textures "
                             f"(value {self.value.tolist()} used as a scalar)", self.location)
        return super().eval_1(si, active)

    def __repr__(self):
        return f"{type(self).__name__}({self.value.tolist()})"
