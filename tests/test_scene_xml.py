"""Mitsuba 3 XML scenes → Properties → plugin objects, with dummy plugins.

The dummies (registered in a private registry, see ``dummy_plugins``) record what each
getter returned, so tests see exactly what a real plugin would.
"""
from __future__ import annotations

import os
import textwrap

import numpy as np
import pytest

from pbr import registry
from pbr.core import Properties, SceneError, Transform, instantiate_default, load_file
from pbr.core import spectrum as spectra
from pbr.textures.constant import ConstantTexture

DATA = os.path.join(os.path.dirname(__file__), "data", "scenes")


# -- dummy plugins -------------------------------------------------------------------------

class Dummy:
    """Reads the parameters in ``spec`` (name -> (getter, kwargs)) and the children of
    ``child_categories``; counts instances to show objects are built once."""
    spec: dict = {}
    child_categories: tuple = ()
    built = 0

    def __init__(self, props: Properties):
        type(self).built += 1
        self.location = props.location
        self.id = props.id
        self.values = {name: getattr(props, getter)(name, **kw) for name, (getter, kw) in self.spec.items()}
        self.children = {c: props.get_objects(c) for c in self.child_categories}


def _plugin(category, name, spec=None, children=()):
    return type(f"Dummy_{name}", (Dummy,), {"spec": spec or {}, "child_categories": children,
                                            "category": category, "name": name})


DUMMIES = [
    _plugin("scene", "scene", children=("integrator", "sensor", "shape", "emitter")),
    _plugin("integrator", "path", {"max_depth": ("get_int", {"default": 5, "min": -1}),
                                   "hide_emitters": ("get_bool", {"default": False})}),
    _plugin("sensor", "perspective", {"fov": ("get_float", {"default": 45.0, "min": 0.0, "min_exclusive": True}),
                                      "to_world": ("get_transform", {})}, ("sampler", "film")),
    _plugin("sampler", "independent", {"sample_count": ("get_int", {"default": 4, "min": 1})}),
    _plugin("film", "hdrfilm", {"width": ("get_int", {"default": 768, "min": 1}),
                                "height": ("get_int", {"default": 576, "min": 1}),
                                "pixel_format": ("get_string", {"default": "rgb", "choices": ("rgb", "rgba")})}),
    _plugin("texture", "bitmap", {"filename": ("get_path", {})}),
    _plugin("bsdf", "diffuse", {"reflectance": ("get_texture", {"default": 0.5})}),
    _plugin("bsdf", "twosided", children=("bsdf",)),
    _plugin("shape", "sphere", {"center": ("get_point", {"default": (0.0, 0.0, 0.0)}),
                                "radius": ("get_float", {"default": 1.0, "min": 0.0, "min_exclusive": True}),
                                "to_world": ("get_transform", {})}, ("bsdf", "emitter")),
    _plugin("emitter", "area", {"radiance": ("get_color", {})}),
    _plugin("emitter", "point", {"intensity": ("get_color", {"default": 1.0}),
                                 "position": ("get_point", {"default": (0.0, 0.0, 0.0)})}),
    _plugin("shape", "allkinds", {"f": ("get_float", {}), "i": ("get_int", {}), "b": ("get_bool", {}),
                                  "s": ("get_string", {}), "p": ("get_point", {}), "v": ("get_vector", {}),
                                  "c": ("get_color", {}), "spec": ("get_color", {}), "t": ("get_transform", {}),
                                  "child": ("get_object", {"category": "bsdf"})}, ("bsdf",)),
]


@pytest.fixture
def dummy_plugins(monkeypatch):
    """A private registry holding only the dummies (pbr.plugins is never imported)."""
    monkeypatch.setattr(registry, "_plugins", {})
    monkeypatch.setattr(registry, "_loaded", True)
    for cls in DUMMIES:
        cls.built = 0
        registry.register(cls.category, cls.name)(cls)
    return {cls.name: cls for cls in DUMMIES}


