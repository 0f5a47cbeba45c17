"""Progressive multi-jittered (0, 2) point sets with blue-noise selection (pmj02bn), generated.

Christensen, Kensler and Kilpatrick, "Progressive Multi-Jittered Sample Sequences" (EGSR
2018): a pmj02 sequence is a progressive (0, 2)-sequence in base 2 (its first 2^k points are
a (0, k, 2)-net: every elementary interval [a/2^j, (a+1)/2^j) × [b/2^(k−j), (b+1)/2^(k−j))
holds one point) whose points are jittered within their strata; pmj02bn picks each new
point, among random candidates that keep these properties, the one farthest from the points
before it (best candidate). pbrt-v4 ships such sets as tables; here they are generated.

Construction (equivalent to an Owen-scrambled Sobol' (0, 2)-sequence whose free digits are
chosen for blue noise instead of at random): in Owen scrambling point i's first k digits in a
coordinate are fixed by the points before it, the rest are free. Going from 2^L to 2^(L+1)
points, new point i (2^L ≤ i < 2^(L+1)) shares its interval of width 2^−L in x with point
i − 2^L and in y with the earlier point whose unscrambled Sobol' value (dimension 1, the
Pascal matrix) has the same L leading bits; it takes the other half of each of those
intervals. Any position in that cell of side 2^−(L+1) keeps every prefix a (0, k, 2)-net (the
free digits are Owen's unvisited tree nodes); the candidates are uniform in the cell and the
one with the largest toroidal distance to the earlier points is kept. Point 0 is uniform.
Positions are truncated to 24 fraction bits, exact in float32, so they stay in their cells.

The selection has less room than Christensen et al.'s, where a new point may take any free
stratum that keeps the net property: here its strata of side 2^−(L+1) are fixed by Sobol's
pairing, and only the position within them is chosen. Measured (tests/test_samplers_qmc.py):
the mean nearest-neighbour distance of the first 16 points is 0.76/√16 against 0.67/√16 with
one random candidate; at 64 points 0.67 against 0.64.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

#: Points per set: the largest sample count pmj02bn supports (pbrt-v4's tables hold 2^16).
LOG2_POINTS = 12
#: Sets: one for the pixel positions, one per 2D draw before the draws reuse them (pbrt-v4's nPMJ02bnSets).
SETS = 5
#: Best-candidate candidates per point.
CANDIDATES = 8
#: Seeds of the sets' random generators.
SEED = 0x706D6A30


def _unscrambled_sobol(log2_count: int) -> tuple[np.ndarray, np.ndarray]:
    """The leading ``log2_count`` bits of Sobol' dimensions 0 and 1 of points 0 .. 2^log2_count − 1."""
    n = 1 << log2_count
    i = np.arange(n, dtype=np.uint64)
    x = np.zeros(n, dtype=np.uint64)
    y = np.zeros(n, dtype=np.uint64)
    v = 1 << (log2_count - 1)          # Pascal column 0, as an integer of log2_count bits
    for k in range(log2_count):
        bit = (i >> np.uint64(k)) & np.uint64(1)
        x |= bit << np.uint64(log2_count - 1 - k)
        y ^= bit * np.uint64(v)
        v ^= v >> 1
    return x, y


def _best_candidate(candidates: np.ndarray, points: np.ndarray) -> np.ndarray:
    """The candidate (rows of ``candidates``) farthest from its nearest point (toroidal distance)."""
    d = np.abs(candidates[:, None, :] - points[None, :, :])
    d = np.minimum(d, 1.0 - d)
    nearest = np.min(np.sum(d * d, axis=2), axis=1)
    return candidates[np.argmax(nearest)]


class _Grid:
    """The points' indices bucketed in g × g square cells, at most ``cap`` per cell."""

    def __init__(self, g: int, cap: int, points: np.ndarray):
        self.g, self.points = g, points
        self.cells = np.full((g, g, cap), -1, dtype=np.int64)
        self.count = np.zeros((g, g), dtype=np.int64)

    def insert(self, i: int) -> None:
        cx, cy = (int(c * self.g) for c in self.points[i])
        self.cells[cx, cy, self.count[cx, cy]] = i
        self.count[cx, cy] += 1

    def near(self, x: float, y: float) -> np.ndarray:
        """The points in the 5 × 5 cells around the cell of (x, y) (wrapping around)."""
        around = np.arange(-2, 3)
        cx, cy = int(x * self.g), int(y * self.g)
        near = self.cells[np.ix_((cx + around) % self.g, (cy + around) % self.g)].ravel()
        return self.points[near[near >= 0]]


def generate_pmj02bn(log2_count: int, seed) -> np.ndarray:
    """2^log2_count pmj02bn points ((n, 2) float64 in [0, 1)), from a seeded generator.

    The nearest earlier point is looked up in a grid of 2^⌊L/2⌋ square cells per axis while
    going from 2^L to 2^(L+1) points: each cell is an elementary interval of the (0, L, 2)-net,
    so it holds at least one earlier point (nearest distance ≤ √2 cells) and at most 4 by the
    end of the level, and the 5 × 5 cells around a candidate hold every point within 2 cells.
    """
    rng = np.random.default_rng(seed)
    n = 1 << log2_count
    _, y_sobol = _unscrambled_sobol(log2_count)
    points = np.empty((n, 2))
    points[0] = rng.random(2)
    for level in range(log2_count):
        half = 1 << level
        prefix = (y_sobol >> np.uint64(log2_count - level)).astype(np.int64)
        y_partner = np.empty(half, dtype=np.int64)
        y_partner[prefix[:half]] = np.arange(half)
        grid = _Grid(1 << (level // 2), 4, points)
        for i in range(half):
            grid.insert(i)
        scale = float(2 << level)
        for i in range(half, 2 * half):
            cell_x = int(points[i - half, 0] * scale) ^ 1
            cell_y = int(points[y_partner[prefix[i]], 1] * scale) ^ 1
            candidates = (np.array([cell_x, cell_y]) + rng.random((CANDIDATES, 2))) / scale
            points[i] = _best_candidate(candidates, grid.near(*candidates[0]))
            grid.insert(i)
    return np.floor(points * 2.0 ** 24) * 2.0 ** -24


@lru_cache(maxsize=None)
def pmj02bn_sets(log2_count: int = LOG2_POINTS, sets: int = SETS) -> np.ndarray:
    """``sets`` independent pmj02bn sets of 2^log2_count points: (sets, n, 2) float32, cached
    for the process."""
    return np.stack([generate_pmj02bn(log2_count, (SEED, s)) for s in range(sets)]).astype(np.float32)
