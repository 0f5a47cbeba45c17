"""Checkerboard (Mitsuba's `checkerboard`): two textures alternating on the unit squares
of half size in uv' = to_uv · (u, v, 1).

========= ========= ======== ===============================================================
Parameter Type      Default  Meaning
========= ========= ======== ===============================================================
color0    texture   0.4      value where the two square indices agree
color1    texture   0.2      value elsewhere
to_uv     transform identity uv' = to_uv · (u, v, 1)
========= ========= ======== ===============================================================

With a = frac(u') > ½ and b = frac(v') > ½, eval gives color0 where a = b and color1
elsewhere. eval_1 swaps the two (color0 where a ≠ b): Mitsuba 3.9 does so, and pbr
reproduces it so that scalar parameters (roughness, weights) match its renders.
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..kinds import Batchable
from ..registry import register
from .base import Texture
from .bitmap import apply_uv, uv_matrix


@register("texture", "checkerboard")
class Checkerboard(Texture, Batchable):     # (its colours gathered in a kind: pbr.kinds)
    modes = ALL_MODES

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.color0 = props.get_texture("color0", 0.4)
        self.color1 = props.get_texture("color1", 0.2)
        self.to_uv = uv_matrix(props.get_transform("to_uv"))

    def _same_half(self, si):
        uv = apply_uv(self.to_uv, si.uv)
        upper = (uv - dr.floor(uv)) > 0.5
        return upper.x == upper.y

    def eval(self, si, active=True):
        first = self._same_half(si)
        c0 = self.color0.eval(si, active & first)
        c1 = self.color1.eval(si, active & ~first)
        return self.mode.Spectrum(dr.select(first, c0, c1))

    def eval_1(self, si, active=True):
        first = ~self._same_half(si)
        c0 = self.color0.eval_1(si, active & first)
        c1 = self.color1.eval_1(si, active & ~first)
        return jt.Float(dr.select(first, c0, c1))

    def mean(self) -> float:
        return 0.5 * (self.color0.mean() + self.color1.mean())

    def __repr__(self):
        return f"Checkerboard({self.color0!r}, {self.color1!r})"
