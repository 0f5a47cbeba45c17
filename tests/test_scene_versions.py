"""Scene-format versions, as Mitsuba 3.9.1's parser reads them.

Mitsuba is the oracle twice over: its parser (``mi.parser.parse_file`` and
``transform_upgrade``) gives the parameters each object gets after the upgrade of
files older than 2.0.0, which pbr's reader must reproduce name for name and value for
value; and ``mi.load_file`` shows that the test scenes are valid Mitsuba 3 scenes.
Version copies of the Cornell box must render bit-identically to the original.
"""
from __future__ import annotations

import os
import re
import shutil

import mitsuba as mi
import numpy as np
import pytest

import pbr
from pbr.core import SceneError
from pbr.core.properties import SceneNode
from pbr.core.version import Version, camel_to_snake, parse_version
from pbr.core.xml import read_file

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VERSIONS = os.path.join(ROOT, "tests", "data", "scenes", "versions")
SCENES = ["v0_6_0", "v2_0_0", "v2_1_0", "v3_0_0"]


@pytest.fixture
def mitsuba():
    """Mitsuba's scalar_rgb variant for the test, then whatever was set before."""
    previous = mi.variant()
    mi.set_variant("scalar_rgb")
    yield mi
    if previous:
        mi.set_variant(previous)


# -- one canonical form for both parsers -------------------------------------------------------
#
# A parsed scene as a list, in document order, of (plugin name, id, {parameter: value}),
# where a child object or reference is ("object", index of its node in that list).

def _pbr_canonical(path: str) -> list:
    nodes = read_file(path).document.nodes
    index = {id(n): i for i, n in enumerate(nodes)}
    out = []
    for n in nodes:
        params = {}
        for name, e in n.entries.items():
            if e.kind == "object":
                params[name] = ("object", index[id(e.value)])
            elif e.kind == "transform":
                params[name] = ("transform", np.asarray(e.value.matrix, dtype=np.float64))
            elif e.kind in ("vector", "rgb"):
                params[name] = (e.kind, tuple(float(x) for x in e.value))
            else:
                params[name] = (e.kind, e.value)
        out.append((n.plugin_type, n.id or "", params))
    return out


def _mitsuba_state(mi, path: str = None, text: str = None):
    cfg = mi.parser.ParserConfig("scalar_rgb")
    state = mi.parser.parse_file(cfg, path) if path else mi.parser.parse_string(cfg, text)
    mi.parser.transform_upgrade(cfg, state)
    return state


def _mitsuba_canonical(mi, path: str) -> list:
    state = _mitsuba_state(mi, path)
    T = mi.Properties.Type
    kinds = {T.Float: "float", T.Integer: "integer", T.Bool: "boolean", T.String: "string"}
    out = []
    for node in state.nodes:
        props, params = node.props, {}
        for name in props.keys():
            t, v = props.type(name), props[name]
            if t in kinds:
                params[name] = (kinds[t], v)
            elif t == T.Transform:
                params[name] = ("transform", np.array(v.matrix, dtype=np.float64))
            elif t in (T.Vector, T.Color):
                params[name] = ("vector" if t == T.Vector else "rgb", tuple(float(x) for x in v))
            elif t == T.ResolvedReference:
                params[name] = ("object", v.index())
            elif t == T.Reference:
                params[name] = ("object", state.id_to_index[v.id()])
            else:
                raise AssertionError(f"{path}: no canonical form for {name} of type {t}")
        out.append((props.plugin_name(), props.id(), params))
    return out


def _assert_same(a: list, b: list) -> None:
    assert len(a) == len(b), (len(a), len(b))
    for (type_a, id_a, pa), (type_b, id_b, pb) in zip(a, b):
        assert (type_a, id_a) == (type_b, id_b)
        assert list(pa) == list(pb), (type_a, list(pa), list(pb))
        for name in pa:
            (ka, va), (kb, vb) = pa[name], pb[name]
            assert ka == kb, (type_a, name, ka, kb)
            if ka == "transform":
                np.testing.assert_allclose(va, vb, rtol=0, atol=1e-12, err_msg=f"{type_a}.{name}")
            else:
                assert va == vb, (type_a, name, va, vb)


# -- the version files ------------------------------------------------------------------------

@pytest.mark.parametrize("name", SCENES)
def test_parameters_after_upgrade_match_mitsuba(mitsuba, name):
    path = os.path.join(VERSIONS, f"{name}.xml")
    _assert_same(_pbr_canonical(path), _mitsuba_canonical(mitsuba, path))


