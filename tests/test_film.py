"""hdrfilm and the box/tent/gaussian reconstruction filters, checked against Mitsuba 3's
ImageBlock: same samples in, same developed image out."""
import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.errors import SceneError
from pbr.film import GaussianFilter
from pbr.film.rfilter import exp_half_minimax

mi.set_variant("llvm_ad_rgb")


def load(d):
    """The same plugin dict in pbr and in Mitsuba."""
    return pbr.load_dict(d), mi.load_dict(d)


FILTERS = {
    "box": {"type": "box"},
    "tent": {"type": "tent"},
    "tent_r1.7": {"type": "tent", "radius": 1.7},
    "gaussian": {"type": "gaussian"},
    "gaussian_s0.3": {"type": "gaussian", "stddev": 0.3},
}


def make_film(rfilter: dict, width, height, **params):
    return pbr.load_dict({"type": "hdrfilm", "width": width, "height": height, "rfilter": rfilter,
                          **params})


def random_samples(rng, n, width, height, margin=1.5):
    """Positions over the image and a margin around it, and 3 channels of values."""
    pos = rng.uniform([-margin, -margin], [width + margin, height + margin], (n, 2))
    return pos.astype(np.float32), rng.uniform(0.0, 1.0, (n, 3)).astype(np.float32)


def pbr_develop(film, pos, vals, n_passes=1, coalesce=False):
    film.prepare(vals.shape[1])
    for p, v in zip(np.array_split(pos, n_passes), np.array_split(vals, n_passes)):
        film.put(jt.Array2f(p[:, 0], p[:, 1]), [jt.Float(c) for c in v.T], coalesce=coalesce)
        dr.eval()
    return film.develop()


def mitsuba_develop(mi_filter, width, height, pos, vals):
    """Mitsuba's ImageBlock with channels (v..., 1) developed as hdrfilm does: v / W.
    Non-coalesced mode visits exactly the pixels within the filter radius (what pbr does)."""
    block = mi.ImageBlock([width, height], [0, 0], vals.shape[1] + 1, rfilter=mi_filter,
                          border=False, normalize=False, coalesce=False)
    block.put(mi.Point2f(pos[:, 0], pos[:, 1]),
              [mi.Float(c) for c in vals.T] + [mi.Float(np.ones(len(pos), np.float32))])
    raw = np.array(block.tensor())
    w = raw[..., -1:]
    return raw[..., :-1] / np.where(w == 0, 1, w), raw[..., -1]


@pytest.mark.parametrize("name", FILTERS)
def test_filter_eval_matches_mitsuba(name):
    f, g = load(FILTERS[name])
    assert f.radius == pytest.approx(g.radius(), rel=1e-7)
    assert f.border_size == g.border_size()
    assert f.is_box == g.is_box_filter()
    x = np.linspace(-f.radius, f.radius, 2001, dtype=np.float32)
    ours, theirs = f.eval(jt.Float(x)).numpy(), np.array(g.eval(mi.Float(x)))
    # Mitsuba sums its Gaussian polynomial in powers of x² in float32, whose terms cancel:
    # its values carry up to 1.4e-5 of rounding error. The others agree to float32 rounding.
    atol = 2e-5 if FILTERS[name]["type"] == "gaussian" else 1e-6
    np.testing.assert_allclose(ours, theirs, atol=atol)


def test_gaussian_polynomial_is_the_minimax_fit():
    """Chebyshev alternation: the degree-9 fit of least maximal relative error to exp(-t/2)
    on [0, 16] is the one whose relative error reaches its maximum 11 times, alternating."""
    t = np.linspace(0.0, 16.0, 400001)
    err = exp_half_minimax()(t) * np.exp(t / 2) - 1
    e_max = np.abs(err).max()
    assert e_max == pytest.approx(4.04e-4, rel=1e-3)
    peaks = np.flatnonzero(np.abs(err) > 0.999 * e_max)
    signs = np.sign(err[peaks])
    assert 1 + np.count_nonzero(np.diff(signs)) == 11   # sign changes between peak runs


