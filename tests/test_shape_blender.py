"""The blender shape against Mitsuba 3.9.1's, on Blender-layout arrays built here in numpy.

Both loaders read the same memory (the arrays' addresses), for every layout Mitsuba 3.9.1
tells apart; their meshes are compared vertex by vertex in Mitsuba's order (positions,
normals, uvs, colours within float32 round-off; faces exactly). Bad addresses and counts
must be refused with SceneError before anything is read; and a quad through the blender
shape renders as the same quad as a PLY file.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

import pbr
from pbr.color import from_srgb
from pbr.core.transform import Transform
from pbr.errors import SceneError
from pbr.io import MeshData, write_ply
from pbr.io.blender import MLOOP, MLOOPTRI, MLOOPUV, MPOLY, MVERT_2, MVERT_3

import mitsuba as mi  # noqa: E402  (after pbr)

mi.set_variant("llvm_ad_rgb")

#: Versions on each side of every layout test in Mitsuba 3.9.1's blender.cpp, and the
#: patch releases its comparisons send to the newer vertex (3.0.1) or uv (3.4.1) layout.
VERSIONS = ["2.93.4", "3.0.0", "3.0.1", "3.1.0", "3.3.2", "3.4.0", "3.4.1", "3.5.0", "3.6.0",
            "4.2.1"]


@dataclass
class Polygons:
    """A Blender mesh: vertices, polygons (lists of vertex indices) and per-loop layers."""
    positions: np.ndarray                 # (V, 3)
    normals: np.ndarray                   # (V, 3)
    polygons: list                        # P lists of vertex indices
    smooth: np.ndarray                    # (P,) bool
    material: np.ndarray                  # (P,) int
    uvs: np.ndarray | None = None         # (L, 2)
    colors: dict = field(default_factory=dict)   # name -> (L, 4) uint8

    def loop_triangles(self):
        """Fan triangulation: per triangle its 3 loops and its polygon."""
        tris, owner, start = [], [], 0
        for p, poly in enumerate(self.polygons):
            for i in range(1, len(poly) - 1):
                tris.append([start, start + i, start + i + 1])
                owner.append(p)
            start += len(poly)
        return np.array(tris, np.uint32).reshape(-1, 3), np.array(owner, np.int64)


def blender_layout(mesh: Polygons, version: str, mat_nr: int = 0):
    """The shape's parameters for ``mesh`` as Blender ``version`` lays it out, and the arrays
    (which must outlive every load)."""
    v = tuple(int(x) for x in version.split("."))
    tris, owner = mesh.loop_triangles()
    loop_vertex = np.concatenate([np.asarray(p) for p in mesh.polygons])
    n_polys = len(mesh.polygons)
    arrays = {}
    if v >= (3, 6, 0):
        arrays["loops"] = loop_vertex.astype(np.int32)
        arrays["loop_tris"] = tris.astype(np.uint32)
        arrays["polys"] = owner.astype(np.int32)
        arrays["sharp_face"] = ~mesh.smooth
    else:
        arrays["loops"] = np.zeros(len(loop_vertex), MLOOP)
        arrays["loops"]["v"] = loop_vertex
        arrays["loops"]["e"] = 12345
        arrays["loop_tris"] = np.zeros(len(tris), MLOOPTRI)
        arrays["loop_tris"]["tri"], arrays["loop_tris"]["poly"] = tris, owner
        mpoly = np.zeros(n_polys, MPOLY)
        sizes = np.array([len(p) for p in mesh.polygons])
        mpoly["loopstart"], mpoly["totloop"] = np.cumsum(sizes) - sizes, sizes
        mpoly["mat_nr"] = mesh.material if v < (3, 4, 0) else 99       # unread from 3.4 on
        mpoly["flag"] = np.where(mesh.smooth, 1, 0) | 0x40             # other bits: ignored
        arrays["polys"] = mpoly
    if v >= (3, 4, 0):
        arrays["mat_indices"] = mesh.material.astype(np.int32)
    if v <= (3, 0, 0):
        verts = np.zeros(len(mesh.positions), MVERT_2)
        verts["co"], verts["no"] = mesh.positions, np.round(mesh.normals * 32767)
    elif (3, 1, 0) <= v <= (3, 4, 0):
        verts = np.zeros(len(mesh.positions), MVERT_3)
        verts["co"] = mesh.positions
    else:
        verts = np.ascontiguousarray(mesh.positions, np.float32)
    arrays["verts"] = verts
    if v > (3, 0, 0):
        arrays["normals"] = np.ascontiguousarray(mesh.normals, np.float32)
    if mesh.uvs is not None:
        if v <= (3, 4, 0):
            arrays["uvs"] = np.zeros(len(mesh.uvs), MLOOPUV)
            arrays["uvs"]["uv"], arrays["uvs"]["flag"] = mesh.uvs, 7
        else:
            arrays["uvs"] = np.ascontiguousarray(mesh.uvs, np.float32)
    for name, rgba in mesh.colors.items():
        arrays[f"vertex_{name}"] = np.ascontiguousarray(rgba, np.uint8)
    params = {"type": "blender", "name": "Suzanne", "version": version, "mat_nr": mat_nr,
              "vert_count": len(mesh.positions), "loop_tri_count": len(tris)}
    params.update({key: a.ctypes.data for key, a in arrays.items()})
    return params, arrays


def random_mesh(seed: int, n: int = 6, flat_fraction: float = 0.3, materials: int = 2) -> Polygons:
    """An n × n grid of quads and triangles on a bumpy sheet, with uv islands that share one
    coordinate along their seams (Mitsuba's weld keeps extra vertices there), smooth and flat
    polygons, and two colour layers."""
    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij"), -1).reshape(-1, 2)
    positions = np.column_stack([g, rng.uniform(-0.3, 0.3, len(g))]).astype(np.float32)
    normals = np.column_stack([rng.normal(0, 0.3, (len(g), 2)), np.ones(len(g))])
    normals = (normals / np.linalg.norm(normals, axis=1, keepdims=True)).astype(np.float32)
    polygons = []
    for i in range(n):
        for j in range(n):
            a, b = i * (n + 1) + j, (i + 1) * (n + 1) + j
            c, d = b + 1, a + 1
            polygons += [[a, b, c], [a, c, d]] if rng.random() < 0.3 else [[a, b, c, d]]
    loop_vertex = np.concatenate(polygons)
    island = rng.integers(0, 3, len(polygons))
    uv_of_vertex = positions[:, :2] / n
    uvs = np.concatenate([uv_of_vertex[p] + [0.25 * island[k], 0.0] for k, p in enumerate(polygons)])
    colors = {"Col": rng.integers(0, 256, (len(loop_vertex), 4)),
              "Attribute": rng.integers(0, 256, (len(loop_vertex), 4))}
    return Polygons(positions, normals, polygons, rng.random(len(polygons)) >= flat_fraction,
                    rng.integers(0, materials, len(polygons)), uvs.astype(np.float32), colors)


def mitsuba_mesh(params, to_world=None):
    """Mitsuba's mesh as (positions, faces, normals or None, uvs or None, attributes)."""
    d = dict(params)
    if to_world is not None:
        d["to_world"] = mi.ScalarTransform4f(to_world.matrix.tolist())
    shape = mi.load_dict(d)
    p = mi.traverse(shape)
    faces = np.array(p["faces"]).reshape(-1, 3)
    positions = np.array(p["vertex_positions"]).reshape(-1, 3)
    normals = np.array(p["vertex_normals"]).reshape(-1, 3) if shape.has_vertex_normals() else None
    uvs = np.array(p["vertex_texcoords"]).reshape(-1, 2) if shape.has_vertex_texcoords() else None
    attributes = {k: np.array(p[k]).reshape(-1, 3) for k in p.keys() if k.startswith("vertex_")
                  and k not in ("vertex_positions", "vertex_normals", "vertex_texcoords")}
    return positions, faces, normals, uvs, attributes


def pbr_mesh(params, to_world=None):
    d = dict(params)
    if to_world is not None:
        d["to_world"] = to_world
    return pbr.load_dict(d)


def assert_same_mesh(ours, theirs, what):
    positions, faces, normals, uvs, attributes = theirs
    assert ours.faces.tolist() == faces.tolist(), f"{what}: faces differ"
    np.testing.assert_allclose(ours.positions, positions, rtol=0, atol=2e-6, err_msg=what)
    assert (ours.normals is None) == (normals is None), f"{what}: vertex normals or not"
    if normals is not None:
        np.testing.assert_allclose(ours.normals, normals, rtol=0, atol=2e-6, err_msg=what)
    assert (ours.uvs is None) == (uvs is None), f"{what}: texture coordinates or not"
    if uvs is not None:
        np.testing.assert_array_equal(ours.uvs, uvs, err_msg=what)
    assert sorted(ours.attributes) == sorted(attributes), what
    for name, value in attributes.items():
        np.testing.assert_allclose(ours.attributes[name], value, rtol=0, atol=1e-6, err_msg=f"{what} {name}")


@pytest.mark.parametrize("version", VERSIONS)
def test_every_layout_reads_as_mitsuba(version):
    mesh = random_mesh(seed=1)
    for mat_nr in (0, 1, 7):
        params, arrays = blender_layout(mesh, version, mat_nr)
        theirs = mitsuba_mesh(params)
        assert_same_mesh(pbr_mesh(params), theirs, f"Blender {version}, mat_nr {mat_nr}")
        if mat_nr < 2:
            assert len(theirs[1]) > 0
        del arrays


@pytest.mark.parametrize("version", ["3.2.0", "4.2.1"])
def test_transformed_mixed_and_flat_meshes_read_as_mitsuba(version):
    """A non-uniform to_world (Mitsuba transforms flat faces' normals as vectors, smooth
    ones as normals); an all-flat mesh (no vertex normals); an all-smooth one."""
    to_world = (Transform.translate([1, -2, 0.5]) @ Transform.rotate([1, 2, 3], 40)
                @ Transform.scale([2, 0.5, 1.5]))
    for fraction in (0.5, 1.0, 0.0):
        mesh = random_mesh(seed=2, flat_fraction=fraction, materials=1)
        params, arrays = blender_layout(mesh, version)
        ours, theirs = pbr_mesh(params, to_world), mitsuba_mesh(params, to_world)
        assert_same_mesh(ours, theirs, f"Blender {version}, {fraction:.0%} flat")
        assert (ours.normals is None) == (fraction == 1.0)


@pytest.mark.parametrize("uv_a, uv_b", [((0.5, 0.2), (0.7, 0.2)), ((0.0, 0.3), (-0.0, 0.7))])
def test_weld_keeps_mitsubas_extra_vertices_at_seams(uv_a, uv_b):
    """A vertex whose corners alternate between two uvs that agree in one component (as
    floats: 0 = -0): Mitsuba's chain drops the second entry each time and makes a new
    vertex, so 4 triangles around the vertex give it 3 copies (not 2). pbr's count and
    order are Mitsuba's."""
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], np.float32)
    normals = np.tile(np.float32([0, 0, 1]), (5, 1))
    polygons = [[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]]
    uv_of_corner0 = [uv_a, uv_b, uv_a, uv_b]
    uvs = np.array([uv_of_corner0[k] if i == 0 else [0.1 * k, 0.3 * i]
                    for k in range(4) for i in range(3)], np.float32)
    mesh = Polygons(positions, normals, polygons, np.ones(4, bool), np.zeros(4, int), uvs)
    params, arrays = blender_layout(mesh, "4.2.1")
    ours, theirs = pbr_mesh(params), mitsuba_mesh(params)
    assert_same_mesh(ours, theirs, "seam")
    centre = np.flatnonzero(np.all(ours.positions == 0, axis=1))
    assert len(centre) == 3


