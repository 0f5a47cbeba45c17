"""Shapegroups instanced in Embree (pbr.accel.embree_instances) against pbr's own BVH and
against the same triangles flattened into world space.

Instances of shapegroups of meshes go to Embree, one instance geometry each over one Embree
scene per shapegroup; instances of groups with other shapes stay in pbr's BVH. Both sides
trace in float32 (Embree takes the ray into the instance by its own float32 inverse of
to_world, pbr by the float64 inverse rounded to float32), so hits agree up to rounding: per
scene >= 99.9 % of rays must agree on hit or miss, and on the hits both find the same
instance, primitive and shape, with t to 1e-4 relative and u, v to 1e-4 (AGREE, REL, BARY).
The barycentrics' float32 error grows as the triangles shrink against the ray's length (both
sides are ~1e-4 off the float64 hit on triangles 0.02 wide seen from 6 away): the instances
here are scaled by 0.5 or more, their triangles 0.05 wide or more.
"""
import gc

import drjit as dr
import numpy as np
import pytest

import pbr
from mitsuba_compare import jt_ray, sphere_rays
from pbr import jit as jt
from pbr.accel import Accel, embree, embree_abi
from pbr.accel import _GroupTree
from pbr.core.transform import Transform
from pbr.io import generate, write_ply
from pbr.ray import Ray
from pbr.shapes.base import NativeGeometry

pytestmark = pytest.mark.skipif(not embree.available()[0],
                                reason=f"Embree unavailable: {embree.available()[1]}")

AGREE = 0.999
REL = 1e-4
BARY = 1e-4
AXIS = np.array([1.0, 2.0, 0.5]) / np.linalg.norm([1.0, 2.0, 0.5])

#: Instance placements: rotation, rotation with non-uniform scale, mirror (det < 0), shear.
PLACEMENTS = [
    Transform.translate([1.6, 0.2, -0.3]) @ Transform.rotate([0, 0, 1], 30) @ Transform.scale(0.8),
    Transform.translate([-1.5, 0.3, 0.2]) @ Transform.rotate(AXIS, 55) @ Transform.scale([1.2, 0.6, 0.9]),
    Transform.translate([0.1, -1.4, 0.5]) @ Transform.scale([-0.9, 0.9, 0.9]),
    Transform(np.array([[1.1, 0.35, 0, 0.2], [0, 0.7, 0, 1.4], [0, 0, 0.9, -0.4], [0, 0, 0, 1]])),
]


def mesh_file(tmp_path, name="ico.ply", subdivisions=2):
    mesh = generate.icosphere(subdivisions, radius=0.5)
    mesh.normals, mesh.uvs = None, None
    write_ply(tmp_path / name, mesh)
    return str(tmp_path / name)


#: A Bézier patch (tessellated: a second group of triangles) under group "m"'s meshes.
PATCH = " ".join(f"{x} {y} {-0.9 + 0.3 * (i % 3 == 1) * (j % 3 == 1)}"
                 for i, x in enumerate(np.linspace(-0.6, 0.6, 4)) for j, y in enumerate(np.linspace(-0.6, 0.6, 4)))


