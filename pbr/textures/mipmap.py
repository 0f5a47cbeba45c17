"""Mip pyramids of `bitmap` textures and filtered lookups from uv derivatives (rasterizer and ray differentials).

The pyramid is built once per bitmap (kept with the scene): level k+1 is the 2×2 box average
of level k (odd sizes repeat their last row/column), down to 1×1. With the uv derivatives
∂uv/∂x, ∂uv/∂y across one pixel (after the bitmap's to_uv), in texels of level 0
(s = (W, H)·∂uv), the level is

    λ = log2 max(|s_x|, |s_y|),   clamped to [0, levels − 1],

and the filters are: ``nearest`` and ``bilinear``: the bitmap's own level-0 lookup (its filter_type);
``trilinear`` the bilinear lookups of levels ⌊λ⌋ and ⌊λ⌋ + 1 mixed with weights
(1 − f, f), f = λ − ⌊λ⌋; and ``ewa``, the elliptically weighted average of Heckbert as
pbrt-v4's MIPMap::EWA: the footprint is the ellipse spanned by the two derivative vectors
(the longer one a, the shorter b, b stretched so that |a| ≤ max_anisotropy·|b|), the level
is λ = (levels − 1) + log2|b| (the minor axis covers about one texel), and on each of the two
levels around λ the texels (s, t) inside the ellipse

    Q(s, t) = A s² + B s t + C t² < 1,   A = (a_y² + b_y² + 1)/F,  B = −2(a_x a_y + b_x b_y)/F,
                                          C = (a_x² + b_x² + 1)/F,  F = A'C' − B'²/4

(derivatives in texels of the level, the +1 a texel's own extent) are averaged with the
Gaussian weights w = exp(−α Q) − exp(−α), α = 2.
"""
from __future__ import annotations

import math

import drjit as dr
import numpy as np

from .. import jit as jt

FILTERS = ("nearest", "bilinear", "trilinear", "ewa")
EWA_ALPHA = 2.0
MAX_ANISOTROPY = 8.0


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
        # every level's texels in one array, for the EWA gathers
        self.channels = texels.shape[2]
        self.level_offset = np.cumsum([0] + [lv.shape[0] * lv.shape[1] for lv in self.levels])
        flat = np.concatenate([lv.reshape(-1, self.channels) for lv in self.levels])
        self._flat = [jt.floats(flat[:, c]) for c in range(self.channels)]
        self._lw = jt.UInt32([lv.shape[1] for lv in self.levels])
        self._lh = jt.UInt32([lv.shape[0] for lv in self.levels])
        self._lo = jt.uints(self.level_offset[:-1])
        self.wrap = wrap
        self.textures = [jt.Texture2f(jt.TensorXf(np.pad(lv, ((0, max(0, 2 - lv.shape[0])),
                                                               (0, max(0, 2 - lv.shape[1])), (0, 0)), mode="edge")),
                                      use_accel=False, filter_mode=dr.FilterMode.Linear, wrap_mode=wrap)
                         for lv in self.levels]

    def ewa(self, uv, duv_dx, duv_dy, active=True):
        """EWA-filtered texel values (list of channels) at uv with uv derivatives (module docstring)."""
        L = len(self.levels)
        a, b, lam = ewa_footprint(duv_dx, duv_dy, L)
        lo = dr.minimum(jt.UInt32(dr.floor(lam)), L - 1)
        f = dr.select(lo >= L - 1, 0.0, lam - dr.floor(lam))
        first = _ewa_level(self, lo, uv, a, b, active)
        second = _ewa_level(self, dr.minimum(lo + 1, L - 1), uv, a, b, jt.Bool(active) & (f > 0))
        return [dr.lerp(x, y, f) for x, y in zip(first, second)]

    def lookup(self, uv, duv_dx, duv_dy, filter_type: str, active=True):
        """The filtered value as jt.Spectrum (grey images repeated)."""
        v = self.values(uv, duv_dx, duv_dy, filter_type, active)
        if self.bitmap.channels == 1:
            return jt.Spectrum(v[0], v[0], v[0])
        return jt.Spectrum(v[0], v[1], v[2])

    def values(self, uv, duv_dx, duv_dy, filter_type: str, active=True):
        """The filtered texel channels (list) at the bitmap's uv (before to_uv) with its derivatives."""
        from .bitmap import apply_uv, uv_entry  # cycle: textures.bitmap imports this module
        b = self.bitmap
        m = b.to_uv
        uv = apply_uv(m, uv)
        lin = lambda d: jt.Array2f(uv_entry(m, 0, 0) * d.x + uv_entry(m, 0, 1) * d.y,   # noqa: E731
                                   uv_entry(m, 1, 0) * d.x + uv_entry(m, 1, 1) * d.y)
        if filter_type in ("nearest", "bilinear"):
            v = b.texture.eval(uv, active)
        elif filter_type == "ewa":
            v = self.ewa(uv, lin(duv_dx), lin(duv_dy), active)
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
        return v


