"""hdrfilm and the box/tent/gaussian reconstruction filters, checked against Mitsuba 3's
ImageBlock: same samples in, same developed image out."""
import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

from pbr import jit as jt
from pbr.film import BoxFilter, GaussianFilter, HDRFilm, TentFilter
from pbr.film.rfilter import _EXP_HALF_MINIMAX

mi.set_variant("llvm_ad_rgb")


class FakeProps:
    """Dict-backed stand-in for pbr.scene.properties.Properties; records the queried names."""

    def __init__(self, plugin, params=None, children=()):
        self.values, self.children = dict(params or {}), list(children)
        self.queried, self.id, self.location = set(), "", f"<{plugin}>"

    def _get(self, name, default):
        self.queried.add(name)
        return self.values.get(name, default)

    def get_float(self, name, default, **_):
        v = self._get(name, default)
        return None if v is None else float(v)

    def get_int(self, name, default, *, min=None, max=None):
        v = self._get(name, default)
        if (min is not None and v < min) or (max is not None and v > max):
            self.error(f"{name} {v} out of range")
        return int(v)

    def get_bool(self, name, default):
        return bool(self._get(name, default))

    def get_string(self, name, default, **_):
        return self._get(name, default)

    def get_objects(self, category):
        return [c for c in self.children if c.plugin_category == category]

    def error(self, msg):
        raise ValueError(f"{self.location}: {msg}")


def build(cls, plugin, params=None, children=()):
    props = FakeProps(plugin, params, children)
    obj = cls(props)
    assert set(props.values) <= props.queried, "a supported parameter was not queried"
    return obj


FILTERS = {  # id: (pbr constructor, Mitsuba dict)
    "box": (lambda: build(BoxFilter, "box"), {"type": "box"}),
    "tent": (lambda: build(TentFilter, "tent"), {"type": "tent"}),
    "tent_r1.7": (lambda: build(TentFilter, "tent", {"radius": 1.7}), {"type": "tent", "radius": 1.7}),
    "gaussian": (lambda: build(GaussianFilter, "gaussian"), {"type": "gaussian"}),
    "gaussian_s0.3": (lambda: build(GaussianFilter, "gaussian", {"stddev": 0.3}),
                      {"type": "gaussian", "stddev": 0.3}),
}


def make_film(rfilter, width, height, **params):
    return build(HDRFilm, "hdrfilm", {"width": width, "height": height, **params}, [rfilter])


def random_samples(rng, n, width, height, margin=1.5):
    """Positions over the image and a margin around it, and 3 channels of values."""
    pos = rng.uniform([-margin, -margin], [width + margin, height + margin], (n, 2))
    return pos.astype(np.float32), rng.uniform(0.0, 1.0, (n, 3)).astype(np.float32)


def pbr_develop(film, pos, vals, n_passes=1):
    film.prepare(vals.shape[1])
    for p, v in zip(np.array_split(pos, n_passes), np.array_split(vals, n_passes)):
        film.put(jt.Array2f(p[:, 0], p[:, 1]), [jt.Float(c) for c in v.T])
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
    make, mi_dict = FILTERS[name]
    f, g = make(), mi.load_dict(mi_dict)
    assert f.radius == pytest.approx(g.radius(), rel=1e-7)
    assert f.border_size == g.border_size()
    assert f.is_box == g.is_box_filter()
    x = np.linspace(-f.radius, f.radius, 2001, dtype=np.float32)
    ours, theirs = f.eval(jt.Float(x)).numpy(), np.array(g.eval(mi.Float(x)))
    # Mitsuba sums its Gaussian polynomial in powers of x² in float32, whose terms cancel:
    # its values carry up to 1.4e-5 of rounding error. The others agree to float32 rounding.
    atol = 2e-5 if mi_dict["type"] == "gaussian" else 1e-6
    np.testing.assert_allclose(ours, theirs, atol=atol)


def test_gaussian_polynomial_is_the_minimax_fit():
    """Chebyshev alternation: the degree-9 fit of least maximal relative error to exp(-t/2)
    on [0, 16] is the one whose relative error reaches its maximum 11 times, alternating."""
    t = np.linspace(0.0, 16.0, 400001)
    err = _EXP_HALF_MINIMAX(t) * np.exp(t / 2) - 1
    e_max = np.abs(err).max()
    assert e_max == pytest.approx(4.04e-4, rel=1e-3)
    peaks = np.flatnonzero(np.abs(err) > 0.999 * e_max)
    signs = np.sign(err[peaks])
    assert 1 + np.count_nonzero(np.diff(signs)) == 11   # sign changes between peak runs


@pytest.mark.skipif(jt.backend == "cuda", reason="on CUDA the filter uses the exponential")
@pytest.mark.parametrize("stddev", [0.5, 0.3, 1.1])
def test_gaussian_is_the_shifted_fit(stddev):
    """w(x) = q(x²/σ²) - q(16) for |x| < 4σ, else 0."""
    f = build(GaussianFilter, "gaussian", {"stddev": stddev})
    x = np.linspace(-1.2 * f.radius, 1.2 * f.radius, 3001, dtype=np.float32)
    w = f.eval(jt.Float(x)).numpy()
    t = (x.astype(np.float64) / stddev) ** 2
    q = _EXP_HALF_MINIMAX
    np.testing.assert_allclose(w, np.where(t < 16, np.maximum(q(t) - q(16), 0), 0),
                               atol=1e-6)   # float32 evaluation
    # Within the fit's error of the exact shifted Gaussian, and visibly the fit.
    exact = np.where(t < 16, np.exp(-t / 2) - np.exp(-8.0), 0)
    assert 3e-4 < np.abs(w - exact).max() < 4.1e-4


