"""Sampling a bilinear interpolant on [0, 1]²: by hierarchical sample warping
(``Hierarchical2D``) and by continuous marginal/conditional inversion with a dependence
on extra parameters (``MarginalContinuous2D``, see its docstring).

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
from dataclasses import dataclass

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
        self._level0_jit = jt.floats(self._level0)
        self._levels_jit = [(jt.floats(lvl), lvl.shape[1]) for lvl in levels]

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


@dataclass
class _ParamWeights:
    """Where a lookup's parameters fall: the first slice and, per parameter, the weights
    (w0, w1) of the bracketing grid values."""
    slice_offset: object        # jt.UInt32
    weights: list               # [(w0, w1)] per parameter


class MarginalContinuous2D:
    """Mitsuba's ``Marginal2D<Float, Dimension, Continuous=true>`` (core/distr_2d.h).

    ``data`` has shape (N0, ..., Nk−1, H, W): for each grid point of k parameters (values
    ``param_values[d]``, increasing, Nd of them) an (H, W) grid of non-negative vertex values
    whose bilinear interpolant on [0, 1]² is the density. Lookups interpolate linearly
    between the 2^k slices around the parameters (clamped at the ends; a parameter with one
    value is ignored). With ``sampling`` the continuous marginal CDF over y (the integral
    of the rows' x-integrals, trapezoidal in y) and conditional CDFs over x per row are
    built in float64 as Mitsuba does, and ``sample``/``invert`` invert them (quadratic
    inversion on each segment); with ``normalize`` each slice is scaled to integrate to 1.
    """

    def __init__(self, data, param_values=(), normalize=True, sampling=True, what="2D distribution"):
        data = np.asarray(data, np.float32)
        k = len(param_values)
        if data.ndim != k + 2 or min(data.shape[k:]) < 2:
            raise ValueError(f"{what}: needs shape ({'N, ' * k}H, W) with H, W >= 2, got {data.shape}")
        res = data.shape[:k]
        self.shape = h, w = data.shape[k:]
        self.patch_size = (np.float32(1.0 / (w - 1)), np.float32(1.0 / (h - 1)))
        self.inv_patch_size = (float(w - 1), float(h - 1))
        self.normalized = normalize
        self.strides, slices = [0] * k, 1
        for d in reversed(range(k)):                 # the last parameter varies fastest
            self.strides[d] = slices if res[d] > 1 else 0
            slices *= res[d]
        self.param_sizes = list(res)
        self.param_values = [jt.floats(v) for v in param_values]
        data = data.reshape(slices, h, w)
        norm = np.ones((slices, 1, 1), np.float32)
        if sampling:
            marg, cond = self._cdfs(data)
            if normalize:
                if not np.all(marg[:, -1] > 0):
                    raise ValueError(f"{what}: a slice integrates to {marg[:, -1].min()}, cannot normalise")
                norm[:, 0, 0] = (1.0 / marg[:, -1]).astype(np.float32)
            self.marg_cdf = jt.Float((marg.astype(np.float32) * norm[:, 0]).ravel())
            self.cond_cdf = jt.Float((cond.astype(np.float32) * norm).ravel())
        elif normalize:
            d64 = data.astype(np.float64)
            patches = ((d64[:, :-1, :-1] + d64[:, :-1, 1:]) + d64[:, 1:, :-1]) + d64[:, 1:, 1:]
            norm[:, 0, 0] = 1.0 / ((0.5 / (w - 1)) * (0.5 / (h - 1)) * patches.sum(axis=(1, 2)))
        self.data = jt.Float((data * norm).ravel())

    def _cdfs(self, data):
        """(marginal CDF (S, H − 1), conditional CDFs (S, H, W − 1)), float64, unnormalised."""
        h, w = self.shape
        d64 = data.astype(np.float64)
        cond = np.cumsum((0.5 / (w - 1)) * (d64[:, :, :-1] + d64[:, :, 1:]), axis=2)
        rows = cond[:, :, -1]
        marg = np.cumsum((0.5 / (h - 1)) * (rows[:, :-1] + rows[:, 1:]), axis=1)
        return marg, cond

    def _weights(self, params, active) -> _ParamWeights:
        """Mitsuba's interpolate_weights: per parameter the interval (math::find_interval)
        and the clamped linear weights within it."""
        offset, weights = jt.UInt32(0), []
        for d, values in enumerate(self.param_values):
            if self.param_sizes[d] == 1:
                weights.append((1.0, 0.0))
                continue
            p = params[d]
            i = dr.binary_search(1, self.param_sizes[d] - 1,
                                 lambda idx: dr.gather(jt.Float, values, idx, active) < p) - 1
            p0, p1 = dr.gather(jt.Float, values, i, active), dr.gather(jt.Float, values, i + 1, active)
            w1 = dr.clip((p - p0) / (p1 - p0), 0.0, 1.0)
            weights.append((1.0 - w1, w1))
            offset = offset + self.strides[d] * i
        return _ParamWeights(offset, weights)

    def _lookup(self, table, offset: int, i0, size: int, pw: _ParamWeights, active, dim=None):
        """table[i0 + offset], interpolated over the parameters (Mitsuba's lookup<Dim>)."""
        dim = len(self.param_values) if dim is None else dim
        if dim == 0:
            return dr.gather(jt.Float, table, i0 + offset, active)
        w0, w1 = pw.weights[dim - 1]
        v0 = self._lookup(table, offset, i0, size, pw, active, dim - 1)
        v1 = self._lookup(table, offset, i0 + self.strides[dim - 1] * size, size, pw, active, dim - 1)
        return dr.fma(v0, w0, v1 * w1)

    def _corners(self, index, pw, active):
        """The four vertex values of the patch whose first vertex is ``index``."""
        w, size = self.shape[1], self.shape[0] * self.shape[1]
        return tuple(self._lookup(self.data, o, index, size, pw, active) for o in (0, 1, w, w + 1))

    def _patch(self, pos):
        """(first vertex (x, y) of the patch holding pos ∈ [0, 1]², position in it)."""
        pos = dr.clip(jt.Array2f(pos), 0.0, 1.0)
        x, y = pos.x * self.inv_patch_size[0], pos.y * self.inv_patch_size[1]
        ox = dr.minimum(jt.UInt32(jt.Int32(x)), self.shape[1] - 2)
        oy = dr.minimum(jt.UInt32(jt.Int32(y)), self.shape[0] - 2)
        return ox, oy, jt.Array2f(x - jt.Float(jt.Int32(ox)), y - jt.Float(jt.Int32(oy)))

    def eval(self, pos, params=(), active=True):
        """The density at pos (clamped into [0, 1]²) for the given parameters."""
        pw = self._weights(params, active)
        ox, oy, f = self._patch(pos)
        index = ox + oy * self.shape[1]
        if self.param_values:
            index = index + pw.slice_offset * (self.shape[0] * self.shape[1])
        v00, v10, v01, v11 = self._corners(index, pw, active)
        return square_to_bilinear_pdf(v00, v10, v01, v11, f)

    def _row_integrals(self, offset_cond, pw, active):
        """The x-integrals r0, r1 of the rows bounding a row of patches (conditional CDFs at x = 1)."""
        w, n_cond = self.shape[1], self.shape[0] * (self.shape[1] - 1)
        return (self._lookup(self.cond_cdf, w - 2, offset_cond, n_cond, pw, active),
                self._lookup(self.cond_cdf, 2 * (w - 1) - 1, offset_cond, n_cond, pw, active))

    def _conditional(self, offset_cond, idx, y, pw, active):
        """The conditional CDF at column idx + 1, interpolated linearly in y between rows."""
        w, n_cond = self.shape[1], self.shape[0] * (self.shape[1] - 1)
        v0 = self._lookup(self.cond_cdf, 0, offset_cond + idx, n_cond, pw, active)
        v1 = self._lookup(self.cond_cdf, w - 1, offset_cond + idx, n_cond, pw, active)
        return dr.lerp(v0, v1, y)

    def sample(self, u, params=(), active=True):
        """Mitsuba's sample_continuous: u ∈ [0, 1]² -> (point in [0, 1]², its density)."""
        h, w = self.shape
        n_marg, n_cond = h - 1, h * (w - 1)
        pw = self._weights(params, active)
        u = dr.clip(jt.Array2f(u), dr.epsilon(jt.Float), dr.one_minus_epsilon(jt.Float))
        ux, uy = u.x, u.y
        offset_marg = pw.slice_offset * n_marg

        def marginal(idx, mask):
            return self._lookup(self.marg_cdf, 0, offset_marg + idx, n_marg, pw, mask)

        if not self.normalized:
            uy = uy * marginal(n_marg - 1, active)
        row = dr.binary_search(0, n_marg - 1, lambda idx: marginal(idx, active) < uy)
        uy = uy - marginal(row - 1, active & (row > 0))
        offset_cond = pw.slice_offset * n_cond + row * (w - 1)
        r0, r1 = self._row_integrals(offset_cond, pw, active)
        y = self._sample_segment(uy, self.inv_patch_size[1], r0, r1)
        ux = ux * dr.lerp(r0, r1, y)
        col = dr.binary_search(0, w - 1, lambda idx: self._conditional(offset_cond, idx, y, pw, active) < ux)
        ux = ux - self._conditional(offset_cond, col - 1, y, pw, active & (col > 0))
        index = pw.slice_offset * (h * w) + row * w + col
        v00, v10, v01, v11 = self._corners(index, pw, active)
        c0, c1 = dr.lerp(v00, v01, y), dr.lerp(v10, v11, y)
        x = self._sample_segment(ux, self.inv_patch_size[0], c0, c1)
        point = jt.Array2f((jt.Float(jt.Int32(col)) + x) * float(self.patch_size[0]),
                           (jt.Float(jt.Int32(row)) + y) * float(self.patch_size[1]))
        return point, dr.lerp(c0, c1, x)

    def invert(self, p, params=(), active=True):
        """Mitsuba's invert_continuous: the u that sample() maps to p, and the density at p."""
        h, w = self.shape
        n_marg, n_cond = h - 1, h * (w - 1)
        pw = self._weights(params, active)
        ox, oy, f = self._patch(p)
        v00, v10, v01, v11 = self._corners(pw.slice_offset * (h * w) + oy * w + ox, pw, active)
        c0, c1 = dr.lerp(v00, v01, f.y), dr.lerp(v10, v11, f.y)
        pdf = dr.lerp(c0, c1, f.x)
        x = self._invert_segment(f.x, float(self.patch_size[0]), c0, c1)
        offset_cond = pw.slice_offset * n_cond + oy * (w - 1)
        x = x + self._conditional(offset_cond, ox - 1, f.y, pw, active & (ox > 0))
        r0, r1 = self._row_integrals(offset_cond, pw, active)
        x = x / dr.lerp(r0, r1, f.y)
        y = self._invert_segment(f.y, float(self.patch_size[1]), r0, r1)
        offset_marg = pw.slice_offset * n_marg
        y = y + self._lookup(self.marg_cdf, 0, offset_marg + oy - 1, n_marg, pw, active & (oy > 0))
        if not self.normalized:
            y = y / self._lookup(self.marg_cdf, 0, offset_marg + n_marg - 1, n_marg, pw, active)
        return jt.Array2f(x, y), pdf

    @staticmethod
    def _sample_segment(u, inv_width: float, v0, v1):
        """x ∈ [0, 1] with ∫₀ˣ lerp(v0, v1, t) dt · width = u (linear density on a segment)."""
        non_const = dr.abs(v0 - v1) > 1e-4 * (v0 + v1)
        divisor = dr.select(non_const, v0 - v1, v0 + v1)
        u = u * float(np.float32(2.0 * inv_width))
        u = dr.select(non_const, v0 - dr.safe_sqrt(dr.square(v0) + u * (v1 - v0)), u)
        return dr.select(divisor != 0, u / divisor, u)

    @staticmethod
    def _invert_segment(x, width: float, v0, v1):
        return x * dr.lerp(v0, v1, 0.5 * x) * width
