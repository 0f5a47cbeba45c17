"""Mitsuba's spectrum plugins as its RGB variants evaluate them: the same dict loaded in
Mitsuba (llvm_ad_rgb) and in pbr, eval / eval_1 / mean compared; bad input refused by both;
regular, irregular and blackbody, which Mitsuba's RGB variants load but cannot evaluate:
loaded by pbr too, and refused with Mitsuba's reason when evaluated."""
import drjit as dr
import numpy as np
import pytest

import pbr
from pbr.errors import SceneError
from test_textures import make_mi_si, make_si

import mitsuba as mi
mi.set_variant("llvm_ad_rgb")

CHECKER = {"type": "checkerboard", "color0": {"type": "rgb", "value": [0.9, 0.2, 0.1]},
           "color1": {"type": "rgb", "value": [0.1, 0.3, 0.8]}}
SPECTRA = {
    "srgb": {"type": "srgb", "color": [0.2, 0.5, 0.7]},
    "srgb_unbounded": {"type": "srgb", "color": [-0.1, 2.5, 0.3], "unbounded": True},
    "uniform": {"type": "uniform", "value": 0.3},
    "uniform_negative_range": {"type": "uniform", "value": -2.0, "wavelength_min": 400.0,
                               "wavelength_max": 700.0},
    "d65": {"type": "d65"},
    "d65_scale": {"type": "d65", "scale": 2.5},
    "d65_color": {"type": "d65", "color": [0.2, 0.5, 3.0], "scale": 2.0},
    "d65_nested": {"type": "d65", "scale": 3.0, "nested": CHECKER},       # scale ignored in RGB
    "d65_nested_srgb": {"type": "d65", "nested": {"type": "srgb", "color": [0.1, 0.2, 0.3]}},
    "rawconstant": {"type": "rawconstant", "value": 0.4},
    "rawconstant_3d": {"type": "rawconstant", "value": [0.4, -2.0, 3.0]},
}
SCALAR = {k for k in SPECTRA if k != "rawconstant_3d"}   # those with an eval_1


@pytest.fixture(scope="module")
def uv():
    rng = np.random.default_rng(3)
    return rng.uniform(-1.0, 2.0, (2, 64)).astype(np.float32)


@pytest.mark.parametrize("name", SPECTRA)
def test_matches_mitsuba(name, uv):
    d = SPECTRA[name]
    ours, theirs = pbr.load_dict(d), mi.load_dict(d)
    si, mi_si = make_si(uv), make_mi_si(uv)
    n = uv.shape[1]
    a = np.stack([np.broadcast_to(c.numpy(), n) for c in ours.eval(si)], -1)
    b = np.array(theirs.eval(mi_si), dtype=np.float32)          # (3, n) or (3, 1)
    b = np.broadcast_to(b.reshape(3, -1).T, a.shape)
    np.testing.assert_allclose(a, b, rtol=1e-6, atol=0)
    if name in SCALAR:
        a1 = np.broadcast_to(ours.eval_1(si).numpy(), n)
        np.testing.assert_allclose(a1, np.broadcast_to(np.array(theirs.eval_1(mi_si)), n), rtol=1e-6)
    assert ours.mean() == pytest.approx(float(np.array(theirs.mean())[0]), rel=1e-6)


def test_d65_expands_as_in_mitsuba():
    """In RGB d65 is white: it becomes uniform(scale), srgb(color·scale) or its child."""
    assert type(pbr.load_dict(SPECTRA["d65_scale"])).__name__ == "UniformSpectrum"
    assert type(pbr.load_dict(SPECTRA["d65_color"])).__name__ == "SRGBSpectrum"
    assert type(pbr.load_dict(SPECTRA["d65_nested"])).__name__ == "Checkerboard"
    for name, theirs in (("d65_scale", "UniformSpectrum"), ("d65_color", "SRGBReflectanceSpectrum")):
        assert str(mi.load_dict(SPECTRA[name])).startswith(theirs)


def _area_scene(radiance):
    return {"type": "scene", "light": {"type": "rectangle", "emitter": {"type": "area", "radiance": radiance}}}


@pytest.mark.parametrize("radiance", [
    {"type": "uniform", "value": 2.0},                 # (2, 2, 2): not the purple of the property form
    {"type": "spectrum", "value": 2.0},                # property: 2·M_XYZ→sRGB·(1, 1, 1)
    {"type": "d65", "color": [0.5, 2.0, 4.0]},         # unbounded srgb
    {"type": "d65", "scale": 3.0},
    {"type": "srgb", "color": [0.1, 0.9, 0.4]},
])
def test_area_emitter_radiance_matches_mitsuba(radiance):
    """The emitted radiance of a rectangle light (front side) in both renderers."""
    ours = pbr.load_dict(_area_scene(radiance)).shapes[0].emitter
    theirs = mi.load_dict(_area_scene(radiance)).shapes()[0].emitter()
    uv = np.array([[0.3], [0.6]], np.float32)
    si, mi_si = make_si(uv), make_mi_si(uv)
    mi_si.wi = mi.Vector3f(0, 0, 1)
    a = np.array([c.numpy()[0] for c in ours.eval(si)])
    b = np.array(theirs.eval(mi_si)).reshape(3)
    np.testing.assert_allclose(a, b, rtol=1e-6)