@pytest.mark.skipif(jt.backend == "cuda", reason="on CUDA the filter uses the exponential")
@pytest.mark.parametrize("stddev", [0.5, 0.3, 1.1])
def test_gaussian_is_the_shifted_fit(stddev):
    """w(x) = q(x²/σ²) - q(16) for |x| < 4σ, else 0."""
    f = pbr.load_dict({"type": "gaussian", "stddev": stddev})
    x = np.linspace(-1.2 * f.radius, 1.2 * f.radius, 3001, dtype=np.float32)
    w = f.eval(jt.Float(x)).numpy()
    t = (x.astype(np.float64) / stddev) ** 2
    q = exp_half_minimax()
    np.testing.assert_allclose(w, np.where(t < 16, np.maximum(q(t) - q(16), 0), 0),
                               atol=1e-6)   # float32 evaluation
    # Within the fit's error of the exact shifted Gaussian, and visibly the fit.
    exact = np.where(t < 16, np.exp(-t / 2) - np.exp(-8.0), 0)
    assert 3e-4 < np.abs(w - exact).max() < 4.1e-4


@pytest.mark.parametrize("name", FILTERS)
def test_splats_match_mitsuba_imageblock(name):
    width, height = 13, 9
    pos, vals = random_samples(np.random.default_rng(1), 3000, width, height)
    ours = pbr_develop(make_film(FILTERS[name], width, height), pos, vals)
    theirs, theirs_w = mitsuba_develop(mi.load_dict(FILTERS[name]), width, height, pos, vals)
    if FILTERS[name]["type"] != "box":
        assert (theirs_w > 0).all()
    # float32 sums of ~100 weighted samples per pixel, added in a different order.
    np.testing.assert_allclose(ours, theirs, atol=1e-5)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["tent_r1.7", "gaussian"])
def test_coalesced_splats_give_the_same_image(name):
    width, height, spp = 10, 7, 8
    rng = np.random.default_rng(5)
    pixel = np.repeat(np.stack(np.meshgrid(np.arange(width), np.arange(height)), -1).reshape(-1, 2),
                      spp, axis=0)       # consecutive lanes: samples of one pixel
    pos = (pixel + rng.uniform(0, 1, pixel.shape)).astype(np.float32)
    vals = rng.uniform(0, 1, (len(pos), 3)).astype(np.float32)
    plain = make_film(FILTERS[name], width, height)
    merged = make_film(FILTERS[name], width, height)
    image = pbr_develop(plain, pos, vals)
    np.testing.assert_allclose(pbr_develop(merged, pos, vals, coalesce=True), image,
                               rtol=1e-6, atol=1e-7)   # only summation order differs
    np.testing.assert_allclose(merged.weights(), plain.weights(), rtol=1e-6)


def test_box_filter_is_plain_per_pixel_mean():
    width, height = 7, 5
    pos, vals = random_samples(np.random.default_rng(2), 2000, width, height, margin=0.5)
    film = make_film(FILTERS["box"], width, height)
    image = pbr_develop(film, pos, vals)
    px = np.floor(pos).astype(int)
    inside = (px[:, 0] >= 0) & (px[:, 0] < width) & (px[:, 1] >= 0) & (px[:, 1] < height)
    total, count = np.zeros((height, width, 3)), np.zeros((height, width, 1))
    np.add.at(total, (px[inside, 1], px[inside, 0]), vals[inside])
    np.add.at(count, (px[inside, 1], px[inside, 0]), 1)
    assert (count > 0).all()
    np.testing.assert_allclose(image, total / count, rtol=1e-5)   # float32 sums of ~60 samples
    np.testing.assert_array_equal(film.weights(), count[..., 0])


def test_unsampled_pixels_develop_to_zero():
    film = make_film(FILTERS["gaussian"], 16, 16)
    image = pbr_develop(film, np.array([[2.5, 2.5]], np.float32), np.ones((1, 3), np.float32))
    assert image[2, 2, 0] == pytest.approx(1.0)
    assert image[10, 10].tolist() == [0, 0, 0] and film.weights()[10, 10] == 0


@pytest.mark.parametrize("name", ["box", "gaussian"])
def test_multi_pass_equals_single_pass(name):
    width, height = 11, 8
    pos, vals = random_samples(np.random.default_rng(3), 3000, width, height)
    one = pbr_develop(make_film(FILTERS[name], width, height), pos, vals, n_passes=1)
    three = pbr_develop(make_film(FILTERS[name], width, height), pos, vals, n_passes=3)
    np.testing.assert_allclose(three, one, rtol=1e-6, atol=1e-7)   # only summation order differs


