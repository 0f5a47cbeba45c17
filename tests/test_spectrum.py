"""Spectra → linear sRGB, against Mitsuba's RGB variant (llvm_ad_rgb) on the same input.

Mitsuba integrates in double but stores the resulting colour as float32, so the
tolerance is two float32 ulps of the largest component: 2 · 2⁻²³ · max(1, max|rgb|).
"""
from __future__ import annotations

import os

import numpy as np
import pytest

import mitsuba as mi
from pbr import registry
from pbr.core import load_dict, load_file
from pbr.core import spectrum as spectra

mi.set_variant("llvm_ad_rgb")
MI_DIR = os.path.dirname(mi.__file__)

SPECTRA = {
    "smooth": [(400, 0.1), (500, 0.3), (600, 0.8), (700, 0.5)],
    "narrow_green": [(520, 0.0), (540, 0.9), (560, 0.0)],
    "wide_range": [(300, 0.5), (450, 0.05), (620, 0.7), (900, 0.2)],
    "irregular": [(380.5, 0.2), (401.0, 0.6), (455.25, 0.4), (610.0, 0.95), (611.0, 0.1), (779.0, 0.3)],
    "bright": [(360, 1.8), (830, 1.8)],
    "blue_out_of_gamut": [(400, 0.1), (500, 1.9)],
}


def close_to_mitsuba(ours, theirs):
    theirs = np.asarray(theirs, dtype=np.float64).reshape(-1)
    tol = 2 * 2.0 ** -23 * max(1.0, np.abs(theirs).max())
    assert np.abs(np.asarray(ours) - theirs).max() <= tol, (ours, theirs)


def mitsuba_rgb(plugin: dict, key: str) -> np.ndarray:
    return np.array(mi.traverse(mi.load_dict(plugin))[key], dtype=np.float64).reshape(-1)


@pytest.mark.parametrize("name", SPECTRA)
def test_reflectance_spectrum(name):
    ours, _ = spectra.to_srgb(spectra.from_pairs(SPECTRA[name]), emissive=False)
    theirs = mitsuba_rgb({"type": "diffuse", "reflectance": {"type": "spectrum", "value": SPECTRA[name]}},
                         "reflectance.value")
    close_to_mitsuba(ours, theirs)


@pytest.mark.parametrize("name", SPECTRA)
def test_emission_spectrum(name):
    ours, _ = spectra.to_srgb(spectra.from_pairs(SPECTRA[name]), emissive=True)
    theirs = mitsuba_rgb({"type": "point", "intensity": {"type": "spectrum", "value": SPECTRA[name]}},
                         "intensity.value")
    close_to_mitsuba(ours, theirs)


@pytest.mark.parametrize("name", ["smooth", "bright"])
def test_unbounded_spectrum(name):
    ours, _ = spectra.to_srgb(spectra.from_pairs(SPECTRA[name]), emissive=False, unbounded=True)
    theirs = mitsuba_rgb({"type": "conductor", "eta": {"type": "spectrum", "value": SPECTRA[name]}}, "eta.value")
    close_to_mitsuba(ours, theirs)
    assert np.any(ours > 1) == (name == "bright")          # not clamped to [0, 1]


def test_constant_spectrum_reflectance_vs_emitter():
    refl, _ = spectra.to_srgb(spectra.uniform(0.3), emissive=False)
    np.testing.assert_array_equal(refl, [0.3, 0.3, 0.3])   # Mitsuba: a 'uniform' texture
    emit, _ = spectra.to_srgb(spectra.uniform(2.0), emissive=True)
    close_to_mitsuba(emit, mitsuba_rgb({"type": "point", "intensity": {"type": "spectrum", "value": 2.0}},
                                       "intensity.value"))


def test_unit_reflectance_is_white():
    # D65 weighting: a perfectly white reflector stays white (up to the CIE tables' rounding)
    rgb, _ = spectra.spectrum_list_to_srgb([360, 830], [1, 1], bounded=False, d65=True)
    np.testing.assert_allclose(rgb, 1.0, atol=2e-3)


def test_out_of_gamut_reflectance_is_clamped():
    rgb, clamped = spectra.to_srgb(spectra.from_pairs(SPECTRA["blue_out_of_gamut"]), emissive=False)
    assert clamped and rgb.min() == 0.0 and rgb.max() == 1.0


