"""Orthogonal-array sampler: every pair of dimensions stratified like a multi-jittered pattern."""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..registry import register
from .base import StratifyingSampler
from .permute import permute_kensler


def _is_prime(x: int) -> bool:
    """Mitsuba's test (trial division up to x/2; 0 and 1 count as prime, never reached)."""
    return all(x % i for i in range(2, x // 2 + 1))


@register("sampler", "orthogonal")
class OrthogonalSampler(StratifyingSampler):
    """Orthogonal-array samples (Jarosz et al. 2019), as Mitsuba's ``orthogonal``.

    ============  =======  =======  ==========================================================
    Parameter     Type     Default  Meaning
    ============  =======  =======  ==========================================================
    sample_count  integer  4        samples per pixel; rounded up to p² for the least prime
                                    p ≥ 2 with p² ≥ sample_count (warning when that changes it)
    strength      integer  2        strength t of the orthogonal array (≥ 2; t > 2 takes
                                    Bush's construction, which Mitsuba does not recommend)
    seed          integer  0        seed offset, added to the render's seed
    jitter        boolean  true     a uniform position within the substratum (else its centre)
    ============  =======  =======  ==========================================================

    Strength 2 (Bose): sample k of a pixel is row i = π(k) of the orthogonal array
    OA(p², p + 1, p, 2) with columns a₀ = i div p, a₁ = i mod p, a_j = (a₀ + (j − 1) a₁) mod p:
    any two of the columns 0 .. p take each of the p² value pairs once. Dimension j is
    (π_j(a_j) + (π'_j(a_k) + ξ)/p)/p with k the partner column (j ± 1): so any two
    dimensions among 0 .. p are stratified on the p × p grid, and each alone into p² intervals.
    next_2d is two next_1d. Dimension j + p repeats column j with other permutations.

    Strength t > 2 (Bush) follows Mitsuba's code exactly, digit order and all: it draws
    p² samples from an array of p^t rows, so it does not have the strength-t property.

    Differences from Mitsuba:

    - ``strength`` < 2 is refused (Mitsuba never returns).
    """

    def __init__(self, props):
        self.jitter = props.get_bool("jitter", True)
        # t < 2: Mitsuba's cycle walk over p^t < p² rows never ends (t = 0, 1) or wraps (t < 0)
        self.strength = props.get_int("strength", 2, min=2)
        self._read_common(props)
        if self.resolution ** self.strength > 0xFFFFFFFF:
            props.error(f"strength {self.strength}: {self.resolution}^{self.strength} array rows "
                        f"do not fit Mitsuba's 32-bit arithmetic")

    def round_sample_count(self, spp):
        p = 2
        while p * p < spp or not _is_prime(p):
            p += 1
        # Mitsuba's text, verbatim (sic: "primenumber")
        warning = None if p * p == spp else \
            f"Sample count should be the square of a primenumber, rounding to {p * p}"
        return p * p, warning

    def _prepare(self):
        self.resolution = 2
        while self.resolution ** 2 != self.sample_count:
            self.resolution += 1

    def sample_1d(self, stream, dimension, active):
        if self.strength != 2:
            return self._bush(stream, dimension, active)
        return self._bose(stream, dimension, active)

    def sample_2d(self, stream, dimension, active):
        # two next_1d, the second on the next dimension
        u = self.sample_1d(stream, dimension, active)
        stream.dimension = dimension + 2
        return jt.Array2f(u, self.sample_1d(stream, dimension + 1, active))

    def _bose(self, stream, j, active):
        p, seed = self.resolution, stream.seed
        i = permute_kensler(stream.sample % self.sample_count, self.sample_count, seed, active)
        a0 = i // p
        a1 = i - a0 * p
        k = dr.select((j % 2) > 0, j - 1, j + 1)
        a_ij = (a0 + (j - 1) * a1) % p
        a_ik = (a0 + (k - 1) * a1) % p
        a_ij, a_ik = dr.select(j == 0, a0, a_ij), dr.select(j == 0, a1, a_ik)
        a_ij, a_ik = dr.select(j == 1, a1, a_ij), dr.select(j == 1, a0, a_ik)
        stratum = permute_kensler(a_ij, p, seed * (j + 1) * 0x51633E2D, active)
        sub = permute_kensler(a_ik, p, seed * (j + 1) * 0x68BC21EB, active)
        return (jt.Float(stratum) + (jt.Float(sub) + stream.jitter(active)) / p) / p

    def _bush(self, stream, j, active):
        p, t, seed = self.resolution, self.strength, stream.seed
        rows = p ** t
        stm = rows // p
        i = permute_kensler(stream.sample, rows, seed, active)
        # Mitsuba's to_base_s: digit 0 is i − p·i (mod 2^32), digit l ≥ 1 the (l−1)-th base-p digit
        digits, tmp, q = [], i, i
        for _ in range(t):
            digits.append(tmp - q * p)
            tmp = q
            q = q // p
        phi = jt.UInt32(0)
        for c in reversed(digits):           # Horner: Σ_l digit_l · j^l
            phi = phi * j + c
        stratum = permute_kensler(phi % p, p, seed * (j + 1) * 0x51633E2D, active)
        sub = permute_kensler((i // p) % stm, stm, seed * (j + 1) * 0x68BC21EB, active)
        return (jt.Float(stratum) + (jt.Float(sub) + stream.jitter(active)) / stm) / p
