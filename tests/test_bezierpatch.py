"""The bezierpatch shape: a planar patch is its plane (t, normal, uv = the bilinear parameters),
a cubic sphere octant stays within its bound of the sphere and hits lie within the
tessellation bound of the patch at the hit's (u, v), both accelerators agree, it rasterizes,
its area sampling, and bad input."""
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.errors import SceneError
from pbr.io import bezier
from pbr.ray import Ray
from tessellated_shapes import (assert_matches_mitsuba_on_its_mesh, assert_rasterizes_as_traced,
                                assert_reference_meshes_are_tessellations)

#: the plugin, and its reference scene (pbr_scene.xml: pbr's; scene.xml: the same as meshes)
KIND = "bezierpatch"
SCENE = "shape_bezierpatch"
from pbr.core.transform import Transform

#: the cubic circle-arc constant: the quarter arc (1, 0), (1, k), (k, 1), (0, 1) has radius
#: within [1, 1 + 2.7253e-4] (its largest relative error, at the arc's middle)
K = 4.0 / 3.0 * (np.sqrt(2.0) - 1.0)
ARC_ERROR = 2.7253e-4


def octant() -> np.ndarray:
    """The tensor product of two cubic quarter arcs: P[i, j] = (cᵢ Rⱼ, sᵢ Rⱼ, Zⱼ), the sphere
    octant x, y, z ≥ 0 (the pole at v = 1 collapses its last row of control points)."""
    arc = np.array([[1, 0], [1, K], [K, 1], [0, 1]], np.float64)
    return np.array([[(arc[i, 0] * arc[j, 0], arc[i, 1] * arc[j, 0], arc[j, 1]) for j in range(4)]
                     for i in range(4)])


def planar() -> np.ndarray:
    """A bilinear map of the unit square onto the plane z = 0.3 with its control points in
    the ratios 0, 1/3, 2/3, 1 (so S is exactly bilinear in u, v): S = (2u - 1, 3v - 1, 0.3)."""
    t = np.arange(4) / 3
    return np.array([[(2 * t[i] - 1, 3 * t[j] - 1, 0.3) for j in range(4)] for i in range(4)])


def numbers(patches) -> str:
    return " ".join(repr(float(x)) for x in np.asarray(patches).reshape(-1))


def load(patches, accel="bvh", **extra):
    return pbr.load_dict({"type": "scene", "s": {"type": "bezierpatch", "control_points": numbers(patches),
                                                 **extra}}, accel=accel)


def trace(scene, o, d):
    n = len(o)
    return scene.ray_intersect(Ray(jt.Array3f(*o.T.astype(np.float32)), jt.Array3f(*d.T.astype(np.float32)),
                                   jt.Float(np.full(n, np.inf, np.float32))))


def angle(a, b):
    """Degrees between unit vectors, from their chord (accurate near 0, unlike arccos)."""
    return np.degrees(2 * np.arcsin(np.minimum(np.linalg.norm(a - b, axis=1) / 2, 1)))


def arr(v):
    return np.array(v, np.float64).T


@pytest.mark.parametrize("accel", ["bvh", "embree"])
def test_planar_patch_is_its_plane(accel):
    """Rays from z = 2 down onto S = (2u - 1, 3v - 1, 0.3): t = 1.7/|d_z|, normal +z, and uv
    the bilinear parameters u = (x + 1)/2, v = (y + 1)/3 of the hit point."""
    if accel == "embree":
        from pbr.accel import embree
        if not embree.available()[0]:
            pytest.skip("Embree unavailable")
    rng = np.random.default_rng(1)
    n = 4000
    target = np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-1, 2, n), np.full(n, 0.3)])
    o = target + np.column_stack([rng.uniform(-0.5, 0.5, (n, 2)), np.full(n, 1.7)])
    d = target - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    scene = load(planar()[None], accel)
    si = trace(scene, o, d)
    t = np.array(si.t, np.float64)
    inside = (np.abs(target[:, 0]) < 0.999) & (target[:, 1] > -0.999) & (target[:, 1] < 1.999)
    assert np.isfinite(t[inside]).all()
    np.testing.assert_allclose(t[inside], (1.7 / -d[:, 2])[inside], rtol=2e-6)
    p = arr(si.p)[inside]
    np.testing.assert_allclose(p, target[inside], atol=3e-6)
    np.testing.assert_allclose(arr(si.n)[inside], np.tile([0, 0, 1.0], (inside.sum(), 1)), atol=1e-6)
    np.testing.assert_allclose(arr(si.sh_frame.n)[inside], np.tile([0, 0, 1.0], (inside.sum(), 1)), atol=1e-6)
    uv = arr(si.uv)[inside]
    np.testing.assert_allclose(uv, np.column_stack([(p[:, 0] + 1) / 2, (p[:, 1] + 1) / 3]), atol=3e-6)
    assert scene.shapes[0].resolution == 1           # flat: one cell, two triangles
    assert scene.shapes[0].surface_area() == pytest.approx(6.0, rel=1e-6)


