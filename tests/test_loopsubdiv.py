"""The loopsubdiv shape (pbr.io.loop): face counts, convergence to the limit surface, the limit
masks against deep subdivision, boundary creases, limit normals, both accelerators, the
rasterizer, and bad input."""
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.errors import SceneError
from pbr.io import MeshData, write_obj, write_ply
from pbr.io.loop import limit_normals, limit_positions, loop_subdivide, subdivide_once
from pbr.ray import Ray
from tessellated_shapes import (assert_matches_mitsuba_on_its_mesh, assert_rasterizes_as_traced,
                                assert_reference_meshes_are_tessellations)

#: the plugin, and its reference scene (pbr_scene.xml: pbr's; scene.xml: the same as meshes)
KIND = "loopsubdiv"
SCENE = "shape_loopsubdiv"

TET_P = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], np.float64)
TET_F = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])          # outward
#: an open, non-planar pyramid: apex over a rhombus (valence-4 apex, boundary vertices of valence 3)
PYR_P = np.array([[0, 0, 1], [1, 0, 0], [0, 1.5, 0], [-1, 0, 0], [0, -1.5, 0]], np.float64)
PYR_F = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]])


def inline(p, f, levels, **extra):
    return {"type": "loopsubdiv", "levels": levels, "P": " ".join(map(repr, map(float, p.reshape(-1)))),
            "indices": " ".join(map(str, f.reshape(-1))), **extra}


def load(shape, accel="bvh"):
    return pbr.load_dict({"type": "scene", "s": shape}, accel=accel)


@pytest.mark.parametrize("p, f", [(TET_P, TET_F), (PYR_P, PYR_F)])
def test_face_counts_are_4_to_the_k(p, f):
    for k in range(5):
        mesh = loop_subdivide(p, f, k, "test")
        assert len(mesh.faces) == 4 ** k * len(f)
        # Euler: closed V - E + F = 2 (E = 3F/2); the open pyramid is a disk, 1
        edges = {tuple(sorted(e)) for tri in mesh.faces for e in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0]))}
        assert len(mesh.positions) - len(edges) + len(mesh.faces) == (2 if p is TET_P else 1)
    shape = load(inline(p, f, 3)).shapes[0]
    assert len(shape.faces) == 64 * len(f)


def test_tetrahedron_converges_geometrically():
    """Control points: from level 1 on, each level moves the old vertices by a quarter as much
    as the one before (the largest move is a valence-3 corner's, whose subdominant eigenvalue
    is 3/8 + cos(2π/3)/4 = 1/4; ≤ 1/2 at valence 6); the new
    edge points' limit positions approach the previous level's limit mesh likewise."""
    p, f = TET_P, TET_F
    moves, bulges = [], []
    for _ in range(6):
        q, g = subdivide_once(p, f, "tet")
        moves.append(np.linalg.norm(q[:len(p)] - p, axis=1).max())
        lim_p, lim_q = limit_positions(p, f, "tet"), limit_positions(q, g, "tet")
        edges = np.unique(np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1), axis=0)
        # odd vertex of edge e is number len(p) + e (edges in sorted order)
        mid = 0.5 * (lim_p[edges[:, 0]] + lim_p[edges[:, 1]])
        bulges.append(np.linalg.norm(lim_q[len(p):] - mid, axis=1).max())
        # even vertices keep their limit point: the limit mask is the left eigenvector
        np.testing.assert_allclose(lim_q[:len(p)], lim_p, atol=1e-12)
        p, f = q, g
    ratios = np.array(moves[1:]) / np.array(moves[:-1])
    assert np.all(ratios < 0.55), ratios
    np.testing.assert_allclose(ratios[1:], 0.25, rtol=1e-6)
    b = np.array(bulges[1:]) / np.array(bulges[:-1])
    assert np.all(b[1:] < 0.31) and 0.24 < b[-1] < 0.27, b     # → 1/4: O(h²) of a smooth surface


@pytest.mark.parametrize("p, f", [(TET_P, TET_F), (PYR_P, PYR_F)])
def test_limit_mask_agrees_with_deep_subdivision(p, f):
    """The limit positions of the control vertices (interior and boundary masks) are where 8
    further levels of plain subdivision take them, within what those levels still move."""
    lim = limit_positions(p, f, "test")
    q, g = p, f
    for _ in range(8):
        q, g = subdivide_once(q, g, "test")
    np.testing.assert_allclose(q[:len(p)], lim, atol=2e-4)
    assert np.abs(q[:len(p)] - p).max() > 0.1          # the limit is not the control point