def _wrap(i, n, mode):
    """Texel index i (jt.Int32) into [0, n) by the bitmap's wrap mode."""
    if mode == dr.WrapMode.Clamp:
        return dr.clip(i, 0, n - 1)
    r = i - n * jt.Int32(dr.floor(jt.Float(i) / jt.Float(n)))       # i mod n, non-negative
    if mode == dr.WrapMode.Mirror:
        period = i - 2 * n * jt.Int32(dr.floor(jt.Float(i) / jt.Float(2 * n)))
        r = dr.select(period >= n, 2 * n - 1 - period, period)
    return r


def ewa_footprint(duv_dx, duv_dy, n_levels: int, max_anisotropy: float = MAX_ANISOTROPY):
    """(major a, minor b, level λ) of pbrt-v4's EWA (module docstring), uv units."""
    swap = dr.squared_norm(duv_dx) < dr.squared_norm(duv_dy)
    a = dr.select(swap, duv_dy, duv_dx)
    b = dr.select(swap, duv_dx, duv_dy)
    la, lb = dr.norm(a), dr.norm(b)
    stretch = (lb * max_anisotropy < la) & (lb > 0)
    scale = dr.select(stretch, la / dr.select(stretch, lb * max_anisotropy, 1.0), 1.0)
    b = b * scale
    lb = lb * scale
    lam = dr.maximum(0.0, (n_levels - 1) + dr.log2(dr.maximum(lb, 1e-30)))
    return a, b, lam


def ewa_coefficients(a, b):
    """(A, B, C) of the ellipse Q < 1 for derivative vectors in texels (module docstring)."""
    A = dr.square(a.y) + dr.square(b.y) + 1.0
    B = -2.0 * (a.x * a.y + b.x * b.y)
    C = dr.square(a.x) + dr.square(b.x) + 1.0
    inv_f = 1.0 / (A * C - 0.25 * B * B)
    return A * inv_f, B * inv_f, C * inv_f


def _ewa_level(mm, level, st, a, b, active):
    """The EWA sum on one level (jt.UInt32 per lane) at texture coordinates st."""
    w = dr.gather(jt.UInt32, mm._lw, level, active)
    h = dr.gather(jt.UInt32, mm._lh, level, active)
    off = dr.gather(jt.UInt32, mm._lo, level, active)
    wf, hf = jt.Float(w), jt.Float(h)
    sx, sy = dr.fma(st.x, wf, -0.5), dr.fma(st.y, hf, -0.5)
    a = jt.Array2f(a.x * wf, a.y * hf)
    b = jt.Array2f(b.x * wf, b.y * hf)
    A, B, C = ewa_coefficients(a, b)
    det = 4.0 * A * C - B * B
    inv_det = 1.0 / det
    u_half, v_half = 2.0 * inv_det * dr.safe_sqrt(det * C), 2.0 * inv_det * dr.safe_sqrt(det * A)
    s0, s1 = jt.Int32(dr.ceil(sx - u_half)), jt.Int32(dr.floor(sx + u_half))
    t0, t1 = jt.Int32(dr.ceil(sy - v_half)), jt.Int32(dr.floor(sy + v_half))
    ns = dr.maximum(s1 - s0 + 1, 1)
    count = jt.UInt32(ns * dr.maximum(t1 - t0 + 1, 1))
    n = dr.width(sx)
    k = dr.zeros(jt.UInt32, n)
    total = [dr.zeros(jt.Float, n) for _ in range(mm.channels)]
    wsum = dr.zeros(jt.Float, n)
    floor_w = math.exp(-EWA_ALPHA)
    wrap = mm.wrap

    def cond(k, total, wsum):
        return jt.Bool(active) & (k < count)

    def body(k, total, wsum):
        ii = jt.Int32(k) % ns
        jj = jt.Int32(k) // ns
        ix, iy = s0 + ii, t0 + jj
        ss, tt = jt.Float(ix) - sx, jt.Float(iy) - sy
        q = A * ss * ss + B * ss * tt + C * tt * tt
        inside = q < 1.0
        wgt = dr.select(inside, dr.exp(-EWA_ALPHA * q) - floor_w, 0.0)
        idx = off + jt.UInt32(_wrap(iy, jt.Int32(h), wrap)) * w + jt.UInt32(_wrap(ix, jt.Int32(w), wrap))
        for c in range(mm.channels):
            total[c] = dr.fma(dr.gather(jt.Float, mm._flat[c], idx, inside), wgt, total[c])
        return k + 1, total, wsum + wgt

    k, total, wsum = dr.while_loop((k, total, wsum), cond, body, label="ewa")
    inv = dr.select(wsum > 0, 1.0 / wsum, 0.0)
    return [t * inv for t in total]