def scene_dict(tmp_path, with_spheres=False, extra=0):
    """Shapegroup "m" (two meshes, one moved by its own to_world, and a Bézier patch: two
    groups of triangles) placed by PLACEMENTS and by ``extra`` random similarities; a plain
    mesh and a plain sphere beside them; with_spheres: a group "s" of a sphere and a mesh,
    placed twice (it stays in pbr's BVH)."""
    ply = mesh_file(tmp_path)
    scene = {"type": "scene",
             "m": {"type": "shapegroup", "id": "m",
                   "a": {"type": "ply", "filename": ply},
                   "b": {"type": "ply", "filename": ply,
                         "to_world": Transform.translate([0.0, 0.0, 0.8]) @ Transform.scale([1.0, 0.6, 0.5])},
                   "p": {"type": "bezierpatch", "control_points": PATCH, "max_error": 0.04}},
             "plain": {"type": "ply", "filename": ply, "to_world": Transform.translate([0.0, 2.2, 0.0])},
             "ball": {"type": "sphere", "center": [0.0, 0.0, -2.0], "radius": 0.5}}
    for k, m in enumerate(PLACEMENTS):
        scene[f"i{k}"] = {"type": "instance", "to_world": m, "group": {"type": "ref", "id": "m"}}
    rng = np.random.default_rng(1)
    for k in range(extra):
        m = (Transform.translate(rng.uniform(-2, 2, 3))
             @ Transform.rotate(rng.normal(size=3), rng.uniform(0, 360)) @ Transform.scale(rng.uniform(0.5, 0.8)))
        scene[f"x{k}"] = {"type": "instance", "to_world": m, "group": {"type": "ref", "id": "m"}}
    if with_spheres:
        scene["s"] = {"type": "shapegroup", "id": "s", "c": {"type": "sphere", "radius": 0.3},
                      "d": {"type": "ply", "filename": ply, "to_world": Transform.translate([0.0, 0.0, 0.6])}}
        for k, t in enumerate(([2.0, -1.5, 1.0], [-2.0, 1.5, -1.0])):
            scene[f"s{k}"] = {"type": "instance", "to_world": Transform.translate(t),
                              "group": {"type": "ref", "id": "s"}}
    return scene


def instance_trees(accel):
    """pbr's trees over the instances group in an Accel."""
    return [t for t in accel._trees if isinstance(t, _GroupTree) and t.test.__self__.name == "instances"]


def assert_agree(a, b, what, least=500):
    """PreliminaryHits a (Embree) and b (pbr's BVH): hit or miss; instance, primitive in the
    group, t, u, v on the common hits."""
    va, vb = np.array(a.valid), np.array(b.valid)
    assert np.mean(va == vb) >= AGREE, f"{what}: {np.sum(va != vb)} rays disagree on hit or miss"
    both = va & vb
    assert both.sum() > least, f"{what}: only {both.sum()} hits"
    same = np.ones(both.sum(), bool)
    for f in ("prim", "sub"):                  # the instance, the primitive in its group
        same &= np.array(getattr(a, f))[both] == np.array(getattr(b, f))[both]
    ta, tb = np.array(a.t)[both], np.array(b.t)[both]
    same &= np.abs(ta - tb) <= REL * tb
    for f in ("u", "v"):
        same &= np.abs(np.array(getattr(a, f))[both] - np.array(getattr(b, f))[both]) <= BARY
    assert np.mean(same) >= AGREE, f"{what}: {np.sum(~same)} of {both.sum()} hits differ"
    return both


# ----------------------------------------------------------------------------- scenes

@pytest.mark.parametrize("with_spheres", [False, True])
def test_scene_hits_agree_with_bvh(tmp_path, with_spheres):
    """The closest hit, its surface interaction (shape, primitive, p, n) and shadow rays
    through instances: Embree against pbr's BVH. Instances of the meshes-only group are
    Embree's alone; those of the group with a sphere stay in pbr's BVH."""
    scene = scene_dict(tmp_path, with_spheres, extra=40)
    ours, ref = pbr.load_dict(scene, accel="embree"), pbr.load_dict(scene, accel="bvh")
    kinds = [n.geometry.kind for n in ours.accel._native_groups]
    assert "instances" in kinds
    trees = instance_trees(ours.accel)
    if with_spheres:                                   # the two instances of group "s"
        assert len(trees) == 1 and trees[0].size == 2
    else:
        assert not trees
    o, d = sphere_rays(20_000, spread=2.4)
    ray = jt_ray(o, d)
    both = assert_agree(ours.accel.intersect(ray), ref.accel.intersect(ray), "closest hit")
    si, sr = ours.ray_intersect(ray), ref.ray_intersect(ray)
    for f in ("shape", "prim"):
        assert np.mean(np.array(getattr(si, f))[both] == np.array(getattr(sr, f))[both]) >= AGREE, f
    for f in ("p", "n"):
        err = np.abs(np.array(getattr(si, f)) - np.array(getattr(sr, f))).T[both].max(axis=1)
        assert np.mean(err <= 1e-3) >= AGREE, f
    instanced = np.isin(np.array(si.shape)[both], [s.index for s in ours.instanced])
    assert instanced.mean() > 0.3                      # most hits are in instances

    maxt = np.random.default_rng(5).uniform(1.0, 9.0, len(o)).astype(np.float32)
    shadow = Ray(jt.Array3f(*o.T), jt.Array3f(*d.T), jt.Float(maxt))
    occ, occ_ref = np.array(ours.ray_test(shadow)), np.array(ref.ray_test(shadow))
    assert np.mean(occ == occ_ref) >= AGREE and 0.1 < occ.mean() < 0.9
    t = np.array(si.t)
    clear = np.abs(t - maxt) > REL * maxt               # the closest hit decides
    assert np.array_equal(occ[clear], (t < maxt)[clear])


