"""pbr.spectral.srgb_model against Mitsuba 3.9.1's scalar_spectral variant: the table read from
the mitsuba wheel, srgb_model_fetch bit for bit (random colours, greys, ties, clamped and NaN
channels, lookups on the table's grid), srgb_model_eval and srgb_model_mean within 2 float32
ulps (Mitsuba's scalar rsqrt is not correctly rounded), the ``srgb`` plugin's eval, the model's
round trip through D65 and the CIE curves, and malformed tables refused."""
import os

import numpy as np
import pytest

from pbr import jit as jt
from pbr.core import spectrum as spectra
from pbr.core.properties import mitsuba_package_dir
from pbr.errors import SceneError
from pbr.spectral import srgb_model as sm
from spectral_mitsuba import array4, lanes, scalar_spectral

#: 2 ulps of values in [0.5, 1): eval's outputs lie in [0, 1]
EVAL_ATOL = 2.5e-7


@pytest.fixture(scope="module")
def mi():
    with scalar_spectral() as m:
        yield m


def edge_colours(table):
    """Colours that take every branch of rgb2spec_fetch and land on the table's grid."""
    z = float(table.scale[37])                      # z exactly on a slice
    on_grid = [z * 11 / (table.resolution - 1), z * 63 / (table.resolution - 1)]
    return np.array([
        [0, 0, 0], [1, 1, 1], [0.5, 0.5, 0.5], [0.2, 0.2, 0.2], [1.5, 1.5, 1.5], [-1, -1, -1],
        [0.7, 0.7, 0.2], [0.3, 0.7, 0.7], [0.7, 0.2, 0.7], [0, 0, 0.3], [1, 0, 0], [1e-8, 0, 0],
        [1, 1, 0.999], [-0.5, 0.3, 2.0], [np.nan, 0.2, 0.3], [0.2, np.inf, 0.1], [0.3, 0.2, -np.inf],
        [z, on_grid[0], on_grid[1]], [on_grid[1], z, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 1.0],
        [float(table.scale[-2]), 0.1, 0.05], [float(table.scale[1]), 0.0, 0.0]], dtype=np.float32)


def mitsuba_fetch(mi, colours):
    return np.array([list(mi.srgb_model_fetch(mi.Color3f(*map(float, c)))) for c in colours], np.float32)


def test_table_is_read_from_the_mitsuba_wheel():
    table = sm.srgb_table()
    assert table.resolution == 64 and table.data.shape == (3, 64, 64, 64, 3)
    assert table.scale[0] == 0 and table.scale[-1] == 1 and np.all(np.diff(table.scale) > 0)
    assert np.all(np.isfinite(table.data))
    assert os.path.isfile(os.path.join(mitsuba_package_dir(), "data", "srgb.coeff"))


def test_fetch_matches_mitsuba_bit_for_bit(mi):
    rng = np.random.default_rng(7)
    colours = np.concatenate([rng.random((1500, 3)), rng.random((300, 3)) ** 6,
                              edge_colours(sm.srgb_table())]).astype(np.float32)
    np.testing.assert_array_equal(sm.srgb_model_fetch(colours), mitsuba_fetch(mi, colours))


def test_fetch_of_greys_is_the_closed_form():
    v = np.array([0.25, 0.5, 0.9], np.float32)
    c = sm.srgb_model_fetch(np.repeat(v[:, None], 3, axis=1))
    np.testing.assert_array_equal(c[:, :2], 0)
    np.testing.assert_allclose(c[:, 2], (v - 0.5) / np.sqrt(v * (1 - v)), rtol=1e-6)
    np.testing.assert_array_equal(sm.srgb_model_fetch([[0, 0, 0], [1, 1, 1]])[:, 2], [-8192, 8192])


def test_fetch_keeps_the_shape_and_refuses_non_colours():
    rng = np.random.default_rng(1)
    colours = rng.random((2, 5, 3)).astype(np.float32)
    c = sm.srgb_model_fetch(colours)
    assert c.shape == (2, 5, 3)
    np.testing.assert_array_equal(c.reshape(-1, 3), sm.srgb_model_fetch(colours.reshape(-1, 3)))
    with pytest.raises(ValueError, match=r"\(\.\.\., 3\)"):
        sm.srgb_model_fetch(np.zeros((4, 2)))


