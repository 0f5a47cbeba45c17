"""The loader against Mitsuba's parser, case by case: the behaviours Mitsuba's own parser
tests check (src/core/tests/test_parser.py and the older test_xml.py / test_dict.py),
written anew as small XML strings and dicts with the expected outcome.

Each case either loads, or is refused with a SceneError (never another exception) whose
message holds the given fragment. Where Mitsuba is importable, it must agree: pbr loads
exactly what Mitsuba loads (variant scalar_rgb).
"""
from __future__ import annotations

import os
import re
import warnings
from dataclasses import dataclass
from typing import Any

import drjit as dr
import numpy as np
import pytest

import pbr
import pbr.checkpoint
import pbr.image
from pbr.errors import SceneError

try:
    import mitsuba as mi
except ImportError:        # the cross-checks need it; pbr's own expectations do not
    mi = None

needs_mitsuba = pytest.mark.skipif(mi is None, reason="needs Mitsuba for the cross-check")


@pytest.fixture(autouse=True)
def keep_mitsuba_variant():
    """The cross-checks use scalar_rgb; other test modules set their variant once, on import."""
    previous = mi.variant() if mi is not None else None
    yield
    if previous is not None:
        mi.set_variant(previous)


def scene(body: str, version: str = "3.0.0") -> str:
    return f'<scene version="{version}">{body}</scene>'


@dataclass
class Case:
    source: Any                       # XML text, a dict, or a function of the mitsuba module giving one
    loads: bool
    fragment: str = ""                # part of pbr's message when refused
    params: dict | None = None        # $name values (XML)
    mitsuba: bool | None = None       # Mitsuba's outcome where pbr knowingly differs (else: ``loads``)

    def resolved(self):
        return self.source(mi) if callable(self.source) else self.source


REGULAR = {"type": "regular", "wavelength_min": 400.0, "wavelength_max": 700.0, "values": "0.1, 0.5, 0.9"}
AREA_BY_REF = ('<emitter type="area" id="light"><rgb name="radiance" value="2"/></emitter>'
               '<shape type="rectangle"><ref id="light"/></shape>')

