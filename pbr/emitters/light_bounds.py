"""Light bounds (pbrt-v4's LightBounds, DirectionCone): where a light is, how much it emits
and into which directions, and the importance of such bounds for a reference point.

A ``LightBounds`` holds k bounds as numpy arrays (host side, for building the light BVH);
``pack`` lays bounds out for a kernel and ``importance`` evaluates pbrt's
``LightBounds::Importance`` there for bounds gathered from such rows. Emission leaves a light in directions within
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

        def filled(v, shape, dtype=np.float64):     # v broadcast to shape, a new array
            out = np.empty(shape, dtype)
            out[...] = np.asarray(v, dtype)
            return out
        w = filled(w, (k, 3))
        w /= np.maximum(np.sqrt(np.add.reduce(w * w, axis=1, keepdims=True)), 1e-30)   # |w|
        return LightBounds(lo, np.atleast_2d(np.asarray(hi, np.float64)).copy(), w, filled(phi, k),
                           filled(cos_o, k), filled(cos_e, k), filled(two_sided, k, bool))

    def __len__(self):
        return len(self.phi)

    @staticmethod
    def concatenate(items: list["LightBounds"]) -> "LightBounds":
        return LightBounds(*(np.concatenate([getattr(b, f) for b in items])
                             for f in ("lo", "hi", "w", "phi", "cos_o", "cos_e", "two_sided")))

    def take(self, idx) -> "LightBounds":
        return LightBounds(self.lo[idx], self.hi[idx], self.w[idx], self.phi[idx], self.cos_o[idx],
                           self.cos_e[idx], self.two_sided[idx])

    def put(self, idx, items: "LightBounds"):
        """Set bounds idx to those of items (as many)."""
        for f in ("lo", "hi", "w", "phi", "cos_o", "cos_e", "two_sided"):
            getattr(self, f)[idx] = getattr(items, f)


def bounding_cones(w, cos_theta):
    """Per set i of cones (w_ij, θ_ij) (w: (n, m, 3), cos_theta: (n, m)), a cone holding
    them: axis the normalised Σ_j w_ij, half-angle max_j(angle(axis, w_ij) + θ_ij), capped
    at π (the whole sphere if Σ_j w_ij = 0). Conservative as pbrt's pairwise DirectionCone
    Union, and never wider for sets of normals. -> axes (n, 3), cosines (n,)."""
    axis = w.sum(1)
    length = np.sqrt(axis[:, 0] * axis[:, 0] + axis[:, 1] * axis[:, 1] + axis[:, 2] * axis[:, 2])
    none = length < 1e-9
    axis = axis / np.where(none, 1.0, length)[:, None]
    theta = np.arccos(np.clip(np.matmul(w, axis[:, :, None])[..., 0], -1.0, 1.0)) \
        + np.arccos(np.clip(cos_theta, -1.0, 1.0))
    theta_max = theta.max(1)
    cos_max = np.where(theta_max >= np.pi, -1.0, np.cos(theta_max))
    axis[none] = (0.0, 0.0, 1.0)
    return axis, np.where(none, -1.0, cos_max)


# Packed bounds: three float32 quadruples per bounds, so that a kernel fetches them with three
# packet gathers and nothing it can compute once per bounds is recomputed per lane:
#   [c_x, c_y, c_z, h]  box centre, h = |hi − lo| / 2 (bounding sphere radius, d² floor)
#   [w_x, w_y, w_z, ±Φ]  cone axis, power (negative: two-sided)
#   [cos θ_o, sin θ_o, cos θ_e, link]  link: a uint32 for the owner's use, as a float's bits
PACKED = 12


def pack(lb: LightBounds, link) -> np.ndarray:
    """(k, PACKED) float32 rows of lb and the k uint32 links."""
    rows = np.zeros((len(lb), PACKED), np.float32)
    rows[:, 0:3] = 0.5 * (lb.lo + lb.hi)
    rows[:, 3] = 0.5 * np.linalg.norm(lb.hi - lb.lo, axis=1)
    rows[:, 4:7] = lb.w
    rows[:, 7] = np.where(lb.two_sided, -lb.phi, lb.phi)
    rows[:, 8] = lb.cos_o
    rows[:, 9] = np.sqrt(np.maximum(1.0 - np.square(lb.cos_o), 0.0))
    rows[:, 10] = lb.cos_e
    rows[:, 11] = np.asarray(link, np.uint32).view(np.float32)
    return rows


@dataclass
class PackedBounds:
    """Light bounds of a batch of lanes, three packet gathers of packed rows."""
    centre_h: object     # jt.Array4f
    w_phi: object        # jt.Array4f
    cones_link: object   # jt.Array4f

    @staticmethod
    def gather(buffer, row, active) -> "PackedBounds":
        """Row `row` of a flat buffer of packed rows (three Array4f each from 3·row)."""
        base = 3 * row
        return PackedBounds(*(dr.gather(jt.Array4f, buffer, base + k, active) for k in range(3)))

    @property
    def link(self):
        return dr.reinterpret_array(jt.UInt32, self.cones_link.w)


@dataclass
class Shading:
    """The reference point of importance: p, normal n (0: in a medium), whether at a surface."""
    p: object            # jt.Array3f
    n: object            # jt.Array3f
    at_surface: object   # jt.Bool

    @staticmethod
    def of(it) -> "Shading":
        return Shading(it.p, it.n, dr.squared_norm(it.n) > 0)


def _cos_sub(sin_a, cos_a, sin_b, cos_b):
    """cos(max(a − b, 0))."""
    return dr.select(cos_a > cos_b, 1.0, dr.fma(cos_a, cos_b, sin_a * sin_b))


def _sin_sub(sin_a, cos_a, sin_b, cos_b):
    """sin(max(a − b, 0))."""
    return dr.select(cos_a > cos_b, 0.0, dr.fma(sin_a, cos_b, -cos_a * sin_b))


def _safe_sin(cos):
    return dr.sqrt(dr.maximum(dr.fma(-cos, cos, 1.0), 0.0))


def importance(b: PackedBounds, x: Shading, two_sided: bool = True):
    """pbrt's LightBounds::Importance at x.p with normal x.n:
    Φ cos θ' / max(d², |diag|/2) · cos θ'_i, where θ' = max(θ_w − θ_o − θ_b, 0) is the smallest
    angle between the cone of emission and the direction to p, θ_b the half-angle the box
    subtends at p, θ_w the angle between w and p − centre; 0 when θ' >= θ_e. Angles are
    subtracted by cos(a − b) = cos a cos b + sin a sin b, sin(a − b) = sin a cos b − cos a sin b.
    For p inside the box's bounding sphere θ_b = π and every cosine factor is 1, whatever the
    direction to p (so d = 0 needs no special case). two_sided=False: no bounds is two-sided
    (Φ >= 0 in all), which spares the test."""
    c, h = jt.Array3f(b.centre_h.x, b.centre_h.y, b.centre_h.z), b.centre_h.w
    w, phi = jt.Array3f(b.w_phi.x, b.w_phi.y, b.w_phi.z), b.w_phi.w
    cos_o, sin_o, cos_e = b.cones_link.x, b.cones_link.y, b.cones_link.z
    to_p = x.p - c
    d2_raw = dr.squared_norm(to_p)
    d2 = dr.maximum(d2_raw, h)
    inside = d2_raw <= h * h
    inv_d = dr.rsqrt(dr.select(inside, 1.0, d2_raw))
    cos_w = dr.dot(w, to_p) * inv_d
    if two_sided:
        cos_w = dr.select(phi < 0, dr.abs(cos_w), cos_w)
        phi = dr.abs(phi)
    sin_w = _safe_sin(cos_w)

    # θ_b: sin θ_b = h / d, the cone of directions from p to the bounding sphere
    sin_b = dr.select(inside, 0.0, h * inv_d)
    cos_b = dr.select(inside, -1.0, _safe_sin(sin_b))

    cos_x = _cos_sub(sin_w, cos_w, sin_o, cos_o)
    sin_x = _sin_sub(sin_w, cos_w, sin_o, cos_o)
    cos_p = _cos_sub(sin_x, cos_x, sin_b, cos_b)
    value = phi * cos_p / d2

    # cos θ_i at a surface, reduced by θ_b: cos(max(θ_i − θ_b, 0))
    cos_i = dr.abs(dr.dot(to_p, x.n)) * inv_d
    value = dr.select(x.at_surface, value * _cos_sub(_safe_sin(cos_i), cos_i, sin_b, cos_b), value)
    return dr.select(cos_p > cos_e, dr.maximum(value, 0.0), 0.0)
