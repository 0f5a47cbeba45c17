"""The CIE D65 illuminant (Mitsuba's `d65`), which in RGB variants is white.

=========  =======  =======  ====================================================
Parameter  Type     Default  Meaning
=========  =======  =======  ====================================================
scale      float    1        factor on the emitted spectrum
color      rgb      none     a colour multiplying D65 (not with a child texture)
(child)    texture  none     a texture multiplying D65 (not with ``color``)
=========  =======  =======  ====================================================

sRGB's white point is D65, so in RGB the illuminant is (1, 1, 1) and the plugin expands, as
Mitsuba's ``D65Spectrum::expand()`` does in RGB variants, into

* the child texture itself (``scale`` is then ignored, as in Mitsuba);
* else ``srgb`` with color·scale, unbounded;
* else ``uniform`` with value = scale.
"""
from __future__ import annotations

from ..registry import register
from .srgb import SRGBSpectrum, read_rgb
from .uniform import UniformSpectrum


@register("spectrum", "d65")
class D65Spectrum:
    def __new__(cls, props):
        # The loader keeps what the constructor returns: here the expanded plugin, never a
        # D65Spectrum (so __init__ does not run).
        scale = props.get_float("scale", 1.0)
        children = props.get_objects("texture")
        if len(children) > 1:
            props.error(f"only a single texture child object can be specified, got {len(children)}")
        if children and props.has("color"):
            props.error("'color' and a child texture object cannot be given at the same time")
        if children:
            return children[0]
        if props.has("color"):
            return SRGBSpectrum.of(read_rgb(props, "color") * scale)
        return UniformSpectrum.of(scale)