@pytest.mark.parametrize("name", FILTERS)
def test_splats_match_mitsuba_imageblock(name):
    make, mi_dict = FILTERS[name]
    width, height = 13, 9
    pos, vals = random_samples(np.random.default_rng(1), 3000, width, height)
    ours = pbr_develop(make_film(make(), width, height), pos, vals)
    theirs, theirs_w = mitsuba_develop(mi.load_dict(mi_dict), width, height, pos, vals)
    if mi_dict["type"] != "box":
        assert (theirs_w > 0).all()
    # float32 sums of ~100 weighted samples per pixel, added in a different order.
    np.testing.assert_allclose(ours, theirs, atol=1e-5)


def test_box_filter_is_plain_per_pixel_mean():
    width, height = 7, 5
    pos, vals = random_samples(np.random.default_rng(2), 2000, width, height, margin=0.5)
    film = make_film(build(BoxFilter, "box"), width, height)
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
    film = make_film(build(GaussianFilter, "gaussian"), 16, 16)
    image = pbr_develop(film, np.array([[2.5, 2.5]], np.float32), np.ones((1, 3), np.float32))
    assert image[2, 2, 0] == pytest.approx(1.0)
    assert image[10, 10].tolist() == [0, 0, 0] and film.weights()[10, 10] == 0


@pytest.mark.parametrize("name", ["box", "gaussian"])
def test_multi_pass_equals_single_pass(name):
    width, height = 11, 8
    pos, vals = random_samples(np.random.default_rng(3), 3000, width, height)
    one = pbr_develop(make_film(FILTERS[name][0](), width, height), pos, vals, n_passes=1)
    three = pbr_develop(make_film(FILTERS[name][0](), width, height), pos, vals, n_passes=3)
    np.testing.assert_allclose(three, one, rtol=1e-6, atol=1e-7)   # only summation order differs


def test_nonfinite_samples_are_counted_and_dropped():
    width, height = 9, 6
    pos, vals = random_samples(np.random.default_rng(4), 1000, width, height)
    bad = np.zeros(len(pos), bool)
    bad[[3, 100, 512, 999]] = True
    bad_vals, bad_pos = vals.copy(), pos.copy()
    bad_vals[3, 0], bad_vals[100, 2], bad_vals[512, 1] = np.nan, np.inf, -np.inf
    bad_pos[999, 1] = np.nan
    film = make_film(build(GaussianFilter, "gaussian"), width, height)
    film.prepare(3)
    film.put(jt.Array2f(bad_pos[:, 0], bad_pos[:, 1]), [jt.Float(c) for c in bad_vals.T],
             active=jt.Bool(np.arange(len(pos)) != 7))   # an inactive lane is not counted
    assert film.nonfinite_count == 4
    image = film.develop()
    assert np.isfinite(image).all()
    clean = pbr_develop(make_film(build(GaussianFilter, "gaussian"), width, height),
                        pos[~bad & (np.arange(len(pos)) != 7)], vals[~bad & (np.arange(len(pos)) != 7)])
    np.testing.assert_allclose(image, clean, atol=1e-6)
    film.prepare(3)
    assert film.nonfinite_count == 0


def test_defaults_match_mitsuba():
    film, theirs = build(HDRFilm, "hdrfilm"), mi.load_dict({"type": "hdrfilm"})
    assert film.full_size == tuple(theirs.size()) and film.size == tuple(theirs.crop_size())
    assert film.crop_offset == tuple(theirs.crop_offset())
    assert film.sample_border == theirs.sample_border() is False
    assert isinstance(film.rfilter, GaussianFilter)
    assert film.rfilter.radius == theirs.rfilter().radius()
    assert (film.pixel_format, film.component_format, film.file_format) == ("rgb", "float16", "openexr")


def test_crop_window_and_formats_are_recorded():
    film = make_film(build(TentFilter, "tent"), 40, 30, crop_offset_x=5, crop_offset_y=7,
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
    with pytest.raises(ValueError, match=message):
        make_film(build(BoxFilter, "box"), 40, 30, **params)


@pytest.mark.parametrize("cls, params, message", [
    (TentFilter, {"radius": 0.0}, "radius"),
    (TentFilter, {"radius": float("nan")}, "nan"),
    (GaussianFilter, {"stddev": -1.0}, "-1.0"),
])
def test_bad_filter_parameters_are_errors(cls, params, message):
    with pytest.raises(ValueError, match=message):
        build(cls, cls.plugin_name, params)


def test_put_checks_channel_count():
    film = make_film(build(BoxFilter, "box"), 4, 4)
    film.prepare(3)
    with pytest.raises(ValueError, match="3 channels"):
        film.put(jt.Array2f(0.5, 0.5), [jt.Float(1.0)])
