"""A 2D texture that reads its tensor by gathers: Dr.Jit's Texture2f lookups, for AD leaves.

Dr.Jit's Texture2f derives a variable from its tensor at each lookup; inside a traced loop
that variable is made outside the loop's scope, and a forward traversal from the tensor
there fails (Dr.Jit 1.5). A differentiable render (pbr.differentiable) therefore reads a
differentiated bitmap or envmap through this class, whose lookups gather from the leaf
tensor itself, with Texture2f's (non-accelerated) rules:

- nearest: texel floor(p·res);
- linear: p·res − 1/2 = i + f, the four texels i, i + 1 per axis weighted (1 − f, f);
- wrap: clamp to [0, res − 1], repeat i mod res, or mirror (i mod 2·res, reflected at res).
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt


class GatheredTexture2D:
    """``tensor`` (H, W, C) looked up at positions in [0, 1]² as Texture2f.eval."""

    def __init__(self, tensor, filter_mode, wrap_mode):
        self._tensor, self._filter, self._wrap = tensor, filter_mode, wrap_mode
        self._height, self._width, self._channels = tensor.shape

    def tensor(self):
        return self._tensor

    def filter_mode(self):
        return self._filter

    def wrap_mode(self):
        return self._wrap

    def _wrapped(self, i, res: int):
        if self._wrap == dr.WrapMode.Clamp:
            return dr.clip(i, 0, res - 1)
        if self._wrap == dr.WrapMode.Repeat:
            return i - jt.Int32(dr.floor(jt.Float(i) / res)) * res
        twice = 2 * res
        i = i - jt.Int32(dr.floor(jt.Float(i) / twice)) * twice
        return dr.select(i >= res, twice - 1 - i, i)

    def _fetch(self, x, y, active) -> list:
        texel = jt.UInt32(self._wrapped(y, self._height) * self._width + self._wrapped(x, self._width))
        return [dr.gather(jt.Float, self._tensor.array, texel * self._channels + c, active)
                for c in range(self._channels)]

    def eval(self, pos, active=True) -> list:
        """The C channels at ``pos`` (jt.Array2f)."""
        if self._filter == dr.FilterMode.Nearest:
            x = jt.Int32(dr.floor(pos.x * self._width))
            y = jt.Int32(dr.floor(pos.y * self._height))
            return self._fetch(x, y, active)
        px = dr.fma(pos.x, self._width, -0.5)
        py = dr.fma(pos.y, self._height, -0.5)
        fx, fy = dr.floor(px), dr.floor(py)
        x, y = jt.Int32(fx), jt.Int32(fy)
        wx, wy = px - fx, py - fy
        c00, c10 = self._fetch(x, y, active), self._fetch(x + 1, y, active)
        c01, c11 = self._fetch(x, y + 1, active), self._fetch(x + 1, y + 1, active)
        return [dr.lerp(dr.lerp(a, b, wx), dr.lerp(c, d, wx), wy) for a, b, c, d in zip(c00, c10, c01, c11)]