def octant_hits(shape, scene, n=20000, seed=2):
    """Hits of rays from far outside towards points of the octant's directions."""
    rng = np.random.default_rng(seed)
    w = np.abs(rng.normal(size=(n, 3)))
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    o = 3.0 * w + rng.normal(scale=0.2, size=(n, 3))
    d = 0.5 * w - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    si = trace(scene, o, d)
    hit = np.isfinite(np.array(si.t))
    return arr(si.p)[hit], arr(si.sh_frame.n)[hit], arr(si.uv)[hit], hit.mean()


@pytest.mark.slow
@pytest.mark.parametrize("max_error", [None, 1e-5])
def test_sphere_octant_stays_within_its_bound(max_error):
    """Every hit is within the tessellation bound of the patch at the hit's (u, v) (the
    triangle point and S(u, v) differ by the linear interpolation error only), the patch is
    within [1, (1 + 2.7253e-4)²] of the origin, and shading normals are the exact patch
    normals at (u, v) (float32 rounding) and within 0.2° of the radial direction."""
    extra = {} if max_error is None else {"max_error": max_error}
    scene = load(octant()[None], **extra)
    shape = scene.shapes[0]
    bound = shape.max_error
    if max_error is not None:
        assert bound <= max_error
    p, n, uv, fraction = octant_hits(shape, scene)
    assert fraction > 0.9
    s, _, _ = bezier.evaluate(octant(), uv[:, 0], uv[:, 1])
    gap = np.linalg.norm(p - s, axis=1)
    assert gap.max() <= bound + 1e-6, (gap.max(), bound)
    assert gap.max() > 0.05 * bound          # the bound is not vacuous: hits use it
    r = np.linalg.norm(p, axis=1)
    assert r.min() >= 1 - bound - 1e-6 and r.max() <= (1 + ARC_ERROR) ** 2 + 1e-6
    exact = bezier.normal(octant(), uv[:, 0], uv[:, 1])
    off_exact = angle(n, exact).max()
    print(f"n = {shape.resolution}: |p - S(u, v)| <= {gap.max():.3g} (bound {bound:.3g}), "
          f"normals within {off_exact:.3g} deg of the exact ones")
    assert off_exact < 0.001                 # exact at (u, v), to float32 rounding
    assert angle(n, p / r[:, None]).max() < 0.2
    assert shape.surface_area() == pytest.approx(np.pi / 2, rel=2e-3)   # 1/8 of 4π


@pytest.mark.slow
def test_hit_derivatives_are_the_patch_derivatives():
    """At a hit, ∂p/∂u and ∂p/∂v are S_u and S_v at the hit's (u, v), also through to_world
    (whose linear part maps them); the geometric normal is the triangle's, within a few
    degrees of the exact one at the default bound."""
    m = Transform.translate([0.5, -0.2, 1.0]) @ Transform.rotate(np.array([0.0, 1.0, 0.0]), 30) @ Transform.scale(2.0)
    scene = load(octant()[None], to_world=m)
    rng = np.random.default_rng(6)
    n = 4000
    w = np.abs(rng.normal(size=(n, 3)))
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    target = m.apply_point(0.9 * w)
    o = m.apply_point(3 * w)
    d = (target - o) / np.linalg.norm(target - o, axis=1, keepdims=True)
    si = trace(scene, o, d)
    hit = np.isfinite(np.array(si.t))
    assert hit.mean() > 0.9
    uv = arr(si.uv)[hit]
    _, s_u, s_v = bezier.evaluate(octant(), uv[:, 0], uv[:, 1])
    a = np.asarray(m.matrix)[:3, :3]
    # float32 control points of magnitude ~3 and float32 uv: ~10⁻⁶ of |S_u| per term; S_u
    # vanishes at the pole (v = 1), where only its direction is compared
    for got, want in ((arr(si.dp_du)[hit], s_u @ a.T), (arr(si.dp_dv)[hit], s_v @ a.T)):
        scale = np.linalg.norm(want, axis=1, keepdims=True)
        ok = scale[:, 0] > 1e-3
        assert ok.mean() > 0.99
        np.testing.assert_allclose((got / scale)[ok], (want / scale)[ok], atol=1e-5)
    exact = np.cross(s_u @ a.T, s_v @ a.T)
    exact /= np.linalg.norm(exact, axis=1, keepdims=True)
    assert angle(arr(si.n)[hit], exact).max() < 3


