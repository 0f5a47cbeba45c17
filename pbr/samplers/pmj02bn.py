"""PMJ02BN sampler: progressive multi-jittered (0, 2) points with blue-noise selection."""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import jit as jt
from ..registry import register
from .base import PixelSampler
from .bits import blue_noise, hash_words, low
from .permute import permute_kensler
from .pmj02 import LOG2_POINTS, SETS, pmj02bn_sets
from .qmc import ONE_MINUS_EPSILON

MAX_SAMPLES = 1 << LOG2_POINTS


def _below_one(x):
    return dr.select(x < 1.0, x, ONE_MINUS_EPSILON)


@register("sampler", "pmj02bn")
class PMJ02BNSampler(PixelSampler):
    """pmj02bn samples (Christensen et al. 2018), as pbrt-v4's ``PMJ02BNSampler``.

    ============  =======  =======  ==========================================================
    Parameter     Type     Default  Meaning
    ============  =======  =======  ==========================================================
    sample_count  integer  4        samples per pixel N ≤ 4096 (best a power of 4: others warn)
    seed          integer  0        seed of the shuffles and rotations, combined with the
                                    render's seed
    ============  =======  =======  ==========================================================

    Five sets of 4096 pmj02bn points are generated once per process (pbr.samplers.pmj02: every
    prefix of 2^k points is a (0, k, 2)-net, the points chosen for blue noise). Coordinates
    0, 1 (the position in the pixel): set 0 spread over a tile of t × t pixels, t² = 4096 / 4^⌈log₄ N⌉,
    each pixel taking, in order, the first N points that fall in it, scaled to the pixel; so the
    pixel positions of neighbouring pixels are stratified together. 2D draw at coordinate d:
    point k of set (d/2) mod 5, for d/2 ≥ 5 point π(k) (Kensler's permutation seeded by hash(x, y,
    d, seed)), Cranley-Patterson rotated (mod 1) by a per-pixel offset that is blue noise over the
    pixels (pbr.samplers.bits.blue_noise, seeded by (d, seed), in place of pbrt's blue-noise
    texture). 1D draw: (π(k) + δ)/N, δ the blue-noise offset. The N points of a pixel in a 2D draw
    form a (0, log₂ N, 2)-net for N a power of two, rotated.

    Differences from pbrt-v4:

    - The point sets are generated (pbrt ships tables): an Owen-scrambled Sobol' (0, 2)-sequence
      whose free digits are picked by best candidate (8 per point) for blue noise, weaker than
      Christensen's (mean nearest-neighbour spacing of 16 points 0.76/√N against 0.67 with
      random choice).
    - The per-pixel rotations are hashed blue-noise values (pbrt's BlueNoiseSample, not its
      texture).
    """

    def __init__(self, props):
        self._read_common(props)

    def round_sample_count(self, spp):
        log4 = (spp.bit_length() - 1) // 2
        warning = None if spp == 1 << (2 * log4) else \
            f"pmj02bn sampling is best with a power of 4 samples per pixel (1, 4, 16, 64, ...), got {spp}"
        return spp, warning

    def _prepare(self, error):
        if self.sample_count > MAX_SAMPLES:
            error(f"pmj02bn supports at most {MAX_SAMPLES} samples per pixel, got {self.sample_count}")
        sets = pmj02bn_sets()
        self._set_x = jt.floats(sets[..., 0].ravel())
        self._set_y = jt.floats(sets[..., 1].ravel())
        self.tile, pixel_samples = pixel_tile(sets[0].astype(np.float64), self.sample_count)
        self._pixel_x = jt.floats(pixel_samples[:, 0])
        self._pixel_y = jt.floats(pixel_samples[:, 1])

    def _pixel_position(self, stream):
        t = self.tile
        offset = ((stream.x % t) + (stream.y % t) * t) * self.sample_count + stream.sample
        return jt.Array2f(dr.gather(jt.Float, self._pixel_x, offset), dr.gather(jt.Float, self._pixel_y, offset))

    def _shuffled(self, stream, dimension):
        seed = low(hash_words(stream.x, stream.y, dimension, stream.seed))
        return permute_kensler(stream.sample, self.sample_count, seed)

    def _rotation(self, stream, dimension):
        return blue_noise(stream.x, stream.y, low(hash_words(dimension, stream.seed)))

    def sample_1d(self, stream, dimension):
        k = jt.Float(self._shuffled(stream, dimension))
        return _below_one((k + self._rotation(stream, dimension)) * (1.0 / self.sample_count))

    def sample_2d(self, stream, dimension):
        d = jt.UInt32(dimension)
        instance = d // 2
        index = dr.select(instance >= SETS, self._shuffled(stream, d), stream.sample)
        offset = (instance % SETS) * MAX_SAMPLES + index
        u = jt.Array2f(dr.gather(jt.Float, self._set_x, offset), dr.gather(jt.Float, self._set_y, offset))
        u += jt.Array2f(self._rotation(stream, d), self._rotation(stream, d + 1))
        u = dr.select(u >= 1.0, u - 1.0, u)
        u = jt.Array2f(_below_one(u.x), _below_one(u.y))
        return dr.select(d == 0, self._pixel_position(stream), u)


def pixel_tile(points: np.ndarray, spp: int) -> tuple[int, np.ndarray]:
    """-> (t, positions): ``points`` (a pmj02bn set, (n, 2)) spread over t × t pixels, t² = n /
    4^⌈log₄ spp⌉; pixel (x, y) of the tile takes, in order, the first ``spp`` points that fall in
    it, as positions within the pixel at rows ((x + y t) spp + k)."""
    log4_points = (len(points).bit_length() - 1) // 2
    log4_spp = ((spp - 1).bit_length() + 1) // 2
    t = 1 << (log4_points - log4_spp)
    scaled = points * t
    cell = np.floor(scaled).astype(np.int64)
    pixel = cell[:, 0] + cell[:, 1] * t
    # rank of each point among the earlier points in its pixel
    order = np.argsort(pixel, kind="stable")
    first = np.searchsorted(pixel[order], np.arange(t * t))
    rank = np.empty(len(points), dtype=np.int64)
    rank[order] = np.arange(len(points)) - first[pixel[order]]
    keep = rank < spp
    positions = np.zeros((t * t * spp, 2), dtype=np.float32)
    positions[pixel[keep] * spp + rank[keep]] = (scaled - cell)[keep]
    return t, positions
