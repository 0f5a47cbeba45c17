"""Multisample patterns and the box resolve.

Sample positions inside the pixel [0, 1)², the standard Direct3D patterns (offsets in
1/16 pixel from the centre): 1 sample at the centre; 4 on a rotated grid (no two share a
row or column, so near-horizontal and near-vertical edges get 4 coverage levels); 8 on
the standard sparse 8× pattern. The resolve is the box filter: the mean of a pixel's
samples.
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt

_OFFSETS_16 = {
    1: [(0, 0)],
    4: [(-2, -6), (6, -2), (-6, 2), (2, 6)],
    8: [(1, -3), (-1, 3), (5, 1), (-3, -5), (-5, 5), (-7, -1), (3, 7), (7, -7)],
}
SAMPLE_COUNTS = tuple(_OFFSETS_16)


def pattern(samples: int) -> list[tuple[float, float]]:
    """Sample positions (x, y) inside the pixel, [0, 1)²."""
    if samples not in _OFFSETS_16:
        raise ValueError(f"MSAA takes {', '.join(map(str, SAMPLE_COUNTS))} samples per pixel, got {samples}")
    return [(0.5 + dx / 16.0, 0.5 + dy / 16.0) for dx, dy in _OFFSETS_16[samples]]


def resolve(values, samples: int):
    """Box resolve: per pixel, the mean of its ``samples`` consecutive sample values."""
    if samples == 1:
        return values
    return dr.block_sum(values, samples) * (1.0 / samples)


def coverage(covered, samples: int):
    """Fraction of each pixel's samples that are covered (covered: jt.Bool, pixel-major)."""
    return resolve(dr.select(covered, jt.Float(1.0), 0.0), samples)