def test_octant_error_bound_is_the_measured_one():
    """The resolution rule: halving max_error at least halves the measured largest distance
    between the grid's triangles and the patch (sampled densely in each cell)."""
    patch = octant()

    def measured(n):
        t = bezier.tessellate(patch[None], n)
        rng = np.random.default_rng(3)
        f = rng.integers(0, len(t.faces), 20000)
        b = rng.dirichlet([1, 1, 1], 20000)
        p = np.einsum("fk,fkc->fc", b, t.positions[t.faces[f]])
        uv = np.einsum("fk,fkc->fc", b, t.uvs[t.faces[f]])
        return np.linalg.norm(p - bezier.evaluate(patch, uv[:, 0], uv[:, 1])[0], axis=1).max()

    for n in (4, 8, 16):
        assert measured(n) <= bezier.error_bound(patch[None], n)
    assert measured(16) < 0.3 * measured(8) < 0.3 * 0.3 * measured(4)       # O(1/n²)


def test_to_world_moves_the_patches_and_keeps_the_bound():
    m = Transform.translate([0.5, -0.2, 1.0]) @ Transform.scale(2.0)
    scene = load(octant()[None], to_world=m)
    shape = scene.shapes[0]
    r = np.linalg.norm(shape.positions - np.array([0.5, -0.2, 1.0]), axis=1)
    assert r.min() >= 2 * (1 - 1e-6) and r.max() <= 2 * (1 + ARC_ERROR) ** 2 + 1e-5
    assert shape.max_error <= 1e-3 * 2 * np.sqrt(3) + 1e-12
    assert shape.surface_area() == pytest.approx(4 * np.pi / 2, rel=2e-3)


def test_patch_file_and_inline_points_agree(tmp_path):
    """The same two patches from a file (comments, several lines), from control_points and
    (the first) from p0 .. p15; shared edges meet (one resolution for all patches)."""
    second = octant() * np.array([-1, 1, 1])       # the mirrored octant x ≤ 0, sharing the edge x = 0
    path = tmp_path / "two.txt"
    path.write_text("# two octants\n" + "\n".join(" ".join(map(repr, map(float, c))) for c in
                                                    np.concatenate([octant(), second]).reshape(-1, 3)) + "\n")
    from_file = pbr.load_dict({"type": "scene", "s": {"type": "bezierpatch", "filename": str(path)}}).shapes[0]
    inline = load(np.stack([octant(), second])).shapes[0]
    np.testing.assert_array_equal(from_file.positions, inline.positions)
    assert from_file.area == pytest.approx(np.pi, rel=2e-3)
    points = {f"p{k}": octant().reshape(16, 3)[k].tolist() for k in range(16)}
    one = pbr.load_dict({"type": "scene", "s": {"type": "bezierpatch", **points}}).shapes[0]
    np.testing.assert_array_equal(one.positions, load(octant()[None]).shapes[0].positions)
    # the shared edge x = 0 (u = 1 on both) is the same points in both grids
    n = inline.resolution + 1
    grid = inline.positions.reshape(2, n, n, 3)
    np.testing.assert_array_equal(grid[0, -1], grid[1, -1])


def test_emitter_samples_by_area():
    """An emissive patch: sampled points lie on the patch with pdf 1/A; half of the
    octant's area is at z > 1/2 (a zone of height h on the unit sphere has area 2πh: the
    cap z > 1/2 is π of the upper hemisphere's 2π), within three standard errors."""
    scene = pbr.load_dict({"type": "scene", "s": {"type": "bezierpatch", "control_points": numbers(octant()[None]),
                                                  "emitter": {"type": "area", "radiance": 1.0}}})
    shape = scene.shapes[0]
    n = 1 << 16
    rng = np.random.default_rng(4)
    u = rng.random((n, 2)).astype(np.float32)
    ps = shape.sample_position(jt.Array2f(jt.Float(u[:, 0]), jt.Float(u[:, 1])))
    p = arr(ps.p)
    np.testing.assert_allclose(np.array(ps.pdf), 1 / shape.surface_area(), rtol=1e-6)
    r = np.linalg.norm(p, axis=1)
    assert r.min() >= 1 - shape.max_error - 1e-6 and r.max() <= (1 + ARC_ERROR) ** 2 + 1e-6
    frac = np.mean(p[:, 2] > 0.5)
    assert abs(frac - 0.5) <= 3 * np.sqrt(0.25 / n)


def test_reference_scene_rasterizes_as_it_is_traced():
    """pbr.raster sees, at each pixel centre of pbr_scene.xml, the shape that a primary ray
    hits (all but pixels on silhouettes, < 2 %), and every shape of the scene."""
    assert_rasterizes_as_traced(SCENE, KIND)