def snapshot(obj):
    """Plain-data view of what the dummies recorded (for comparing two loads)."""
    if isinstance(obj, Dummy):
        return (type(obj).name, snapshot(obj.values), snapshot(obj.children))
    if isinstance(obj, dict):
        return {k: snapshot(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [snapshot(v) for v in obj]
    if isinstance(obj, Transform):
        return ("T", obj.matrix.tolist())
    if isinstance(obj, ConstantTexture):
        return ("const", obj.value.tolist())
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, str) and os.path.isabs(obj):
        return os.path.normpath(obj)
    return obj


def write(tmp_path, body: str, name: str = "scene.xml", version: str = "3.0.0") -> str:
    """A scene file holding ``body`` inside <scene> (line 2 is the first body line)."""
    path = tmp_path / name
    path.write_text(f'<scene version="{version}">\n' + textwrap.dedent(body).strip("\n") + "\n</scene>\n")
    return str(path)


def load_error(path, **params) -> str:
    with pytest.raises(SceneError) as info:
        load_file(path, **params)
    return str(info.value)


# -- good scenes ----------------------------------------------------------------------------

def test_every_property_kind_and_child(dummy_plugins):
    scene = load_file(os.path.join(DATA, "features.xml"))
    ch = scene.children
    assert [type(o).name for o in ch["shape"]] == ["sphere", "sphere", "allkinds"]
    kinds = ch["shape"][2].values
    assert kinds["f"] == -0.15 and isinstance(kinds["f"], float)
    assert kinds["i"] == -7 and isinstance(kinds["i"], int)
    assert kinds["b"] is False
    assert kinds["s"] == "a $literal dollar"                 # '\$' escapes substitution
    np.testing.assert_array_equal(kinds["p"], [1, 2, 3])
    np.testing.assert_array_equal(kinds["v"], [0.5, 0.5, 0.5])
    np.testing.assert_array_equal(kinds["c"], [0.25, 0.25, 0.25])
    rgb, _ = spectra.to_srgb(spectra.parse("400:0.1 500:0.5 600:0.9 700:0.2"), emissive=False)
    np.testing.assert_array_equal(kinds["spec"], rgb)
    np.testing.assert_array_equal(kinds["t"].translation, [1, 2, 3])
    # a named child is reachable by name, and get_objects lists every bsdf child in order
    child = kinds["child"]
    assert type(child).name == "diffuse"
    np.testing.assert_array_equal(child.values["reflectance"].value, [0.5, 0.5, 0.5])   # the default
    assert [type(b).name for b in ch["shape"][2].children["bsdf"]] == ["diffuse", "twosided"]
    assert ch["shape"][2].children["bsdf"][0] is child


def test_nested_objects_and_defaults(dummy_plugins):
    scene = load_file(os.path.join(DATA, "features.xml"))
    integrator, = scene.children["integrator"]
    assert integrator.values == {"max_depth": 32, "hide_emitters": True}   # $res, and "True"
    sensor, = scene.children["sensor"]
    assert sensor.values["fov"] == pytest.approx(39.3077)
    sampler, = sensor.children["sampler"]
    film, = sensor.children["film"]
    assert sampler.values["sample_count"] == 16 and film.values["width"] == 32
    assert film.values["height"] == 24 and film.values["pixel_format"] == "rgb"
    two = scene.children["shape"][2].children["bsdf"][1]
    inner, = two.children["bsdf"]
    bitmap = inner.values["reflectance"]                    # a <ref name=...> to a texture
    assert type(bitmap).name == "bitmap"
    assert bitmap.values["filename"] == os.path.join(DATA, "textures", "wood.txt")   # via <path>
    sphere0 = scene.children["shape"][0]
    assert sphere0.id == "ball" and sphere0.values["radius"] == 0.5
    assert sphere0.values["to_world"].is_identity()
    # defaults of absent parameters
    assert isinstance(scene.children["shape"][1].values["radius"], float)
    assert scene.children["shape"][1].values["radius"] == 1.0


def test_refs_share_one_object(dummy_plugins):
    scene = load_file(os.path.join(DATA, "features.xml"))
    a, b = (s.children["bsdf"][0] for s in scene.children["shape"][:2])
    assert a is b and a.id == "red"
    np.testing.assert_array_equal(a.values["reflectance"].value, [0.8, 0.1, 0.1])
    # built exactly once, although referenced twice
    assert dummy_plugins["twosided"].built == 1
    assert dummy_plugins["diffuse"].built == 3               # red, two's inner, allkinds' child


def test_emitter_spectrum_is_emissive(dummy_plugins):
    scene = load_file(os.path.join(DATA, "features.xml"))
    emitter, = scene.children["shape"][1].children["emitter"]
    rgb, _ = spectra.to_srgb(spectra.uniform(2.5), emissive=True)
    np.testing.assert_array_equal(emitter.values["radiance"], rgb)
    assert not np.allclose(rgb, 2.5)                    # a flat emission spectrum is not grey in sRGB


def test_transform_document_order(dummy_plugins):
    scene = load_file(os.path.join(DATA, "features.xml"))
    t = scene.children["shape"][1].values["to_world"]
    expected = (Transform.translate([1, 0, 0]) @ Transform.rotate([1, 0, 0], 90) @ Transform.scale(2))
    np.testing.assert_allclose(t.matrix, expected.matrix, atol=1e-15)
    # scale first, then rotate, then translate: the local +y axis ends up at 2·(+z) + (1,0,0)
    np.testing.assert_allclose(t.apply_point([0, 1, 0]), [1, 0, 2], atol=1e-15)
    sensor, = scene.children["sensor"]
    np.testing.assert_allclose(sensor.values["to_world"].translation, [0, 1, 6.8])


def test_defaults_overridden_by_caller(dummy_plugins):
    scene = load_file(os.path.join(DATA, "features.xml"), spp=64, res=8)
    sampler, = scene.children["sensor"][0].children["sampler"]
    assert sampler.values["sample_count"] == 64
    assert scene.children["integrator"][0].values["max_depth"] == 8


def test_substitution_inside_values(dummy_plugins, tmp_path):
    path = write(tmp_path, """
        <default name="r" value="0.25"/>
        <default name="rr" value="9"/>
        <shape type="sphere">
            <point name="center" x="$r" y="$rr" z="$rr$r"/>
        </shape>""")
    sphere, = load_file(path).children["shape"]
    # the longest defined name wins ($rr, not $r followed by 'r'); several in one attribute
    np.testing.assert_array_equal(sphere.values["center"], [0.25, 9, 90.25])


def test_include(dummy_plugins):
    scene = load_file(os.path.join(DATA, "with_include.xml"))
    s0, s1 = scene.children["shape"]
    gold, = s0.children["bsdf"]                          # <include name="bsdf"> of a single object
    assert gold.id == "gold"
    # a path written in an included file resolves against that file's folder
    assert gold.values["reflectance"].values["filename"] == os.path.join(DATA, "sub", "local.txt")
    green, = s1.children["bsdf"]                         # id declared in the included scene
    np.testing.assert_array_equal(green.values["reflectance"].value, [0.1, 0.7, 0.1])
    assert "sub/materials.xml" in green.location.replace(os.sep, "/")


def test_forward_reference(dummy_plugins, tmp_path):
    path = write(tmp_path, """
        <shape type="sphere"><ref id="later"/></shape>
        <bsdf type="diffuse" id="later"/>""")
    sphere, = load_file(path).children["shape"]
    assert sphere.children["bsdf"][0].id == "later"


def test_version_3x_accepted(dummy_plugins, tmp_path):
    load_file(write(tmp_path, "", version="3.5.1"))


def test_unreferenced_declarations_are_built_and_checked(dummy_plugins, tmp_path):
    ok = write(tmp_path, '<bsdf type="diffuse" id="spare"/>', "ok.xml")
    load_file(ok)
    assert dummy_plugins["diffuse"].built == 1
    bad = write(tmp_path, """
        <bsdf type="diffuse" id="spare">
            <float name="reflectanse" value="0.3"/>
        </bsdf>""", "bad.xml")
    msg = load_error(bad)
    assert "bad.xml:2" in msg and '<bsdf type="diffuse" id="spare">' in msg
    assert "unknown parameter 'reflectanse'" in msg and 'value="0.3"' in msg


def test_instantiate_default(dummy_plugins):
    film = instantiate_default("film", "hdrfilm")
    assert film.values == {"width": 768, "height": 576, "pixel_format": "rgb"}
    with pytest.raises(SceneError, match="no sensor plugin 'hdrfilm'"):
        instantiate_default("sensor", "hdrfilm")


# -- bad scenes -----------------------------------------------------------------------------

def _sphere(prop: str) -> str:
    return f'<shape type="sphere">\n    {prop}\n</shape>'


BAD = [
    # (body, fragments the message must contain)
    (_sphere('<float name="radius" value="-2"/>'),
     ["scene.xml:3", '<float name="radius" value="-2">', '<shape type="sphere">', "> 0", "-2"]),
    (_sphere('<float name="radius" value="nan"/>'),
     ["scene.xml:3", '<float name="radius" value="nan">', "finite", "nan"]),
    (_sphere('<float name="radius" value="inf"/>'), ["scene.xml:3", "finite", "inf"]),
    (_sphere('<float name="radius" value="1.5x"/>'),
     ["scene.xml:3", '<float name="radius" value="1.5x">', "could not parse", "1.5x"]),
    (_sphere('<string name="radius" value="big"/>'),
     ["scene.xml:3", '<string name="radius" value="big">', "wrong type", "expected float", "got string"]),
    (_sphere('<float name="radiuss" value="2"/>'),
     ["scene.xml:2", '<shape type="sphere">', "unknown parameter 'radiuss'", "scene.xml:3", 'value="2"']),
    (_sphere('<point name="center" x="1" y="2"/>'), ["scene.xml:3", "<point", "x, y, z"]),
    (_sphere('<point name="center" value="1 2"/>'), ["scene.xml:3", 'value="1 2"', "1 or 3", "got 2"]),
    (_sphere('<boolean name="flip" value="yes"/>'), ["scene.xml:3", "yes", "true"]),
    (_sphere('<integer name="n" value="2.5"/>'), ["scene.xml:3", "integer", "2.5"]),
    (_sphere('<floot name="radius" value="2"/>'), ["scene.xml:3", "unknown element <floot>", "<float>"]),
    (_sphere('<float name="radius" value="1" units="m"/>'), ["scene.xml:3", "unexpected attribute 'units'"]),
    (_sphere('<float name="radius" value="1"/>\n<float name="radius" value="2"/>'),
     ["scene.xml:4", "'radius' given twice", "scene.xml:3"]),
    (_sphere('<translate x="1"/>'), ["scene.xml:3", "<translate>", "inside a <transform>"]),
    (_sphere('<transform name="to_world"><rotate x="1" angle="ninety"/></transform>'),
     ["scene.xml:3", "<rotate", "ninety"]),
    (_sphere('<transform name="to_world"><rotate angle="30"/></transform>'), ["scene.xml:3", "axis", "zero"]),
    (_sphere('<transform name="to_world"><lookat origin="0 0 0" target="0 1 0" up="0 2 0"/></transform>'),
     ["scene.xml:3", "<lookat", "parallel", "[0.0, 2.0, 0.0]"]),
    (_sphere('<transform name="to_world"><matrix value="1 0 0 1"/></transform>'),
     ["scene.xml:3", "<matrix", "16 or 9", "got 4"]),
    (_sphere('<ref id="nowhere"/>'), ["scene.xml:3", '<ref id="nowhere">', "unknown id 'nowhere'"]),
    ('<shape type="spere"/>', ["scene.xml:2", '<shape type="spere">', "unknown shape plugin type 'spere'", "'sphere'"]),
    ('<bsdf type="sphere"/>', ["scene.xml:2", '<bsdf type="sphere">', "'sphere' is a shape plugin, not a bsdf"]),
    ('<shape/>', ["scene.xml:2", "<shape>", "'type'"]),
    ('<bsdf type="diffuse" id="a"/>\n<bsdf type="diffuse" id="a"/>',
     ["scene.xml:3", '<bsdf type="diffuse" id="a">', "duplicate id 'a'", "scene.xml:2"]),
    ('<bsdf type="diffuse" id="x"><ref name="reflectance" id="x"/></bsdf>', ["scene.xml:2", "circular", "x -> x"]),
    ('<bsdf type="diffuse"><rgb name="reflectance" value="1.5 0.2 0.2"/></bsdf>',
     ["scene.xml:2", '<rgb name="reflectance" value="1.5 0.2 0.2">', '<bsdf type="diffuse">', "[0, 1]", "1.5"]),
    ('<bsdf type="diffuse"><rgb name="reflectance" value="0.1 0.2"/></bsdf>', ["scene.xml:2", "0.1 0.2", "got 2"]),
    ('<bsdf type="diffuse"><spectrum name="reflectance" value="400:0.1, 300:0.2"/></bsdf>',
     ["scene.xml:2", "<spectrum", "increasing", "300"]),
    ('<bsdf type="diffuse"><spectrum name="reflectance" filename="nope.spd"/></bsdf>',
     ["scene.xml:2", "<spectrum", "nope.spd", "not found"]),
    ('<bsdf type="diffuse"><spectrum name="reflectance" value="400:0.5"/></bsdf>', ["scene.xml:2", "two", "400:0.5"]),
    ('<bsdf type="diffuse"><bsdf type="diffuse"/></bsdf>',
     ["scene.xml:2", '<bsdf type="diffuse">', "unused child bsdf"]),
    ('<texture type="bitmap"><string name="filename" value="missing.png"/></texture>',
     ["scene.xml:2", '<string name="filename" value="missing.png">', '<texture type="bitmap">', "not found"]),
    ('<texture type="bitmap"/>', ["scene.xml:2", '<texture type="bitmap">', "missing required parameter 'filename'"]),
    ('<film type="hdrfilm"><integer name="width" value="0"/></film>', ["scene.xml:2", "'width' must be >= 1, got 0"]),
    ('<film type="hdrfilm"><string name="pixel_format" value="rgbb"/></film>',
     ["scene.xml:2", "'rgbb'", "'rgb'"]),
    ('<emitter type="area"/>', ["scene.xml:2", '<emitter type="area">', "missing required parameter 'radiance'"]),
    ('<shape type="sphere"><float name="radius" value="$r"/></shape>', ["scene.xml:2", "undefined parameter $r"]),
    ('<path value="no_such_folder"/>', ["scene.xml:2", "no_such_folder", "not found"]),
    ('<include filename="missing.xml"/>', ["scene.xml:2", "<include", "missing.xml", "not found"]),
    ('<shape type="sphere">\n    <float name="radius" value="1">\n</shape>', ["scene.xml:4", "malformed XML", "mismatched tag"]),
]


@pytest.mark.parametrize("body, fragments", BAD, ids=[f"bad{i}" for i in range(len(BAD))])
def test_bad_scene_messages(dummy_plugins, tmp_path, body, fragments):
    msg = load_error(write(tmp_path, body))
    for fragment in fragments:
        assert fragment in msg, f"{fragment!r} not in {msg!r}"


def test_missing_file(dummy_plugins, tmp_path):
    msg = load_error(tmp_path / "absent.xml")
    assert "absent.xml" in msg and "not found" in msg


def test_missing_version(dummy_plugins, tmp_path):
    """(Older versions load, with Mitsuba's upgrade: tests/test_scene_versions.py.)"""
    (tmp_path / "nov.xml").write_text("<scene>\n</scene>\n")
    assert "version" in load_error(tmp_path / "nov.xml")


def test_unused_caller_parameter(dummy_plugins, tmp_path):
    msg = load_error(write(tmp_path, ""), sppp=4)
    assert "sppp" in msg and "scene.xml" in msg


def test_include_cycle_is_bounded(dummy_plugins, tmp_path):
    (tmp_path / "loop.xml").write_text('<scene version="3.0.0">\n<include filename="loop.xml"/>\n</scene>\n')
    assert "nested deeper" in load_error(tmp_path / "loop.xml")