def test_boundary_is_a_crease_on_the_boundary_curve():
    """Boundary vertices depend on boundary vertices only: the pyramid's boundary stays in z = 0
    at every level (its apex pulls the interior up), boundary edges join boundary vertices, and
    the limit boundary is the cubic B-spline of the rhombus: its points at the even vertices
    are (b₋₁ + 4 b + b₊₁)/6 and the mid-edge ones (b + b₊₁)/2 · 23/24 + (b₋₁ + b₊₂)/48."""
    mesh = loop_subdivide(PYR_P, PYR_F, 3, "pyramid")
    f = mesh.faces
    edges, count = np.unique(np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1),
                             axis=0, return_counts=True)
    boundary = np.unique(edges[count == 1])
    assert len(edges[count == 1]) == 4 * 8                     # 4 edges, each split 3 times
    np.testing.assert_allclose(mesh.positions[boundary, 2], 0.0, atol=1e-15)
    interior = np.setdiff1d(np.arange(len(mesh.positions)), boundary)
    assert mesh.positions[interior, 2].min() > 0
    b = PYR_P[1:]
    corners = (np.roll(b, 1, 0) + 4 * b + np.roll(b, -1, 0)) / 6
    np.testing.assert_allclose(mesh.positions[1:5], corners, atol=1e-12)
    # the B-spline's point at the middle of segment (b, b₊₁): (b₋₁ + 23 b + 23 b₊₁ + b₊₂)/48
    mid = (np.roll(b, 1, 0) + 23 * b + 23 * np.roll(b, -1, 0) + np.roll(b, -2, 0)) / 48
    d = np.linalg.norm(mesh.positions[boundary][:, None] - mid[None], axis=2).min(axis=0)
    np.testing.assert_allclose(d, 0.0, atol=1e-12)
    # boundary normals are perpendicular to the boundary tangent
    n = mesh.normals[1:5]
    tangent = np.roll(b, -1, 0) - np.roll(b, 1, 0)
    np.testing.assert_allclose(np.sum(n * tangent, axis=1), 0.0, atol=1e-12)


@pytest.mark.parametrize("p, f", [(TET_P, TET_F), (PYR_P, PYR_F)])
def test_limit_normals_are_the_surface_normals(p, f):
    """At level 4 the limit normals are unit, point out (the tetrahedron) or up (the pyramid),
    and are within a few degrees of the normals of the level-7 surface around each point."""
    coarse = loop_subdivide(p, f, 4, "test")
    np.testing.assert_allclose(np.linalg.norm(coarse.normals, axis=1), 1.0, rtol=1e-12)
    fine = loop_subdivide(p, f, 7, "test")
    # even vertices keep their index and their limit point through further levels
    np.testing.assert_allclose(fine.positions[:len(coarse.positions)], coarse.positions, atol=1e-12)
    # the same limit normal at both levels (|Δn| = the angle, in radians)
    assert np.linalg.norm(fine.normals[:len(coarse.normals)] - coarse.normals, axis=1).max() < 1e-8
    from pbr.io import angle_weighted_normals
    around = angle_weighted_normals(fine.positions, fine.faces.astype(np.uint32))[:len(coarse.positions)]
    assert np.degrees(np.arccos(np.clip(np.sum(around * coarse.normals, axis=1), -1, 1))).max() < 3
    centre = p.mean(axis=0)
    outward = coarse.normals[:, 2] if p is PYR_P else np.sum((coarse.positions - centre) * coarse.normals, axis=1)
    assert outward.min() > 0


def test_rays_hit_the_limit_mesh():
    """Rays towards the centre of the subdivided tetrahedron hit it once, on the triangle and
    at the barycentrics reported, with the interpolated limit normals; Embree and pbr's BVH
    find the same t."""
    from pbr.accel import embree
    rng = np.random.default_rng(3)
    n = 5000
    w = rng.normal(size=(n, 3))
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    o, d = (4 * w).astype(np.float32), (-w).astype(np.float32)
    ts = []
    for accel in ("bvh", "embree") if embree.available()[0] else ("bvh",):
        scene = load(inline(TET_P, TET_F, 3), accel)
        shape = scene.shapes[0]
        si = scene.ray_intersect(Ray(jt.Array3f(*o.T), jt.Array3f(*d.T), jt.Float(np.full(n, np.inf, np.float32))))
        t = np.array(si.t, np.float64)
        assert np.isfinite(t).all()
        v = shape.positions[shape.faces[np.array(si.prim)]].astype(np.float64)     # (n, 3, 3)
        b1, b2 = np.array(si.bary)
        on = (1 - b1 - b2)[:, None] * v[:, 0] + b1[:, None] * v[:, 1] + b2[:, None] * v[:, 2]
        np.testing.assert_allclose(np.array(si.p).T, on, atol=2e-6)
        np.testing.assert_allclose(o + t[:, None] * d, on, atol=2e-6)
        sh_n = np.array(si.sh_frame.n).T
        assert np.sum(sh_n * w, axis=1).min() > 0.5
        ts.append(t)
    np.testing.assert_allclose(ts[-1], ts[0], rtol=1e-6)