def test_degenerate_flat_triangles_are_dropped_as_by_mitsuba():
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0]], np.float32)
    normals = np.tile(np.float32([0, 0, 1]), (4, 1))
    polygons = [[0, 1, 2], [0, 1, 3], [1, 3, 2]]          # the second is degenerate
    mesh = Polygons(positions, normals, polygons, np.array([True, False, False]), np.zeros(3, int))
    params, arrays = blender_layout(mesh, "3.6.0")
    ours, theirs = pbr_mesh(params), mitsuba_mesh(params)
    assert_same_mesh(ours, theirs, "degenerate")
    assert len(ours.faces) == 2 and ours.uvs is None


def test_the_shape_copies_what_it_reads():
    mesh = random_mesh(seed=3)
    params, arrays = blender_layout(mesh, "4.2.1")
    ours = pbr_mesh(params)
    before = ours.positions.copy(), ours.faces.copy(), ours.normals.copy(), ours.uvs.copy()
    for a in arrays.values():
        a.view(np.uint8)[...] = 0xFF
    after = ours.positions, ours.faces, ours.normals, ours.uvs
    for b, a in zip(before, after):
        np.testing.assert_array_equal(a, b)


def _quad():
    positions = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    normals = np.tile(np.float32([0, 0, 1]), (4, 1))
    uvs = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float32)
    return Polygons(positions, normals, [[0, 1, 2, 3]], np.ones(1, bool), np.zeros(1, int), uvs)


