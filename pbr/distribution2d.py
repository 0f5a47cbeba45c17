"""Sampling a bilinear interpolant on [0, 1]² by hierarchical sample warping.

The density is the bilinear interpolant of an (H, W) grid of non-negative vertex values,
vertex (i, j) at (i/(W − 1), j/(H − 1)), normalised to integrate to 1. It is sampled as
Mitsuba's ``Hierarchical2D`` (include/mitsuba/core/distr_2d.h) does, so that the same
uniform variates give the same points:

* level 1 holds the mass of every bilinear patch (the mean of its four corners), levels
  2, 3, ... sum 2×2 blocks of the level below (each level zero-padded to even size), up
  to a 2×2 top level;
* from the top down, each level picks the row of its 2×2 block by the rows' masses, then
  the column within that row, and rescales the variate to [0, 1] in the chosen cell;
* in the chosen patch, ``square_to_bilinear`` inverts the bilinear marginal and
  conditional CDFs.

Tables are built in float32 with Mitsuba's operation order, so that points and densities
agree with Mitsuba's bit for bit. One deviation: a variate exactly on the border of an
empty cell picks its non-empty neighbour, where Mitsuba divides 0 by 0.
"""
from __future__ import annotations

import math

import drjit as dr
import numpy as np

from . import jit as jt


def interval_to_linear(v0, v1, u):
    """Inverse CDF on [0, 1] of the linear density through v0 (at 0) and v1 (at 1):
    x = (v0 − √((1 − u) v0² + u v1²)) / (v0 − v1); u itself where v0 ≈ v1."""
    linear = (v0 - dr.safe_sqrt(dr.lerp(dr.square(v0), dr.square(v1), u))) / (v0 - v1)
    return dr.select(dr.abs(v0 - v1) > 1e-4 * (v0 + v1), linear, u)


def square_to_bilinear(v00, v10, v01, v11, u):
    """A point of [0, 1]² with density ∝ the bilinear interpolant of the corners vXY
    (y by its marginal, then x given y), and that interpolant's value there."""
    y = interval_to_linear(v00 + v10, v01 + v11, u.y)
    c0 = dr.lerp(v00, v01, y)
    c1 = dr.lerp(v10, v11, y)
    x = interval_to_linear(c0, c1, u.x)
    return jt.Array2f(x, y), dr.lerp(c0, c1, x)


def square_to_bilinear_pdf(v00, v10, v01, v11, p):
    return dr.lerp(dr.lerp(v00, v10, p.x), dr.lerp(v01, v11, p.x), p.y)


def _even(n: int) -> int:
    return n + (n & 1)