CASES: dict[str, Case] = {
    # -- XML syntax, as lenient as pugixml -------------------------------------------------
    "text_before_root": Case('stray text <scene version="3.0.0"/>', True),
    "text_after_root": Case('<scene version="3.0.0"/> trailing', True),
    "second_root_ignored": Case('<scene version="3.0.0"/><scene version="3.0.0"><shape type="nope"/></scene>', True),
    "declaration_after_text": Case('x<?xml version="1.0"?><scene version="3.0.0"/>', True),
    "ampersand_before_root": Case('& <scene version="3.0.0"/>', True),
    "text_between_elements": Case(scene('hello<shape type="sphere"/>there'), True),
    "comments": Case(scene('<!-- a --><shape type="sphere"><!-- b --></shape>'), True),
    "empty": Case("", False, "no element found"),
    "only_text": Case("hello", False, "no element found"),
    "mismatched_tag": Case(scene('<shape type="sphere">'), False, "mismatched tag"),
    "missing_version": Case('<scene><shape type="sphere"/></scene>', False, "missing version"),
    "bad_version": Case('<scene version="3.0"/>', False, "invalid version"),
    "unknown_element": Case(scene('<shape type="sphere"><floot name="radius" value="2"/></shape>'), False,
                            "unknown element <floot>"),
    # -- properties --------------------------------------------------------------------------
    "boolean_any_case": Case(scene('<shape type="sphere"><boolean name="flip_normals" value="True"/></shape>'), True),
    "bad_boolean": Case(scene('<shape type="sphere"><boolean name="flip_normals" value="yes"/></shape>'), False,
                        '"true" or "false"'),
    "bad_float": Case(scene('<shape type="sphere"><float name="radius" value="1.5x"/></shape>'), False,
                      "could not parse"),
    "missing_float_value": Case(scene('<shape type="sphere"><float name="radius"/></shape>'), False,
                                "needs the attribute 'value'"),
    "vector_xyz": Case(scene('<emitter type="point"><point name="position" x="1" y="2" z="3"/></emitter>'), True),
    "vector_mixed": Case(scene('<emitter type="point"><point name="position" value="1" x="1"/></emitter>'), False,
                         "cannot mix"),
    "duplicate_parameter": Case(scene('<shape type="sphere"><float name="radius" value="1"/>'
                                      '<float name="radius" value="2"/></shape>'), False, "given twice"),
    "object_in_property": Case(scene('<shape type="sphere"><float name="radius" value="1">'
                                     '<bsdf type="diffuse"/></float></shape>'), False, "cannot appear inside <float>"),
    "property_in_transform": Case(scene('<shape type="sphere"><transform name="to_world">'
                                        '<float name="x" value="1"/></transform></shape>'), False,
                                  "cannot appear inside <transform>"),
    "unknown_parameter": Case(scene('<shape type="sphere"><float name="radiuss" value="1"/></shape>'), False,
                              "unknown parameter 'radiuss'"),
    "unknown_plugin": Case(scene('<shape type="sphear"/>'), False, "unknown shape plugin type 'sphear'"),
    # -- parameters, ids, references -------------------------------------------------------
    "substitution": Case(scene('<shape type="sphere"><float name="radius" value="$r"/></shape>'), True,
                         params={"r": "2"}),
    "default": Case(scene('<default name="r" value="2"/><shape type="sphere"><float name="radius" value="$r"/>'
                          '</shape>'), True),
    "undefined_parameter": Case(scene('<shape type="sphere"><float name="radius" value="$r"/></shape>'), False,
                                "undefined parameter $r"),
    "unused_parameter": Case(scene('<shape type="sphere"/>'), False, "never used", params={"r": "2"}),
    "forward_reference": Case(scene('<shape type="sphere"><ref id="m"/></shape><bsdf type="diffuse" id="m"/>'), True),
    "alias": Case(scene('<bsdf type="diffuse" id="a"/><alias id="a" as="b"/><shape type="sphere"><ref id="b"/>'
                        '</shape>'), True),
    "duplicate_id": Case(scene('<bsdf type="diffuse" id="a"/><bsdf type="diffuse" id="a"/>'), False,
                         "duplicate id 'a'"),
    "unknown_reference": Case(scene('<shape type="sphere"><ref id="nope"/></shape>'), False,
                              "unknown id 'nope'"),
    "circular_reference": Case(scene('<bsdf type="diffuse" id="a"><ref name="reflectance" id="a"/></bsdf>'), False,
                               "circular reference"),
    "unused_child": Case(scene('<shape type="sphere"><bsdf type="diffuse"><texture type="checkerboard"/></bsdf>'
                               '</shape>'), False, "unused child texture"),
    "nested_path": Case(scene('<shape type="sphere"><path value="."/></shape>'), False, "direct child"),
    "missing_include": Case(scene('<include filename="missing.xml"/>'), False, "not found"),
    "old_version_upgrade": Case(scene('<shape type="sphere"><transform name="toWorld"><translate x="1"/>'
                                      '</transform></shape>', version="0.5.0"), True),
    # -- emitters, shapes ---------------------------------------------------------------------
    "area_default_radiance": Case(scene('<shape type="sphere"><emitter type="area"/></shape>'), True),
    "area_by_reference": Case(scene(AREA_BY_REF), True),
    "area_unattached_ignored": Case(scene('<emitter type="area"/>'), True),
    "area_shared_by_two_shapes": Case(scene(AREA_BY_REF + '<shape type="sphere"><ref id="light"/></shape>'), False,
                                      "one shape only"),
    "two_emitters_in_a_shape": Case(scene('<shape type="sphere"><emitter type="area"/><emitter type="area"/>'
                                          '</shape>'), False, "at most one emitter"),
    "sphere_nonuniform_scale": Case(scene('<shape type="sphere"><transform name="to_world"><scale y="2" z="3"/>'
                                          '</transform></shape>'), True),
    "sphere_shear": Case(scene('<shape type="sphere"><transform name="to_world">'
                               '<matrix value="1 0.5 0 0 0 1 0 0 0 0 1 0 0 0 0 1"/></transform></shape>'), True),
    # -- spectra ------------------------------------------------------------------------------------
    "regular_root": Case('<spectrum type="regular" version="2.0.0"><float name="wavelength_min" value="400"/>'
                         '<float name="wavelength_max" value="700"/><string name="values" value="0.1, 0.2, 0.4"/>'
                         '</spectrum>', True),
    "regular_dict": Case(REGULAR, True),
    "regular_as_reflectance": Case({"type": "diffuse", "reflectance": REGULAR}, True),
    "regular_as_radiance": Case({"type": "scene", "panel": {"type": "rectangle", "emitter": {
        "type": "area", "radiance": REGULAR}}}, True),
    "regular_one_value": Case({**REGULAR, "values": "0.1"}, False, "at least 2 values"),
    "regular_empty_range": Case({**REGULAR, "wavelength_max": 400.0}, False, "invalid range"),
    "regular_negative": Case({**REGULAR, "values": "0.1, -0.2"}, False, "non-negative"),
    "regular_all_zero": Case({**REGULAR, "values": "0, 0"}, False, "no probability mass"),
    "regular_bad_number": Case({**REGULAR, "values": "0.1 0.2 x"}, False, 'could not parse floating point value "x"'),
    "irregular": Case({"type": "irregular", "wavelengths": "400, 500", "values": "0.1, 0.2"}, True),
    "irregular_sizes": Case({"type": "irregular", "wavelengths": "400, 500", "values": "0.1"}, False,
                            "incompatible sizes"),
    "irregular_decreasing": Case({"type": "irregular", "wavelengths": "500, 400", "values": "0.1, 0.2"}, False,
                                 "increasing order"),
    "blackbody": Case({"type": "blackbody", "temperature": 3000.0}, True),
    "blackbody_no_temperature": Case({"type": "blackbody"}, False, "'temperature'"),
    "top_spectrum_pairs": Case({"type": "spectrum", "value": [(400.0, 0.1), (500.0, 0.2), (600.0, 0.4)]}, True),
    "top_spectrum_uniform": Case({"type": "spectrum", "value": 2.0}, True),
    "top_rgb": Case({"type": "rgb", "value": [0.5, 0.2, 0.1]}, True),
    "top_rgb_out_of_range": Case({"type": "rgb", "value": [2.0, 0.0, 0.0]}, False, "invalid RGB reflectance"),
    "top_rgb_extra_key": Case({"type": "rgb", "value": [0.5, 0.2, 0.1], "id": "c"}, False, "exactly the keys"),
    "rgb_nested_array": Case({"type": "point", "intensity": {"type": "rgb", "value": np.array([[0.5, 0.5, 0.3]])}},
                             False, "not a number or a sequence"),
    # -- dicts --------------------------------------------------------------------------------
    "dict_missing_type": Case({"type": "scene", "s": {"radius": 1.0}}, False, "needs a 'type'"),
    "dict_dotted_key": Case({"type": "sphere", "a.b": 1.0}, False, "contains '.'"),
    "dict_ref": Case({"type": "scene", "m": {"type": "diffuse", "id": "mat"},
                      "s": {"type": "sphere", "bsdf": {"type": "ref", "id": "mat"}}}, True),
    "dict_area_by_reference": Case({"type": "scene", "light": {"type": "area"},
                                    "panel": {"type": "rectangle", "emitter": {"type": "ref", "id": "light"}}}, True),
    "dict_numpy_vector": Case({"type": "point", "position": np.array([1.0, 2.0, 3.0])}, True),
    # pbr's extension (dictform): a 4×4 array or nested list is a transform; Mitsuba wants mi.ScalarTransform4f
    "dict_numpy_matrix": Case({"type": "sphere", "to_world": np.diag([2.0, 2.0, 2.0, 1.0])}, True, mitsuba=False),
}