BAD_INPUT = [
    ({"verts": 0}, r"'verts' must be the address of 4 12-byte elements, got 0"),
    ({"loops": -8}, r"'loops' must be the address of 4 int32, got -8"),
    ({"loop_tris": 16}, r"'loop_tris' = 0x10: 24 bytes there are not readable memory"),
    ({"polys": 0}, r"'polys' must be the address of 2 int32, got 0"),
    ({"uvs": 0}, r"'uvs' must be the address"),
    ({"vertex_Col": 0}, r"'vertex_Col' must be the address"),
    ({"sharp_face": 8}, r"'sharp_face' = 0x8: 1 bytes there are not readable memory"),
    ({"vert_count": -1}, r"'vert_count' must be >= 0, got -1"),
    ({"vert_count": 3}, r"reference to invalid vertex 3 \(vert_count = 3\)"),
    ({"loop_tri_count": 2 ** 31}, r"'loop_tri_count' must be <= 2147483647"),
    ({"version": "4.2"}, r"'version' must be three period-separated numbers, got '4.2'"),
    ({"mat_nr": None}, r"missing required parameter 'mat_nr'"),
    ({"verts": 1.5}, r"'verts' has the wrong type"),
]


@pytest.mark.parametrize("change, message", BAD_INPUT)
def test_bad_input_is_refused_before_it_is_read(change, message):
    mesh = _quad()
    mesh.colors = {"Col": np.zeros((4, 4), np.uint8)}
    params, arrays = blender_layout(mesh, "4.2.1")
    params.update(change)
    params = {k: v for k, v in params.items() if v is not None}
    with pytest.raises(SceneError, match=message):
        pbr_mesh(params)