def test_group_accelerator_is_shared(tmp_path):
    """One Embree scene per shapegroup: every instance of "m" refers to the same prototype,
    whose geometries are the group's groups of triangles (meshes, the patch), each with its
    first primitive in the group's accelerator."""
    ours = pbr.load_dict(scene_dict(tmp_path, extra=3), accel="embree")
    (native,) = [n for n in ours.accel._native_groups if n.geometry.kind == "instances"]
    (prototype,) = native.geometry.arrays[2]
    groups = native.group.accels[0].groups
    assert [g.name for g in groups] == ["triangles", "bezier patches"]
    assert [first for first, _ in prototype] == [0, groups[0].size]
    assert [len(tris.arrays[1]) for _, tris in prototype] == [g.size for g in groups]
    built = ours.accel._embree._instances
    assert built.prototypes == [[0, 1]] and built.placements[0].count == len(PLACEMENTS) + 3


# ------------------------------------------------------------------- the Embree scene alone

def _triangles(rng, n, center):
    c = center + rng.normal(size=(n, 1, 3)) * 0.4
    p = (c + rng.normal(size=(n, 3, 3)) * 0.15).reshape(-1, 3).astype(np.float32)
    return NativeGeometry("triangles", (p, np.arange(3 * n, dtype=np.uint32).reshape(-1, 3)))


def _moved(geometry, m):
    p, f = geometry.arrays
    world = p.astype(np.float64) @ m[:3, :3].T + m[:3, 3]
    return NativeGeometry("triangles", (world.astype(np.float32), f))