#: Mitsuba's and Dr.Jit's scalar value types in dicts, as Mitsuba's users write them.
MITSUBA_VALUE_CASES: dict[str, Case] = {
    "color3f": Case(lambda m: {"type": "point", "intensity": m.ScalarColor3f(1.0, 2.0, 3.0)}, True),
    "point3f": Case(lambda m: {"type": "point", "position": m.ScalarPoint3f(1.0, 2.0, 3.0)}, True),
    "vector3f": Case(lambda m: {"type": "point", "position": m.ScalarVector3f(1.0, 2.0, 3.0)}, True),
    "drjit_array3f": Case(lambda m: {"type": "point", "position": dr.scalar.Array3f(1.0, 2.0, 3.0)}, True),
    "tensor3": Case(lambda m: {"type": "point", "position": dr.scalar.TensorXf([1.0, 2.0, 3.0])}, True),
    "transform4f": Case(lambda m: {"type": "sphere", "to_world": m.ScalarTransform4f().translate([1.0, 2.0, 3.0])},
                        True),
    "matrix4f": Case(lambda m: {"type": "sphere", "to_world": m.ScalarMatrix4f(2.0)}, True),
    "ref_and_color": Case(lambda m: {"type": "scene",
                                     "m": {"type": "diffuse", "id": "mat", "reflectance": m.ScalarColor3f(0.8, 0.6, 0.4)},
                                     "s": {"type": "sphere", "bsdf": {"type": "ref", "id": "mat"}}}, True),
    "color_as_position": Case(lambda m: {"type": "point", "position": m.ScalarColor3f(1.0, 2.0, 3.0)}, False,
                              "wrong type"),
    "point_as_intensity": Case(lambda m: {"type": "point", "intensity": m.ScalarPoint3f(1.0, 2.0, 3.0)}, False,
                               "wrong type"),
    "transform_as_radius": Case(lambda m: {"type": "sphere", "radius": m.ScalarTransform4f()}, False, "wrong type"),
    "point2f": Case(lambda m: {"type": "point", "position": m.ScalarPoint2f(1.0, 2.0)}, False, "shape (2,)"),
    # built Mitsuba objects are Mitsuba's, not pbr's: pbr asks for their dict
    "mitsuba_object": Case(lambda m: {"type": "sphere", "bsdf": m.load_dict({"type": "diffuse"})}, False,
                           "Mitsuba BSDF object cannot be part of a pbr scene", mitsuba=True),
    "jit_array": Case(lambda m: {"type": "point", "position": dr.llvm.Array3f(1.0, 2.0, 3.0)}, False,
                      "JIT variant"),
}