def test_smooth_faces_without_normals_and_zero_normals_are_refused():
    mesh = _quad()
    params, arrays = blender_layout(mesh, "4.2.1")
    with pytest.raises(SceneError, match=r"Blender mesh 'Suzanne': smooth-shaded faces need 'normals'"):
        pbr_mesh({**params, "normals": 0})
    arrays["normals"][2] = 0
    with pytest.raises(SceneError, match=r"invalid normals! \(vertex 2 has a zero normal\)"):
        pbr_mesh(params)
    mitsuba_error = "invalid normals"
    with pytest.raises(RuntimeError, match=mitsuba_error):
        mi.load_dict(params)


def test_negative_polygon_index_is_refused():
    params, arrays = blender_layout(_quad(), "3.6.0")
    arrays["polys"][1] = -3
    with pytest.raises(SceneError, match=r"'polys' gives triangle 1 the polygon -3"):
        pbr_mesh(params)


def _render(shape, reflectance=None):
    scene = pbr.load_dict({
        "type": "scene", "integrator": {"type": "path", "max_depth": 3},
        "sensor": {"type": "perspective", "fov": 50,
                   "to_world": Transform.lookat([0.5, -1.5, 3], [0, 0, 0], [0, 1, 0]),
                   "film": {"type": "hdrfilm", "width": 24, "height": 24},
                   "sampler": {"type": "independent", "sample_count": 4}},
        "light": {"type": "point", "position": [1, 1, 2], "intensity": {"type": "rgb", "value": 8}},
        "quad": {**shape, "to_world": Transform.rotate([1, 0, 0], 20),
                 "bsdf": {"type": "diffuse", "reflectance": reflectance or {"type": "checkerboard"}}}})
    return np.asarray(pbr.render(scene, spp=4, progress=False))