def test_eval_matches_mitsuba(mi):
    rng = np.random.default_rng(2)
    colours = np.concatenate([rng.random((400, 3)), edge_colours(sm.srgb_table())]).astype(np.float32)
    coeffs = sm.srgb_model_fetch(colours)
    coeffs = np.concatenate([coeffs, [[0, 0, np.inf], [0, 0, -np.inf]]]).astype(np.float32)
    wl = rng.uniform(360, 830, (coeffs.shape[0], 4)).astype(np.float32)
    wl[0] = [360, 830, 538, 600]
    theirs = np.array([list(mi.srgb_model_eval(mi.ScalarArray3f(*map(float, c)), mi.Spectrum(*map(float, w))))
                       for c, w in zip(coeffs, wl)], np.float32)
    np.testing.assert_array_equal(theirs[-2:], [[1] * 4, [0] * 4])
    np.testing.assert_allclose(sm.srgb_model_eval(coeffs, wl), theirs, rtol=0, atol=EVAL_ATOL)
    ours = lanes(sm.srgb_model_eval_jit(jt.vec3(coeffs), array4(wl)))
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=EVAL_ATOL)
    one = np.array(sm.srgb_model_eval_jit(jt.vec3(coeffs), jt.floats(wl[:, 1])), np.float32)
    np.testing.assert_allclose(one, theirs[:, 1], rtol=0, atol=EVAL_ATOL)
    assert (ours >= 0).all() and (ours <= 1).all()


def test_srgb_plugin_evaluates_the_model(mi):
    rng = np.random.default_rng(4)
    colours = rng.random((60, 3)).astype(np.float32)
    wl = rng.uniform(360, 830, (60, 4)).astype(np.float32)
    si = mi.SurfaceInteraction3f()
    theirs = []
    for c, w in zip(colours, wl):
        si.wavelengths = mi.Spectrum(*map(float, w))
        theirs.append(list(mi.load_dict({"type": "srgb", "color": list(map(float, c))}).eval(si)))
    ours = sm.srgb_model_eval(sm.srgb_model_fetch(colours), wl)
    np.testing.assert_allclose(ours, np.array(theirs, np.float32), rtol=0, atol=EVAL_ATOL)


def test_mean_matches_mitsuba(mi):
    rng = np.random.default_rng(5)
    coeffs = sm.srgb_model_fetch(np.concatenate([rng.random((200, 3)), [[0, 0, 0], [1, 1, 1]]]))
    theirs = np.array([mi.srgb_model_mean(mi.ScalarArray3f(*map(float, c))) for c in coeffs], np.float32)
    np.testing.assert_allclose(sm.srgb_model_mean(coeffs), theirs, rtol=0, atol=EVAL_ATOL)


def test_upsampled_spectrum_under_d65_is_the_colour_again():
    """Jakob & Hanika's fit: the reflectance spectrum of c, lit by D65 and projected on the CIE
    curves (Mitsuba's spectrum_list_to_srgb), gives back c to the table's accuracy (its
    interpolation in a 64³ grid: max 1.2·10⁻³ over these colours)."""
    rng = np.random.default_rng(0)
    colours = rng.random((200, 3)).astype(np.float32)
    wl = np.linspace(360.0, 830.0, 1901)
    spectra_ = sm.srgb_model_eval(sm.srgb_model_fetch(colours), np.broadcast_to(wl.astype(np.float32), (200, wl.size)))
    back = np.array([spectra.spectrum_list_to_srgb(wl, s.astype(np.float64), bounded=False, d65=True)[0]
                     for s in spectra_])
    np.testing.assert_allclose(back, colours, rtol=0, atol=2e-3)


def write_table(path, res=2, header=b"SPEC", nfine=1, fwd=None):
    blob = header + np.uint32(res).tobytes() + np.linspace(0, 1, res, dtype=np.float32).tobytes()
    blob += np.zeros(3 * res ** 3 * 3, np.float32).tobytes() + np.uint32(nfine).tobytes()
    blob += np.zeros(4 * nfine + 12 if fwd is None else fwd, np.float32).tobytes()
    path.write_bytes(blob)
    return str(path)


def test_small_table_reads_and_bad_tables_are_refused(tmp_path):
    table = sm.read_table(write_table(tmp_path / "ok.coeff"))
    assert table.resolution == 2 and table.data.shape == (3, 2, 2, 2, 3)
    np.testing.assert_array_equal(sm.srgb_model_fetch([[0.3, 0.1, 0.2]], table), [[0, 0, 0]])
    for name, kwargs, message in [("header.coeff", {"header": b"SPEK"}, "no 'SPEC' header"),
                                  ("nofwd.coeff", {"nfine": 0}, "forward model"),
                                  ("short.coeff", {"fwd": 3}, "forward model")]:
        path = write_table(tmp_path / name, **kwargs)
        with pytest.raises(SceneError, match=message) as e:
            sm.read_table(path)
        assert name in str(e.value)
    (tmp_path / "cut.coeff").write_bytes(b"SPEC" + np.uint32(64).tobytes() + b"\0" * 100)
    with pytest.raises(SceneError, match="truncated"):
        sm.read_table(str(tmp_path / "cut.coeff"))