class Hierarchical2D:
    """Density ∝ the bilinear interpolant of ``values`` ((H, W), H, W ≥ 2, ≥ 0, sum > 0)."""

    def __init__(self, values, what: str = "2D distribution"):
        data = np.asarray(values, dtype=np.float32)
        if data.ndim != 2 or min(data.shape) < 2:
            raise ValueError(f"{what}: needs an (H, W) grid with H, W >= 2, got shape {data.shape}")
        if not np.all(np.isfinite(data)) or (data < 0).any():
            raise ValueError(f"{what}: values must be finite and >= 0")
        h, w = data.shape
        ny, nx = h - 1, w - 1                                   # bilinear patches
        # Mass of each patch: the mean of its corners, summed in Mitsuba's order.
        patch = np.float32(0.25) * (((data[:-1, :-1] + data[:-1, 1:]) + data[1:, :-1]) + data[1:, 1:])
        total = float(np.sum(patch, dtype=np.float64))
        if not total > 0:
            raise ValueError(f"{what}: all values are zero")
        scale = np.float32(nx * ny / total)                     # ∫ interpolant = 1
        self.shape = (h, w)
        self.patch_size = (1.0 / nx, 1.0 / ny)
        self.inv_patch_size = (float(nx), float(ny))
        self.normalization = float(scale)
        self._level0 = data * scale

        levels = []                                             # finest (1) to coarsest
        n_levels = math.ceil(math.log2(max(nx, ny))) if max(nx, ny) > 1 else 0
        if n_levels:
            lvl = np.zeros((_even(ny), _even(nx)), np.float32)
            lvl[:ny, :nx] = patch * scale
            levels.append(lvl)
            for _ in range(n_levels - 1):
                fy, fx = (levels[-1].shape[0] // 2, levels[-1].shape[1] // 2)
                below = levels[-1]
                summed = ((below[0::2, 0::2] + below[0::2, 1::2]) + below[1::2, 0::2]) + below[1::2, 1::2]
                lvl = np.zeros((_even(fy), _even(fx)), np.float32)
                lvl[:fy, :fx] = summed
                levels.append(lvl)
        self._levels_host = levels
        self._level0_jit = jt.Float(self._level0.ravel())
        self._levels_jit = [(jt.Float(lvl.ravel()), lvl.shape[1]) for lvl in levels]

    def _corners(self, table, width: int, x, y, active):
        """v00, v10, v01, v11 at (x, y), (x+1, y), (x, y+1), (x+1, y+1) of a row-major table."""
        i = y * width + x
        return (dr.gather(jt.Float, table, i, active), dr.gather(jt.Float, table, i + 1, active),
                dr.gather(jt.Float, table, i + width, active),
                dr.gather(jt.Float, table, i + width + 1, active))

    def sample(self, u, active=True):
        """-> (point in [0, 1]², its density)."""
        u = dr.clip(jt.Array2f(u), 0.0, 1.0)
        ux, uy = u.x, u.y
        n = dr.width(ux)
        ox, oy = dr.zeros(jt.UInt32, n), dr.zeros(jt.UInt32, n)
        for table, width in reversed(self._levels_jit):
            ox, oy = ox * 2, oy * 2
            v00, v10, v01, v11 = self._corners(table, width, ox, oy, active)
            ux, uy = dr.clip(ux, 0.0, 1.0), dr.clip(uy, 0.0, 1.0)
            # the row, by the masses of the block's two rows
            r0, r1 = v00 + v10, v01 + v11
            uy = uy * (r0 + r1)
            lower = (uy > r0) | (r0 == 0)        # never an empty row (see the module docstring)
            oy = dr.select(lower, oy + 1, oy)
            uy = dr.select(lower, uy - r0, uy)
            dy = dr.select(lower, r1, r0)
            # the column, within that row
            c0, c1 = dr.select(lower, v01, v00), dr.select(lower, v11, v10)
            ux = ux * dy
            right = (ux > c0) | (c0 == 0)
            ux = dr.select(right, ux - c0, ux)
            ox = dr.select(right, ox + 1, ox)
            dx = dr.select(right, c1, c0)
            # rescale both variates to [0, 1] in the chosen cell: uy / dy, ux / dx
            inv = dr.rcp(dy * dx)
            uy = uy * (dx * inv)
            ux = ux * (dy * inv)
        v00, v10, v01, v11 = self._corners(self._level0_jit, self.shape[1], ox, oy, active)
        p, pdf = square_to_bilinear(v00, v10, v01, v11, jt.Array2f(ux, uy))
        point = jt.Array2f((jt.Float(ox) + p.x) * self.patch_size[0],
                           (jt.Float(oy) + p.y) * self.patch_size[1])
        return point, pdf

    def eval(self, p, active=True):
        """The normalised density at p ∈ [0, 1]² (clamped into the square)."""
        p = dr.clip(jt.Array2f(p), 0.0, 1.0)
        x, y = p.x * self.inv_patch_size[0], p.y * self.inv_patch_size[1]
        ox = dr.minimum(jt.UInt32(jt.Int32(x)), self.shape[1] - 2)
        oy = dr.minimum(jt.UInt32(jt.Int32(y)), self.shape[0] - 2)
        f = jt.Array2f(x - jt.Float(jt.Int32(ox)), y - jt.Float(jt.Int32(oy)))
        v00, v10, v01, v11 = self._corners(self._level0_jit, self.shape[1], ox, oy, active)
        return square_to_bilinear_pdf(v00, v10, v01, v11, f)
