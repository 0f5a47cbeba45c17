"""Bicubic Bézier patches: reading them, evaluating them and tessellating them to a flatness bound.

A patch is 16 control points P[i, j] (i along u, j along v, both 0..3) and the surface

    S(u, v) = Σᵢ Σⱼ P[i, j] bᵢ(u) bⱼ(v),   bₖ(t) = C(3, k) tᵏ (1 - t)³⁻ᵏ   (Bernstein, degree 3).

Patch files are text: numbers separated by spaces or commas, 48 per patch (its 16 points x y z in the
order P[0, 0], P[0, 1], ..., P[0, 3], P[1, 0], ..., P[3, 3]); ``#`` starts a comment.

The tessellation is a uniform (n + 1) x (n + 1) grid in (u, v) per patch, split into two
triangles per cell, with n chosen so that every triangle stays within ``max_error`` of its
patch: a linear interpolant on a right triangle with legs h = 1/n is within
(1/2) R² M = (h²/4) M of a C² surface, R = h/√2 its circumradius and M a bound of the
second directional derivative per unit parameter length; for a Bézier patch
M ≤ max(|S_uu|, |S_vv|) + |S_uv| ≤ max(6 max|Δ²ᵤP|, 6 max|Δ²ᵥP|) + 9 max|ΔᵤΔᵥP| (the
derivatives are Bézier patches of the control points' differences, whose values lie in the
hull of their coefficients).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .files import parse_numbers, scene_error

#: Grid cells per side of a patch at most (2·512² triangles), and triangles of a shape at
#: most: bound the memory any input takes.
MAX_RESOLUTION = 512
MAX_TRIANGLES = 1 << 24


def bernstein(t: np.ndarray) -> np.ndarray:
    """(..., 4) cubic Bernstein values b₀..b₃ at t."""
    t = np.asarray(t, np.float64)[..., None]
    k = np.arange(4)
    return np.array([1, 3, 3, 1]) * t ** k * (1 - t) ** (3 - k)


def bernstein_derivative(t: np.ndarray) -> np.ndarray:
    """(..., 4) derivatives b₀'..b₃' at t: bₖ' = 3 (bₖ₋₁,₂ - bₖ,₂) in the quadratic basis."""
    t = np.asarray(t, np.float64)[..., None]
    q = np.concatenate([np.zeros_like(t), (1 - t) ** 2, 2 * t * (1 - t), t ** 2, np.zeros_like(t)], -1)
    return 3 * (q[..., :4] - q[..., 1:])


