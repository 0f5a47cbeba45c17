"""The mitchell, catmullrom and lanczos reconstruction filters against Mitsuba's (llvm_ad_rgb):
w(x) bit for bit, radius, border, the film's splats; bad parameters; the squared filter that
gives Σw² for the weighted-mean variance (pbr.compare)."""
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.errors import SceneError
from pbr.film.rfilter import SquaredFilter
from test_film import make_film, mitsuba_develop, pbr_develop, random_samples

import mitsuba as mi
mi.set_variant("llvm_ad_rgb")

FILTERS = {
    "mitchell": {"type": "mitchell"},
    "mitchell_bspline": {"type": "mitchell", "B": 1.0, "C": 0.0},
    "mitchell_B0.2_C0.7": {"type": "mitchell", "B": 0.2, "C": 0.7},
    "catmullrom": {"type": "catmullrom"},
    "lanczos": {"type": "lanczos"},
    "lanczos_1": {"type": "lanczos", "lobes": 1},
    "lanczos_2": {"type": "lanczos", "lobes": 2},
}


def evaluate(d, x):
    ours, theirs = pbr.load_dict(d), mi.load_dict(d)
    return ours.eval(jt.Float(x)).numpy(), np.array(theirs.eval(mi.Float(x)), dtype=np.float32)


@pytest.mark.parametrize("name", FILTERS)
def test_filter_matches_mitsuba(name):
    d = FILTERS[name]
    f, g = pbr.load_dict(d), mi.load_dict(d)
    assert f.radius == g.radius() and f.border_size == g.border_size()
    assert f.is_box is False and g.is_box_filter() is False
    # [-r, r] and a margin beyond it, where w = 0; plus the knots and the centre exactly
    x = np.concatenate([np.linspace(-1.1 * f.radius, 1.1 * f.radius, 20001, dtype=np.float32),
                        np.float32([0, 1, -1, 2, -2, f.radius, -f.radius, 1e-9, 5.9e-8, 6e-8])])
    ours, theirs = evaluate(d, x)
    assert np.array_equal(ours, theirs), np.abs(ours - theirs).max()
    assert (ours[np.abs(x) > f.radius] == 0).all()


def test_mitchell_matches_mitsuba_over_b_and_c():
    """Bit for bit over an 11 x 11 grid of (B, C) in [0, 1]²: the coefficients are rounded as
    Mitsuba's compiled arithmetic rounds them."""
    x = np.linspace(-2.2, 2.2, 4001, dtype=np.float32)
    for b in np.linspace(0, 1, 11):
        for c in np.linspace(0, 1, 11):
            ours, theirs = evaluate({"type": "mitchell", "B": float(b), "C": float(c)}, x)
            assert np.array_equal(ours, theirs), (b, c, np.abs(ours - theirs).max())


def test_known_values():
    """Closed forms: Mitchell (1/3, 1/3) at 0 is (6 - 2/3)/6 = 8/9; Catmull-Rom interpolates
    (w(0) = 1, w(±1) = w(±2) = 0); the cubic family integrates to 1; Lanczos w(1.4) =
    sinc(1.4) sinc(1.4/3)."""
    x = np.linspace(-2, 2, 400001)
    dx = x[1] - x[0]
    for d in ({"type": "mitchell"}, {"type": "mitchell", "B": 0.2, "C": 0.7}, {"type": "catmullrom"}):
        w = pbr.load_dict(d).eval(jt.Float(x.astype(np.float32))).numpy().astype(np.float64)
        assert np.sum(w) * dx == pytest.approx(1.0, abs=1e-6)
    m = pbr.load_dict({"type": "mitchell"}).eval(jt.Float([0.0])).numpy()[0]
    assert m == pytest.approx(8 / 9, rel=1e-6)
    cr = pbr.load_dict({"type": "catmullrom"}).eval(jt.Float([0.0, 1.0, -1.0, 2.0])).numpy()
    assert np.allclose(cr, [1, 0, 0, 0], atol=1e-7)
    lz = pbr.load_dict({"type": "lanczos"}).eval(jt.Float([1.4])).numpy()[0]
    assert lz == pytest.approx(np.sinc(1.4) * np.sinc(1.4 / 3), rel=1e-5)


@pytest.mark.parametrize("name, negative", [("mitchell", True), ("mitchell_bspline", False),
                                            ("catmullrom", True), ("lanczos", True),
                                            ("lanczos_1", False), ("lanczos_2", True)])
