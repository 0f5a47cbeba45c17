"""Perspective-correct barycentric interpolation.

Screen-space barycentrics λ_k = E_{k+1,k+2}(p)/A interpolate linearly in the image only
what is affine in it: z_ndc and 1/w. An attribute a that is affine on the triangle in
space (position, normal, uv) is interpolated with the perspective-correct weights

    μ_k = (λ_k / w_k) / Σ_j (λ_j / w_j),    a(p) = Σ_k μ_k a_k,

which are the barycentrics of the surface point seen through p. A near-plane piece maps
them to its source triangle by its vertex weights q: b = Σ_k μ_k q_k.
"""
from __future__ import annotations

import drjit as dr

from .setup import edge_value, NEGATED


def screen_barycentrics(s, p_x, p_y):
    """(λ0, λ1, λ2) of gathered setups s at points p, in the setup's (possibly swapped) order."""
    e = [edge_value(p_x, p_y, s.edge_o[k], s.edge_d[k], (s.flags & NEGATED[k]) != 0) for k in range(3)]
    return [e[1] * s.inv_area, e[2] * s.inv_area, e[0] * s.inv_area]


def perspective_correct(s, lam):
    """μ from λ (module docstring), returned in the triangle's original vertex order."""
    a = [lam[k] * s.inv_w[k] for k in range(3)]
    inv = 1.0 / (a[0] + a[1] + a[2])
    mu = [a[k] * inv for k in range(3)]
    return [mu[0], dr.select(s.swapped, mu[2], mu[1]), dr.select(s.swapped, mu[1], mu[2])]


def to_source(mu, q):
    """Barycentrics of the source triangle from those of a piece with vertex weights q."""
    b = q[0] * mu[0] + q[1] * mu[1] + q[2] * mu[2]
    return [b.x, b.y, b.z]


def interpolate(values, b):
    """Σ_k b_k values_k for three per-vertex values (any jt array type)."""
    return dr.fma(values[0], b[0], dr.fma(values[1], b[1], values[2] * b[2]))