@pytest.mark.slow
def test_nonfinite_samples_are_counted_and_dropped():
    width, height = 9, 6
    pos, vals = random_samples(np.random.default_rng(4), 1000, width, height)
    bad = np.zeros(len(pos), bool)
    bad[[3, 100, 512, 999]] = True
    bad_vals, bad_pos = vals.copy(), pos.copy()
    bad_vals[3, 0], bad_vals[100, 2], bad_vals[512, 1] = np.nan, np.inf, -np.inf
    bad_pos[999, 1] = np.nan
    film = make_film(FILTERS["gaussian"], width, height)
    film.prepare(3)
    film.put(jt.Array2f(bad_pos[:, 0], bad_pos[:, 1]), [jt.Float(c) for c in bad_vals.T],
             active=jt.Bool(np.arange(len(pos)) != 7))   # an inactive lane is not counted
    assert film.nonfinite_count == 4
    image = film.develop()
    assert np.isfinite(image).all()
    clean = pbr_develop(make_film(FILTERS["gaussian"], width, height),
                        pos[~bad & (np.arange(len(pos)) != 7)], vals[~bad & (np.arange(len(pos)) != 7)])
    np.testing.assert_allclose(image, clean, atol=1e-6)
    film.prepare(3)
    assert film.nonfinite_count == 0


def test_defaults_match_mitsuba():
    film, theirs = load({"type": "hdrfilm"})
    assert film.full_size == tuple(theirs.size()) and film.size == tuple(theirs.crop_size())
    assert film.crop_offset == tuple(theirs.crop_offset())
    assert film.sample_border == theirs.sample_border() is False
    assert isinstance(film.rfilter, GaussianFilter)
    assert film.rfilter.radius == theirs.rfilter().radius()
    assert (film.pixel_format, film.component_format, film.file_format) == ("rgb", "float16", "openexr")


def test_crop_window_and_formats_are_recorded():
    film = make_film(FILTERS["tent"], 40, 30, crop_offset_x=5, crop_offset_y=7,
                     crop_width=20, crop_height=11, pixel_format="RGBA",
                     component_format="float32", sample_border=True)
    assert film.size == (20, 11) and film.crop_offset == (5, 7) and film.full_size == (40, 30)
    assert film.pixel_format == "rgba" and film.has_alpha and film.component_format == "float32"
    assert film.sample_window() == ((-1, -1), (22, 13))   # tent border: ceil(1 - 1/2) = 1
    film.prepare(4)
    assert film.develop().shape == (11, 20, 4)


@pytest.mark.parametrize("params, message", [
    ({"crop_offset_x": 30, "crop_width": 20}, "exceeds the film size"),
    ({"pixel_format": "cmyk"}, "'cmyk'"),
    ({"component_format": "int8"}, "'int8'"),
    ({"file_format": "png"}, "'png'"),
])
def test_bad_film_parameters_are_errors(params, message):
    d = {"type": "hdrfilm", "width": 40, "height": 30, **params}
    with pytest.raises(SceneError, match=message):
        pbr.load_dict(d)
    with pytest.raises(RuntimeError):       # Mitsuba rejects them too
        mi.load_dict(d)


def test_empty_film_is_an_error():
    # Mitsuba accepts a 0-pixel film (and renders nothing); pbr says so instead.
    with pytest.raises(SceneError, match="'height' must be >= 1, got 0"):
        pbr.load_dict({"type": "hdrfilm", "height": 0})


@pytest.mark.parametrize("params, message", [
    ({"type": "tent", "radius": 0.0}, "'radius' must be > 0.0, got 0.0"),
    ({"type": "tent", "radius": float("nan")}, "'radius' must be a finite number, got nan"),
    ({"type": "gaussian", "stddev": -1.0}, "'stddev' must be > 0.0, got -1.0"),
    ({"type": "box", "radius": 2.0}, "unknown parameter 'radius'"),
])
def test_bad_filter_parameters_are_errors(params, message):
    with pytest.raises(SceneError, match=message):
        pbr.load_dict(params)


def test_put_checks_channel_count():
    film = make_film(FILTERS["box"], 4, 4)
    film.prepare(3)
    with pytest.raises(ValueError, match="3 channels"):
        film.put(jt.Array2f(0.5, 0.5), [jt.Float(1.0)])


def fixed_point_words(x, max_value):
    """The fixed-point words of contributions x (float32), in float64 numpy: c = x·2^40 within
    ±max_value·2^40, hi = sign·floor(|c|·2^-32), lo = sign·round(|c| - |hi|·2^32)."""
    c = np.clip(x.astype(np.float64), -max_value, max_value) * 2.0 ** 40
    hi = np.floor(np.abs(c) * 2.0 ** -32)
    lo = np.round(np.abs(c) - hi * 2.0 ** 32)
    return (np.sign(c) * hi).astype(np.int64), (np.sign(c) * lo).astype(np.int64)


