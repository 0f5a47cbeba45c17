"""merge: which children become one mesh (the same groups as Mitsuba's, face counts equal),
hits and surface interactions of the merged scene against Mitsuba's and against the unmerged
scene, and Mitsuba's refusals."""
import mitsuba as mi
import numpy as np
import pytest

import pbr
from mitsuba_compare import for_mitsuba, intersect_both, jt_ray, np3, sphere_rays
from pbr.errors import SceneError
from pbr.io import generate, write_obj, write_ply
from pbr.core.transform import Transform

mi.set_variant("llvm_ad_rgb")

N_RAYS = 3000


def files(tmp_path):
    sphere = generate.uv_sphere(8, 12, radius=0.6)
    write_obj(tmp_path / "a.obj", sphere)
    ico = generate.icosphere(1, radius=0.5)
    write_ply(tmp_path / "b.ply", ico)                    # normals, no uvs
    bare = generate.icosphere(1, radius=0.4)
    bare.normals, bare.uvs = None, None
    write_ply(tmp_path / "c.ply", bare)
    return str(tmp_path / "a.obj"), str(tmp_path / "b.ply"), str(tmp_path / "c.ply")


def children(tmp_path) -> dict:
    a, b, c = files(tmp_path)
    ref = {"type": "ref", "id": "grey"}
    return {
        "m1": {"type": "obj", "filename": a, "bsdf": ref, "to_world": Transform.translate([-1.2, 0, 0])},
        "m2": {"type": "obj", "filename": a, "bsdf": ref, "to_world": Transform.translate([1.2, 0, 0])},
        "m3": {"type": "ply", "filename": b, "bsdf": ref, "to_world": Transform.translate([0, 1.2, 0])},
        "m4": {"type": "ply", "filename": c, "bsdf": ref, "to_world": Transform.translate([0, -1.2, 0])},
        "m5": {"type": "ply", "filename": c, "bsdf": ref, "face_normals": True,
               "to_world": Transform.translate([0, -1.2, 1.0])},
        "own": {"type": "cube", "to_world": Transform.translate([0, 0, -1.5]) @ Transform.scale(0.3)},
        "cube": {"type": "cube", "bsdf": ref, "to_world": Transform.translate([0, 0, 1.5]) @ Transform.scale(0.3)},
        "ball": {"type": "sphere", "bsdf": ref, "radius": 0.3},
        "rect": {"type": "rectangle", "bsdf": ref, "to_world": Transform.translate([1.5, 1.5, 0]) @ Transform.scale(0.3)},
    }


def scene_dict(tmp_path, merged: bool) -> dict:
    grey = {"type": "diffuse", "id": "grey", "reflectance": {"type": "rgb", "value": [0.3, 0.4, 0.5]}}
    shapes = children(tmp_path)
    if merged:
        return {"type": "scene", "grey": grey, "m": {"type": "merge", **shapes}}
    return {"type": "scene", "grey": grey, **shapes}


def mesh_faces(scene) -> list[int]:
    return sorted(len(s.faces) for s in scene.shapes if s.kind == "mesh")


def test_groups_match_mitsuba(tmp_path):
    ours = pbr.load_dict(scene_dict(tmp_path, merged=True))
    theirs = mi.load_dict(for_mitsuba(scene_dict(tmp_path, merged=True)))
    their_faces = sorted(s.face_count() for s in theirs.shapes() if s.is_mesh())
    assert mesh_faces(ours) == their_faces
    assert len(ours.shapes) == len(theirs.shapes()) == 5      # and the sphere, passed on
    # with normals and uvs: the OBJs, the cube and the rectangle (meshes in Mitsuba too); with
    # normals (read or computed at load) but no uvs: two PLYs; the face-normals PLY and the
    # cube with its own default BSDF stay alone
    unmerged = pbr.load_dict(scene_dict(tmp_path, merged=False))
    n = {s.id: len(s.faces) for s in unmerged.shapes if s.kind == "mesh"}
    expect = [n["m1"] + n["m2"] + n["cube"] + n["rect"], n["m3"] + n["m4"], n["m5"], n["own"]]
    assert sorted(expect) == their_faces


