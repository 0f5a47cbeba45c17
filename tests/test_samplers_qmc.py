"""The quasi-Monte Carlo samplers after pbrt-v4 (zsobol, sobol, halton, pmj02bn):

* their building blocks against direct computations: Sobol' dimensions 0 and 1 (bit
  reversal, Pascal's triangle mod 2), the Owen scrambles and the base-4 digit permutations
  (nested bijections), Kensler's permutation of any size, Halton's radical inverses and its
  pixel indexing (the Chinese remainder theorem);
* the stratification each construction claims, checked exactly per pixel in the renderer's
  layout (samples of a pixel split over passes): (0, k, 2)-nets, blue-noise quads of pixels
  (zsobol), progressive nets of the generated pmj02bn sets;
* uniformity by χ² in pairs of dimensions, low and high, within and across draws;
* one kernel for every seed, values and images that do not depend on the passes;
* on reference scenes, images that pass the weighted-mean Z-test against Mitsuba's reference
  with an error (relMSE) at most independent's at the same spp.
"""
import math
import warnings
from math import comb

import drjit as dr
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr import renderer
from pbr.chi2 import chi2_sf, chi2_statistic
from pbr.compare import PixelVariance, compare
from pbr.errors import SceneError
from pbr.reference import REFERENCE_SCENES, has_reference
from pbr.samplers import bits, pmj02
from pbr.samplers import permute as pm
from pbr.samplers.halton import first_primes
from test_reference_scenes import render_with_pixel_variance, render_with_variance
from sampler_draws import window_draws

QMC = {
    "zsobol": {"type": "zsobol"},
    "zsobol-owen": {"type": "zsobol", "randomize": "owen"},
    "zsobol-none": {"type": "zsobol", "randomize": "none"},
    "sobol": {"type": "sobol"},
    "sobol-owen": {"type": "sobol", "scramble": "owen"},
    "halton": {"type": "halton"},
    "halton-owen": {"type": "halton", "randomize": "owen"},
    "pmj02bn": {"type": "pmj02bn"},
}
DEFAULTS = ["zsobol", "sobol", "halton", "pmj02bn"]