@pytest.mark.parametrize("channels", [3, 4])      # 8 words a pixel; 10, padded to 12
def test_fixed_point_words_are_the_sums_of_each_rounded_contribution(channels):
    width, height, spp = 6, 5, 12
    rng = np.random.default_rng(11)
    pixel = rng.integers(0, [width, height], (width * height * spp, 2))
    vals = (rng.standard_normal((len(pixel), channels)) * 10.0 ** rng.uniform(-9, 9, (len(pixel), 1)))
    vals = vals.astype(np.float32)
    film = make_film(FILTERS["box"], width, height)
    film.prepare(channels, spp)
    vals[5, 1] = 4 * film.max_value                # clamped to max_value, and counted
    film.put(jt.Array2f(*pixel.T.astype(np.float32)), [jt.Float(c) for c in vals.T])
    state = film.state()
    entries = np.concatenate([vals, np.ones((len(vals), 1), np.float32)], 1)   # values, weight 1
    flat = (pixel[:, 1] * width + pixel[:, 0])[:, None] * (channels + 1) + np.arange(channels + 1)
    for word, part in zip(("hi", "lo"), fixed_point_words(entries, film.max_value)):
        expected = np.zeros(width * height * (channels + 1), np.int64)
        np.add.at(expected, flat.ravel(), part.ravel())
        np.testing.assert_array_equal(state[word], expected)
    assert film.clamped_count == 1 and film.nonfinite_count == 0


@pytest.mark.parametrize("name", ["tent_r1.7", "gaussian"])
def test_packet_and_atomic_splats_give_the_same_words(name):
    """A film of per-thread copies (ReduceMode.Expand, packets of words) and one of atomic
    scatters (a zero expand threshold), coalesced or not: the same integer sums."""
    width, height, spp = 9, 7, 8
    rng = np.random.default_rng(12)
    pixel = np.repeat(np.stack(np.meshgrid(np.arange(width), np.arange(height)), -1).reshape(-1, 2),
                      spp, axis=0)       # consecutive lanes: samples of one pixel
    pos = jt.Array2f(*(pixel + rng.uniform(0, 1, pixel.shape)).astype(np.float32).T)
    vals = [jt.Float(c) for c in rng.uniform(-1, 2, (len(pixel), 3)).astype(np.float32).T]
    states = []
    threshold = dr.expand_threshold()
    for expand in (threshold, 0):
        for coalesce in (False, True):
            film = make_film(FILTERS[name], width, height)
            dr.set_expand_threshold(expand)
            try:
                film.prepare(3, spp)
            finally:
                dr.set_expand_threshold(threshold)
            assert (film._mode == dr.ReduceMode.Expand) == (expand > 0)
            film.put(pos, vals, coalesce=coalesce)
            states.append(film.state())
    for state in states[1:]:
        for key in ("hi", "lo", "counts"):
            np.testing.assert_array_equal(state[key], states[0][key])


def test_state_of_a_window_and_restore_continue_bit_for_bit():
    width, height, channels = 8, 6, 4
    pos, vals = random_samples(np.random.default_rng(13), 1500, width, height)
    vals = np.concatenate([vals, vals[:, :1] - 0.5], 1)          # 4 channels, some negative
    put = lambda film, s: film.put(jt.Array2f(*pos[s].T), [jt.Float(c) for c in vals[s].T])  # noqa: E731
    whole = make_film(FILTERS["gaussian"], width, height)
    whole.prepare(channels)
    put(whole, slice(None))
    first, resumed = (make_film(FILTERS["gaussian"], width, height) for _ in range(2))
    first.prepare(channels)
    put(first, slice(0, 700))
    resumed.prepare(channels)
    resumed.restore(first.state())
    put(resumed, slice(700, None))
    state = whole.state()
    for key in ("hi", "lo", "counts"):
        np.testing.assert_array_equal(resumed.state()[key], state[key])
    window = pbr.film.hdrfilm.Window(range(1, 4), range(2, 7))
    part = whole.state(window)
    index = window.entries(width, channels + 1)
    for key in ("hi", "lo"):
        np.testing.assert_array_equal(part[key], state[key][index])
