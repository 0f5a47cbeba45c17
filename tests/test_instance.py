"""shapegroup and instance: hits against brute force over the same geometry flattened into world
space, surface interactions against Mitsuba's for the same rays, geometry shared between
instances, and Mitsuba's refusals (nested groups, emitters and sensors in groups, instances of
missing or wrong objects) as SceneErrors naming the file and element.
"""
import mitsuba as mi
import numpy as np
import pytest

import pbr
from mitsuba_compare import (INTERACTION_FIELDS, assert_interactions_match, common_hits, for_mitsuba,
                             intersect_both, jt_ray, np3, off_sphere_seams, sphere_rays)
from pbr import jit as jt
from pbr.accel import embree
from pbr.errors import SceneError
from pbr.io import generate, write_obj, write_ply
from pbr.ray import Ray
from pbr.core.transform import Transform

mi.set_variant("llvm_ad_rgb")

N_RAYS = 3000
AXIS = np.array([1.0, 2.0, 0.5]) / np.linalg.norm([1.0, 2.0, 0.5])
#: Instance placements: a similarity, a rotation with non-uniform scale, a mirror (det < 0).
PLACEMENTS = [
    Transform.translate([1.6, 0.2, -0.3]) @ Transform.rotate([0, 0, 1], 30) @ Transform.scale(0.8),
    Transform.translate([-1.5, 0.3, 0.2]) @ Transform.rotate(AXIS, 55) @ Transform.scale([1.2, 0.6, 0.9]),
    Transform.translate([0.1, -1.4, 0.5]) @ Transform.scale([-0.9, 0.9, 0.9]),
    Transform.translate([0.0, 1.5, -0.4]) @ Transform.rotate([1, 0, 0], -70),
]


def mesh_files(tmp_path):
    sphere = generate.uv_sphere(8, 12, radius=0.6)          # vertex normals and uvs
    write_obj(tmp_path / "uv_sphere.obj", sphere)
    ico = generate.icosphere(1, radius=0.5)
    ico.normals = None
    ico.uvs = None                                            # barycentric parameterisation
    write_ply(tmp_path / "ico.ply", ico)
    return str(tmp_path / "uv_sphere.obj"), str(tmp_path / "ico.ply")


def group_shapes(tmp_path) -> dict:
    """A shapegroup's shapes: an OBJ mesh, a PLY mesh moved by its own to_world, a sphere, a disk."""
    obj, ply = mesh_files(tmp_path)
    return {
        "mesh": {"type": "obj", "filename": obj},
        "ply": {"type": "ply", "filename": ply, "face_normals": True, "flip_normals": True,
                "to_world": Transform.translate([0.0, 0.0, 0.9]) @ Transform.scale([1.0, 0.7, 1.0])},
        "ball": {"type": "sphere", "center": [0.0, 0.9, 0.0], "radius": 0.3},
        "disk": {"type": "disk", "to_world": Transform.translate([0.0, -0.9, 0.0]) @ Transform.scale(0.4)},
    }


def instanced_scene(tmp_path) -> dict:
    """Two shapegroups (one empty), instanced by PLACEMENTS, and a plain sphere beside them."""
    scene = {"type": "scene", "g": {"type": "shapegroup", "id": "g", **group_shapes(tmp_path)},
             "other": {"type": "shapegroup", "id": "other", "s": {"type": "sphere", "radius": 0.4}},
             "empty": {"type": "shapegroup", "id": "empty"},
             "plain": {"type": "sphere", "center": [0.0, 0.0, -2.0], "radius": 0.5}}
    for k, m in enumerate(PLACEMENTS):
        scene[f"i{k}"] = {"type": "instance", "to_world": m, "group": {"type": "ref", "id": "g"}}
    scene["o"] = {"type": "instance", "to_world": Transform.translate([2.0, -1.5, 1.0]),
                  "group": {"type": "ref", "id": "other"}}
    scene["e"] = {"type": "instance", "group": {"type": "ref", "id": "empty"}}
    return scene


def flattened_scene(tmp_path) -> dict:
    """The same geometry without instancing: each group shape with to_world = M · its own."""
    scene = {"type": "scene", "plain": {"type": "sphere", "center": [0.0, 0.0, -2.0], "radius": 0.5},
             "o": {"type": "sphere", "radius": 0.4, "to_world": Transform.translate([2.0, -1.5, 1.0])}}
    for k, m in enumerate(PLACEMENTS):
        for name, shape in group_shapes(tmp_path).items():
            own = shape.get("to_world", Transform())
            flat = dict(shape, to_world=m @ own)
            if name == "ball":                    # a sphere moved by a non-similarity is a mesh's job
                if k in (1,):
                    continue
                flat = {"type": "sphere", "radius": 0.3, "to_world": m @ Transform.translate([0.0, 0.9, 0.0])}
            scene[f"{name}{k}"] = flat
    return scene