@pytest.mark.slow
def test_hits_match_unmerged_and_mitsuba(tmp_path):
    merged = pbr.load_dict(scene_dict(tmp_path, merged=True))
    plain = pbr.load_dict(scene_dict(tmp_path, merged=False))
    theirs = mi.load_dict(for_mitsuba(scene_dict(tmp_path, merged=True)))
    o, d = sphere_rays(N_RAYS, seed=7, spread=1.8)
    ray = jt_ray(o, d)
    a, b = merged.ray_intersect(ray), plain.ray_intersect(ray)
    msi = theirs.ray_intersect(mi.Ray3f(mi.Point3f(*o.T), mi.Vector3f(*d.T)))
    t = np.array(a.t)
    assert np.isfinite(t).sum() > N_RAYS // 5
    for field in ("t", "p", "n", "uv", "dp_du", "dp_dv"):
        assert np.array_equal(np.array(getattr(a, field)), np.array(getattr(b, field))), field
    assert np.array_equal(np.array(a.sh_frame.n), np.array(b.sh_frame.n))
    mt = np.array(msi.t)
    assert np.array_equal(np.isfinite(t), np.isfinite(mt))
    both = np.isfinite(t)
    assert np.allclose(t[both], mt[both], rtol=1e-5, atol=1e-5)
    for ours_v, theirs_v in ((a.p, msi.p), (a.n, msi.n), (a.sh_frame.n, msi.sh_frame.n), (a.uv, msi.uv)):
        err = np.abs(np3(ours_v)[both] - np3(theirs_v)[both]).max(axis=1)
        assert np.mean(err > 2e-4) < 1e-3, err.max()


def test_merged_id_and_nesting(tmp_path):
    a, _, _ = files(tmp_path)
    ref = {"type": "ref", "id": "grey"}
    grey = {"type": "diffuse", "id": "grey"}
    mesh = lambda x: {"type": "obj", "filename": a, "bsdf": ref, "to_world": Transform.translate([x, 0, 0])}
    d = {"type": "scene", "grey": grey,
         "m": {"type": "merge", "id": "all", "inner": {"type": "merge", "p": mesh(0), "q": mesh(2)}, "r": mesh(4)}}
    ours = pbr.load_dict(d)
    theirs = mi.load_dict(for_mitsuba(d))
    assert len(ours.shapes) == len(theirs.shapes()) == 1
    assert ours.shapes[0].id == theirs.shapes()[0].id() == "all"
    assert len(ours.shapes[0].faces) == theirs.shapes()[0].face_count()


def test_merge_inside_a_shapegroup(tmp_path):
    a, _, _ = files(tmp_path)
    ref = {"type": "ref", "id": "grey"}
    d = {"type": "scene", "grey": {"type": "diffuse", "id": "grey"},
         "g": {"type": "shapegroup", "id": "g",
               "m": {"type": "merge", "p": {"type": "obj", "filename": a, "bsdf": ref},
                     "q": {"type": "obj", "filename": a, "bsdf": ref, "to_world": Transform.translate([0, 2, 0])}}},
         "i": {"type": "instance", "g": {"type": "ref", "id": "g"}, "to_world": Transform.translate([0, -1, 0])}}
    ours = pbr.load_dict(d)
    assert len(ours.instanced) == 1
    o = np.array([[0.13, -1.07, 5], [-0.21, 1.11, 5]], np.float32)
    dirs = np.array([[0, 0, -1], [0, 0, -1]], np.float32)
    si, msi = intersect_both(ours, mi.load_dict(for_mitsuba(d)), o, dirs)
    assert np.allclose(np.array(si.t), np.array(msi.t), rtol=1e-5)
    assert np.array_equal(np.array(si.prim), np.array(msi.prim_index))


def load_xml(tmp_path, body):
    path = tmp_path / "scene.xml"
    path.write_text('<scene version="3.0.0">\n' + body + "</scene>\n")
    return path


BAD = {
    "flip_differs": ('<bsdf type="diffuse" id="b"/>\n<shape type="merge">\n'
                     '  <shape type="cube"><ref id="b"/></shape>\n'
                     '  <shape type="cube"><ref id="b"/><boolean name="flip_normals" value="true"/></shape>\n'
                     '</shape>\n', 'type="merge"', "flip_normals"),
    "to_world": ('<shape type="merge">\n  <transform name="to_world"><translate x="1"/></transform>\n'
                 '  <shape type="cube"/>\n</shape>\n', "to_world", "unknown parameter"),
}


@pytest.mark.parametrize("name", list(BAD))
def test_bad_input(tmp_path, name):
    body, element, words = BAD[name]
    path = load_xml(tmp_path, body)
    with pytest.raises(SceneError) as e:
        pbr.load_file(path)
    msg = str(e.value)
    assert "scene.xml:" in msg and element in msg and words in msg, msg
    with pytest.raises(Exception):
        mi.load_file(str(path))