def test_quad_renders_as_the_same_quad_from_a_ply_file(tmp_path):
    """The PLY holds the quad as written here: Blender's fan triangles and (u, 1 - v)."""
    mesh = _quad()
    params, arrays = blender_layout(mesh, "4.2.1")
    path = tmp_path / "quad.ply"
    uvs = np.column_stack([mesh.uvs[:, 0], 1 - mesh.uvs[:, 1]]).astype(np.float32)
    write_ply(path, MeshData(mesh.positions, np.array([[0, 1, 2], [0, 2, 3]], np.uint32),
                             mesh.normals, uvs, "quad"))
    ours = _render(params)
    assert ours.max() > 0.05 and np.ptp(ours) > 0.05            # the checkerboard in light
    np.testing.assert_array_equal(ours, _render({"type": "ply", "filename": str(path)}))


def test_colour_layer_renders_as_the_same_vertex_attribute_from_a_ply_file(tmp_path):
    """A loop colour layer is the vertex attribute vertex_Col, sRGB-decoded, as a texture
    reads it."""
    mesh = _quad()
    mesh.colors = {"Col": np.array([[255, 0, 0, 255], [0, 255, 0, 255], [0, 0, 255, 255],
                                    [128, 128, 128, 255]], np.uint8)}
    params, arrays = blender_layout(mesh, "4.2.1")
    path = tmp_path / "quad.ply"
    linear = from_srgb(mesh.colors["Col"][:, :3] / 255.0).astype(np.float32)
    write_ply(path, MeshData(mesh.positions, np.array([[0, 1, 2], [0, 2, 3]], np.uint32),
                             mesh.normals, None, "quad", {"vertex_Col": linear}))
    texture = {"type": "mesh_attribute", "name": "vertex_Col"}
    ours = _render({k: v for k, v in params.items() if k != "uvs"}, texture)
    assert ours[..., 0].max() > 0.05 and ours[..., 2].max() > 0.05
    np.testing.assert_array_equal(ours, _render({"type": "ply", "filename": str(path)}, texture))


