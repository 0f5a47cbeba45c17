"""The strands of curves.xml: a tuft of 1000 cubic B-spline hairs and a ring of 2000 linear
curves ("grass") around it.

Curve files are Mitsuba's text format (``x y z r`` per control point, an empty line between
curves), which pbr reads as well. Each B-spline strand has 8 control points rising from a
root in the disk of radius 0.6 on the floor (y = 0) to a height in [0.5, 0.9] and bending
away from the centre (a quadratic arc, plus a seeded wobble); its radius tapers from 0.006
to 0.0025 (not to 0: Mitsuba 3.9.1's Embree crashed on strands tapering to 0). Each linear
strand has 5 points, rooted in the ring 0.6 < |xz| < 1.2, height [0.15, 0.35], radius 0.006
to 0.003. Every radius stays far below the centre line's radius of curvature (checked).
Seeded, so the files are the same on every machine. The scene measures ray-curve
intersection (pbr's own against Embree's round curves) and the hair BSDF.

    python -m benchmarks.scenes.curves         # -> benchmarks/results/cache/curves_{bspline,linear}.txt
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from pbr.io import atomic_output

from ._common import cache_path, is_fresh

BSPLINE_COUNT, BSPLINE_POINTS = 1000, 8
LINEAR_COUNT, LINEAR_POINTS = 2000, 5
FILES = {"bspline": "curves_bspline.txt", "linear": "curves_linear.txt"}


def strands(rng: np.random.Generator, count: int, points: int, r_root: tuple[float, float],
            height: tuple[float, float], radius: tuple[float, float]) -> np.ndarray:
    """(count, points, 4) control points x, y, z, r: arcs from roots in the annulus r_root
    (uniform by area), rising to ``height``, bending outwards by up to 0.4 of their height."""
    rho = np.sqrt(rng.uniform(r_root[0] ** 2, r_root[1] ** 2, count))
    phi = rng.uniform(0.0, 2.0 * np.pi, count)
    out = np.stack([np.cos(phi), np.zeros(count), np.sin(phi)], 1)
    root = rho[:, None] * out
    h = rng.uniform(*height, count)
    bend = rng.uniform(0.1, 0.4, count) * h
    t = np.linspace(0.0, 1.0, points)
    wobble = rng.normal(0.0, 0.01, (count, points, 3)) * t[None, :, None]
    p = (root[:, None] + (h[:, None] * t)[..., None] * np.array([0.0, 1.0, 0.0])
         + (bend[:, None] * t ** 2)[..., None] * out[:, None] + wobble)
    r = np.broadcast_to(np.linspace(*radius, points), (count, points))
    return np.concatenate([p, r[..., None]], 2)


def max_r_kappa(c: np.ndarray) -> float:
    """max over the control polygons of r / (radius of the circle through three consecutive
    points): a bound on r κ of the polygon's bends, which the curves follow."""
    a, b, d = c[:, :-2, :3], c[:, 1:-1, :3], c[:, 2:, :3]
    ab, bd, ad = (np.linalg.norm(x, axis=-1) for x in (b - a, d - b, d - a))
    area2 = np.linalg.norm(np.cross(b - a, d - a), axis=-1)        # 2 x triangle area
    kappa = 2.0 * area2 / (ab * bd * ad)                          # 1 / circumradius
    return float((kappa * c[:, 1:-1, 3]).max())


def write(path: Path, curves: np.ndarray) -> None:
    text = "\n\n".join("\n".join(" ".join(f"{v:.6f}" for v in row) for row in c) for c in curves) + "\n"
    with atomic_output(path) as tmp:
        Path(tmp).write_text(text)


def ensure() -> Path:
    """The B-spline curve file (and the linear one next to it), written if missing or older
    than this script."""
    rng = np.random.default_rng(23)
    sets = {"bspline": strands(rng, BSPLINE_COUNT, BSPLINE_POINTS, (0.0, 0.6), (0.5, 0.9), (0.006, 0.0025)),
            "linear": strands(rng, LINEAR_COUNT, LINEAR_POINTS, (0.6, 1.2), (0.15, 0.35), (0.006, 0.003))}
    for kind, curves in sets.items():
        path = cache_path(FILES[kind])
        if not is_fresh(path, Path(__file__).name):
            assert max_r_kappa(curves) < 0.2, kind      # r κ < 1: a well-defined tube
            write(path, curves)
    return cache_path(FILES["bspline"])


if __name__ == "__main__":
    print(ensure())
