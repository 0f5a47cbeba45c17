"""The CIE D65 illuminant (Mitsuba's `d65`), which in RGB variants is white.

=========  =======  =======  ====================================================
Parameter  Type     Default  Meaning
=========  =======  =======  ====================================================
scale      float    1        factor on the emitted spectrum
color      rgb      none     a colour multiplying D65 (not with a child texture)
(child)    texture  none     a texture multiplying D65 (not with ``color``)
=========  =======  =======  ====================================================

In spectral mode it is the illuminant itself, D65 · scale (times the upsampled colour:
pbr.textures.modal.emitter_rgb, d65; or times the child texture's spectrum at the
interaction: modal.D65Texture); in mono mode, as in RGB then luminance.

sRGB's white point is D65, so in RGB the illuminant is (1, 1, 1) and the plugin expands, as
Mitsuba's ``D65Spectrum::expand()`` does in RGB variants, into

* the child texture itself (``scale`` is then ignored, as in Mitsuba);
* else ``srgb`` with color·scale, unbounded;
* else ``uniform`` with value = scale.
"""
from __future__ import annotations

from ..core.spectrum import ALL_MODES
from ..registry import register
from . import modal
from .srgb import SRGBSpectrum, read_rgb
from .uniform import UniformSpectrum


@register("spectrum", "d65")
class D65Spectrum:
    modes = ALL_MODES

    def __new__(cls, props):
        # The loader keeps what the constructor returns: here the expanded plugin, never a
        # D65Spectrum (so __init__ does not run).
        scale = props.get_float("scale", 1.0)
        children = props.get_objects("texture")
        if len(children) > 1:
            props.error(f"only a single texture child object can be specified, got {len(children)}")
        if children and props.has("color"):
            props.error("'color' and a child texture object cannot be given at the same time")
        mode = props.mode
        if children:
            return modal.D65Texture(mode, children[0], scale) if mode.is_spectral else children[0]
        if props.has("color"):
            color = read_rgb(props, "color")
            return (SRGBSpectrum.of(color * scale) if mode.is_rgb
                    else modal.emitter_rgb(mode, color, scale))
        return UniformSpectrum.of(scale) if mode.is_rgb else modal.d65(mode, scale)