def test_spd_file_matches_mitsuba():
    for name in ("Au.eta", "Cu.k"):
        path = os.path.join(MI_DIR, "data", "ior", f"{name}.spd")
        ours, _ = spectra.to_srgb(spectra.read_spd(path), emissive=False, unbounded=True)
        theirs = mitsuba_rgb({"type": "conductor", "eta": {"type": "spectrum", "filename": path}}, "eta.value")
        close_to_mitsuba(ours, theirs)


def test_spd_parse_errors_name_file_and_line(tmp_path):
    good = tmp_path / "ok.spd"
    good.write_text("# comment\n400 0.5\n\n500 0.25 extra\n")
    s = spectra.read_spd(str(good))
    np.testing.assert_array_equal(s.wavelengths, [400, 500])
    np.testing.assert_array_equal(s.values, [0.5, 0.25])
    bad = tmp_path / "bad.spd"
    bad.write_text("400 0.5\n500 x\n")
    with pytest.raises(ValueError, match=r"bad\.spd:2: .*'500 x'"):
        spectra.read_spd(str(bad))


def test_parse_text_forms():
    assert spectra.parse("0.5") == spectra.uniform(0.5)
    assert spectra.parse("400:0.1,500:0.3") == spectra.parse(" 400:0.1, 500:0.3 ")
    for bad in ("400:0.1 500", "400:0.1 400:0.2", "abc", "400:0.5"):
        with pytest.raises(ValueError):
            spectra.parse(bad)


# -- the same XML through pbr and Mitsuba --------------------------------------------------

class _Colors:
    """Dummy plugin reading each parameter of ``names`` with get_color(**kwargs)."""
    names: dict = {}

    def __init__(self, props):
        self.rgb = {n: props.get_color(n, **kw) for n, kw in self.names.items()}


@pytest.fixture
def color_plugins(monkeypatch):
    monkeypatch.setattr(registry, "_plugins", {})
    monkeypatch.setattr(registry, "_loaded", True)
    for cat, name, names in [("bsdf", "diffuse", {"reflectance": {}}),
                             ("emitter", "point", {"intensity": {}}),
                             ("bsdf", "conductor", {"eta": {"unbounded": True}, "k": {"unbounded": True}})]:
        registry.register(cat, name)(type(name, (_Colors,), {"names": names}))


XML_CASES = {
    "reflectance": ('<bsdf type="diffuse"><spectrum name="reflectance" value="420:0.2, 550:0.7, 650:0.4"/></bsdf>',
                    ["reflectance"]),
    "intensity": ('<emitter type="point"><spectrum name="intensity" value="420:2, 550:5, 650:3"/></emitter>',
                  ["intensity"]),
    "intensity_flat": ('<emitter type="point"><spectrum name="intensity" value="3"/></emitter>', ["intensity"]),
    "ior_files": ('<bsdf type="conductor"><spectrum name="eta" filename="data/ior/Al.eta.spd"/>'
                  '<spectrum name="k" filename="data/ior/Al.k.spd"/></bsdf>', ["eta", "k"]),
}


@pytest.mark.parametrize("name", XML_CASES)
def test_xml_spectrum_matches_mitsuba(color_plugins, tmp_path, name):
    body, keys = XML_CASES[name]
    text = body.replace(" type=", ' version="3.0.0" type=', 1)
    path = tmp_path / "s.xml"
    path.write_text(text)
    ours = load_file(str(path)).rgb                       # data/ior/ found in Mitsuba's package folder
    params = mi.traverse(mi.load_string(text))
    for key in keys:
        close_to_mitsuba(ours[key], np.array(params[f"{key}.value"], dtype=np.float64))


def test_out_of_gamut_warns_with_location(color_plugins):
    spec = {"type": "spectrum", "value": SPECTRA["blue_out_of_gamut"]}
    with pytest.warns(UserWarning, match=r"dict\['reflectance'\]: .*out of gamut.*clamped"):
        bsdf = load_dict({"type": "diffuse", "reflectance": spec})
    assert bsdf.rgb["reflectance"].min() == 0 and bsdf.rgb["reflectance"].max() == 1