# --------------------------------------------------------------------------- brute force

def brute_force_t(scene, o, d):
    """Nearest hit distance over every triangle and sphere of a loaded (flattened) pbr scene,
    in float64; inf where nothing is hit. The instance of the sphere under a non-similarity
    (PLACEMENTS[1]) is intersected as the ellipsoid it is: the unit ball of the inverse map."""
    o, d = o.astype(np.float64), d.astype(np.float64)
    best = np.full(len(o), np.inf)
    for s in scene.shapes:
        if s.kind == "mesh":
            v = s.positions.astype(np.float64)[s.faces.astype(np.int64)]
            v0, e1, e2 = v[:, 0], v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
            p = np.cross(d[:, None], e2[None])
            det = np.einsum("ftk,tk->ft", p, e1)
            with np.errstate(divide="ignore", invalid="ignore"):
                s_ = o[:, None] - v0[None]
                u = np.einsum("ftk,ftk->ft", s_, p) / det
                q = np.cross(s_, e1[None])
                w = np.einsum("fk,ftk->ft", d, q) / det
                t = np.einsum("tk,ftk->ft", e2, q) / det
            ok = (det != 0) & (u >= 0) & (w >= 0) & (u + w <= 1) & (t > 1e-6)
            best = np.minimum(best, np.where(ok, t, np.inf).min(axis=1))
        elif s.kind == "sphere":
            f = o - s.center
            b = np.einsum("nk,nk->n", f, d)
            c = np.einsum("nk,nk->n", f, f) - s.radius ** 2
            disc = b * b - c
            root = np.sqrt(np.maximum(disc, 0))
            t0, t1 = -b - root, -b + root
            t = np.where(t0 > 1e-6, t0, t1)
            best = np.minimum(best, np.where((disc >= 0) & (t > 1e-6), t, np.inf))
        elif s.kind == "disk":
            inv = np.linalg.inv(s.to_world.matrix)
            lo = o @ inv[:3, :3].T + inv[:3, 3]
            ld = d @ inv[:3, :3].T
            with np.errstate(divide="ignore", invalid="ignore"):
                t = -lo[:, 2] / ld[:, 2]
            x, y = lo[:, 0] + t * ld[:, 0], lo[:, 1] + t * ld[:, 1]
            best = np.minimum(best, np.where((t > 1e-6) & (x * x + y * y <= 1), t, np.inf))
        else:
            raise AssertionError(f"unexpected shape {s.kind}")
    # the ball of group g under PLACEMENTS[1]: |A⁻¹ (x - c')| = r in group space
    m = PLACEMENTS[1].matrix
    inv = np.linalg.inv(m)
    lo = o @ inv[:3, :3].T + inv[:3, 3] - np.array([0.0, 0.9, 0.0])
    ld = d @ inv[:3, :3].T
    a = np.einsum("nk,nk->n", ld, ld)
    b = np.einsum("nk,nk->n", lo, ld)
    c = np.einsum("nk,nk->n", lo, lo) - 0.3 ** 2
    disc = b * b - a * c
    root = np.sqrt(np.maximum(disc, 0))
    t0, t1 = (-b - root) / a, (-b + root) / a
    t = np.where(t0 > 1e-6, t0, t1)
    return np.minimum(best, np.where((disc >= 0) & (t > 1e-6), t, np.inf))


@pytest.mark.slow
@pytest.mark.parametrize("width", [2, 4])
def test_hits_match_brute_force(tmp_path, width):
    ours = pbr.load_dict(instanced_scene(tmp_path), bvh_width=width)   # the scene's and the groups' trees
    flat = pbr.load_dict(flattened_scene(tmp_path))
    o, d = sphere_rays(N_RAYS, spread=2.2)
    t = np.array(ours.ray_intersect(jt_ray(o, d)).t, np.float64)
    ref = brute_force_t(flat, o, d)
    hit, ref_hit = np.isfinite(t), np.isfinite(ref)
    assert ref_hit.sum() > N_RAYS // 4
    # a ray grazing an edge may go either way in float32
    assert np.mean(hit != ref_hit) < 2e-3, f"{np.sum(hit != ref_hit)} rays disagree on hit/miss"
    both = hit & ref_hit
    err = np.abs(t[both] - ref[both]) / np.maximum(ref[both], 1.0)
    assert np.mean(err > 1e-4) < 2e-3, f"t differs on {np.sum(err > 1e-4)} of {both.sum()} rays, max {err.max():.2e}"

    # any-hit: occluded before maxt exactly where the closest hit is nearer than maxt
    maxt = np.random.default_rng(5).uniform(2.0, 9.0, N_RAYS).astype(np.float32)
    occluded = np.array(ours.ray_test(Ray(jt.Array3f(*o.T), jt.Array3f(*d.T), jt.Float(maxt))))
    clear = np.abs(t - maxt) > 1e-4 * maxt
    assert np.array_equal(occluded[clear], (t < maxt)[clear])
    assert occluded.sum() > N_RAYS // 10 and (~occluded & hit).sum() > 10


