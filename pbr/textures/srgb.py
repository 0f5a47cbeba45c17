"""An RGB colour as a spectrum plugin (Mitsuba's `srgb`): in RGB variants, the colour itself.

=========  =======  ========  ===================================================
Parameter  Type     Default   Meaning
=========  =======  ========  ===================================================
color      rgb      required  the linear sRGB value (an <rgb>, or 3 numbers in a dict)
unbounded  boolean  false     allow components outside [0, 1]
=========  =======  ========  ===================================================

Mitsuba's spectral variants upsample the colour to a smooth spectrum; its RGB variants, and
pbr, use it as it is: eval = color, eval_1 = mean = (r + g + b)/3. Outside [0, 1] without
``unbounded`` it is an error (Mitsuba's "Invalid RGB reflectance value ..."), also as an
emitter's radiance: only the colours Mitsuba builds itself for emitters are unbounded.
"""
from __future__ import annotations

import numpy as np

from ..registry import register
from .constant import ConstantTexture


def read_rgb(props, name: str) -> np.ndarray:
    """An rgb parameter as Mitsuba's ``props.get<Color3f>`` reads it: an <rgb>, or a 3-vector
    from a dict; a float or a spectrum is the wrong type, as in Mitsuba."""
    kind = props.kind(name)
    if kind == "vector":
        return props.get_vector(name)
    if kind not in (None, "rgb"):
        props.error(f"the property '{name}' has the wrong type (expected rgb, got {kind})")
    return props.get_color(name, emissive=False, unbounded=True)


@register("spectrum", "srgb")
class SRGBSpectrum(ConstantTexture):
    def __init__(self, props):
        self.id = props.id
        color = read_rgb(props, "color")
        if not props.get_bool("unbounded", False) and np.any((color < 0) | (color > 1)):
            props.error(f"invalid RGB reflectance value {color.tolist()}, must be in the range "
                        "[0, 1] (as in Mitsuba; set 'unbounded' to allow it)")
        super().__init__(color)

    @classmethod
    def of(cls, color) -> "SRGBSpectrum":
        """The plugin for an already validated colour (Mitsuba's expansions build it so)."""
        self = cls.__new__(cls)
        self.id = None
        ConstantTexture.__init__(self, color)
        return self

    def __repr__(self):
        return f"{type(self).__name__}({self.value.tolist()})"