def load(d, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return pbr.load_dict({**d, **kw})


def arr(v):
    return np.array(v)


def rand_u32(n, seed):
    return np.random.default_rng(seed).integers(0, 2 ** 32, n, dtype=np.uint64).astype(np.uint32)


# ----------------------------------------------------------------- building blocks
def pascal_column(k):
    """Column k of the Pascal matrix mod 2 as 32 fraction bits: bit 31 − r is C(k, r) mod 2."""
    return sum((comb(k, r) & 1) << (31 - r) for r in range(32))


def test_sobol_dimensions_are_van_der_corput_and_pascal():
    i32 = rand_u32(3000, 1)
    ours = arr(bits.sobol_0(jt.uints(i32)))
    assert np.array_equal(ours, [int(f"{int(i):032b}"[::-1], 2) for i in i32])
    i64 = [int(a) << 32 | int(b) for a, b in zip(rand_u32(300, 2), rand_u32(300, 3))]
    for index, values in ((list(map(int, i32[:300])), bits.sobol_1(jt.uints(i32[:300]))),
                          (i64, bits.sobol_1(jt.UInt64(i64)))):
        direct = []
        for i in index:
            v = 0
            for k in range(64):
                if i >> k & 1:
                    v ^= pascal_column(k)
            direct.append(v)
        assert np.array_equal(arr(values), direct)
    # dimension 0 of a 64-bit index ignores the bits beyond 32 (they fall below 2^-32)
    assert np.array_equal(arr(bits.sobol_0(jt.UInt64(i64))), arr(bits.sobol_0(jt.uints([i & 0xFFFFFFFF for i in i64]))))


def test_mix_bits_on_arrays_and_ints():
    v = [int(a) << 32 | int(b) for a, b in zip(rand_u32(500, 4), rand_u32(500, 5))]
    assert np.array_equal(arr(bits.mix_bits(jt.UInt64(v))), [bits.mix_bits(x) for x in v])


@pytest.mark.parametrize("kind", ["permutedigits", "fastowen", "owen"])
def test_scrambles_permute_every_prefix(kind):
    """A nested bijection: for each b ≤ 12, the first b output bits are a function of the first b
    input bits, and a permutation of the 2^b prefixes (so every elementary interval keeps its
    count: a net stays a net); the low bits are scrambled too."""
    prefixes = np.arange(1 << 12, dtype=np.uint32)
    v = (prefixes << 20) | (rand_u32(prefixes.size, 6) >> 12)
    for seed in (0x1234567, 0xDEADBEEF):
        out = arr(bits.scramble(jt.uints(v), seed, kind))
        for b in range(1, 13):
            a, o = v >> (32 - b), out >> (32 - b)
            assert np.array_equal(np.sort(o[np.unique(a, return_index=True)[1]]), np.arange(1 << b))
            assert all(len(set(o[a == p])) == 1 for p in range(0, 1 << b, max(1, (1 << b) // 16)))
        assert np.count_nonzero(out != v) > 0.9 * v.size
    other = arr(bits.scramble(jt.uints(v), 0x1234568, kind))
    assert np.count_nonzero(other != arr(bits.scramble(jt.uints(v), 0x1234567, kind))) > 0.4 * v.size
    if kind != "permutedigits":      # Owen scrambles are not a digital shift
        o = arr(bits.scramble(jt.uints(v), 7, kind))
        assert len(set((o ^ v) >> 20)) > 1


@pytest.mark.parametrize("odd_bit", [False, True])
def test_base4_digit_permutation_is_a_nested_bijection(odd_bit):
    n_digits = 5
    bits_count = 2 * n_digits - (1 if odd_bit else 0)
    code = np.arange(1 << bits_count, dtype=np.uint64)
    for salt in (0, 0x55555555 * 7 & 0xFFFFFFFF):
        out = arr(bits.permute_base4_digits(jt.UInt64(code), n_digits, odd_bit, salt)).astype(np.uint64)
        assert np.array_equal(np.sort(out), code)
        assert np.count_nonzero(out != code) > 0.5 * code.size
        for shift in range(1 if odd_bit else 2, bits_count, 2):      # blocks of codes stay blocks
            high_in, high_out = code >> np.uint64(shift), out >> np.uint64(shift)
            assert all(len(set(high_out[high_in == h])) == 1 for h in range(0, int(high_in.max()) + 1, 3))
    # all 24 permutations of a digit are used, none twice
    seen = {tuple(arr(bits.permute_digit_4(jt.uints([p] * 4), jt.uints(range(4))))) for p in range(24)}
    assert len(seen) == 24 and all(sorted(s) == [0, 1, 2, 3] for s in seen)


def test_blue_noise_is_stratified_over_aligned_pixel_blocks():
    """Over each aligned 2^k × 2^k block of pixels the 4^k values take one of each interval
    [j/4^k, (j+1)/4^k): the Morton digits of the block's pixels run through all values."""
    y, x = np.mgrid[0:32, 0:32]
    v = arr(bits.blue_noise(jt.uints(x.ravel()), jt.uints(y.ravel()), 12345)).reshape(32, 32)
    assert np.all((v >= 0) & (v < 1))
    for k in (1, 2, 3):
        b = 1 << k
        blocks = v.reshape(32 // b, b, 32 // b, b).transpose(0, 2, 1, 3).reshape(-1, b * b)
        assert is_stratified_1d(blocks, b * b)
        assert not is_stratified_1d(np.roll(v, 1, axis=1).reshape(32 // b, b, 32 // b, b)
                                    .transpose(0, 2, 1, 3).reshape(-1, b * b), b * b)
    other = arr(bits.blue_noise(jt.uints(x.ravel()), jt.uints(y.ravel()), 54321))
    assert np.count_nonzero(other != v.ravel()) > 0.9 * v.size


def test_permutation_element_of_any_size_is_kenslers():
    seed = rand_u32(4096, 7)
    for size in (2, 3, 5, 7, 16, 25, 97, 1000):
        idx = np.arange(size, dtype=np.uint32).repeat(4)[:4096]
        s = seed[: idx.size]
        ours = arr(bits.permutation_element(jt.uints(idx), jt.uints([size] * idx.size), jt.uints(s)))
        assert np.array_equal(ours, arr(pm.permute_kensler(jt.uints(idx), size, jt.uints(s))))


def test_primes():
    p = first_primes(1000)
    assert p[0] == 2 and p[-1] == 7919 and all(all(int(q) % int(r) for r in p[:k] if r * r <= q)
                                               for k, q in enumerate(p))


# ----------------------------------------------------------------- draws in the renderer's layout
def is_net(x, y, k):
    """Whether each row of points (x, y) (arrays sets × 2^k) has one point in every elementary
    interval of volume 2^-k."""
    x, y = np.asarray(x, np.float64), np.asarray(y, np.float64)
    assert x.shape[-1] == 1 << k
    for j in range(k + 1):
        c = np.floor(x * 2 ** j).astype(np.int64) * (1 << (k - j)) + np.floor(y * 2 ** (k - j)).astype(np.int64)
        if not np.all(np.diff(np.sort(c, axis=-1), axis=-1) > 0):
            return False
    return True


def is_stratified_1d(x, n):
    c = np.sort(np.floor(np.asarray(x, np.float64) * n).astype(np.int64), axis=-1)
    return bool(np.all(c == np.arange(n)))


PLAN = [2, 2, 1, 2, 1, 2, 2]     # coordinate pairs at 0, 2, 5, 8, 10 (rows below); 1D at 4, 7
PAIRS, SINGLES = [(0, 1), (2, 3), (5, 6), (8, 9), (10, 11)], [4, 7]


@pytest.mark.parametrize("spp", [16, 32])
@pytest.mark.parametrize("randomize", ["none", "permutedigits", "fastowen", "owen"])
def test_zsobol_pixels_and_pixel_quads_are_nets(spp, randomize):
    s = load({"type": "zsobol", "sample_count": spp, "randomize": randomize})
    w = h = 8
    v = window_draws(s, w, h, 3, PLAN, passes=3)
    k = spp.bit_length() - 1
    assert np.all((v >= 0) & (v < 1))
    for a, b in PAIRS:
        assert is_net(v[a], v[b], k), (a, b)
        # the 4 pixels of each aligned 2 × 2 block together: a (0, k + 2, 2)-net
        quads = lambda c: c.reshape(h // 2, 2, w // 2, 2, spp).transpose(0, 2, 1, 3, 4).reshape(-1, 4 * spp)  # noqa: E731
        assert is_net(quads(v[a]), quads(v[b]), k + 2), (a, b)
        # the power of the check: blocks shifted by one pixel are not nets
        shifted = lambda c: quads(np.roll(c.reshape(h, w, spp), 1, axis=1))  # noqa: E731
        assert not is_net(shifted(v[a]), shifted(v[b]), k + 2)
    for a in SINGLES:
        assert is_stratified_1d(v[a], spp)


@pytest.mark.parametrize("spp", [16, 64])
@pytest.mark.parametrize("scramble", ["none", "permutedigits", "fastowen", "owen"])
def test_sobol_pixel_samples_are_nets(spp, scramble):
    s = load({"type": "sobol", "sample_count": spp, "scramble": scramble})
    v = window_draws(s, 6, 5, 4, PLAN, passes=3)
    k = spp.bit_length() - 1
    for a, b in PAIRS:
        assert is_net(v[a], v[b], k)
    for a in SINGLES:
        assert is_stratified_1d(v[a], spp)
    # the shuffles differ between draws: sample j's points in two draws are not the same
    assert not np.array_equal(np.argsort(v[2], axis=1), np.argsort(v[8], axis=1))


@pytest.mark.slow
def test_pmj02bn_sets_are_progressive_nets_with_blue_noise():
    sets = pmj02.pmj02bn_sets()
    assert sets.shape == (pmj02.SETS, 1 << pmj02.LOG2_POINTS, 2) and sets.dtype == np.float32
    assert np.all((sets >= 0) & (sets < 1))
    for points in sets:
        for k in range(pmj02.LOG2_POINTS + 1):
            assert is_net(points[None, : 1 << k, 0], points[None, : 1 << k, 1], k), k
    assert not np.array_equal(sets[0], sets[1])
    # best candidate against the same construction with one (random) candidate: the mean
    # distance to the nearest neighbour (toroidal) over the first 16 points, in units of 1/√16;
    # measured 0.76 and 0.67 (at 64 points 0.67 and 0.64: the finer the level, the less room)
    from scipy.spatial import cKDTree

    def spacing(points, n=16):
        d, _ = cKDTree(points[:n], boxsize=1.0).query(points[:n], k=2)
        return d[:, 1].mean() * math.sqrt(n)
    blue = np.mean([spacing(p.astype(np.float64)) for p in sets])
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pmj02, "CANDIDATES", 1)
        white = np.mean([spacing(pmj02.generate_pmj02bn(4, (1, s))) for s in range(20)])
    print(f"pmj02bn nearest-neighbour spacing {blue:.3f}, random candidates {white:.3f}")
    assert blue > 1.08 * white


@pytest.mark.parametrize("spp", [16, 64, 8])
def test_pmj02bn_pixel_positions_and_1d_draws_are_stratified(spp):
    s = load({"type": "pmj02bn", "sample_count": spp})
    w, h = 12, 10        # beyond one tile of pixels (8 × 8 at 64 spp)
    v = window_draws(s, w, h, 5, PLAN, passes=2)
    k = spp.bit_length() - 1
    assert is_net(v[0], v[1], k)        # coordinates 0, 1: the position in the pixel
    for a in SINGLES:
        assert is_stratified_1d(v[a], spp)
    # a 2D draw is a set's points rotated (mod 1) per pixel: the same points up to the rotation
    table = pmj02.pmj02bn_sets()[1, :spp].astype(np.float64)     # coordinates 2, 3: set 1
    for axis in (0, 1):
        got = v[2 + axis].astype(np.float64)                         # (pixels, samples)
        rotation = np.mod(got[:, :1] - table[None, :1, axis], 1.0)   # sample 0 gives the pixel's rotation
        off = np.abs(np.mod(table[None, :, axis] + rotation, 1.0) - got)
        assert np.all(np.minimum(off, 1.0 - off) < 2e-6)
        assert np.std(rotation) > 0.2            # and the rotations differ between pixels


def radical_inverse_direct(i, base, perms=None):
    """Φ_b(i) in float64, digit l mapped by perms[l] (the scrambled form runs over a fixed
    number of digits: those with (b − 1)·b^−l in float32 precision)."""
    value, scale, l = 0.0, 1.0 / base, 0
    inv = np.float32(1)
    while (i if perms is None else np.float32(1) - np.float32(base - 1) * inv < 1):
        digit = i % base
        value += (digit if perms is None else perms[l][digit]) * scale
        i, scale, l = i // base, scale / base, l + 1
        inv = np.float32(inv * np.float32(1.0 / base))
    return value


@pytest.mark.parametrize("randomize", ["none", "permutedigits"])
def test_halton_against_direct_radical_inverses(randomize):
    s = load({"type": "halton", "sample_count": 5, "randomize": randomize})
    w, h = 7, 5
    st = s.rng(w * h * 5, 9, 0, resolution=(w, h))
    prepared = st.sampler
    (s0, s1), (e0, e1) = prepared.scales, prepared.exponents
    assert (s0, s1, e0, e1) == (8, 9, 3, 2)
    index = arr(st.index).astype(np.int64)
    pixel = np.repeat(np.arange(w * h), 5)
    # the indices of pixel (x, y): Φ₂(i)·8 in column x mod 8, Φ₃(i)·9 in row y mod 9
    assert np.all(np.floor([radical_inverse_direct(int(i), 2) * s0 for i in index]) == pixel % w % s0)
    assert np.all(np.floor([radical_inverse_direct(int(i), 3) * s1 for i in index]) == pixel // w % s1)
    assert len(set(index)) == index.size
    draws = [st.next_2d(), st.next_1d(), st.next_2d()]
    values = [arr(draws[0].x), arr(draws[0].y), arr(draws[1]), arr(draws[2].x), arr(draws[2].y)]
    assert np.allclose(values[0], [radical_inverse_direct(int(i) >> e0, 2) for i in index], atol=1e-7)
    assert np.allclose(values[1], [radical_inverse_direct(int(i) // s1, 3) for i in index], atol=1e-7)
    seed = int(arr(st.seed)[0])
    for coordinate, got in zip((2, 3, 4), values[2:]):
        base = int(first_primes(coordinate + 1)[-1])
        perms = None
        if randomize == "permutedigits":
            perms = [arr(pm.permute_kensler(jt.uints(np.arange(base)), base,
                                            bits.low(bits.hash_words(base, l, seed)))) for l in range(40)]
        expected = [radical_inverse_direct(int(i), base, perms) for i in index]
        assert np.allclose(got, expected, atol=2e-6, rtol=0), coordinate
    # after the 1000th prime the bases start again at coordinate 2
    st2 = s.rng(w * h * 5, 9, 0, resolution=(w, h))
    st2.dimension = st2.dimension + 1000
    assert np.array_equal(arr(st2.next_1d()), values[2])


# ----------------------------------------------------------------- uniformity
def chi2_p(x, y, cells=16):
    """p-value of Pearson's χ² for uniformity of points (x, y) on a cells × cells grid."""
    h, _, _ = np.histogram2d(np.ravel(x), np.ravel(y), bins=cells, range=[[0, 1], [0, 1]])
    stat, dof, _ = chi2_statistic(h.ravel(), np.full(h.size, np.size(x) / h.size), 5.0)
    return chi2_sf(stat, dof)


CHI2_PLAN = [2, 2, 1] + [2, 1] * 10 + [2]      # coordinates up to 35
# (row, row) pairs: draws at coordinates 2-3, 30-31, 33-34; across draws
CHI2_PAIRS = [(2, 3), (31, 32), (34, 35), (1, 2), (4, 20), (5, 33), (0, 35)]


@pytest.mark.parametrize("name", list(QMC))
def test_uniform_in_pairs_of_dimensions(name):
    """Points pooled over the 64 × 64 pixels of a window, 16 samples each: coordinates 0, 1 as
    positions on the image (halton's positions within a pixel are a function of the pixel, by
    design: pooled over pixels they are not uniform in the pixel, on the image they are), the
    other pairs as they are, high coordinates and pairs across draws included."""
    s = load(QMC[name], sample_count=16)
    w = h = 64
    v = window_draws(s, w, h, 11, CHI2_PLAN, passes=1)
    pixel = np.arange(w * h)[:, None]
    image = ((pixel % w + v[0]) / w, (pixel // w + v[1]) / h)
    pairs = {"image": image, **{pair: (v[pair[0]], v[pair[1]]) for pair in CHI2_PAIRS}}
    alpha = 1 - (1 - 0.01) ** (1 / len(pairs))
    ps = {pair: chi2_p(*points) for pair, points in pairs.items()}
    print(name, {k: f"{p:.3g}" for k, p in ps.items()})
    assert all(p > alpha for p in ps.values()), ps
    # the power of the test: a dimension against itself is far from uniform in 2D
    assert chi2_p(v[2], v[2]) < 1e-10


# ----------------------------------------------------------------- determinism
@pytest.mark.parametrize("name", list(QMC))
def test_values_do_not_depend_on_passes(name):
    s = load(QMC[name], sample_count=16)
    a = window_draws(s, 9, 7, 2, PLAN, passes=1)
    b = window_draws(s, 9, 7, 2, PLAN, passes=5)
    c = window_draws(s, 9, 7, 3, PLAN, passes=1)
    assert np.array_equal(a, b)
    # another seed, other values (but for halton's and pmj02bn's positions in the pixel, as pbrt's)
    assert np.count_nonzero(a[2:] != c[2:]) > 0.9 * a[2:].size


@pytest.mark.parametrize("name", DEFAULTS)
def test_advance_starts_the_next_sample(name):
    s = load(QMC[name], sample_count=16)
    pixel = jt.uints(np.arange(12))
    st = s.rng(12, 5, 0, pixel=pixel, sample=jt.uints([3] * 12), resolution=(4, 3))
    first = [arr(c) for c in (st.next_2d().x, st.next_1d())]
    st.advance(2)
    fresh = s.rng(12, 5, 0, pixel=pixel, sample=jt.uints([5] * 12), resolution=(4, 3))
    for a, b in zip((st.next_2d(), st.next_1d(), st.next_2d()), (fresh.next_2d(), fresh.next_1d(), fresh.next_2d())):
        assert np.array_equal(arr(a), arr(b))
    assert not np.array_equal(first[1], arr(fresh.next_1d()))


def _small_scene(kind):
    return pbr.load_dict({
        "type": "scene", "integrator": {"type": "path", "max_depth": 4},
        "sensor": {"type": "perspective", "fov": 40,
                   "film": {"type": "hdrfilm", "width": 24, "height": 16, "rfilter": {"type": "gaussian"}},
                   "sampler": {"type": kind, "sample_count": 16}},
        "env": {"type": "constant", "radiance": {"type": "rgb", "value": [0.8, 0.9, 1.0]}},
        "sphere": {"type": "sphere", "center": [0, 0, 3], "radius": 1.0, "bsdf": {"type": "diffuse"}},
    })


@pytest.mark.slow
@pytest.mark.parametrize("kind", DEFAULTS)
def test_one_kernel_for_every_seed_and_images_that_do_not_depend_on_passes(kind):
    scene = _small_scene(kind)
    a = np.asarray(pbr.render(scene, seed=1, progress=False, max_lanes=2048))
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        dr.kernel_history()                  # clear
        b_img = pbr.render(scene, seed=2, progress=False, max_lanes=2048)
        b = np.asarray(b_img)
        history = dr.kernel_history()
    finally:
        dr.set_flag(dr.JitFlag.KernelHistory, False)
    passes = b_img.stats.passes
    assert passes > 1
    big = [k for k in history if k.get("operation_count", 0) > 200]
    assert len(big) >= passes
    assert not [k for k in big if not k["cache_hit"]], "kernels compiled again for a new seed"
    assert not np.array_equal(a, b)
    c_img = pbr.render(scene, seed=1, progress=False, max_lanes=1000)
    c = np.asarray(c_img)
    assert c_img.stats.passes > passes
    assert np.array_equal(a, c)


# ----------------------------------------------------------------- rendered images
# box filter, path depth 3 (sampler_stratified); Gaussian filter, direct light with MIS
# (direct_mis: the weighted-mean variance from a second render with w²); unbounded depth, many
# dimensions (cbox). relMSE measured at 64 spp, seed 7: independent 0.0059, 0.0016, 0.0047;
# zsobol 0.0022, 0.00019, 0.0028; halton 0.0026, 0.00059, 0.0034.
IMAGE_SCENES = [n for n in ("sampler_stratified", "direct_mis", "cbox")
                if has_reference(REFERENCE_SCENES / n)]
IMAGE_SPP = 64


def _render(name, sampler):
    scene = pbr.load_file(str(REFERENCE_SCENES / name / "scene.xml"))
    scene.sensors[0].sampler = load(sampler, sample_count=IMAGE_SPP)
    if scene.sensors[0].film.rfilter.is_box:
        r = render_with_variance(scene, IMAGE_SPP, seed=7)
        pixel_var = PixelVariance(r.var, np.full(r.mean.shape[:2], 1.0 / r.spp))
    else:
        r = render_with_pixel_variance(scene, IMAGE_SPP, seed=7)
        pixel_var = r.pixel_var
    return compare(r.mean, r.spp, REFERENCE_SCENES / name, image_var=r.var, pixel_var=pixel_var,
                   flip=False)


@pytest.fixture(scope="module")
def independent_results():
    return {}


@pytest.mark.slow
@pytest.mark.parametrize("name", IMAGE_SCENES)
@pytest.mark.parametrize("kind", DEFAULTS)
def test_image_passes_and_error_at_most_independent(kind, name, independent_results):
    """The weighted-mean Z-test and the block means against Mitsuba's reference (lenient for
    QMC: the variance of a stratified mean is below the per-sample variance / spp it assumes),
    and relMSE at most independent's at the same spp and seed."""
    if name not in independent_results:
        independent_results[name] = _render(name, {"type": "independent"})
    base = independent_results[name]
    result = _render(name, QMC[kind])
    print(f"{kind} on {name}: relMSE {result.relmse:.4g}, independent {base.relmse:.4g}\n{result}")
    assert base.passed, str(base)
    assert result.passed, str(result)
    assert result.relmse <= base.relmse


def test_image_test_rejects_a_biased_sampler(monkeypatch):
    """The power of the image test: zsobol with its 2D draws squeezed to [0, 0.97)² fails."""
    from pbr.samplers.zsobol import ZSobolSampler
    original = ZSobolSampler.sample_2d
    monkeypatch.setattr(ZSobolSampler, "sample_2d", lambda self, stream, d: original(self, stream, d) * 0.97)
    result = _render("sampler_stratified", QMC["zsobol"])
    print(result)
    assert not result.passed


# ----------------------------------------------------------------- parameters
def test_sample_counts_and_bad_input():
    with pytest.warns(UserWarning, match="power of two, rounding to 32"):
        assert pbr.load_dict({"type": "zsobol", "sample_count": 20}).sample_count == 32
    with pytest.warns(UserWarning, match="not a power of two"):
        assert pbr.load_dict({"type": "sobol", "sample_count": 20}).sample_count == 20
    with pytest.warns(UserWarning, match="power of 4"):
        assert pbr.load_dict({"type": "pmj02bn", "sample_count": 32}).sample_count == 32
    assert load({"type": "halton", "sample_count": 7}).with_sample_count(11).sample_count == 11
    with pytest.raises(SceneError, match="at most 4096"), pytest.warns(UserWarning, match="power of 4"):
        pbr.load_dict({"type": "pmj02bn", "sample_count": 8192})
    with pytest.raises(SceneError, match="randomize"):
        pbr.load_dict({"type": "zsobol", "randomize": "owne"})
    with pytest.raises(SceneError, match="scramble"):
        pbr.load_dict({"type": "sobol", "scramble": "random"})
    with pytest.raises(SceneError, match="randomize"):
        pbr.load_dict({"type": "halton", "randomize": "fastowen"})
    with pytest.raises(SceneError, match="sample_count"):
        pbr.load_dict({"type": "zsobol", "sample_count": 0})