def pbr_outcome(source, params=None) -> tuple[bool, str]:
    """(loaded, message): only SceneError may refuse a scene."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            if isinstance(source, dict):
                pbr.load_dict(source)
            else:
                pbr.load_string(source, **(params or {}))
        except SceneError as e:
            return False, str(e)
    return True, ""


def mitsuba_loads(source, params=None) -> bool:
    mi.set_variant("scalar_rgb")
    try:
        if isinstance(source, dict):
            mi.load_dict(source)
        else:
            mi.load_string(source, **(params or {}))
    except Exception:              # noqa: BLE001  (Mitsuba raises RuntimeError, TypeError, ...)
        return False
    return True


@pytest.mark.slow
@pytest.mark.parametrize("name", CASES)
def test_case_outcome(name):
    case = CASES[name]
    loaded, message = pbr_outcome(case.source, case.params)
    assert loaded == case.loads, message
    assert case.fragment in message, message
    if mi is not None:
        expected = case.loads if case.mitsuba is None else case.mitsuba
        assert mitsuba_loads(case.source, case.params) == expected


@needs_mitsuba
@pytest.mark.parametrize("name", MITSUBA_VALUE_CASES)
def test_mitsuba_value_types_in_dicts(name):
    mi.set_variant("scalar_rgb")
    case = MITSUBA_VALUE_CASES[name]
    source = case.resolved()
    loaded, message = pbr_outcome(source)
    assert loaded == case.loads, message
    assert case.fragment in message, message
    assert mitsuba_loads(source) == (case.loads if case.mitsuba is None else case.mitsuba)


@needs_mitsuba
def test_mitsuba_values_arrive_as_written():
    mi.set_variant("scalar_rgb")
    light = pbr.load_dict({"type": "point", "position": mi.ScalarPoint3f(1.0, 2.0, 3.0),
                           "intensity": mi.ScalarColor3f(4.0, 5.0, 6.0)})
    np.testing.assert_array_equal(light.position, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(light.intensity, [4.0, 5.0, 6.0])
    t = mi.ScalarTransform4f().translate([1.0, 2.0, 3.0]) @ mi.ScalarTransform4f().scale(2.0)
    ball = pbr.load_dict({"type": "sphere", "to_world": t})
    np.testing.assert_allclose(ball.center, [1.0, 2.0, 3.0])
    assert ball.radius == pytest.approx(2.0)


# -- what the cases above load -------------------------------------------------------------------

def test_area_emitter_by_reference_is_the_shapes():
    s = pbr.load_string(scene(AREA_BY_REF))
    assert len(s.emitters) == 1 and s.shapes[0].emitter is s.emitters[0]
    np.testing.assert_array_equal(s.emitters[0].radiance.value, [2.0, 2.0, 2.0])


LIGHT_ABOVE = '<transform name="to_world"><rotate x="1" angle="90"/><translate y="3"/></transform>'
LIT_SPHERE = ('<integrator type="direct"/><shape type="sphere"/>'
              '<sensor type="perspective"><transform name="to_world"><lookat origin="0 0 4" target="0 0 0" '
              'up="0 1 0"/></transform><film type="hdrfilm"><integer name="width" value="8"/>'
              '<integer name="height" value="8"/></film></sensor>')


@pytest.mark.slow
def test_area_emitter_by_reference_renders_as_nested():
    def render(light: str) -> np.ndarray:
        return np.asarray(pbr.render(pbr.load_string(scene(light + LIT_SPHERE)), spp=4, seed=3, progress=False))
    by_ref = render(AREA_BY_REF.replace('<shape type="rectangle">', f'<shape type="rectangle">{LIGHT_ABOVE}'))
    nested = render(f'<shape type="rectangle">{LIGHT_ABOVE}<emitter type="area"><rgb name="radiance" value="2"/>'
                    '</emitter></shape>')
    assert by_ref.max() > 0
    np.testing.assert_array_equal(by_ref, nested)


def test_unattached_area_emitter_warns_and_is_ignored():
    with pytest.warns(UserWarning, match="attached to no shape"):
        s = pbr.load_string(scene('<emitter type="area" id="spare"/>'))
    assert not s.emitters


def test_sphere_under_a_nonuniform_scale_warns_and_keeps_its_first_axis():
    text = scene('<shape type="sphere"><float name="radius" value="0.5"/><transform name="to_world">'
                 '<scale x="2" y="3" z="4"/><translate x="1"/></transform></shape>')
    with pytest.warns(UserWarning, match="non-uniform scaling or shearing"):
        ball = pbr.load_string(text).shapes[0]
    assert ball.radius == pytest.approx(1.0)
    np.testing.assert_allclose(ball.center, [1.0, 0.0, 0.0])
    if mi is not None:
        mi.set_variant("scalar_rgb")
        theirs = mi.load_string(text).shapes()[0]
        lo, hi = np.array(theirs.bbox().min), np.array(theirs.bbox().max)
        np.testing.assert_allclose(0.5 * (hi - lo), ball.radius, rtol=1e-6)
        np.testing.assert_allclose(0.5 * (hi + lo), ball.center, atol=1e-6)


def test_spectral_only_plugin_fails_the_render():
    reflectance = {"type": "regular", "wavelength_min": 400.0, "wavelength_max": 700.0, "values": "0.1, 0.5"}
    s = pbr.load_dict({"type": "scene", "ball": {"type": "sphere", "bsdf": {"type": "diffuse",
                                                                            "reflectance": reflectance}},
                       "sensor": {"type": "perspective", "film": {"type": "hdrfilm", "width": 4, "height": 4}},
                       "light": {"type": "constant"}})
    with pytest.raises(SceneError, match=r"RegularSpectrum::eval\(\): not implemented") as e:
        pbr.render(s, spp=1, progress=False)
    assert "dict['ball']['bsdf']['reflectance']" in str(e.value)


# -- where errors point ----------------------------------------------------------------------------

def _line_col(message: str) -> list[tuple[int, int]]:
    """Every (line, col) in a Mitsuba message: '(line 3, col 6)'."""
    return [(int(a), int(b)) for a, b in re.findall(r"line (\d+), col (\d+)", message)]


def test_errors_give_line_and_column_as_mitsuba():
    text = '<scene version="3.0.0">\n  <shape type="sphere">\n    <float name="radius" value="x"/>\n  </shape>\n</scene>'
    loaded, message = pbr_outcome(text)
    assert not loaded and message.startswith("<string>:3:6: <float")
    if mi is not None:
        mi.set_variant("scalar_rgb")
        with pytest.raises(Exception) as e:
            mi.load_string(text)
        assert _line_col(str(e.value)) == [(3, 6)]


def test_errors_give_the_include_chain(tmp_path):
    (tmp_path / "inc").mkdir()
    (tmp_path / "inc" / "deep.xml").write_text('<scene version="3.0.0">\n\n  <shape type="sphere">\n'
                                               '    <float name="radius" value="-q"/>\n  </shape>\n</scene>\n')
    (tmp_path / "inc" / "mid.xml").write_text('<scene version="3.0.0">\n <include filename="deep.xml"/>\n</scene>\n')
    main = tmp_path / "main.xml"
    main.write_text('<scene version="3.0.0">\n\n  <include filename="inc/mid.xml"/>\n</scene>\n')
    with pytest.raises(SceneError) as e:
        pbr.load_file(str(main))
    deep, mid = os.path.join(tmp_path, "inc", "deep.xml"), os.path.join(tmp_path, "inc", "mid.xml")
    assert str(e.value).startswith(f"{deep}:4:6 (included from {mid}:2:3 (included from {main}:3:4)): "
                                   f'<float name="radius" value="-q">: could not parse'), str(e.value)
    if mi is not None:
        mi.set_variant("scalar_rgb")
        with pytest.raises(Exception) as e:
            mi.load_file(str(main))
        assert _line_col(str(e.value)) == [(3, 4), (2, 3), (4, 6)]     # outermost first


def test_malformed_xml_in_an_included_file_names_the_chain(tmp_path):
    (tmp_path / "bad.xml").write_text('<scene version="3.0.0">\n  <shape type="sphere">\n</scene>\n')
    main = tmp_path / "main.xml"
    main.write_text('<scene version="3.0.0">\n  <include filename="bad.xml"/>\n</scene>\n')
    with pytest.raises(SceneError, match=r"bad\.xml:3:\d+ \(included from .*main\.xml:2:4\): malformed XML"):
        pbr.load_file(str(main))


# -- files named relative to an included file's folder, or the scene's ------------------------

def test_relative_path_in_an_included_file_is_found_on_the_search_path(tmp_path):
    """A <path> and a filename in parts/inc.xml, both relative to the main scene's folder:
    Mitsuba's file resolver tries the file's folder, then the search path (the scene's
    folder among them)."""
    (tmp_path / "parts").mkdir()
    (tmp_path / "textures").mkdir()
    pbr.image.write_png(tmp_path / "textures" / "t.png", np.full((2, 2, 3), 0.5, np.float32))
    (tmp_path / "textures" / "ball.xml").write_text('<scene version="3.0.0"><shape type="sphere"/></scene>')
    (tmp_path / "parts" / "inc.xml").write_text(
        '<scene version="3.0.0">\n  <path value="textures"/>\n  <include filename="ball.xml"/>\n'
        '  <texture type="bitmap" id="tex"><string name="filename" value="textures/t.png"/></texture>\n</scene>\n')
    main = tmp_path / "main.xml"
    main.write_text('<scene version="3.0.0">\n  <include filename="parts/inc.xml"/>\n'
                    '  <shape type="sphere"><bsdf type="diffuse"><ref name="reflectance" id="tex"/></bsdf></shape>\n'
                    '</scene>\n')
    assert len(pbr.load_file(str(main)).shapes) == 2
    if mi is not None:
        mi.set_variant("scalar_rgb")
        assert len(mi.load_file(str(main)).shapes()) == 2


def test_a_path_in_an_included_file_ends_with_it(tmp_path):
    """Mitsuba reads an included file with a copy of the file resolver: its <path>s are gone
    once it is read."""
    (tmp_path / "parts").mkdir()
    (tmp_path / "textures").mkdir()
    (tmp_path / "textures" / "ball.xml").write_text('<scene version="3.0.0"><shape type="sphere"/></scene>')
    (tmp_path / "parts" / "inc.xml").write_text('<scene version="3.0.0"><path value="textures"/></scene>')
    main = tmp_path / "main.xml"
    main.write_text('<scene version="3.0.0">\n  <include filename="parts/inc.xml"/>\n'
                    '  <include filename="ball.xml"/>\n</scene>\n')
    with pytest.raises(SceneError, match=r"main\.xml:3:4: <include filename=\"ball\.xml\">: .*not found"):
        pbr.load_file(str(main))
    if mi is not None:
        mi.set_variant("scalar_rgb")
        with pytest.raises(RuntimeError, match="not found"):
            mi.load_file(str(main))
    (tmp_path / "parts" / "inc.xml").write_text('<scene version="3.0.0"><path value="nowhere"/></scene>')
    with pytest.raises(SceneError, match="folder 'nowhere' not found"):
        pbr.load_file(str(main))


def test_load_string_scenes_can_be_checkpointed():
    text = scene('<shape type="sphere"><float name="radius" value="$r"/></shape>')
    one, two = pbr.load_string(text, r=1), pbr.load_string(text, r=2)
    assert pbr.checkpoint.scene_hash_of(one) == pbr.checkpoint.scene_hash_of(pbr.load_string(text, r=1))
    assert pbr.checkpoint.scene_hash_of(one) != pbr.checkpoint.scene_hash_of(two)


def test_load_string_resolves_from_the_working_folder(tmp_path, monkeypatch):
    (tmp_path / "inc.xml").write_text('<scene version="3.0.0"><shape type="sphere"/></scene>')
    monkeypatch.chdir(tmp_path)
    s = pbr.load_string(scene('<include filename="inc.xml"/>'))
    assert len(s.shapes) == 1