def test_negative_lobes_flag(name, negative):
    f = pbr.load_dict(FILTERS[name])
    assert f.has_negative_lobes is negative
    w = f.eval(jt.Float(np.linspace(0, f.radius, 10001, dtype=np.float32))).numpy()
    assert bool(w.min() < -1e-4) is negative
    assert pbr.load_dict({"type": "gaussian"}).has_negative_lobes is False


@pytest.mark.slow
@pytest.mark.parametrize("name", ["mitchell", "catmullrom", "lanczos"])
def test_splats_match_mitsuba_imageblock(name):
    """The film develops Σw·v / Σw with the signed weights, as Mitsuba's ImageBlock + hdrfilm."""
    width, height = 13, 9
    pos, vals = random_samples(np.random.default_rng(2), 4000, width, height, margin=3.5)
    ours = pbr_develop(make_film(FILTERS[name], width, height), pos, vals)
    theirs, theirs_w = mitsuba_develop(mi.load_dict(FILTERS[name]), width, height, pos, vals)
    assert (theirs_w > 0).all()
    np.testing.assert_allclose(ours, theirs, atol=2e-5)


@pytest.mark.slow
def test_squared_filter_accumulates_squared_weights():
    """Σw² per pixel from the squared filter equals the sum of the squared products
    w(dx)²·w(dy)² over the samples (computed directly in numpy)."""
    base = pbr.load_dict({"type": "lanczos", "lobes": 2})
    film = make_film({"type": "lanczos", "lobes": 2}, 5, 4)
    film.rfilter = SquaredFilter(base)
    pos, vals = random_samples(np.random.default_rng(3), 500, 5, 4, margin=2.5)
    pbr_develop(film, pos, vals)
    w2 = film.weights()
    cx, cy = np.arange(5) + 0.5, np.arange(4) + 0.5
    wx = base.eval(jt.Float((cx[None, :] - pos[:, :1]).ravel().astype(np.float32))).numpy().reshape(-1, 5)
    wy = base.eval(jt.Float((cy[None, :] - pos[:, 1:]).ravel().astype(np.float32))).numpy().reshape(-1, 4)
    expected = np.einsum("nx,ny->yx", wx.astype(np.float64) ** 2, wy.astype(np.float64) ** 2)
    np.testing.assert_allclose(w2, expected, rtol=1e-4)


@pytest.mark.parametrize("params, message", [
    ({"type": "mitchell", "B": -0.1}, r"'B' must be >= 0.0, got -0.1"),
    ({"type": "mitchell", "B": 1.5}, r"'B' must be <= 1.0, got 1.5"),
    ({"type": "mitchell", "C": 5.0}, r"'C' must be <= 1.0, got 5.0"),
    ({"type": "mitchell", "C": float("nan")}, r"'C' must be a finite number, got nan"),
    ({"type": "lanczos", "lobes": 0}, r"'lobes' must be >= 1, got 0"),
    ({"type": "lanczos", "lobes": -2}, r"'lobes' must be >= 1, got -2"),
    ({"type": "lanczos", "lobes": 2.5}, r"'lobes' has the wrong type: expected integer, got float"),
    ({"type": "catmullrom", "B": 1.0}, r"unknown parameter 'B'"),
])
def test_bad_parameters_name_element_and_value(params, message):
    with pytest.raises(SceneError, match=message) as e:
        pbr.load_dict({"type": "hdrfilm", "rfilter": params})
    assert f"rfilter '{params['type']}'" in str(e.value)


def test_bad_parameter_in_xml_names_file_and_line(tmp_path):
    path = tmp_path / "scene.xml"
    path.write_text('<scene version="3.0.0">\n  <sensor type="perspective">\n'
                    '    <film type="hdrfilm">\n      <rfilter type="lanczos">\n'
                    '        <integer name="lobes" value="0"/>\n      </rfilter>\n'
                    '    </film>\n  </sensor>\n</scene>\n')
    with pytest.raises(SceneError) as e:
        pbr.load_file(str(path))
    text = str(e.value)
    assert f"{path}:5" in text and '<rfilter type="lanczos">' in text and "got 0" in text, text


def test_mitsuba_accepts_what_pbr_refuses():
    """The refusals are pbr's: Mitsuba 3.9.1 checks neither B, C nor lobes (so the README
    lists them as a difference)."""
    assert mi.load_dict({"type": "mitchell", "B": 5.0, "C": -3.0}).eval(0.0)[0] < 0
    assert mi.load_dict({"type": "lanczos", "lobes": 0}).radius() == 0
