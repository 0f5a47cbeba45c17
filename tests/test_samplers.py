"""The stratifying samplers (stratified, multijitter, orthogonal, ldsampler) against Mitsuba 3.9.1:

* their numbers bit for bit against Mitsuba's samplers (seed, next_1d, next_2d, advance), and
  their hashes and permutations against Mitsuba's functions;
* sample_count rounding and its warning against Mitsuba's, bad input as SceneError;
* the properties they claim, per pixel, in the renderer's layout (samples of a pixel split
  over passes): one sample per stratum, Latin-hypercube projections, orthogonal-array
  strength 2, the (0, m, 2)-net structure; and through pbr.render with many passes;
* an unbiased mean over pixels, and a smaller error than independent's on smooth integrands;
* one compiled kernel for every seed, and images that do not depend on the pass layout.
"""
import math
import warnings

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest
from scipy import stats

import pbr
from pbr import jit as jt
from pbr import renderer
from pbr.errors import SceneError
from pbr.integrators.base import Integrator, next_1d, next_2d
from pbr.samplers import permute as pm
from pbr.samplers import qmc
from pbr.samplers.base import mitsuba_dimension_seed
from pbr.samplers.independent import IndependentSampler
from sampler_draws import pass_draws

mi.set_variant("llvm_ad_rgb")

STRATIFYING = ("stratified", "multijitter", "orthogonal", "ldsampler")


def load(d):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return pbr.load_dict(d)


def arr(v):
    return np.array(v)


# ----------------------------------------------------------------- bit for bit against Mitsuba
def test_hashes_and_permutations_match_mitsuba():
    rng = np.random.default_rng(1)
    a = rng.integers(0, 2 ** 32, 4000, dtype=np.uint64).astype(np.uint32)
    b = rng.integers(0, 2 ** 32, 4000, dtype=np.uint64).astype(np.uint32)
    ours = pm.sample_tea_32(jt.uints(a), jt.uints(b))
    theirs = mi.sample_tea_32(mi.UInt32(a), mi.UInt32(b))
    assert np.array_equal(arr(ours[0]), arr(theirs[0])) and np.array_equal(arr(ours[1]), arr(theirs[1]))
    for size in (1, 2, 7, 16, 25, 121, 1000):
        idx = np.arange(size, dtype=np.uint32).repeat(4)
        seed = b[: idx.size]
        k_ours = arr(pm.permute_kensler(jt.uints(idx), size, jt.uints(seed)))
        assert np.array_equal(k_ours, arr(mi.permute_kensler(mi.UInt32(idx), size, mi.UInt32(seed))))
        if size & (size - 1) == 0:
            for rounds in (2, 4):     # the C++ default (ldsampler's) is 2, the binding's 4
                p_ours = arr(pm.permute(jt.uints(idx), size, jt.uints(seed), rounds))
                assert np.array_equal(p_ours, arr(mi.permute(mi.UInt32(idx), size, mi.UInt32(seed), rounds)))
        # a permutation of 0 .. size-1 for each seed
        one_seed = np.full(size, b[size], dtype=np.uint32)
        perm = arr(pm.permute_kensler(jt.uints(np.arange(size, dtype=np.uint32)), size, jt.uints(one_seed)))
        assert np.array_equal(np.sort(perm), np.arange(size))


def test_radical_inverses_match_mitsuba():
    rng = np.random.default_rng(2)
    i = rng.integers(0, 2 ** 32, 20000, dtype=np.uint64).astype(np.uint32)
    s = rng.integers(0, 2 ** 32, 20000, dtype=np.uint64).astype(np.uint32)
    assert np.array_equal(arr(qmc.radical_inverse_2(jt.uints(i), jt.uints(s))).view(np.uint32),
                          arr(mi.radical_inverse_2(mi.UInt32(i), mi.UInt32(s))).view(np.uint32))
    ours = arr(qmc.sobol_2(jt.uints(i), jt.uints(s)))
    theirs = arr(mi.sobol_2(mi.UInt32(i), mi.UInt32(s)))
    assert np.array_equal(ours.view(np.uint32), theirs.view(np.uint32))
    # where Mitsuba's float conversion rounds up to 1.0, pbr gives the largest float below 1
    top = np.full(4, 2 ** 32 - 1, dtype=np.uint32)
    assert np.all(arr(mi.sobol_2(mi.UInt32(np.zeros(4, np.uint32)), mi.UInt32(top))) == 1.0)
    assert np.all(arr(qmc.sobol_2(jt.uints(np.zeros(4, np.uint32)), jt.uints(top))) == qmc.ONE_MINUS_EPSILON)