def test_geometry_is_shared(tmp_path):
    """One accelerator per shapegroup, whatever the number of its instances; the scene's
    accelerator holds one primitive per instance."""
    ours = pbr.load_dict(instanced_scene(tmp_path))
    (instances,) = [g for g in ours.groups if g.name == "instances"]
    assert instances.size == len(PLACEMENTS) + 2
    assert len(instances.accels) == 3                      # g, other, empty
    mesh_index = next(s for s in ours.instanced if s.kind == "mesh").index
    group_g = next(sg for sg in (i.shapegroup for i in ours.shapes if i.kind == "instance")
                   if sg.id == "g")
    assert instances.accels[0] is group_g.accel()
    n_tri = sum(len(s.faces) for s in group_g.shapes if s.kind == "mesh")
    assert group_g.accel().groups[0].size == n_tri         # the group's triangles, once
    assert mesh_index >= len(ours.shapes)                  # instanced shapes after the scene's own
    assert len(ours.emitters) == 0


# --------------------------------------------------------------- against Mitsuba, value by value

CASES = {
    "obj": lambda shapes: {"mesh": shapes["mesh"]},
    "ply_flip": lambda shapes: {"ply": shapes["ply"]},
    "sphere": lambda shapes: {"ball": shapes["ball"]},
    "disk": lambda shapes: {"disk": shapes["disk"]},
    "all": lambda shapes: shapes,
}


