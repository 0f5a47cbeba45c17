"""Samplers that stratify the samples of a pixel (Mitsuba's Sampler / PCG32Sampler).

Such a sampler gives every pixel (a *sequence*) a set of ``sample_count`` points in the unit
hypercube, consumed one dimension (``next_1d``) or one pair (``next_2d``) at a time. A lane
of the render holds sample ``k`` of a pixel; its value in dimension ``d`` is point
π_d(k) of the pixel's stratified set, where π_d is a pseudorandom permutation of
0 .. sample_count-1 seeded by (pixel, d). A pixel's samples therefore share one
stratification whichever passes they fall in, and different dimensions are decorrelated by
their different permutations. A PCG32 stream per lane adds the jitter within a stratum.

As in Mitsuba (vectorised render, one pass of spp samples):

* the sequence of pixel q is q·spp, its permutation seed tea(base_seed, q·spp + seed)₀;
* the jitter stream of sample k of pixel q is PCG32 seeded tea(base_seed + seed, q·spp + k);
* ``seed`` is the render's seed, added to the sampler's own ``seed`` parameter (base_seed);
* dimension d permutes with the pixel seed + d (multijitter, orthogonal, as Mitsuba) or
  tea(pixel seed, d) (stratified, ldsampler: Mitsuba's seed + d correlates their
  dimensions, see :func:`dimension_seed`).

The seeds are kernel parameters (``dr.opaque``), so a new seed or pass reuses the kernel.
"""
from __future__ import annotations

import copy
import warnings
from dataclasses import dataclass

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from .permute import sample_tea_32


def opaque_u32(value):
    """A seed as a kernel parameter: a Python int made opaque, a jt.UInt32 as it is."""
    return dr.opaque(jt.UInt32, value) if isinstance(value, int) else jt.UInt32(value)


_U32 = 0xFFFFFFFF


def dimension_seed(seed, dimension):
    """The permutation seed of ``dimension`` for pixel seed ``seed`` (stratified, ldsampler):
    tea(seed, d)₀, a 4-round TEA hash.

    Mitsuba's stratified and ldsampler use seed + d (:func:`mitsuba_dimension_seed`). Their
    permutations see little of a small change of the seed (Kensler's hash mixes the low seed
    bits by one XOR; permute's TEA runs 2 rounds), so nearby dimensions get related
    permutations: x₀ and x₂ of an ldsampler pixel correlate at −0.25, and Mitsuba's ldsampler
    renders soft shadows 5 % too bright or too dark at 4096 spp (against independent; the
    stratified sampler's consecutive 1D dimensions give E[x_d x_(d+1)] = 0.2486). Hashed, the
    dimensions are jointly uniform (tests/test_samplers.py).
    """
    return sample_tea_32(seed, dimension)[0]


def mitsuba_dimension_seed(seed, dimension):
    """Mitsuba's permutation seed of ``dimension``: seed + d (see :func:`dimension_seed`)."""
    return seed + dimension


@dataclass
class SampleStream:
    """Per-lane state of a stratifying sampler (loop state: a dataclass of Dr.Jit arrays)."""
    sampler: object    # the plugin: sample_count, jitter and the construction (static)
    rng: object        # jt.PCG32, the jitter (None for samplers without jitter)
    sample: object     # jt.UInt32, index of the lane's sample in its pixel (Mitsuba's current_sample_index)
    seed: object       # jt.UInt32, the pixel's permutation seed (Mitsuba's m_permutation_seed)
    dimension: object  # jt.UInt32, index of the next dimension

    def next_1d(self, active=True):
        d = self.dimension
        self.dimension = d + 1
        return self.sampler.sample_1d(self, d, active)

    def next_2d(self, active=True):
        d = self.dimension
        self.dimension = d + 1
        return self.sampler.sample_2d(self, d, active)

    #: The integrators' name for one uniform number (jt.PCG32's).
    next_float32 = next_1d

    def jitter(self, active=True):
        """A uniform offset within a stratum, or its centre 0.5 without ``jitter``."""
        if not self.sampler.jitter:
            return jt.Float(0.5)
        return self.rng.next_float32(active) if active is not True else self.rng.next_float32()

    def advance(self, step: int = 1):
        """On to the lane's sample ``sample + step``, dimension 0 (Mitsuba's advance with
        samples_per_wavefront = step)."""
        self.sample = self.sample + step
        self.dimension = dr.zeros(jt.UInt32, dr.width(self.sample))