def test_a_material_without_triangles_is_an_empty_mesh_that_renders_as_nothing():
    """Mitsuba loads it as a mesh with no faces (the add-on skips such parts by their face
    count; Mitsuba's LLVM variant cannot render a scene holding one); pbr renders it as
    absent."""
    params, arrays = blender_layout(_quad(), "4.2.1", mat_nr=3)
    assert len(mitsuba_mesh(params)[1]) == 0
    empty = pbr_mesh(params)
    assert empty.faces.shape == (0, 3) and empty.normals is None and empty.uvs is None

    def render(shapes):
        scene = pbr.load_dict({
            "type": "scene", "sky": {"type": "constant"}, **shapes,
            "sensor": {"type": "perspective", "to_world": Transform.lookat([0, 0, 5], [0, 0, 0], [0, 1, 0]),
                       "film": {"type": "hdrfilm", "width": 8, "height": 8}}})
        return np.asarray(pbr.render(scene, spp=2, progress=False))
    np.testing.assert_array_equal(render({"quad": params}), render({}))
    ball = {"type": "sphere", "radius": 0.5}
    np.testing.assert_array_equal(render({"quad": params, "ball": ball}), render({"ball": ball}))


def test_smooth_corner_takes_the_flat_vertex_of_polygon_0_as_mitsuba_does():
    """Mitsuba's key of a smooth corner holds polygon 0, and an entry of a flat corner
    compares polygons: a smooth corner meeting polygon 0's flat vertex with the same uv
    reuses it, face normal and all. pbr's mesh is Mitsuba's."""
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.5]], np.float32)
    normals = np.array([[0.6, 0.1, 0.8], [0, 0, 1], [0, 0, 1], [0, 0, 1]], np.float32)
    polygons = [[0, 1, 2], [0, 3, 2], [1, 3, 0]]
    uvs = np.tile(np.float32([0.25, 0.5]), (9, 1))
    mesh = Polygons(positions, normals, polygons, np.array([False, True, True]), np.zeros(3, int), uvs)
    params, arrays = blender_layout(mesh, "4.2.1")
    ours, theirs = pbr_mesh(params), mitsuba_mesh(params)
    assert_same_mesh(ours, theirs, "polygon 0")
    at_origin = np.flatnonzero(np.all(ours.positions == 0, axis=1))
    assert len(at_origin) == 1 and ours.normals[at_origin[0]].tolist() == [0, 0, 1]


def test_absent_optional_arrays_and_ignored_parameters_as_mitsuba():
    """The add-on passes mat_indices = 0 where Blender has no material_index attribute, and
    no sharp_face where no face is flat; face_normals is read and ignored by Mitsuba's
    blender shape; flip_normals is any shape's."""
    mesh = random_mesh(seed=4, flat_fraction=0.0)
    params, arrays = blender_layout(mesh, "4.2.1", mat_nr=1)
    del params["sharp_face"]
    params["mat_indices"] = 0
    ours = pbr_mesh({**params, "face_normals": True, "flip_normals": True})
    theirs = mitsuba_mesh({**params, "face_normals": True, "flip_normals": True})
    assert_same_mesh(ours, theirs, "optional arrays")
    assert len(ours.faces) == len(mesh.loop_triangles()[0]) and ours.flip_normals


def test_polygon_through_a_vertex_twice_in_a_flat_mesh():
    """A (non-manifold) polygon visiting vertex 0 twice, with uvs sharing v: Mitsuba's flat
    keys agree in their polygon, '!=' stops at the first entry and the chain loses the
    second, so vertex 0 gets 3 copies; pbr's mesh is Mitsuba's."""
    positions = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    normals = np.tile(np.float32([0, 0, 1]), (4, 1))
    uvs = np.array([[0.1, 0.5], [0.2, 0.1], [0.3, 0.3], [0.4, 0.5], [0.5, 0.9]], np.float32)
    mesh = Polygons(positions, normals, [[0, 1, 2, 0, 3]], np.zeros(1, bool), np.zeros(1, int), uvs)
    params, arrays = blender_layout(mesh, "3.6.0")
    ours, theirs = pbr_mesh(params), mitsuba_mesh(params)
    assert_same_mesh(ours, theirs, "polygon through a vertex twice")
    assert ours.normals is None and np.all(ours.positions == 0, axis=1).sum() == 3