def test_ids_map_back_to_instance_and_primitive():
    """An Embree scene of a plain geometry, instances of two prototypes (one of two
    geometries) and of a third that Embree does not hold, another plain geometry, and a
    second set of instances: each hit gives the position in the list, the instance, and the
    primitive in its prototype (first + primID), as the same triangles flattened into one
    plain scene give them."""
    rng = np.random.default_rng(2)
    a1, a2, b = _triangles(rng, 300, 0.0), _triangles(rng, 200, 0.3), _triangles(rng, 250, -0.2)
    prototypes = (((0, a1), (300, a2)), None, ((0, b),))
    m = np.stack([p.matrix for p in PLACEMENTS] + [np.eye(4)])
    m[4, :3, 3] = [0.0, 0.0, 3.0]
    group_of = np.array([0, 2, 0, 2, 1])                     # instance 4: the unheld prototype
    m2 = np.stack([(Transform.translate([x, 0.0, -3.0]) @ Transform.scale(0.7)).matrix for x in (-1, 1)])
    prototypes2 = (((0, _triangles(rng, 150, 0.0)),),)
    before, after = _triangles(rng, 400, -2.5), _triangles(rng, 400, 2.5)
    sets = [(1, m, group_of, prototypes, np.arange(4)), (3, m2, np.zeros(2, int), prototypes2, None)]
    scene = embree.EmbreeScene([before, NativeGeometry("instances", sets[0][1:4], held=sets[0][4]), after,
                                NativeGeometry("instances", sets[1][1:4])])
    assert scene.sizes == [400, 5, 400, 2]

    # Per flattened geometry: (position, instance, first primitive); -1: a plain geometry's.
    flat, expect = [before, after], [(0, -1, -1), (2, -1, -1)]
    for position, mats, groups, protos, held in sets:
        for i in (range(len(mats)) if held is None else held):
            for first, g in protos[groups[i]]:
                flat.append(_moved(g, mats[i]))
                expect.append((position, i, first))
    reference = embree.EmbreeScene(flat)
    o, d = sphere_rays(20_000, radius=6.0, spread=3.0)
    O, D = jt.Array3f(*o.T), jt.Array3f(*d.T)
    h, r = scene.intersect(O, D, np.inf), reference.intersect(O, D, np.inf)
    h, r = [x.numpy() for x in h], [x.numpy() for x in r]
    assert np.mean(h[0] == r[0]) >= AGREE
    both = h[0] & r[0]
    position, instance, first = np.array(expect)[r[5][both]].T
    plain = instance < 0
    want_prim = np.where(plain, r[4][both], instance)
    want_sub = np.where(plain, 0, first + r[4][both])
    same = (h[5][both] == position) & (h[4][both] == want_prim) & (h[6][both] == want_sub)
    same &= np.abs(h[1][both] - r[1][both]) <= REL * r[1][both]
    same &= (np.abs(h[2][both] - r[2][both]) <= BARY) & (np.abs(h[3][both] - r[3][both]) <= BARY)
    assert both.sum() > 2000 and (~plain).sum() > 1000 and np.mean(same) >= AGREE
    # every held instance is hit (not instance 4 of the first set)
    assert set(zip(h[5][both][~plain], h[4][both][~plain])) == {(1, 0), (1, 1), (1, 2), (1, 3), (3, 0), (3, 1)}
    occ, occ_ref = scene.occluded(O, D, 4.0).numpy(), reference.occluded(O, D, 4.0).numpy()
    assert np.mean(occ == occ_ref) >= AGREE and occ.any()


def test_scene_count_returns_to_zero():
    """Scenes with instances (and their prototypes, which their instances hold) are released
    once dropped and their queued queries run."""
    rng = np.random.default_rng(3)
    proto = ((0, _triangles(rng, 10, 0.0)),)
    m = np.stack([p.matrix for p in PLACEMENTS])
    gc.collect()
    dr.sync_thread()
    before = embree.live_scenes()
    scenes = [embree.EmbreeScene([NativeGeometry("instances", (m, np.zeros(4, int), (proto,)))])
              for _ in range(10)]
    assert embree.live_scenes() == before + 10
    o, d = sphere_rays(100)
    hits = [s.intersect(jt.Array3f(*o.T), jt.Array3f(*d.T), np.inf).t for s in scenes]
    del scenes
    gc.collect()
    dr.sync_thread()
    assert embree.live_scenes() == before + 10          # the traced queries hold them
    dr.eval(hits)
    assert np.isfinite(hits[0].numpy()).any()
    del hits
    gc.collect()
    dr.sync_thread()
    assert embree.live_scenes() == before


# --------------------------------------------------------------------------- refusals