def evaluate(control: np.ndarray, u, v) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(S, S_u, S_v) of one patch (control (4, 4, 3)) at parameters u, v of any equal shape."""
    bu, bv = bernstein(u), bernstein(v)
    du, dv = bernstein_derivative(u), bernstein_derivative(v)
    s = np.einsum("...i,...j,ijk->...k", bu, bv, control)
    s_u = np.einsum("...i,...j,ijk->...k", du, bv, control)
    s_v = np.einsum("...i,...j,ijk->...k", bu, dv, control)
    return s, s_u, s_v


def normal(control: np.ndarray, u, v) -> np.ndarray:
    """Unit normal S_u × S_v / |S_u × S_v|. Where the patch is degenerate (a corner or edge
    collapsed to a point, as at a sphere's pole), the limit from inside: the normal at the
    point moved towards the patch centre by 10⁻⁴, 10⁻³, ... of the parameter square."""
    u, v = np.asarray(u, np.float64), np.asarray(v, np.float64)
    _, s_u, s_v = evaluate(control, u, v)
    n = np.cross(s_u, s_v)
    length = np.linalg.norm(n, axis=-1)
    scale = np.abs(control).max() + 1e-300
    for step in (1e-4, 1e-3, 1e-2, 1e-1):
        bad = length <= 1e-10 * scale * scale
        if not bad.any():
            break
        uu, vv = u[bad] + step * (0.5 - u[bad]), v[bad] + step * (0.5 - v[bad])
        _, a, b = evaluate(control, uu, vv)
        n[bad] = np.cross(a, b)
        length[bad] = np.linalg.norm(n[bad], axis=-1)
    return n / np.where(length > 0, length, 1.0)[..., None]


def curvature_bound(control: np.ndarray) -> float:
    """max(|S_uu|, |S_vv|) + |S_uv| over the patch, bounded from the control points."""
    d2u = control[2:] - 2 * control[1:-1] + control[:-2]
    d2v = control[:, 2:] - 2 * control[:, 1:-1] + control[:, :-2]
    duv = control[1:, 1:] - control[:-1, 1:] - control[1:, :-1] + control[:-1, :-1]
    norm = lambda a: float(np.linalg.norm(a, axis=-1).max())      # noqa: E731
    return max(6 * norm(d2u), 6 * norm(d2v)) + 9 * norm(duv)


def resolution(patches: np.ndarray, max_error: float) -> int:
    """Cells per side n, the same for all patches (so that shared edges meet without
    cracks), with (1/(4n²)) M ≤ max_error on each; at most MAX_RESOLUTION and
    MAX_TRIANGLES / 2 cells over all patches."""
    m = max(curvature_bound(c) for c in patches)
    n = math.ceil(math.sqrt(m / (4 * max_error))) if m > 0 else 1
    most = min(MAX_RESOLUTION, math.isqrt(MAX_TRIANGLES // (2 * len(patches))))
    return int(min(max(n, 1), max(most, 1)))


def error_bound(patches: np.ndarray, n: int) -> float:
    """The largest distance of an n x n tessellation from its patches (see the module doc)."""
    return max(curvature_bound(c) for c in patches) / (4 * n * n)


@dataclass
class Tessellation:
    positions: np.ndarray   # (V, 3) float64
    normals: np.ndarray     # (V, 3) float64, exact unit normals
    uvs: np.ndarray         # (V, 2) float64, the patch parameters
    faces: np.ndarray       # (F, 3) int64, counter-clockwise about S_u × S_v
    patch: np.ndarray       # (F,) patch of each face


def tessellate(patches: np.ndarray, n: int) -> Tessellation:
    """Each patch as an (n + 1)² grid of exact points, normals and (u, v); two triangles
    (00, 10, 11), (00, 11, 01) per cell, whose e1 × e2 points along S_u × S_v."""
    t = np.linspace(0.0, 1.0, n + 1)
    u, v = np.meshgrid(t, t, indexing="ij")                       # [i, j]: u = t[i], v = t[j]
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    c00, c10 = i * (n + 1) + j, (i + 1) * (n + 1) + j
    c01, c11 = c00 + 1, c10 + 1
    cell = np.concatenate([np.stack([c00, c10, c11], -1).reshape(-1, 3),
                           np.stack([c00, c11, c01], -1).reshape(-1, 3)])
    pos, nrm, faces = [], [], []
    for k, control in enumerate(patches):
        pos.append(evaluate(control, u, v)[0].reshape(-1, 3))
        nrm.append(normal(control, u, v).reshape(-1, 3))
        faces.append(cell + k * (n + 1) ** 2)
    uv = np.tile(np.stack([u, v], -1).reshape(-1, 2), (len(patches), 1))
    return Tessellation(np.concatenate(pos), np.concatenate(nrm), uv, np.concatenate(faces),
                        np.repeat(np.arange(len(patches)), len(cell)))


def as_patches(values, location: str) -> np.ndarray:
    """Numbers (48 per patch) as (P, 4, 4, 3) control points; SceneError naming the
    location and the patch for a count that is not a multiple of 48, a non-finite value
    or a patch whose control points are all equal (no surface)."""
    a = np.asarray(values, np.float64).reshape(-1)
    if a.size == 0 or a.size % 48:
        raise scene_error(location, f"Bézier patches need 48 numbers each (16 control points x, y, z), "
                                    f"got {a.size}")
    patches = a.reshape(-1, 4, 4, 3)
    for k, control in enumerate(patches):
        if not np.all(np.isfinite(control)):
            bad = control.reshape(16, 3)[~np.isfinite(control.reshape(16, 3)).all(axis=1)][0]
            raise scene_error(location, f"patch {k} has a non-finite control point {bad.tolist()}")
        if np.all(control == control[0, 0]):
            raise scene_error(location, f"patch {k} is degenerate: all 16 control points are "
                                        f"{control[0, 0].tolist()}")
    return patches


def read_patches(path) -> np.ndarray:
    """(P, 4, 4, 3) control points of a patch file."""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    return as_patches(parse_numbers(text, str(path)), str(path))
