"""Mip pyramids of `bitmap` textures and filtered lookups from screen-space uv derivatives.

The pyramid is built once per bitmap (kept with the scene): level k+1 is the 2×2 box average
of level k (odd sizes repeat their last row/column), down to 1×1. With the uv derivatives
∂uv/∂x, ∂uv/∂y across one pixel (after the bitmap's to_uv), in texels of level 0
(s = (W, H)·∂uv), the level is

    λ = log2 max(|s_x|, |s_y|),   clamped to [0, levels − 1],

and the filters are: ``nearest`` and ``bilinear``: the bitmap's own level-0 lookup (its filter_type);
``trilinear`` the bilinear lookups of levels ⌊λ⌋ and ⌊λ⌋ + 1 mixed with weights
(1 − f, f), f = λ − ⌊λ⌋. (An anisotropic EWA filter is not implemented.)
"""
from __future__ import annotations

import math

import drjit as dr
import numpy as np

from .. import jit as jt

FILTERS = ("nearest", "bilinear", "trilinear")


def downsample(level: np.ndarray) -> np.ndarray:
    """2×2 box average (an odd last row/column is repeated first)."""
    h, w = level.shape[:2]
    if h % 2 and h > 1:
        level = np.concatenate([level, level[-1:]], 0)
    if w % 2 and w > 1:
        level = np.concatenate([level, level[:, -1:]], 1)
    h2, w2 = max(1, level.shape[0] // 2), max(1, level.shape[1] // 2)
    if level.shape[0] == 1:
        return 0.5 * (level[:, 0::2] + level[:, 1::2])
    if level.shape[1] == 1:
        return 0.5 * (level[0::2] + level[1::2])
    return 0.25 * (level[0::2, 0::2] + level[1::2, 0::2] + level[0::2, 1::2] + level[1::2, 1::2]).reshape(h2, w2, -1)


def pyramid(texels: np.ndarray) -> list[np.ndarray]:
    levels = [np.asarray(texels, np.float32)]
    while max(levels[-1].shape[:2]) > 1:
        levels.append(downsample(levels[-1].astype(np.float64)).astype(np.float32))
    return levels


def mip_level(duv_dx, duv_dy, width: int, height: int, n_levels: int):
    """λ of the module docstring (jt.Float), clamped to [0, n_levels − 1]."""
    sx = dr.sqrt(dr.square(duv_dx.x * width) + dr.square(duv_dx.y * height))
    sy = dr.sqrt(dr.square(duv_dy.x * width) + dr.square(duv_dy.y * height))
    lam = dr.log2(dr.maximum(dr.maximum(sx, sy), 1e-30))
    return dr.clip(lam, 0.0, float(n_levels - 1))


def trilinear_weights(lam):
    """(lower level, weight of the lower level, weight of the level above)."""
    lo = dr.floor(lam)
    f = lam - lo
    return jt.UInt32(lo), 1.0 - f, f


class MipMap:
    def __init__(self, bitmap):
        texels = np.asarray(bitmap.texture.tensor().numpy(), np.float32)
        self.bitmap = bitmap
        self.levels = pyramid(texels)
        wrap = bitmap.texture.wrap_mode()
        # ≥ 2 texels per side for the bilinear lookup, as the bitmap does
        self.textures = [jt.Texture2f(jt.TensorXf(np.pad(lv, ((0, max(0, 2 - lv.shape[0])),
                                                               (0, max(0, 2 - lv.shape[1])), (0, 0)), mode="edge")),
                                      use_accel=False, filter_mode=dr.FilterMode.Linear, wrap_mode=wrap)
                         for lv in self.levels]

    def lookup(self, uv, duv_dx, duv_dy, filter_type: str, active=True):
        from ..textures.bitmap import apply_uv
        b = self.bitmap
        m = b.to_uv
        uv = apply_uv(m, uv)
        lin = lambda d: jt.Array2f(float(m[0, 0]) * d.x + float(m[0, 1]) * d.y,   # noqa: E731
                                   float(m[1, 0]) * d.x + float(m[1, 1]) * d.y)
        if filter_type in ("nearest", "bilinear"):
            v = b.texture.eval(uv, active)
        else:
            lam = mip_level(lin(duv_dx), lin(duv_dy), b.width, b.height, len(self.levels))
            lo, w0, w1 = trilinear_weights(lam)
            v = None
            for k, tex in enumerate(self.textures):      # few levels: each evaluated where it is used
                wk = dr.select(lo == k, w0, 0.0) + dr.select(lo + 1 == k, w1, 0.0)
                use = jt.Bool(active) & (wk > 0)
                val = tex.eval(uv, use)
                contrib = [dr.select(use, c * wk, 0.0) for c in val]
                v = contrib if v is None else [a + c for a, c in zip(v, contrib)]
        if b.channels == 1:
            return jt.Spectrum(v[0], v[0], v[0])
        return jt.Spectrum(v[0], v[1], v[2])


def lookup_for(prep, filter_type: str):
    """A callable (texture, si, (∂uv/∂x, ∂uv/∂y), active) -> value, None for non-bitmaps."""
    from ..textures.bitmap import Bitmap
    if filter_type not in FILTERS:
        raise ValueError(f"texture_filter must be 'none' or one of {', '.join(FILTERS)}, got {filter_type!r}")

    def lookup(tex, si, duv, active):
        if not isinstance(tex, Bitmap):
            return None
        mm = prep.mipmaps.get(id(tex))
        if mm is None:
            mm = prep.mipmaps[id(tex)] = MipMap(tex)
        return mm.lookup(si.uv, duv[0], duv[1], filter_type, active)
    return lookup


def level_count(width: int, height: int) -> int:
    return int(math.floor(math.log2(max(width, height)))) + 1
