"""Transform vs Mitsuba's transforms, and <transform> blocks vs Mitsuba's own XML parser.

Mitsuba is compared in double precision (ScalarTransform4d, and its parser, which keeps
XML transforms in double): both sides then compute the same formulas in float64, so the
tolerance is 1e-12 (a few ulps of the O(10) entries), far tighter than the 1e-6 a float32
comparison would allow.
"""
from __future__ import annotations

import numpy as np
import pytest

import mitsuba as mi
from pbr import jit as jt
from pbr.core import SceneError, Transform
from pbr.core.xml import _Reader, parse_xml

mi.set_variant("llvm_ad_rgb")
TOL = 1e-12


def mat(t) -> np.ndarray:
    return np.array(t.matrix, dtype=np.float64)


M = mi.ScalarTransform4d
CASES = {
    "translate": (Transform.translate([1.5, -2, 3.25]), M().translate([1.5, -2, 3.25])),
    "scale_vec": (Transform.scale([2, 0.5, -3]), M().scale([2, 0.5, -3])),
    "scale_scalar": (Transform.scale(1.7), M().scale(1.7)),
    "rotate_x": (Transform.rotate([1, 0, 0], 90), M().rotate([1, 0, 0], 90)),
    "rotate_unit_odd": (Transform.rotate(np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8]), 37.5),
                        M().rotate(mi.ScalarVector3d(np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])), 37.5)),
    "rotate_non_unit": (Transform.rotate([1, 2, 3], -30), M().rotate([1, 2, 3], -30)),   # Mitsuba does not normalise
    "lookat": (Transform.lookat([1, 2, 3], [-1, 0.5, 0], [0, 1, 0]), M().look_at([1, 2, 3], [-1, 0.5, 0], [0, 1, 0])),
    "lookat_odd_up": (Transform.lookat([0, 0, 0], [0, 0, -5], [1, 1, 0.2]), M().look_at([0, 0, 0], [0, 0, -5], [1, 1, 0.2])),
    "composition": (Transform.translate([0, 1, 0]) @ Transform.rotate([0, 0, 1], 45) @ Transform.scale([1, 2, 3]),
                    M().translate([0, 1, 0]) @ M().rotate([0, 0, 1], 45) @ M().scale([1, 2, 3])),
}


@pytest.mark.parametrize("name", CASES)
def test_matches_mitsuba(name):
    ours, theirs = CASES[name]
    np.testing.assert_allclose(ours.matrix, mat(theirs), rtol=0, atol=TOL)
    np.testing.assert_allclose(ours.matrix @ ours.inverse, np.eye(4), rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["translate", "rotate_unit_odd", "lookat", "composition"])
def test_apply_matches_mitsuba(name):
    ours, theirs = CASES[name]
    p = np.array([[0.3, -1.2, 2.0], [4.0, 0.5, -0.25]])
    for row in p:
        np.testing.assert_allclose(ours.apply_point(row), np.array(theirs @ mi.ScalarPoint3d(row)), atol=TOL)
        np.testing.assert_allclose(ours.apply_vector(row), np.array(theirs @ mi.ScalarVector3d(row)), atol=TOL)
        np.testing.assert_allclose(ours.apply_normal(row), np.array(theirs @ mi.ScalarNormal3d(row)), atol=TOL)
    # (N, 3) rows give the same as one at a time
    np.testing.assert_allclose(ours.apply_point(p), [ours.apply_point(r) for r in p], atol=0)


def test_normals_stay_perpendicular_under_nonuniform_scale():
    t = Transform.rotate([0, 1, 0], 30) @ Transform.scale([1, 4, 0.5])
    tangent, normal = np.array([1.0, 1.0, 0.0]), np.array([1.0, -1.0, 0.0])
    assert abs(tangent @ normal) == 0
    assert abs(t.apply_vector(tangent) @ t.apply_normal(normal)) < 1e-14


def test_composition_applies_right_operand_first():
    t = Transform.translate([1, 0, 0]) @ Transform.scale(2)
    np.testing.assert_array_equal(t.apply_point([1, 1, 1]), [3, 2, 2])