def _draws_mitsuba(d, wavefront, spw, seed, plan, advances):
    s = mi.load_dict(d)
    if spw > 1:
        s.set_samples_per_wavefront(spw)
    s.seed(seed, wavefront)
    out = []
    for _ in range(advances + 1):
        for k in plan:
            v = s.next_1d() if k == 1 else s.next_2d()
            out += [arr(v)] if k == 1 else [arr(v.x), arr(v.y)]
        s.advance()
    return np.array(out)


def _draws_pbr(d, wavefront, spw, seed, plan, advances, mitsuba_seeds=True):
    s = load(d)
    if mitsuba_seeds and hasattr(s, "dimension_seed"):
        s.dimension_seed = mitsuba_dimension_seed     # Mitsuba's seed + d (pbr hashes it)
    idx = dr.arange(jt.UInt32, wavefront)
    # Mitsuba's wavefront: sequence spw·(i div spw), sample i mod spw, jitter stream i
    st = s.stream(seed, spw * (idx // spw), idx % spw, jt.UInt64(idx))
    out = []
    for _ in range(advances + 1):
        for k in plan:
            v = st.next_1d() if k == 1 else st.next_2d()
            out += [arr(v)] if k == 1 else [arr(v.x), arr(v.y)]
        st.advance(spw)
    return np.array(out)


MITSUBA_CASES = [
    dict(type="stratified", sample_count=16),
    dict(type="stratified", sample_count=9, jitter=False, seed=5),
    dict(type="multijitter", sample_count=16),
    dict(type="multijitter", sample_count=12, seed=3),
    dict(type="orthogonal", sample_count=25),
    dict(type="orthogonal", sample_count=49, jitter=False, seed=2),
    dict(type="orthogonal", sample_count=9, strength=3),
    dict(type="ldsampler", sample_count=16),
    dict(type="ldsampler", sample_count=64, seed=9),
]


@pytest.mark.parametrize("d", MITSUBA_CASES, ids=lambda d: "-".join(f"{v}" for v in d.values()))
def test_values_match_mitsuba(d):
    """Every number of a 2D, 1D, 2D, 1D, 1D, 2D, 2D draw sequence, over passes, bit for bit
    (stratified and ldsampler with Mitsuba's per-dimension seeds seed + d, which pbr hashes:
    then they differ from dimension 0 on, and only there)."""
    n, plan = d["sample_count"], [2, 1, 2, 1, 1, 2, 2]
    for wavefront, spw, seed, advances in [(n * 8, n, 0, 0), (n * 6, n, 17, 0), (40, 1, 3, 2)]:
        ours = _draws_pbr(d, wavefront, spw, seed, plan, advances)
        theirs = _draws_mitsuba(d, wavefront, spw, seed, plan, advances)
        assert np.array_equal(ours.view(np.uint32), theirs.view(np.uint32)), (wavefront, spw, seed)
        if d["type"] in ("stratified", "ldsampler"):
            hashed = _draws_pbr(d, wavefront, spw, seed, plan, advances, mitsuba_seeds=False)
            assert np.mean(hashed == theirs) < 0.5     # equal only where two permutations agree


# ----------------------------------------------------------------- sample_count, parameters, errors
class _Collect(mi.Appender):
    def __init__(self):
        super().__init__()
        self.messages = []

    def append(self, level, text):
        if level == mi.LogLevel.Warn:
            self.messages.append(text)

    def log_progress(self, *args):
        pass


def _mitsuba_count(d):
    """(Mitsuba's sample_count, the text of its warning or None)."""
    app = _Collect()
    mi.logger().add_appender(app)
    try:
        count = mi.load_dict(d).sample_count()
    finally:
        mi.logger().remove_appender(app)
    assert len(app.messages) <= 1
    return count, (app.messages[0].split("] ", 1)[1].strip() if app.messages else None)


@pytest.mark.parametrize("kind", STRATIFYING)
def test_sample_count_rounding_and_warning_match_mitsuba(kind):
    counts = [1, 2, 3, 4, 5, 10, 16, 17, 48, 49, 64, 100, 2048]
    if kind != "multijitter":
        counts.append(0)      # Mitsuba's multijitter divides by zero (see test_bad_input)
    for spp in counts:
        d = {"type": kind, "sample_count": spp}
        expected, message = _mitsuba_count(d)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            s = pbr.load_dict(d)
        assert s.sample_count == expected, (kind, spp)
        texts = [str(w.message) for w in caught]
        if message is None:
            assert texts == [], (kind, spp, texts)
        else:
            assert len(texts) == 1 and texts[0].endswith(": " + message), (kind, spp, texts, message)
        # a render's spp is rounded as Mitsuba's set_sample_count rounds it
        m = mi.load_dict({"type": kind})
        m.set_sample_count(spp) if spp else None
        if spp:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                assert load({"type": kind}).with_sample_count(spp).sample_count == m.sample_count()


def _scene_file(tmp_path, sampler_xml):
    path = tmp_path / "scene.xml"
    path.write_text(f"""<scene version="3.0.0">
    <sensor type="perspective">
        {sampler_xml}
        <film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/></film>
    </sensor>
</scene>
""")
    return path


@pytest.mark.parametrize("kind, params, value", [
    ("stratified", '<integer name="sample_count" value="-4"/>', "-4"),
    ("multijitter", '<integer name="sample_count" value="-1"/>', "-1"),
    ("multijitter", '<integer name="sample_count" value="0"/>', "0"),       # Mitsuba: SIGFPE
    ("orthogonal", '<integer name="sample_count" value="-9"/>', "-9"),
    ("orthogonal", '<integer name="strength" value="1"/>', "1"),            # Mitsuba: never returns
    ("orthogonal", '<integer name="strength" value="0"/>', "0"),
    ("orthogonal", '<integer name="strength" value="-2"/>', "-2"),
    ("orthogonal", '<integer name="strength" value="40"/>', "40"),          # 2^40 rows: > 32 bits
    ("ldsampler", '<integer name="sample_count" value="-16"/>', "-16"),
    ("stratified", '<integer name="seed" value="-1"/>', "-1"),
    ("ldsampler", '<boolean name="jitter" value="false"/>', "jitter"),     # Mitsuba's has none
])
def test_bad_input(tmp_path, kind, params, value):
    path = _scene_file(tmp_path, f'<sampler type="{kind}">{params}</sampler>')
    with pytest.raises(SceneError) as e:
        pbr.load_file(str(path))
    text = str(e.value)
    assert str(path) in text and "sampler" in text and value in text, text


def test_mitsuba_refuses_negative_counts():
    for kind in STRATIFYING:
        with pytest.raises(RuntimeError, match="out of bounds"):
            mi.load_dict({"type": kind, "sample_count": -1})


def test_warning_names_the_file(tmp_path):
    path = _scene_file(tmp_path, '<sampler type="stratified"><integer name="sample_count" value="10"/></sampler>')
    with pytest.warns(UserWarning, match="Sample count should be square and power of two, rounding to 16") as w:
        scene = pbr.load_file(str(path))
    assert str(path) in str(w[0].message)
    assert scene.sensors[0].sampler.sample_count == 16
    # and rendering at another count rounds (and warns) again, as Mitsuba's render does
    with pytest.warns(UserWarning, match="rounding to 9"):
        img = pbr.render(scene, spp=7)
    assert img.spp == 9


# ----------------------------------------------------------------- properties in the renderer's layout
def one_per_cell(*cells):
    """Whether the integer cell tuples of each pixel (arrays pixels × samples) are all distinct."""
    key = np.zeros_like(cells[0], dtype=np.int64)
    for c in cells:
        key = key * (int(c.max()) + 1) + c
    key.sort(axis=1)
    return bool(np.all(np.diff(key, axis=1) > 0))


def cell(x, k):
    return np.floor(x.astype(np.float64) * k).astype(np.int64)


PLAN = [2, 1, 2, 1, 1, 2]   # rows: 0-1 2D, 2 1D, 3-4 2D, 5 1D, 6 1D, 7-8 2D
PAIRS_2D, ROWS_1D = [(0, 1), (3, 4), (7, 8)], [2, 5, 6]


@pytest.mark.parametrize("jitter", [True, False])
@pytest.mark.parametrize("count", [16, 25])
def test_stratified_one_sample_per_stratum(count, jitter):
    s = load({"type": "stratified", "sample_count": count, "jitter": jitter})
    v = pass_draws(s, 200, 3, PLAN, passes=3)
    r = math.isqrt(count)
    assert np.all((v >= 0) & (v < 1))
    for a, b in PAIRS_2D:
        assert one_per_cell(cell(v[a], r), cell(v[b], r))
        assert not one_per_cell(cell(v[a], count))     # 2D strata only: x alone clumps
    for a in ROWS_1D:
        assert one_per_cell(cell(v[a], count))
    # the power of the check: 1D draws of two dimensions, or one passes' halves, are not strata
    assert not one_per_cell(cell(np.concatenate([v[2][:, : count // 2], v[5][:, count // 2:]], 1), count))


@pytest.mark.parametrize("count", [16, 12, 30])
def test_multijitter_latin_hypercube(count):
    s = load({"type": "multijitter", "sample_count": count})
    m, n = s.resolution
    v = pass_draws(s, 200, 5, PLAN, passes=2)
    for a, b in PAIRS_2D:
        assert one_per_cell(cell(v[a], m), cell(v[b], n))            # m × n cells
        assert one_per_cell(cell(v[a], count)) and one_per_cell(cell(v[b], count))   # both 1D projections
    for a in ROWS_1D:
        assert one_per_cell(cell(v[a], count))
    # stratified's 2D points are not Latin hypercubes
    st = pass_draws(load({"type": "stratified", "sample_count": 16}), 200, 5, [2], passes=1)
    assert not one_per_cell(cell(st[0], 16))


@pytest.mark.parametrize("count, jitter", [(25, True), (49, False), (9, True)])
def test_orthogonal_array_strength_2(count, jitter):
    """Any two of the dimensions 0 .. p are stratified on the p × p grid; each into p² intervals."""
    s = load({"type": "orthogonal", "sample_count": count, "jitter": jitter})
    p = s.resolution
    v = pass_draws(s, 120, 7, [1] * (p + 1) + [2], passes=2)
    for j in range(p + 1):
        assert one_per_cell(cell(v[j], count))
        for k in range(j + 1, p + 1):
            assert one_per_cell(cell(v[j], p), cell(v[k], p)), (j, k)
    assert one_per_cell(cell(v[p + 1], p), cell(v[p + 2], p))   # a next_2d is two of them
    # stratified's 1D dimensions are not jointly stratified
    st = pass_draws(load({"type": "stratified", "sample_count": count}), 120, 7, [1, 1], passes=1)
    assert not one_per_cell(cell(st[0], p), cell(st[1], p))


@pytest.mark.parametrize("count", [16, 64, 256])
def test_ldsampler_elementary_intervals(count):
    """Each elementary interval of volume 1/N, [a/2^k, (a+1)/2^k) × [b/2^(m−k), (b+1)/2^(m−k)),
    holds one of a pixel's N points: a (0, m, 2)-net in every 2D dimension."""
    s = load({"type": "ldsampler", "sample_count": count})
    m = count.bit_length() - 1
    v = pass_draws(s, 100, 11, PLAN, passes=2)
    for a, b in PAIRS_2D:
        for k in range(m + 1):
            assert one_per_cell(cell(v[a], 2 ** k), cell(v[b], 2 ** (m - k))), (a, k)
    for a in ROWS_1D:
        assert one_per_cell(cell(v[a], count))
    # the power of the check: stratified 2D points (one per square cell) fail the 2^m × 1 intervals
    st = pass_draws(load({"type": "stratified", "sample_count": count}), 100, 11, [2], passes=1)
    assert not all(one_per_cell(cell(st[0], 2 ** k), cell(st[1], 2 ** (m - k))) for k in range(m + 1))


def _chi2_pvalue(x, y, bins=8):
    h = np.histogram2d(x.ravel(), y.ravel(), bins=bins, range=[[0, 1], [0, 1]])[0]
    return stats.chisquare(h.ravel()).pvalue


@pytest.mark.slow
@pytest.mark.parametrize("kind", STRATIFYING)
def test_dimensions_are_decorrelated(kind):
    """Pairs of dimensions (1D and 2D draws, nearby and not), pooled over 20000 pixels of 64
    (orthogonal: 49) samples, are jointly uniform on an 8 × 8 grid (χ²; each pixel's
    stratification makes it conservative)."""
    s = load({"type": kind, "sample_count": 64 if kind != "orthogonal" else 49})
    v = pass_draws(s, 20000, 3, [2, 2, 2, 2, 1, 1, 1], passes=1)
    for a, b in [(0, 2), (0, 4), (1, 3), (0, 6), (8, 9), (8, 10), (2, 8)]:
        assert _chi2_pvalue(v[a], v[b]) > 1e-4, (kind, a, b)
    # the power: one permutation for two dimensions puts the points on the diagonal
    assert _chi2_pvalue(v[0], v[0]) < 1e-9


@pytest.mark.parametrize("kind", ["stratified", "ldsampler"])
def test_mitsuba_seeds_correlate_nearby_dimensions(kind):
    """Why pbr hashes the per-dimension seed (pbr.samplers.base.dimension_seed): Mitsuba's
    seed + d relates the permutations of nearby dimensions. Mitsuba's own samplers, 20000
    pixels of 64 samples: stratified's consecutive 1D dimensions give E[x_d x_(d+1)] =
    0.2486, ldsampler's 2D dimensions d and d + 2 correlate at −0.25 (its renders are off
    by up to 5 % in soft shadows with indirect light, against independent). pbr's, in the same
    layout, are jointly uniform (above)."""
    pixels, n = 20000, 64
    m = mi.load_dict({"type": kind, "sample_count": n})
    m.set_samples_per_wavefront(n)
    m.seed(13, pixels * n)
    if kind == "stratified":      # dimensions 0 and 1, 1D
        x, y = arr(m.next_1d()), arr(m.next_1d())
    else:                         # dimensions 0 and 2, 2D (x of each)
        x, _, y = arr(m.next_2d().x), m.next_2d(), arr(m.next_2d().x)
    se = np.std(x * y) / math.sqrt(x.size)
    assert abs(np.mean(x * y) - 0.25) > 5 * se     # measured: 7.4 (stratified), 117 (ldsampler) se
    assert _chi2_pvalue(x, y) < 1e-9


class _Record(Integrator):
    """Records its draws (next_2d, next_1d) and returns black."""

    def __init__(self):
        self.draws = []

    def sample_channels(self, scene, rng, ray, weight, active=True):
        uv, w = next_2d(rng), next_1d(rng)
        self.draws.append((uv.x, uv.y, w))
        zero = dr.zeros(jt.Float, dr.width(w))
        return [zero, zero, zero]


@pytest.mark.parametrize("kind", STRATIFYING)
def test_renderer_keeps_a_pixel_stratified_over_passes(kind):
    """Through pbr.render: one pixel, its 64 (49) samples over passes of at most 8 lanes."""
    scene = pbr.load_dict({
        "type": "scene", "integrator": {"type": "path"},
        "sensor": {"type": "perspective", "film": {"type": "hdrfilm", "width": 1, "height": 1,
                                                   "rfilter": {"type": "box"}},
                   "sampler": {"type": kind, "sample_count": 49 if kind == "orthogonal" else 64}}})
    rec = _Record()
    img = pbr.render(scene, integrator=rec, max_lanes=8, progress=False)
    assert img.stats.passes >= 6
    u, v, w = (np.concatenate([arr(d[i]) for d in rec.draws])[None] for i in range(3))
    n = u.size
    assert n == scene.sensors[0].sampler.sample_count
    r = math.isqrt(n)
    if kind == "orthogonal":     # dims 4, 5 and 6 (after pixel and aperture): pairwise p × p
        assert one_per_cell(cell(u, r), cell(v, r)) and one_per_cell(cell(v, r), cell(w, r))
    elif kind == "ldsampler":
        assert all(one_per_cell(cell(u, 2 ** k), cell(v, 2 ** (6 - k))) for k in range(7))
    else:
        assert one_per_cell(cell(u, r), cell(v, r))
    assert one_per_cell(cell(w, n))


# ----------------------------------------------------------------- unbiased, and better than independent
def f2(u, v):
    """A smooth 2D integrand: ∫∫ = (e − 1)·4/3."""
    return np.exp(u) * (1.0 + v * v)


F2 = (math.e - 1.0) * 4.0 / 3.0


def f1(w):
    """A smooth 1D integrand: ∫ = 1."""
    return 0.5 * math.pi * np.sin(math.pi * w)


def estimates(sampler, n_pixels, seed):
    """Per-pixel estimates of ∫f2 (dims 0, 1: a next_2d) and ∫f1 (dim 2: a next_1d)."""
    v = pass_draws(sampler, n_pixels, seed, [2, 1], passes=2).astype(np.float64)
    return f2(v[0], v[1]).mean(axis=1), f1(v[2]).mean(axis=1)


def independent_estimates(n, n_pixels, seed):
    rng = IndependentSampler.rng(n_pixels * n, seed, 0)
    u, v, w = (arr(rng.next_float32()).astype(np.float64).reshape(n_pixels, n) for _ in range(3))
    return f2(u, v).mean(axis=1), f1(w).mean(axis=1)


@pytest.mark.parametrize("kind", STRATIFYING)
def test_mean_over_pixels_is_unbiased(kind):
    s = load({"type": kind, "sample_count": 16 if kind != "orthogonal" else 25})
    e2, e1 = (np.concatenate(x) for x in zip(*[estimates(s, 2000, seed) for seed in range(4)]))
    for e, exact in ((e2, F2), (e1, 1.0)):
        se = e.std(ddof=1) / math.sqrt(e.size)
        assert abs(e.mean() - exact) < 3 * se + 1e-6, (kind, e.mean(), exact, se)


# RMS error of a pixel's estimate over independent's at 64 (orthogonal 49) samples, 2000
# pixels; measured: 2D (f2) stratified 0.135, multijitter 0.090, orthogonal 0.103, ldsampler
# 0.123; 1D (f1) 0.032, 0.032, 0.043, 0.0015. Independent's own is σ/√N (checked below).
MAX_ERROR_RATIO = 0.25


@pytest.mark.parametrize("kind", STRATIFYING)
def test_error_below_independent(kind):
    s = load({"type": kind, "sample_count": 64 if kind != "orthogonal" else 49})
    n = s.sample_count
    e2, e1 = estimates(s, 2000, 1)
    i2, i1 = independent_estimates(n, 2000, 1)
    rms = lambda e, exact: math.sqrt(np.mean((e - exact) ** 2))   # noqa: E731
    r2, r1 = rms(e2, F2) / rms(i2, F2), rms(e1, 1.0) / rms(i1, 1.0)
    print(f"{kind}: RMS error / independent's: 2D {r2:.4f}, 1D {r1:.4f}")
    assert r2 < MAX_ERROR_RATIO and r1 < MAX_ERROR_RATIO, (kind, r2, r1)
    # independent itself sits at the Monte Carlo rate σ/√N (the reference of the ratio)
    sigma2 = math.sqrt(((math.e ** 2 - 1) / 2) * (1 + 2 / 3 + 1 / 5) - F2 ** 2)
    assert abs(rms(i2, F2) / (sigma2 / math.sqrt(n)) - 1) < 0.1


# ----------------------------------------------------------------- kernels and pass layout
def _small_scene(kind):
    count = 25 if kind == "orthogonal" else 16
    return pbr.load_dict({
        "type": "scene", "integrator": {"type": "path", "max_depth": 3},
        "sensor": {"type": "perspective", "fov": 40,
                   "film": {"type": "hdrfilm", "width": 24, "height": 16, "rfilter": {"type": "box"}},
                   "sampler": {"type": kind, "sample_count": count}},
        "env": {"type": "constant", "radiance": {"type": "rgb", "value": [0.8, 0.9, 1.0]}},
        "sphere": {"type": "sphere", "center": [0, 0, 3], "radius": 1.0, "bsdf": {"type": "diffuse"}},
    })


@pytest.mark.parametrize("kind", STRATIFYING)
def test_one_kernel_for_every_seed_and_pass(kind):
    scene = _small_scene(kind)
    pbr.render(scene, seed=1, progress=False, max_lanes=2048)
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        dr.kernel_history()                  # clear
        img = pbr.render(scene, seed=2, progress=False, max_lanes=2048)
        history = dr.kernel_history()
    finally:
        dr.set_flag(dr.JitFlag.KernelHistory, False)
    assert img.stats.passes > 1
    big = [k for k in history if k.get("operation_count", 0) > 200]     # the path tracer's kernel, once a pass
    assert len(big) >= img.stats.passes
    misses = [k for k in big if not k["cache_hit"]]
    assert not misses, f"{len(misses)} of {len(history)} kernels compiled again for a new seed"


@pytest.mark.parametrize("kind", ["stratified", "ldsampler"])
def test_image_does_not_depend_on_passes(kind):
    scene = _small_scene(kind)
    a = np.asarray(pbr.render(scene, seed=3, progress=False))
    b = np.asarray(pbr.render(scene, seed=3, progress=False, max_lanes=1000))
    c_img = pbr.render(scene, seed=4, progress=False)
    c = np.asarray(c_img)
    assert c_img.stats.passes >= 1
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


# ----------------------------------------------------------------- a rendered image
# measured at 64 (orthogonal 49) spp: stratified 0.49, multijitter 0.46, orthogonal 0.49
IMAGE_ERROR_RATIO = 0.75


@pytest.mark.slow
@pytest.mark.parametrize("kind", STRATIFYING)
def test_image_error_below_independent(kind):
    """On its reference scene (path tracing, soft shadows, checker edges) at 64 spp (orthogonal:
    49), the RMS error of pbr's image against Mitsuba's 16384-spp reference, relative to
    independent's at the same spp (mean over 2 seeds), is below IMAGE_ERROR_RATIO."""
    from pbr.reference import REFERENCE_SCENES
    from pbr.image import read_image
    folder = REFERENCE_SCENES / f"sampler_{kind}"
    ref = np.asarray(read_image(folder / "reference.exr"), dtype=np.float64)[..., :3]
    spp = 49 if kind == "orthogonal" else 64
    errors = {}
    for sampler in (kind, "independent"):
        scene = pbr.load_file(str(folder / "scene.xml"))
        scene.sensors[0].sampler = load({"type": sampler, "sample_count": spp})
        errors[sampler] = np.mean([math.sqrt(np.mean((np.asarray(pbr.render(scene, seed=s, progress=False),
                                                                 dtype=np.float64) - ref) ** 2))
                                   for s in (1, 2)])
    ratio = errors[kind] / errors["independent"]
    print(f"{kind}: image RMS error {errors[kind]:.5f}, independent {errors['independent']:.5f}, ratio {ratio:.3f}")
    assert ratio < IMAGE_ERROR_RATIO