def test_upgraded_file_equals_its_mitsuba_3_form():
    """v0_6_0.xml after the upgrade is the scene v2_0_0, v2_1_0 and v3_0_0 write as is."""
    old = _pbr_canonical(os.path.join(VERSIONS, "v0_6_0.xml"))
    names = {p for _, _, params in old for p in params}
    assert {"max_depth", "to_world", "int_ior", "ext_ior", "to_uv", "flip_normals"} <= names
    assert not any(re.search("[a-z][A-Z]", p) for p in names)
    for new in SCENES[1:]:
        _assert_same(old, _pbr_canonical(os.path.join(VERSIONS, f"{new}.xml")))


@pytest.mark.parametrize("name", SCENES)
def test_version_files_load_in_pbr_and_mitsuba(mitsuba, name):
    path = os.path.join(VERSIONS, f"{name}.xml")
    mitsuba.load_file(path)
    scene = pbr.load_file(path)
    assert len(scene.shapes) == 5


def test_uv_parameters_become_to_uv(mitsuba):
    nodes = read_file(os.path.join(VERSIONS, "v0_6_0.xml")).document.nodes
    checker = next(n for n in nodes if n.plugin_type == "checkerboard")
    assert not any(k in checker.entries for k in ("uoffset", "voffset", "uscale", "vscale"))
    m = checker.entries["to_uv"].value.matrix
    # scale(4, 2.5, 1) · translate(0.25, -0.5, 0): uv ↦ (4 (u + 0.25), 2.5 (v - 0.5))
    np.testing.assert_array_equal(m, [[4, 0, 0, 1], [0, 2.5, 0, -1.25], [0, 0, 1, 0], [0, 0, 0, 1]])
    diffuse = next(n for n in nodes if n.plugin_type == "diffuse")
    assert list(diffuse.entries) == ["reflectance"]          # diffuseReflectance → reflectance
    plastic = next(n for n in nodes if n.plugin_type == "plastic")
    assert "diffuse_reflectance" in plastic.entries          # only diffuse renames it


# -- version strings ---------------------------------------------------------------------------

PROBE = ('<scene version="{}"><integrator type="path"><integer name="maxDepth" value="2"/>'
         '</integrator></scene>')
VERSION_STRINGS = ["3.0.0", "2.1.0", "2.0.0", "1.9.9", "0.6.0", "0.0.0", "3 0 0", "3..0.0",
                   " 3.0.0 ", "3.0.0rc1", "+3.0.0", "-1.0.0", "0x3.0.0", "4294967296.0.0",
                   "18446744073709551615.0.0", "10.20.30",
                   "3", "3.1", "three", "", "3.0", "3.0.0.0", "3.0.x", ".", "3.0.-",
                   "18446744073709551616.0.0", "$v"]


@pytest.mark.slow
@pytest.mark.parametrize("text", VERSION_STRINGS)
def test_version_string_as_mitsuba(mitsuba, text):
    """pbr accepts what Mitsuba accepts, with the same value and the same upgrade decision."""
    try:
        state = _mitsuba_state(mitsuba, text=PROBE.format(text))
    except RuntimeError as e:
        assert "Invalid version number" in str(e)
        with pytest.raises(ValueError):
            parse_version(text)
        return
    version = parse_version(text)
    assert str(version) == str(state.versions[0])
    upgraded = "max_depth" in state.nodes[1].props.keys()
    assert upgraded == (version < Version(2, 0, 0))


@pytest.mark.parametrize("text", ["3", "3.1", "three", "", "3.0.0.0", "3.0.x"])
def test_malformed_version_names_file_and_line(tmp_path, text):
    path = tmp_path / "bad.xml"
    path.write_text(f'<?xml version="1.0"?>\n\n<scene version="{text}">\n</scene>\n')
    with pytest.raises(SceneError) as info:
        pbr.load_file(path)
    msg = str(info.value)
    assert f"{path}:3" in msg and f'invalid version number "{text}"' in msg


def test_missing_version_names_file_and_line(mitsuba, tmp_path):
    path = tmp_path / "nov.xml"
    path.write_text("<!-- no version -->\n<scene>\n</scene>\n")
    with pytest.raises(RuntimeError, match="missing version attribute"):
        mitsuba.load_file(str(path))
    with pytest.raises(SceneError) as info:
        pbr.load_file(path)
    assert f"{path}:2" in str(info.value) and "missing version attribute" in str(info.value)


def test_malformed_version_of_an_included_file_names_that_file(tmp_path):
    (tmp_path / "inc.xml").write_text('<scene version="3.1">\n</scene>\n')
    (tmp_path / "main.xml").write_text('<scene version="3.0.0">\n<include filename="inc.xml"/>\n</scene>\n')
    with pytest.raises(SceneError) as info:
        pbr.load_file(tmp_path / "main.xml")
    assert f"{tmp_path / 'inc.xml'}:1" in str(info.value) and '"3.1"' in str(info.value)