def test_file_input_and_welding(tmp_path):
    """An OBJ with split vertices (per-face copies, as a file with uvs has) is welded by
    position: it subdivides as the connected tetrahedron, not as four loose triangles; a PLY
    gives the same."""
    loose = MeshData(TET_P[TET_F].reshape(-1, 3).astype(np.float32), np.arange(12, dtype=np.uint32).reshape(4, 3),
                     None, None, "loose")
    write_obj(tmp_path / "tet.obj", loose)
    write_ply(tmp_path / "tet.ply", loose)
    ref = load(inline(TET_P, TET_F, 2)).shapes[0]
    for name in ("tet.obj", "tet.ply"):
        shape = load({"type": "loopsubdiv", "levels": 2, "filename": str(tmp_path / name)}).shapes[0]
        assert len(shape.positions) == len(ref.positions) == 34      # connected: 4 + 6 + 24
        assert shape.area == pytest.approx(ref.area, rel=1e-6)


def test_reference_scene_rasterizes_as_it_is_traced():
    """pbr.raster sees, at each pixel centre of pbr_scene.xml, the shape that a primary ray
    hits (all but pixels on silhouettes, < 2 %), and every shape of the scene."""
    assert_rasterizes_as_traced(SCENE, KIND)


@pytest.mark.parametrize("shape, message", [
    (inline(TET_P, TET_F, -1), "'levels' must be >= 0, got -1"),
    (inline(TET_P, TET_F, 40), r"'levels' = 40 would make 4·4\^40 triangles"),
    (inline(np.vstack([TET_P, [[0, 0, 3]]]), np.vstack([TET_F, [[1, 0, 4]]]), 1),
     r"edge \(0, 1\) is shared by 3 faces"),
    (inline(TET_P, np.array([[0, 1, 2], [0, 1, 3]]), 1), r"edge \(0, 1\) is used twice in the same direction"),
    (inline(np.vstack([PYR_P, PYR_P[1:] * [1, 1, 1] + [0, 0, 0.5]]),
            np.vstack([PYR_F, [[0, 6, 5], [0, 7, 6], [0, 8, 7], [0, 5, 8]]]), 1),
     "the faces around vertex 0 do not form one fan"),
    (inline(PYR_P, np.array([[0, 1, 2], [0, 3, 4]]), 1), "vertex 0 has 4 boundary edges"),
    (inline(TET_P, np.array([[0, 1, 5]]), 1), "'indices' has 5, out of range for 4 vertices"),
    (inline(TET_P, np.array([[0, 1, 1]]), 1), r"face 0 .* repeats a vertex: \[0, 1, 1\]"),
    ({**inline(TET_P, TET_F, 1), "P": "0 0 0 1 nan 0 0 1 0 1 1 1"}, "'P' has a non-finite value"),
    ({**inline(TET_P, TET_F, 1), "P": "0 0 0 1"}, "'P' needs 3 numbers per vertex, got 4"),
    ({"type": "loopsubdiv", "P": "0 0 0"}, "needs 'filename', or 'P' and 'indices'"),
])
def test_bad_input_is_named(shape, message):
    with pytest.raises(SceneError, match=message):
        load(shape)


def test_limit_normals_of_a_flat_mesh_are_its_normal():
    """A flat fan (a hexagon around a centre, boundary all round) stays flat: normals +z."""
    a = np.linspace(0, 2 * np.pi, 7)[:-1]
    p = np.vstack([[0, 0, 0], np.column_stack([np.cos(a), np.sin(a), np.zeros(6)])])
    f = np.array([[0, 1 + k, 1 + (k + 1) % 6] for k in range(6)])
    mesh = loop_subdivide(p, f, 3, "hexagon")
    np.testing.assert_allclose(mesh.positions[:, 2], 0.0, atol=1e-15)
    np.testing.assert_allclose(mesh.normals, np.tile([0, 0, 1.0], (len(mesh.normals), 1)), atol=1e-12)
    np.testing.assert_allclose(limit_normals(mesh.positions, mesh.faces, "hexagon"), mesh.normals)


def test_reference_meshes_are_the_shapes_tessellations():
    """The PLY files Mitsuba renders for the reference hold exactly each loopsubdiv shape's
    triangles and normals as pbr makes them now (make_meshes.py)."""
    assert_reference_meshes_are_tessellations(SCENE, KIND, 4, ("positions", "faces"))


@pytest.mark.parametrize("accel", ["embree", "bvh"])
def test_reference_scene_matches_mitsuba_on_its_mesh(accel):
    """pbr's render of pbr_scene.xml (loopsubdiv shapes: inline, OBJ and PLY files, to_world, an
    emissive one) against Mitsuba's reference of scene.xml (the same limit meshes as PLY files): the
    per-pixel Z-test and the block test of tests/test_reference_scenes.py."""
    assert_matches_mitsuba_on_its_mesh(SCENE, accel)