def with_sample_count(sampler, spp: int):
    """A copy of a sampler (one with ``_set_sample_count``) for ``spp`` samples per pixel; the
    sampler itself if it already has them. A count its construction cannot take is a
    ValueError naming the sampler's location."""
    if spp == sampler.sample_count:
        return sampler
    other = copy.copy(sampler)

    def error(message):
        raise ValueError(f"{sampler.location}: {message}")
    other._set_sample_count(int(spp), error)
    return other


class StratifyingSampler:
    """Common parameters of the stratifying samplers: ``sample_count`` (rounded by
    ``round_sample_count``, with a warning) and ``seed``."""
    modes = ALL_MODES

    jitter: bool = True
    uses_rng: bool = True   # PCG32Sampler in Mitsuba

    def _read_common(self, props):
        self.id = props.id
        self.location = props.location
        self.seed = props.get_int("seed", 0, min=0, max=_U32)
        self._set_sample_count(props.get_int("sample_count", 4, min=0, max=_U32), props.error)

    # -- sample count ---------------------------------------------------------------------------

    def round_sample_count(self, spp: int) -> tuple[int, str | None]:
        """-> (the count the construction needs for ``spp``, Mitsuba's warning or None)."""
        raise NotImplementedError

    def _set_sample_count(self, spp: int, error):
        count, warning = self.round_sample_count(spp)
        if count > _U32:
            error(f"sample_count {spp} rounds to {count}, more than 2^32 - 1")
        if warning is not None:
            warnings.warn(f"{self.location}: {warning}", stacklevel=3)
        self.sample_count = count
        self._prepare()

    def _prepare(self):
        """Precompute what the construction needs for ``self.sample_count``."""

    def with_sample_count(self, spp: int) -> "StratifyingSampler":
        """This sampler for a render of ``spp`` samples per pixel (Mitsuba's set_sample_count,
        on a copy): rounded as the construction requires, with the same warning."""
        return with_sample_count(self, spp)

    # -- streams ----------------------------------------------------------------------------------

    def stream(self, seed: int, sequence, sample, lane) -> SampleStream:
        """The sample stream of lanes that hold sample ``sample`` (jt.UInt32) of sequence
        ``sequence`` (jt.UInt32), with jitter stream ``lane`` (jt.UInt64; Mitsuba's wavefront
        index, its high half folded into the start state) for render seed ``seed``."""
        if isinstance(seed, int) and not 0 <= seed <= _U32:
            raise ValueError(f"seed must be in [0, 2^32), got {seed}")
        sequence, sample = jt.UInt32(sequence), jt.UInt32(sample)
        n = max(dr.width(sequence), dr.width(sample), dr.width(lane))
        base, render_seed = dr.opaque(jt.UInt32, self.seed), opaque_u32(seed)
        perm_seed = sample_tea_32(base, sequence + render_seed)[0]
        rng = None
        if self.uses_rng:
            lane = jt.UInt64(lane)
            v0, v1 = sample_tea_32(base + render_seed, jt.UInt32(lane & _U32))   # mod 2^32
            rng = jt.PCG32(n)
            rng.seed(initstate=jt.UInt64(v0) + ((lane >> 32) << 32), initseq=jt.UInt64(v1))
        return SampleStream(self, rng, sample + dr.zeros(jt.UInt32, n), perm_seed + dr.zeros(jt.UInt32, n),
                            dr.zeros(jt.UInt32, n))

    def rng(self, n_lanes: int, seed: int, pass_index: int = 0, lanes=None, *, pixel=None, sample=None,
            resolution=None):
        """The stream of a render pass whose lanes hold sample ``sample`` (jt.UInt32, index
        within the pixel, < sample_count) of pixel ``pixel`` (jt.UInt32): the renderer's
        interface (``pass_index``, ``lanes`` and ``resolution`` are unused here: a
        sample's numbers depend on its pixel and index only). Without ``pixel`` and
        ``sample``, lane i holds sample i mod sample_count of pixel i div sample_count."""
        if pixel is None or sample is None:
            idx = dr.arange(jt.UInt32, n_lanes)
            pixel, sample = idx // self.sample_count, idx % self.sample_count
        first = jt.UInt64(pixel) * self.sample_count
        sequence = jt.UInt32(first & _U32) + jt.UInt32(first >> 32) * 0x9E3779B9
        return self.stream(seed, sequence, sample, first + jt.UInt64(sample))

    # -- the construction ---------------------------------------------------------------------------

    def sample_1d(self, stream: SampleStream, dimension, active):
        raise NotImplementedError

    def sample_2d(self, stream: SampleStream, dimension, active):
        raise NotImplementedError

    def __repr__(self):
        return (f"{type(self).__name__}(sample_count={self.sample_count}, seed={self.seed}"
                + (f", jitter={self.jitter}" if self.uses_rng else "") + ")")