@pytest.mark.parametrize("d, ours, theirs", [
    ({"type": "srgb", "color": [0.2, 0.5, 1.7]}, r"invalid RGB reflectance value \[0.2, 0.5, 1.7\]",
     "Invalid RGB reflectance value"),
    ({"type": "srgb", "color": 0.5}, r"'color' has the wrong type \(expected rgb, got float\)",
     "wrong type"),
    ({"type": "srgb"}, r"missing required parameter 'color'", "cannot be found"),
    ({"type": "uniform"}, r"missing required parameter 'value'", "cannot be found"),
    ({"type": "uniform", "value": [0.1, 0.2, 0.3]}, r"'value' has the wrong type", "wrong type"),
    ({"type": "d65", "color": 0.5}, r"'color' has the wrong type \(expected rgb, got float\)", "wrong type"),
    ({"type": "d65", "color": [0.1, 0.2, 0.3], "nested": {"type": "uniform", "value": 2.0}},
     r"'color' and a child texture", "Color and child texture object"),
    ({"type": "d65", "a": {"type": "uniform", "value": 2.0}, "b": {"type": "uniform", "value": 3.0}},
     r"only a single texture child object can be specified, got 2", "Only a single texture child"),
    ({"type": "rawconstant"}, r"missing required parameter 'value'", "missing required parameter"),
    ({"type": "rawconstant", "value": {"type": "rgb", "value": [0.1, 0.2, 0.3]}},
     r"'value' has incorrect type \(rgb\), expected float or 3D vector", "incorrect type"),
])
def test_bad_input_refused_like_mitsuba(d, ours, theirs):
    with pytest.raises(SceneError, match=ours) as e:
        pbr.load_dict({"type": "diffuse", "reflectance": d})
    assert f"spectrum '{d['type']}'" in str(e.value) or f"texture '{d['type']}'" in str(e.value)
    with pytest.raises(Exception, match=theirs):
        mi.load_dict({"type": "diffuse", "reflectance": d})


def test_bad_input_in_xml_names_file_line_and_element(tmp_path):
    path = tmp_path / "s.xml"
    path.write_text('<bsdf version="3.0.0" type="diffuse">\n'
                    '  <spectrum type="srgb" name="reflectance">\n'
                    '    <rgb name="color" value="0.2, 1.5, 0.1"/>\n  </spectrum>\n</bsdf>\n')
    with pytest.raises(SceneError) as e:
        pbr.load_file(str(path))
    text = str(e.value)
    assert f"{path}:2" in text and '<spectrum type="srgb" name="reflectance">' in text and "1.5" in text


def test_rawconstant_3d_has_no_scalar_value(uv):
    ours = pbr.load_dict(SPECTRA["rawconstant_3d"])
    with pytest.raises(SceneError, match="eval_1\\(\\) is not defined for 3D-valued textures"):
        ours.eval_1(make_si(uv))
    with pytest.raises(RuntimeError, match="eval_1\\(\\) is not defined for 3D-valued textures"):
        mi.load_dict(SPECTRA["rawconstant_3d"]).eval_1(make_mi_si(uv))


SPECTRAL_ONLY = {
    "regular": ({"type": "regular", "wavelength_min": 400.0, "wavelength_max": 700.0, "values": "0.1, 0.5, 0.9"},
                "RegularSpectrum::eval(): not implemented"),
    "irregular": ({"type": "irregular", "wavelengths": "400, 500, 700", "values": "0.1, 0.5, 0.9"},
                  "IrregularSpectrum::eval(): not implemented"),
    "blackbody": ({"type": "blackbody", "temperature": 3000.0}, "Not implemented for non-spectral modes"),
}


@pytest.mark.parametrize("name", SPECTRAL_ONLY)
def test_spectral_only_plugins_load_and_fail_when_evaluated_as_mitsubas(name, uv):
    """Mitsuba's RGB variants build them (alone or as a parameter) but every evaluation
    throws, so a render fails; pbr does the same, quoting Mitsuba's reason."""
    d, reason = SPECTRAL_ONLY[name]
    pattern = reason.replace("(", r"\(").replace(")", r"\)")
    theirs = mi.load_dict(d)
    with pytest.raises(RuntimeError, match=pattern):
        theirs.eval(make_mi_si(uv))
    ours = pbr.load_dict(d)
    with pytest.raises(SceneError, match=pattern) as e:
        ours.eval(make_si(uv))
    assert name in str(e.value)
    mi.load_dict({"type": "diffuse", "reflectance": d})
    bsdf = pbr.load_dict({"type": "diffuse", "reflectance": d})
    with pytest.raises(SceneError, match=pattern) as e:
        bsdf.reflectance.eval(make_si(uv))
    assert "dict['reflectance']" in str(e.value)


def test_spectral_only_in_xml_names_file_and_line(tmp_path, uv):
    path = tmp_path / "s.xml"
    path.write_text('<bsdf version="3.0.0" type="diffuse">\n'
                    '  <spectrum type="regular" name="reflectance">\n'
                    '    <float name="wavelength_min" value="400"/><float name="wavelength_max" value="700"/>\n'
                    '    <string name="values" value="0.1, 0.5"/>\n  </spectrum>\n</bsdf>\n')
    bsdf = pbr.load_file(str(path))
    with pytest.raises(SceneError, match="RegularSpectrum::eval") as e:
        bsdf.reflectance.eval(make_si(uv))
    assert f"{path}:2:4" in str(e.value) and "value=" in str(e.value)   # points to the property form


def test_uniform_plugin_is_not_the_purple_of_the_property_form():
    plugin = pbr.load_dict(_area_scene({"type": "uniform", "value": 2.0})).shapes[0].emitter.radiance
    prop = pbr.load_dict(_area_scene({"type": "spectrum", "value": 2.0})).shapes[0].emitter.radiance
    np.testing.assert_array_equal(plugin.value, [2.0, 2.0, 2.0])
    assert np.abs(prop.value - 2.0).max() > 0.05