def test_probe_checks_instances(monkeypatch):
    """The probe passes for every packet width on this Embree; an unchecked version, or a
    transform read in another layout than pbr writes, is refused."""
    libs = embree._require()
    assert libs.instances_refused is None
    for w in embree_abi.WIDTHS:
        layout = embree_abi.probe_layout(libs.embree, libs.device, w)
        embree_abi.probe_instances(libs.embree, libs.device, w, layout)
    layout = embree_abi.probe_layout(libs.embree, libs.device, 8)
    monkeypatch.setattr(embree_abi, "FORMAT_FLOAT3X4_COLUMN_MAJOR", 0x9134)     # row-major
    with pytest.raises(OSError, match="instance hit is not laid out"):
        embree_abi.probe_instances(libs.embree, libs.device, 8, layout)
    monkeypatch.undo()
    monkeypatch.setattr(embree_abi, "INSTANCES_CHECKED", {(4, 3)})
    with pytest.raises(OSError, match=r"Embree 4\.4.*instances have not been checked \(checked: 4\.3\)"):
        embree_abi.probe_instances(libs.embree, libs.device, 8, layout)


def test_refused_instances_stay_in_the_bvh(tmp_path, monkeypatch, capfd):
    """Where the probe refused Embree's instances, they are traced by pbr's BVH (said in one
    line), with the same hits; the scene's other meshes stay in Embree."""
    import pbr.accel as accel_module
    monkeypatch.setattr(embree._require(), "instances_refused", "a test's reason")
    monkeypatch.setattr(accel_module, "_said", set())
    scene = scene_dict(tmp_path)
    ours = pbr.load_dict(scene, accel="embree")
    again = pbr.load_dict(scene, accel="embree")
    err = capfd.readouterr().err
    assert err.count("Embree's instances unavailable (a test's reason)") == 1, err
    assert [n.geometry.kind for n in ours.accel._native_groups] == ["triangles"]
    assert len(instance_trees(ours.accel)) == 1
    with pytest.raises(RuntimeError, match="a test's reason"):
        embree.EmbreeScene([NativeGeometry("instances", (np.eye(4)[None], [0], (None,)), held=[])])
    monkeypatch.undo()
    ref = pbr.load_dict(scene, accel="embree")
    assert not instance_trees(ref.accel)
    o, d = sphere_rays(5000, spread=2.4)
    assert_agree(again.accel.intersect(jt_ray(o, d)), ref.accel.intersect(jt_ray(o, d)), "refused", least=100)


def test_nested_instancing_is_refused_as_by_mitsuba(tmp_path):
    """Mitsuba 3.9.1 refuses a shapegroup inside a shapegroup and an instance inside one
    (shapegroup.cpp: "Nested ShapeGroup is not permitted", "Nested instancing is not
    permitted"), so Embree's instances need one level only: pbr refuses both too."""
    from pbr.errors import SceneError
    ply = mesh_file(tmp_path)
    inner = {"type": "shapegroup", "id": "h", "a": {"type": "ply", "filename": ply}}
    nested = {"type": "scene", "g": {"type": "shapegroup", "id": "g", "h": inner}}
    with pytest.raises(SceneError, match="nested ShapeGroup is not permitted"):
        pbr.load_dict(nested, accel="embree")
    placed = {"type": "scene", "h": inner,
              "g": {"type": "shapegroup", "id": "g",
                    "i": {"type": "instance", "group": {"type": "ref", "id": "h"}}}}
    with pytest.raises(SceneError, match="nested instancing is not permitted"):
        pbr.load_dict(placed, accel="embree")


def test_groups_accelerators_agree_directly():
    """An Accel of the instances group alone (no other geometry): Embree's and pbr's."""
    import pbr.shapes.instance as instance
    from pbr.shapes.mesh import MeshGroup
    rng = np.random.default_rng(4)
    g = _triangles(rng, 200, 0.0)
    inner = Accel([MeshGroup(*g.arrays)])
    m = np.stack([p.matrix for p in PLACEMENTS])
    group = instance.InstanceGroup(m, [inner], np.zeros(len(m), int))
    ours, ref = Accel([group], kind="embree"), Accel([group], kind="bvh")
    assert [n.geometry.kind for n in ours._native_groups] == ["instances"] and not ours._trees
    o, d = sphere_rays(20_000, spread=2.4)
    assert_agree(ours.intersect(jt_ray(o, d)), ref.intersect(jt_ray(o, d)), "instances alone")