# -- samplers that index samples by pixel (pbrt-v4's zsobol, sobol, halton, pmj02bn) ----------------

#: The sample window assumed when a caller gives no ``resolution``: pixel indices are row-major
#: in rows of 2^16 pixels.
DEFAULT_RESOLUTION = (1 << 16, 1 << 16)


@dataclass
class PixelSampleStream:
    """Per-lane state of a pixel sampler (loop state: a dataclass of Dr.Jit arrays). As in
    pbrt-v4, ``dimension`` counts coordinates: next_1d takes one, next_2d two; the first
    next_2d (coordinates 0, 1) is the renderer's position within the pixel."""
    sampler: object    # the plugin, prepared for the sample window (static)
    x: object          # jt.UInt32, the pixel's column in the sample window
    y: object          # jt.UInt32, its row
    sample: object     # jt.UInt32, index of the lane's sample within its pixel
    index: object      # jt.UInt64, the sampler's global index of the sample (see sample_index)
    seed: object       # jt.UInt32, hash of the sampler's and the render's seeds (opaque)
    dimension: object  # jt.UInt32, index of the next coordinate

    def next_1d(self, active=True):
        d = self.dimension
        self.dimension = d + 1
        return self.sampler.sample_1d(self, d)

    def next_2d(self, active=True):
        d = self.dimension
        self.dimension = d + 2
        return self.sampler.sample_2d(self, d)

    #: The integrators' name for one uniform number (jt.PCG32's).
    next_float32 = next_1d

    def advance(self, step: int = 1):
        """On to the lane's sample ``sample + step``, coordinate 0."""
        self.sample = self.sample + step
        self.index = self.sampler.sample_index(self.x, self.y, self.sample)
        self.dimension = dr.zeros(jt.UInt32, dr.width(self.sample))


