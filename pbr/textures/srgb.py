"""An RGB colour as a spectrum plugin (Mitsuba's `srgb`): in RGB variants, the colour itself.

=========  =======  ========  ===================================================
Parameter  Type     Default   Meaning
=========  =======  ========  ===================================================
color      rgb      required  the linear sRGB value (an <rgb>, or 3 numbers in a dict)
unbounded  boolean  false     allow components outside [0, 1]
=========  =======  ========  ===================================================

In spectral mode the colour is upsampled to a smooth spectrum (Jakob–Hanika, clamped to [0, 1]
first, as Mitsuba's srgb_model_fetch), in mono mode it is its luminance
(pbr.textures.modal.reflectance_rgb); in RGB mode it is used as it is: eval = color, eval_1 = mean = (r + g + b)/3. Outside [0, 1] without
``unbounded`` it is an error (Mitsuba's "Invalid RGB reflectance value ..."), also as an
emitter's radiance: only the colours Mitsuba builds itself for emitters are unbounded.
"""
from __future__ import annotations

import numpy as np

from ..core.spectrum import ALL_MODES
from ..registry import register
from . import modal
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


def _checked_color(props) -> np.ndarray:
    """'color', in [0, 1] unless 'unbounded' (Mitsuba's SRGBReflectanceSpectrum)."""
    color = read_rgb(props, "color")
    if not props.get_bool("unbounded", False) and np.any((color < 0) | (color > 1)):
        props.error(f"invalid RGB reflectance value {color.tolist()}, must be in the range "
                    "[0, 1] (as in Mitsuba; set 'unbounded' to allow it)")
    return color


@register("spectrum", "srgb")
class SRGBSpectrum(ConstantTexture):
    modes = ALL_MODES

    def __new__(cls, props=None):
        # Spectral and mono modes: the colour's spectrum (pbr.textures.modal), built here; the
        # loader keeps what the constructor returns (__init__ then does not run).
        if props is None or props.mode.is_rgb:
            return super().__new__(cls)
        color = _checked_color(props)
        return modal.reflectance_rgb(props.mode, color)

    def __init__(self, props):
        self.id = props.id
        super().__init__(_checked_color(props))

    @classmethod
    def of(cls, color) -> "SRGBSpectrum":
        """The plugin for an already validated colour (Mitsuba's expansions build it so)."""
        self = cls.__new__(cls)
        self.id = None
        ConstantTexture.__init__(self, color)
        return self

    def __repr__(self):
        return f"{type(self).__name__}({self.value.tolist()})"
