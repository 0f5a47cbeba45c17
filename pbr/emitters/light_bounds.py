"""Light bounds (pbrt-v4's LightBounds, DirectionCone): where a light is, how much it emits
and into which directions, and the importance of such bounds for a reference point.

A ``LightBounds`` holds k bounds as numpy arrays (host side, for building the light BVH);
``importance`` evaluates pbrt's ``LightBounds::Importance`` inside a kernel for bounds
gathered from per-node Dr.Jit arrays. Emission leaves a light in directions within
θ_o + θ_e of the axis w: θ_o bounds the surface normals (or a spot's full-intensity cone),
θ_e the spread about each of them (π/2 for a Lambertian surface).
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt


@dataclass
class LightBounds:
    """k bounds: boxes lo, hi (k, 3), axes w (k, 3) (unit), power phi (k,), cos θ_o and
    cos θ_e (k,), two_sided (k,): emission on both sides of the cone."""
    lo: np.ndarray
    hi: np.ndarray
    w: np.ndarray
    phi: np.ndarray
    cos_o: np.ndarray
    cos_e: np.ndarray
    two_sided: np.ndarray

    @staticmethod
    def of(lo, hi, w, phi, cos_o, cos_e, two_sided=False) -> "LightBounds":
        """Bounds from arrays or scalars broadcast to the number of boxes in lo."""
        lo = np.atleast_2d(np.asarray(lo, np.float64))
        k = len(lo)

        def col(v):
            return np.broadcast_to(np.asarray(v, np.float64), (k,)).copy()
        w = np.broadcast_to(np.asarray(w, np.float64), (k, 3))
        w = w / np.maximum(np.linalg.norm(w, axis=1, keepdims=True), 1e-30)
        return LightBounds(lo, np.atleast_2d(np.asarray(hi, np.float64)).copy(), w, col(phi),
                           col(cos_o), col(cos_e), np.broadcast_to(np.asarray(two_sided, bool), (k,)).copy())

    def __len__(self):
        return len(self.phi)

    @staticmethod
    def concatenate(items: list["LightBounds"]) -> "LightBounds":
        return LightBounds(*(np.concatenate([getattr(b, f) for b in items])
                             for f in ("lo", "hi", "w", "phi", "cos_o", "cos_e", "two_sided")))

    def take(self, idx) -> "LightBounds":
        return LightBounds(self.lo[idx], self.hi[idx], self.w[idx], self.phi[idx], self.cos_o[idx],
                           self.cos_e[idx], self.two_sided[idx])

    def union(self) -> "LightBounds":
        """One bounds holding all k (pbrt's Union, applied to a set at once)."""
        w, cos_o = bounding_cone(self.w, self.cos_o)
        return LightBounds(self.lo.min(0, keepdims=True), self.hi.max(0, keepdims=True), w[None],
                           np.array([self.phi.sum()]), np.array([cos_o]), np.array([self.cos_e.min()]),
                           np.array([bool(self.two_sided.any())]))


def bounding_cone(w, cos_theta):
    """A cone holding the cones (w_i, θ_i): axis the normalised Σ w_i, half-angle
    max_i(angle(axis, w_i) + θ_i), capped at π (the whole sphere if Σ w_i = 0). Conservative
    as pbrt's pairwise DirectionCone Union, and never wider for sets of normals."""
    if len(w) == 1:
        return np.asarray(w[0], np.float64), float(cos_theta[0])
    axis = np.asarray(w, np.float64).sum(0)
    length = np.linalg.norm(axis)
    if length < 1e-9:
        return np.array([0.0, 0.0, 1.0]), -1.0
    axis = axis / length
    theta = np.arccos(np.clip(w @ axis, -1.0, 1.0)) + np.arccos(np.clip(cos_theta, -1.0, 1.0))
    theta_max = float(theta.max())
    return axis, (-1.0 if theta_max >= np.pi else float(np.cos(theta_max)))


@dataclass
class NodeBounds:
    """Light bounds of a batch of lanes, gathered from per-node arrays."""
    lo: object          # jt.Array3f
    hi: object          # jt.Array3f
    w: object           # jt.Array3f
    phi: object         # jt.Float
    cos_o: object       # jt.Float
    cos_e: object       # jt.Float
    two_sided: object   # jt.Bool


def _cos_sub(sin_a, cos_a, sin_b, cos_b):
    """cos(max(a − b, 0))."""
    return dr.select(cos_a > cos_b, 1.0, dr.fma(cos_a, cos_b, sin_a * sin_b))


def _sin_sub(sin_a, cos_a, sin_b, cos_b):
    """sin(max(a − b, 0))."""
    return dr.select(cos_a > cos_b, 0.0, dr.fma(sin_a, cos_b, -cos_a * sin_b))


def _safe_sin(cos):
    return dr.sqrt(dr.maximum(1.0 - dr.square(cos), 0.0))


def importance(b: NodeBounds, p, n):
    """pbrt's LightBounds::Importance at point p with normal n (0: in a medium):
    Φ cos θ' / max(d², |diag|/2) · cos θ'_i, where θ' = max(θ_w − θ_o − θ_b, 0) is the smallest
    angle between the cone of emission and the direction to p, θ_b the half-angle the box
    subtends at p, θ_w the angle between w and p − centre; 0 when θ' >= θ_e."""
    pc = 0.5 * (b.lo + b.hi)
    to_p = p - pc
    d2_raw = dr.squared_norm(to_p)
    d2 = dr.maximum(d2_raw, 0.5 * dr.norm(b.hi - b.lo))
    wi = dr.select(d2_raw > 0, to_p * dr.rsqrt(d2_raw), jt.Array3f(0.0, 0.0, 1.0))
    cos_w = dr.dot(b.w, wi)
    cos_w = dr.select(b.two_sided, dr.abs(cos_w), cos_w)
    sin_w = _safe_sin(cos_w)

    # θ_b: the cone of directions from p to the box's bounding sphere (all if p is inside)
    r2 = 0.25 * dr.squared_norm(b.hi - b.lo)
    inside = d2_raw <= r2
    cos_b = dr.select(inside, -1.0, dr.sqrt(dr.maximum(1.0 - r2 / dr.select(inside, 1.0, d2_raw), 0.0)))
    sin_b = _safe_sin(cos_b)

    sin_o = _safe_sin(b.cos_o)
    cos_x = _cos_sub(sin_w, cos_w, sin_o, b.cos_o)
    sin_x = _sin_sub(sin_w, cos_w, sin_o, b.cos_o)
    cos_p = _cos_sub(sin_x, cos_x, sin_b, cos_b)
    value = b.phi * cos_p / d2

    # cos θ_i at a surface, reduced by θ_b: cos(max(θ_i − θ_b, 0))
    cos_i = dr.abs(dr.dot(wi, n))
    at_surface = dr.squared_norm(n) > 0
    value = dr.select(at_surface, value * _cos_sub(_safe_sin(cos_i), cos_i, sin_b, cos_b), value)
    return dr.select(cos_p > b.cos_e, dr.maximum(value, 0.0), 0.0)