class PixelSampler:
    """Common parameters and streams of the samplers whose samples are indexed by pixel (x, y)
    and sample number: ``sample_count`` (rounded by ``round_sample_count``, with a warning)
    and ``seed``. A subclass gives ``sample_1d``, ``sample_2d`` and, where the pixel selects
    the index, ``sample_index`` and ``_prepare_window``.

    The constructions are pbrt-v4's; the hashes are pbr's (bits.hash_words: chained mix_bits,
    where pbrt hashes bytes with MurmurHash64A), so the numbers are not pbrt's. The renderer's
    seed and the ``seed`` parameter are hashed into one 32-bit seed, a kernel parameter."""

    def _read_common(self, props):
        self.id = props.id
        self.location = props.location
        self.seed = props.get_int("seed", 0, min=0, max=_U32)
        self.window = DEFAULT_RESOLUTION
        self._set_sample_count(props.get_int("sample_count", 4, min=1, max=_U32), props.error)

    def round_sample_count(self, spp: int) -> tuple[int, str | None]:
        """-> (the count the construction needs for ``spp``, a warning or None)."""
        return spp, None

    def _set_sample_count(self, spp: int, error):
        count, warning = self.round_sample_count(spp)
        if count > _U32:
            error(f"sample_count {spp} rounds to {count}, more than 2^32 - 1")
        if warning is not None:
            warnings.warn(f"{self.location}: {warning}", stacklevel=3)
        self.sample_count = count
        self._prepare(error)
        self._prepare_window()

    def _prepare(self, error):
        """Precompute what the construction needs for ``self.sample_count``."""

    def _prepare_window(self):
        """Precompute what the construction needs for the sample window ``self.window``."""

    def with_sample_count(self, spp: int):
        """This sampler for a render of ``spp`` samples per pixel (on a copy), rounded as the
        construction requires, with the same warning."""
        return with_sample_count(self, spp)

    def with_window(self, width: int, height: int):
        """This sampler for a sample window of width × height pixels (on a copy)."""
        if (width, height) == self.window:
            return self
        other = copy.copy(self)
        other.window = (int(width), int(height))
        other._prepare_window()
        return other

    def rng(self, n_lanes: int, seed: int, pass_index: int = 0, lanes=None, *, pixel=None, sample=None,
            resolution=None) -> PixelSampleStream:
        """The stream of a render pass whose lanes hold sample ``sample`` (jt.UInt32, < sample_count)
        of pixel ``pixel`` (jt.UInt32, row-major in a sample window of ``resolution`` = (width,
        height), default DEFAULT_RESOLUTION): the renderer's interface (``pass_index`` and
        ``lanes`` are unused: a sample's numbers depend on its pixel and index only). Without
        ``pixel`` and ``sample``, lane i holds sample i mod sample_count of pixel i div sample_count."""
        if isinstance(seed, int) and not 0 <= seed <= _U32:
            raise ValueError(f"seed must be in [0, 2^32), got {seed}")
        sampler = self.with_window(*(resolution or DEFAULT_RESOLUTION))
        if pixel is None or sample is None:
            idx = dr.arange(jt.UInt32, n_lanes)
            pixel, sample = idx // self.sample_count, idx % self.sample_count
        pixel, sample = jt.UInt32(pixel), jt.UInt32(sample)
        n = max(dr.width(pixel), dr.width(sample))
        width = sampler.window[0]
        y = pixel // width
        x = pixel - y * width
        sample = sample + dr.zeros(jt.UInt32, n)
        # opaque: a kernel parameter, so that a new seed reuses the kernel (and a frozen pass,
        # given the seed as a jt.UInt32 input, replays)
        stream_seed = sample_tea_32(dr.opaque(jt.UInt32, self.seed), opaque_u32(seed))[0]
        return PixelSampleStream(sampler, x, y, sample, sampler.sample_index(x, y, sample),
                                 stream_seed + dr.zeros(jt.UInt32, n), dr.zeros(jt.UInt32, n))

    def sample_index(self, x, y, sample):
        """The sampler's index (jt.UInt64) of sample ``sample`` of pixel (x, y): the sample number."""
        return jt.UInt64(sample)

    def sample_1d(self, stream: PixelSampleStream, dimension):
        raise NotImplementedError

    def sample_2d(self, stream: PixelSampleStream, dimension):
        raise NotImplementedError

    def _parameters(self) -> str:
        return ""

    def __repr__(self):
        return f"{type(self).__name__}(sample_count={self.sample_count}, seed={self.seed}{self._parameters()})"