def test_version_is_read_before_parameter_substitution(mitsuba, tmp_path):
    path = tmp_path / "param.xml"
    path.write_text('<scene version="$v">\n</scene>\n')
    with pytest.raises(RuntimeError, match="invalid version number"):
        mitsuba.load_file(str(path), v="3.0.0")
    with pytest.raises(SceneError, match='invalid version number "\\$v"'):
        pbr.load_file(path, v="3.0.0")


# -- the upgrade rules -------------------------------------------------------------------------

NAMES = ["toWorld", "intIOR", "extIOR", "maxDepth", "rrDepth", "sampleCount", "fovAxis",
         "specularReflectance", "centerPOINTxYZ", "rr2Depth", "aBcDe", "ABC", "Abc", "a",
         "already_snake", "mixed_caseName", "_argX", "uvMap2D", "x1Y", "hTTPServer"]


def test_camel_to_snake_as_mitsuba(mitsuba):
    body = "".join(f'<float name="{n}" value="{i}"/>' for i, n in enumerate(NAMES))
    state = _mitsuba_state(mitsuba, text=f'<scene version="0.6.0"><integrator type="path">{body}'
                                         f'</integrator></scene>')
    props = state.nodes[1].props
    got = {int(props[k]): k for k in props.keys()}
    assert [camel_to_snake(n) for n in NAMES] == [got[i] for i in range(len(NAMES))]
    assert camel_to_snake("toWorld") == "to_world" and camel_to_snake("intIOR") == "int_ior"


def _write(tmp_path, name: str, text: str) -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_rename_onto_a_taken_name_is_skipped(mitsuba, tmp_path):
    """As Mitsuba's rename_property: toWorld stays when to_world exists, and is unknown."""
    path = _write(tmp_path, "clash.xml", """<scene version="0.6.0">
<shape type="sphere">
    <transform name="to_world"><translate x="1"/></transform>
    <transform name="toWorld"><translate x="2"/></transform>
</shape>
</scene>
""")
    _assert_same(_pbr_canonical(path), _mitsuba_canonical(mitsuba, path))
    with pytest.raises(SceneError, match="unknown parameter 'toWorld'"):
        pbr.load_file(path)


def test_versions_from_2_0_0_are_not_upgraded(mitsuba, tmp_path):
    for version in ("2.0.0", "2.1.0", "3.0.0", "4.0.0"):
        path = _write(tmp_path, "new.xml", f"""<scene version="{version}">
<shape type="sphere">
    <float name="radius" value="0.5"/>
    <boolean name="flipNormals" value="true"/>
</shape>
</scene>
""")
        _assert_same(_pbr_canonical(path), _mitsuba_canonical(mitsuba, path))
        with pytest.raises(SceneError) as info:
            pbr.load_file(path)
        assert "unknown parameter 'flipNormals'" in str(info.value) and "new.xml:4" in str(info.value)


def test_every_included_file_keeps_its_version(mitsuba, tmp_path):
    shutil.copy(os.path.join(VERSIONS, "bsdf_v0_6_0.xml"), tmp_path)
    _write(tmp_path, "camel_v3.xml", """<scene version="3.0.0">
<bsdf type="dielectric" id="glass"><float name="intIOR" value="1.5"/></bsdf>
</scene>
""")
    _write(tmp_path, "snake_v06.xml", """<scene version="0.6.0">
<bsdf type="dielectric" id="glass"><float name="int_ior" value="1.5"/></bsdf>
</scene>
""")
    # a 0.6.0 object file included by a 3.0.0 scene is upgraded: diffuseReflectance works
    new_includes_old = _write(tmp_path, "a.xml", """<scene version="3.0.0">
<shape type="sphere"><include filename="bsdf_v0_6_0.xml"/></shape>
</scene>
""")
    _assert_same(_pbr_canonical(new_includes_old), _mitsuba_canonical(mitsuba, new_includes_old))
    pbr.load_file(new_includes_old)
    # a 3.0.0 file included by a 0.6.0 scene is not: its intIOR stays and is unknown
    old_includes_new = _write(tmp_path, "b.xml", """<scene version="0.6.0">
<include filename="camel_v3.xml"/>
<shape type="sphere"><ref id="glass"/></shape>
</scene>
""")
    _assert_same(_pbr_canonical(old_includes_new), _mitsuba_canonical(mitsuba, old_includes_new))
    with pytest.raises(SceneError) as info:
        pbr.load_file(old_includes_new)
    assert "unknown parameter 'intIOR'" in str(info.value) and "camel_v3.xml:2" in str(info.value)
    with pytest.raises(RuntimeError, match="intIOR"):
        mitsuba.load_file(old_includes_new)
    # and snake_case names in an old file stay as they are
    both_old = _write(tmp_path, "c.xml", """<scene version="0.6.0">
<include filename="snake_v06.xml"/>
<shape type="sphere"><ref id="glass"/></shape>
</scene>
""")
    _assert_same(_pbr_canonical(both_old), _mitsuba_canonical(mitsuba, both_old))
    pbr.load_file(both_old)


