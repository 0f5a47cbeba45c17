"""A volume looked up at surface points (Mitsuba's ``volume`` texture).

=========  ======  ==========  ==========================================================
Parameter  Type    Default     Meaning
=========  ======  ==========  ==========================================================
volume     volume  (required)  the volume plugin, evaluated at the world position si.p
=========  ======  ==========  ==========================================================

For surfaces without a useful uv map and for solid textures: the volume's ``to_world``
places it in the scene. ``eval``, ``eval_1`` and ``eval_3`` are the volume's.
"""
from __future__ import annotations

from ..registry import register
from .base import Texture


@register("texture", "volume")
class VolumeTexture(Texture):
    def __init__(self, props):
        self.volume = props.get_object("volume", "volume")
        self.is_constant = bool(getattr(self.volume, "is_constant", False))

    def eval(self, si, active=True):
        return self.volume.eval(si, active)

    def eval_1(self, si, active=True):
        return self.volume.eval_1(si, active)

    def eval_3(self, si, active=True):
        return self.volume.eval_3(si, active)

    def mean(self) -> float:
        return self.volume.mean()

    def max(self) -> float:
        return self.volume.max()

    def __repr__(self):
        return f"VolumeTexture({self.volume!r})"