@pytest.mark.parametrize("patch, message", [
    (np.ones((4, 4, 3)), "patch 0 is degenerate: all 16 control points are"),
    (np.where(np.arange(48).reshape(4, 4, 3) == 7, np.nan, octant()), "patch 0 has a non-finite control point"),
])
def test_bad_patches_are_named(patch, message):
    with pytest.raises(SceneError, match=message):
        load(np.concatenate([patch[None]]))


def test_bad_input_is_named(tmp_path):
    with pytest.raises(SceneError, match="48 numbers each .* got 47"):
        pbr.load_dict({"type": "scene", "s": {"type": "bezierpatch", "control_points": numbers(octant().reshape(-1)[:47])}})
    bad = tmp_path / "bad.txt"
    bad.write_text("0 0 0\n1 x 2\n")
    with pytest.raises(SceneError, match=r"bad.txt.*line 2: not a number: 'x'"):
        pbr.load_dict({"type": "scene", "s": {"type": "bezierpatch", "filename": str(bad)}})
    with pytest.raises(SceneError, match="exactly one of"):
        pbr.load_dict({"type": "scene", "s": {"type": "bezierpatch"}})
    with pytest.raises(SceneError, match="missing p3"):
        pbr.load_dict({"type": "scene", "s": {"type": "bezierpatch", "p0": [0, 0, 0], "p1": [1, 0, 0], "p2": [0, 1, 0]}})
    line = np.zeros((4, 4, 3))
    line[..., 0] = np.arange(4)[:, None]
    with pytest.raises(SceneError, match="have no area"):
        load(line[None])
    with pytest.raises(SceneError, match="max_error"):
        load(octant()[None], max_error=0.0)


def test_reference_meshes_are_the_shapes_tessellations():
    """The PLY files Mitsuba renders for the reference hold exactly each bezierpatch shape's
    triangles, normals and uvs as pbr makes them now (make_meshes.py)."""
    assert_reference_meshes_are_tessellations(SCENE, KIND, 3, ("positions", "uvs", "faces"))


@pytest.mark.slow
@pytest.mark.parametrize("accel", ["embree", "bvh"])
def test_reference_scene_matches_mitsuba_on_its_mesh(accel):
    """pbr's render of pbr_scene.xml (bezierpatch shapes: file, inline, to_world, an emissive
    patch) against Mitsuba's reference of scene.xml (the same triangles as PLY meshes): the
    per-pixel Z-test and the block test of tests/test_reference_scenes.py."""
    assert_matches_mitsuba_on_its_mesh(SCENE, accel)


@pytest.mark.slow
def test_unreachable_bound_warns_and_caps_the_grid():
    """A bound that would need more than 512 cells a side: a warning naming the bound reached,
    the grid capped at 512 (2·512² triangles), and that bound still holding."""
    with pytest.warns(UserWarning, match=r"max_error = 1e-09 would need more than .* tessellated to within"):
        shape = load(octant()[None], max_error=1e-9).shapes[0]
    assert shape.resolution == bezier.MAX_RESOLUTION
    assert len(shape.faces) == 2 * 512 ** 2
    assert shape.max_error == pytest.approx(bezier.error_bound(octant()[None], 512))


def test_xml_point_children_and_instancing(tmp_path):
    """A patch given as <point name="p0" .../> .. p15 in a scene file, inside a shapegroup and
    seen through two instances: hits on each copy carry that copy's exact normals."""
    points = "\n".join(f'<point name="p{k}" x="{p[0]!r}" y="{p[1]!r}" z="{p[2]!r}"/>'
                       for k, p in enumerate(octant().reshape(16, 3).tolist()))
    xml = f"""<scene version="3.0.0">
        <shape type="shapegroup" id="g"><shape type="bezierpatch">{points}</shape></shape>
        <shape type="instance"><ref id="g"/></shape>
        <shape type="instance"><ref id="g"/><transform name="to_world"><translate x="5"/></transform></shape>
    </scene>"""
    path = tmp_path / "patch.xml"
    path.write_text(xml)
    scene = pbr.load_file(str(path))
    w = np.array([[1.0, 2.0, 2.0]]) / 3
    o = np.vstack([3 * w, 3 * w + [5, 0, 0]])
    si = trace(scene, o, np.vstack([-w, -w]))
    (patch,) = scene.instanced
    bound = patch.max_error
    # |t - 2|: the patch within 5.5e-4 of r = 1, the triangles within the bound of the patch
    np.testing.assert_allclose(np.array(si.t), 2.0, atol=bound + 5.5e-4)
    np.testing.assert_allclose(arr(si.sh_frame.n), np.vstack([w, w]), atol=3.5e-3)   # 0.2°, as above