def test_bad_uv_parameters(mitsuba, tmp_path):
    not_a_number = _write(tmp_path, "uv1.xml", """<scene version="0.6.0">
<texture type="checkerboard" id="t">
    <string name="uscale" value="two"/>
</texture>
</scene>
""")
    with pytest.raises(SceneError) as info:
        pbr.load_file(not_a_number)
    assert "uv1.xml:3" in str(info.value) and "'uscale' must be a number" in str(info.value)
    with pytest.raises(RuntimeError):
        mitsuba.load_file(not_a_number)
    both = _write(tmp_path, "uv2.xml", """<scene version="0.6.0">
<texture type="checkerboard" id="t">
    <float name="uscale" value="2"/>
    <transform name="toUV"><scale value="3"/></transform>
</texture>
</scene>
""")
    with pytest.raises(SceneError) as info:
        pbr.load_file(both)
    assert "uv2.xml:2" in str(info.value) and "'to_uv' is given along with uscale" in str(info.value)
    with pytest.raises(RuntimeError):
        mitsuba.load_file(both)


def test_upgrade_keeps_the_order_of_children():
    """Renames keep document order, so unnamed children keep theirs (get_objects)."""
    root = read_file(os.path.join(VERSIONS, "v0_6_0.xml"))
    sphere = [n for n in root.document.nodes if n.plugin_type == "sphere"][1]
    assert list(sphere.entries) == ["to_world", "_arg_0"]
    assert isinstance(sphere.entries["_arg_0"].value, SceneNode)


# -- a reference scene in older versions renders the same image -----------------------------

CBOX = os.path.join(ROOT, "reference_scenes", "cbox", "scene.xml")
CBOX_FILES = {"cbox/scene.xml": CBOX,
              "common/cbox_sensor.xml": os.path.join(ROOT, "reference_scenes", "common", "cbox_sensor.xml"),
              "common/cbox_geometry.xml": os.path.join(ROOT, "reference_scenes", "common", "cbox_geometry.xml")}


def _snake_to_camel(name: str) -> str:
    head, *rest = name.split("_")
    camel = head + "".join(w[:1].upper() + w[1:] for w in rest)
    return camel if camel_to_snake(camel) == name else name


def _to_v06(text: str) -> str:
    """A 3.0.0 file as Mitsuba 0.6 would write it: camelCase names, diffuseReflectance."""
    text = text.replace('version="3.0.0"', 'version="0.6.0"')
    text = re.sub(r'(<bsdf type="diffuse"[^>]*>\s*<rgb name=")reflectance"', r'\1diffuseReflectance"', text)
    return re.sub(r'name="([a-z0-9_]+)"', lambda m: f'name="{_snake_to_camel(m.group(1))}"', text)


def _copy_cbox(tmp_path, convert: dict) -> str:
    for rel, src in CBOX_FILES.items():
        text = open(src).read()
        assert 'version="3.0.0"' in text
        dst = tmp_path / rel
        dst.parent.mkdir(parents=True, exist_ok=True)
        dst.write_text(convert.get(rel, lambda t: t)(text))
    return str(tmp_path / "cbox" / "scene.xml")


def _render(path: str) -> np.ndarray:
    return np.asarray(pbr.render(pbr.load_file(path), spp=4, seed=7))


def test_cbox_in_versions_2_and_0_6_renders_identically(tmp_path):
    v2 = lambda t: t.replace('version="3.0.0"', 'version="2.0.0"')
    path_v2 = _copy_cbox(tmp_path / "v2", {rel: v2 for rel in CBOX_FILES})
    # the 0.6 copy keeps the sensor file at 3.0.0: each file is read by its own version
    path_v06 = _copy_cbox(tmp_path / "v06", {"cbox/scene.xml": _to_v06, "common/cbox_geometry.xml": _to_v06})
    old = open(tmp_path / "v06" / "common" / "cbox_geometry.xml").read()
    assert 'name="toWorld"' in old and 'name="diffuseReflectance"' in old
    assert 'name="maxDepth"' in open(path_v06).read()

    reference = _render(CBOX)
    assert np.all(np.isfinite(reference)) and reference.mean() > 0.05
    np.testing.assert_array_equal(_render(path_v2), reference)
    np.testing.assert_array_equal(_render(path_v06), reference)