def test_from_matrix_accepts_mitsuba_numpy_and_lists():
    m4f = mi.ScalarTransform4f().translate([1, 2, 3]) @ mi.ScalarTransform4f().scale(2)
    np.testing.assert_array_equal(Transform.from_matrix(m4f).matrix, mat(m4f))
    a = np.arange(16.0).reshape(4, 4) + np.eye(4) * 20
    np.testing.assert_array_equal(Transform.from_matrix(a.tolist()).matrix, a)
    np.testing.assert_allclose(Transform.from_matrix(a).inverse, np.linalg.inv(a), rtol=1e-14)
    for bad in (np.eye(3), np.full((4, 4), np.nan), np.zeros((4, 4))):
        with pytest.raises(ValueError):
            Transform.from_matrix(bad)


def test_degenerate_lookat_and_scale_raise():
    with pytest.raises(ValueError, match="parallel"):
        Transform.lookat([0, 0, 0], [0, 2, 0], [0, 1, 0])
    with pytest.raises(ValueError, match="equals the origin"):
        Transform.lookat([1, 1, 1], [1, 1, 1], [0, 1, 0])
    with pytest.raises(ValueError, match="singular"):
        Transform.scale([1, 0, 1])


def test_queries():
    assert Transform().is_identity()
    assert not Transform.translate([0, 0, 1e-9]).is_identity()
    assert (Transform.rotate([1, 1, 0] / np.sqrt(2), 20) @ Transform.scale(3)).has_uniform_scale()
    assert not Transform.scale([1, 1, 1.001]).has_uniform_scale()
    np.testing.assert_array_equal(CASES["lookat"][0].translation, [1, 2, 3])
    j = CASES["composition"][0].to_jit()
    assert isinstance(j, jt.Matrix4f)
    np.testing.assert_allclose(Transform.from_matrix(j).matrix, CASES["composition"][0].matrix,
                               rtol=1e-7, atol=0)   # float32 rounding


# -- <transform> blocks against Mitsuba's parser --------------------------------------------

BLOCKS = {
    "translate_xyz": '<translate x="1" z="-2.5"/>',
    "translate_value": '<translate value="1 2 3"/>',
    "rotate_odd_axis": '<rotate x="0.267" y="-0.534" z="0.802" angle="33"/>',
    "rotate_value": '<rotate value="0, 1, 0" angle="-120"/>',
    "rotate_non_unit": '<rotate x="1" y="2" z="3" angle="30"/>',
    "scale_value": '<scale value="2.5"/>',
    "scale_xyz": '<scale x="2" z="-1"/>',
    "matrix16": '<matrix value="0 -1 0 1  1 0 0 2  0 0 1 3  0 0 0 1"/>',
    "matrix9": '<matrix value="1 0.5 0  0 1 0  0 0 2"/>',
    "lookat": '<lookat origin="1, 2, 3" target="0 0 0" up="0 0 1"/>',
    "lookat_no_up": '<lookat origin="1, 2, 3" target="0.5 -1 0"/>',
    "order": '<scale value="2"/><rotate x="1" angle="90"/><translate x="1"/><rotate z="1" angle="45"/>',
    "lookat_then_translate": '<lookat origin="0 1 6" target="0 1 0" up="0 1 0"/><translate y="-3"/>',
    "matrix_then_scale": '<matrix value="1 0 0 0  0 0 -1 0  0 1 0 0  0 0 0 1"/><scale x="1" y="3" z="1"/>',
}


def _xml(block: str) -> str:
    return f'<scene version="3.0.0"><shape type="sphere"><transform name="to_world">{block}</transform></shape></scene>'


@pytest.mark.parametrize("name", BLOCKS)
def test_transform_block_matches_mitsuba_parser(name, tmp_path):
    text = _xml(BLOCKS[name])
    state = mi.parser.parse_string(mi.parser.ParserConfig("llvm_ad_rgb"), text)
    theirs = mat(state.nodes[1].props["to_world"])
    path = tmp_path / "t.xml"
    path.write_text(text)
    el = parse_xml(str(path)).children[0].children[0]
    ours = _Reader(str(path), {})._transform(el)
    np.testing.assert_allclose(ours.matrix, theirs, rtol=0, atol=TOL)


def test_bad_transform_op_names_element(tmp_path):
    path = tmp_path / "t.xml"
    path.write_text(_xml('<translate x="1"/>\n<shear x="1"/>'))
    el = parse_xml(str(path)).children[0].children[0]
    with pytest.raises(SceneError, match=r"t\.xml:2:2: <shear x=\"1\">: <shear> cannot appear inside <transform>"):
        _Reader(str(path), {})._transform(el)