@pytest.mark.slow
@pytest.mark.parametrize("accel", ["embree", "bvh"])
@pytest.mark.parametrize("name", list(CASES))
def test_interaction_matches_mitsuba(tmp_path, name, accel):
    """Each case with each accelerator: groups of meshes only are Embree's instances."""
    if accel == "embree" and not embree.available()[0]:
        pytest.skip(f"Embree unavailable: {embree.available()[1]}")
    group = CASES[name](group_shapes(tmp_path))
    scene = {"type": "scene", "g": {"type": "shapegroup", "id": "g", **group}}
    for k, m in enumerate(PLACEMENTS):
        scene[f"i{k}"] = {"type": "instance", "to_world": m, "group": {"type": "ref", "id": "g"}}
    ours = pbr.load_dict(scene, accel=accel)
    in_embree = any(n.geometry.kind == "instances" for n in ours.accel._native_groups)
    assert in_embree == (accel == "embree" and name in ("obj", "ply_flip")), in_embree
    theirs = mi.load_dict(for_mitsuba(scene))
    si, msi = intersect_both(ours, theirs, *sphere_rays(N_RAYS, spread=2.2))
    both = common_hits(si, msi, agree=0.998, least=N_RAYS // 40, what=name)
    if name in ("sphere", "all"):
        both = off_sphere_seams(both, np3(msi.uv))
    assert_interactions_match(si, msi, both, tol=3e-4, max_bad=2e-3, what=name,
                              fields=INTERACTION_FIELDS + [("wi", "wi")])
    assert np.mean(np.array(si.prim)[both] == np.array(msi.prim_index)[both]) > 0.999


def test_bsdf_is_the_group_shapes(tmp_path):
    scene = {"type": "scene",
             "red": {"type": "diffuse", "id": "red", "reflectance": {"type": "rgb", "value": [0.9, 0.1, 0.1]}},
             "g": {"type": "shapegroup", "id": "g",
                   "a": {"type": "sphere", "bsdf": {"type": "ref", "id": "red"}},
                   "b": {"type": "sphere", "center": [3, 0, 0]}},
             "i": {"type": "instance", "group": {"type": "ref", "id": "g"}}}
    ours = pbr.load_dict(scene)
    o = np.array([[0, 0, 5], [3, 0, 5]], np.float32)
    d = np.array([[0, 0, -1], [0, 0, -1]], np.float32)
    si = ours.ray_intersect(jt_ray(o, d))
    idx = np.array(ours.bsdf_index(si))
    assert ours.bsdfs[idx[0]] is ours.instanced[0].bsdf
    assert ours.bsdfs[idx[1]] is not ours.instanced[0].bsdf


# ------------------------------------------------------------------------------- bad input

HEADER = '<scene version="3.0.0">\n'


def load_xml(tmp_path, body: str):
    path = tmp_path / "scene.xml"
    path.write_text(HEADER + body + "</scene>\n")
    return pbr.load_file(path)


BAD = {
    "missing_group": ('<shape type="instance">\n  <ref id="nope"/>\n</shape>\n', "nope", "unknown id"),
    "nested_group": ('<shape type="shapegroup" id="g">\n  <shape type="shapegroup" id="h">\n'
                     '    <shape type="sphere"/>\n  </shape>\n</shape>\n', 'type="shapegroup"', "nested"),
    "instance_in_group": ('<shape type="shapegroup" id="g"><shape type="sphere"/></shape>\n'
                          '<shape type="shapegroup" id="h">\n  <shape type="instance"><ref id="g"/></shape>\n'
                          '</shape>\n', 'id="h"', "nested instancing"),
    "emitter_in_group": ('<shape type="shapegroup" id="g">\n  <shape type="sphere">\n'
                         '    <emitter type="area"><rgb name="radiance" value="1"/></emitter>\n  </shape>\n</shape>\n', 'id="g"', "emitter"),
    "sensor_in_group": ('<shape type="shapegroup" id="g">\n  <shape type="sphere">\n'
                        '    <sensor type="irradiancemeter"><film type="hdrfilm"><integer name="width" value="1"/>'
                        '<integer name="height" value="1"/><rfilter type="box"/></film></sensor>\n  </shape>\n</shape>\n', 'id="g"', "sensor"),
    "bsdf_in_group": ('<shape type="shapegroup" id="g">\n  <shape type="sphere"/>\n'
                      '  <bsdf type="diffuse"/>\n</shape>\n', 'id="g"', "only shapes"),
    "instance_of_sphere": ('<shape type="sphere" id="s"/>\n<shape type="instance">\n  <ref id="s"/>\n</shape>\n',
                           'type="instance"', "only a shapegroup"),
    "instance_without_group": ('<shape type="instance"/>\n', 'type="instance"', "shapegroup"),
    "instance_of_two": ('<shape type="shapegroup" id="g"><shape type="sphere"/></shape>\n'
                        '<shape type="instance">\n  <ref id="g"/>\n  <ref id="g" name="again"/>\n</shape>\n',
                        'type="instance"', "single shapegroup"),
    "instance_with_bsdf": ('<shape type="shapegroup" id="g"><shape type="sphere"/></shape>\n'
                           '<shape type="instance">\n  <ref id="g"/>\n  <bsdf type="diffuse"/>\n</shape>\n',
                           'type="instance"', "only a shapegroup"),
    "projective_to_world": ('<shape type="shapegroup" id="g"><shape type="sphere"/></shape>\n'
                            '<shape type="instance">\n  <ref id="g"/>\n'
                            '  <transform name="to_world"><matrix value="1 0 0 0  0 1 0 0  0 0 1 0  0 0 1 1"/>'
                            '</transform>\n</shape>\n', 'type="instance"', "affine", False),
    "instance_flip_normals": ('<shape type="shapegroup" id="g"><shape type="sphere"/></shape>\n'
                              '<shape type="instance">\n  <ref id="g"/>\n'
                              '  <boolean name="flip_normals" value="true"/>\n</shape>\n',
                              "flip_normals", "unknown parameter"),
}


@pytest.mark.parametrize("name", list(BAD))
def test_bad_input(tmp_path, name):
    body, element, words, *mitsuba_refuses = BAD[name]
    with pytest.raises(SceneError) as e:
        load_xml(tmp_path, body)
    msg = str(e.value)
    assert "scene.xml:" in msg and element in msg and words in msg.lower(), msg
    # Mitsuba refuses the same file, except a projective to_world, which it cuts to its affine part
    if mitsuba_refuses != [False]:
        with pytest.raises(Exception):
            mi.load_file(str(tmp_path / "scene.xml"))


def test_inline_group_and_ignored_to_world(tmp_path):
    """An inline shapegroup is accepted (Mitsuba 3.9.1 fails on it with "Couldn't find key");
    a shapegroup's to_world is read and ignored, as Mitsuba's."""
    inline = load_xml(tmp_path, '<shape type="instance"><shape type="shapegroup">'
                                '<shape type="sphere"/></shape></shape>\n')
    moved = load_xml(tmp_path, '<shape type="shapegroup" id="g"><transform name="to_world">'
                               '<translate x="5"/></transform><shape type="sphere"/></shape>\n'
                               '<shape type="instance"><ref id="g"/></shape>\n')
    o, d = np.array([[0, 0, 5]], np.float32), np.array([[0, 0, -1]], np.float32)
    for scene in (inline, moved):
        assert np.allclose(np.array(scene.ray_intersect(jt_ray(o, d)).t), 4.0)
    assert mi.load_file(str(tmp_path / "scene.xml")).bbox().min.x == -1.0
