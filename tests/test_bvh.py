"""BVH build and traversal: against brute force (Dr.Jit and float64 numpy) and against Mitsuba."""
import numpy as np
import pytest

import drjit as dr
from pbr import jit as jt
from pbr.accel import Accel as _Accel
from pbr.accel import bvh
from pbr.accel.primitives import xyz
from pbr.accel.traverse import DeviceBVH4, TraversalRay
from pbr.ray import SHADOW_EPSILON, Ray
from pbr.shapes.disk import DiskGroup, ray_disk
from pbr.shapes.mesh import MeshGroup, ray_triangle
from pbr.shapes.sphere import SphereGroup, ray_sphere


def Accel(triangles, spheres, disks, **kwargs):
    """An accelerator over triangles (F, 3, 3), spheres (centers, radii) and disks (D, 4, 4)
    to_world matrices: global primitive indices are triangles, then spheres, then disks."""
    groups = []
    if triangles is not None:
        groups.append(MeshGroup.from_triangles(triangles))
    if spheres is not None:
        groups.append(SphereGroup(*spheres))
    if disks is not None:
        groups.append(DiskGroup(disks))
    return _Accel(groups, **kwargs)

# ---------------------------------------------------------------------------------------------
# Scenes and rays


def soup_scene(rng):
    """Random triangles, axis-aligned ones on exact coordinates, degenerate ones; spheres; disks."""
    c = rng.uniform(-2, 2, (300, 1, 3))
    tris = [c + rng.normal(size=(300, 3, 3)) * 0.3]
    # Axis-aligned triangles: flat boxes, vertices on a 1/4 grid (exactly representable).
    g = np.round(rng.uniform(-2, 2, (30, 1, 3)) * 4) / 4
    flat = np.repeat(g, 3, axis=1)
    for k in range(30):
        a, b = [(0, 1), (1, 2), (0, 2)][k % 3]
        flat[k, 1, a] += 0.5
        flat[k, 2, b] += 0.5
    tris.append(flat)
    # Degenerate triangles (a repeated vertex; three collinear grid points).
    deg = np.array([[[0, 0, 0], [1, 1, 1], [0, 0, 0]], [[0, 0, 0], [0.5, 0.5, 0.5], [1, 1, 1]],
                    [[1, -1, 0], [1, -1, 0], [1, -1, 0]]], float)
    tris.append(deg)
    tris = np.concatenate(tris)
    centers = rng.uniform(-2, 2, (20, 3))
    radii = rng.uniform(0.05, 0.4, 20)
    disks = np.array([_disk_matrix(rng) for _ in range(12)])
    return tris, (centers, radii), disks


def _disk_matrix(rng):
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    m = np.eye(4)
    m[:3, :3] = q @ np.diag(rng.uniform(0.1, 0.5, 3))    # rotation and non-uniform scale
    m[:3, 3] = rng.uniform(-2, 2, 3)
    return m


def random_rays(rng, n, extent=3.0):
    """Origins in a box around the scene (many inside node boxes), directions of any length."""
    o = rng.uniform(-extent, extent, (n, 3))
    d = rng.normal(size=(n, 3)) * rng.uniform(0.1, 10, (n, 1))
    return o, d, np.full(n, np.inf)


def axis_parallel_rays(rng, tris, n, through_vertices):
    """d with exactly-zero components; origins on the planes of vertex coordinates (box faces):
    in all the axes where d is 0 (the ray passes exactly through a vertex), or in one."""
    dirs = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1],
                     [0.6, 0.8, 0], [0, -0.6, 0.8], [0.8, 0, -0.6], [-0.5, 0, 0]], float)
    d = dirs[rng.integers(0, len(dirs), n)]
    o = rng.uniform(-3, 3, (n, 3))
    verts = tris.reshape(-1, 3)
    snap = verts[rng.integers(0, len(verts), n)].astype(np.float32)
    on_plane = d == 0
    if not through_vertices:
        first = np.argmax(on_plane, axis=1)
        on_plane = np.arange(3)[None] == first[:, None]
    o = np.where(on_plane, snap, o)    # origin on a slab plane of some box, moving within it
    return o, d, np.full(n, np.inf)


def shadow_rays(rng, tris, spheres, n):
    """Towards points on primitives, d = target - o (not unit), maxt = 1 - SHADOW_EPSILON."""
    o = rng.uniform(-3, 3, (n, 3))
    k = rng.integers(0, len(tris), n)
    w = rng.dirichlet([1, 1, 1], n)
    target = np.einsum("ni,nij->nj", w, tris[k])
    on_sphere = rng.random(n) < 0.3
    s = rng.integers(0, len(spheres[1]), n)
    dirs = rng.normal(size=(n, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    target = np.where(on_sphere[:, None], spheres[0][s] + spheres[1][s, None] * dirs, target)
    return o, target - o, np.full(n, 1 - SHADOW_EPSILON)


def to_ray(o, d, maxt) -> Ray:
    return Ray(jt.Array3f(*np.asarray(o, np.float32).T), jt.Array3f(*np.asarray(d, np.float32).T),
               jt.Float(np.asarray(maxt, np.float32)))


def all_rays(rng, scene):
    """Rays of every kind, and a mask of those that pass exactly through a vertex."""
    tris, spheres, _ = scene
    parts = [random_rays(rng, 3000), axis_parallel_rays(rng, tris, 800, through_vertices=False),
             axis_parallel_rays(rng, tris, 700, through_vertices=True),
             shadow_rays(rng, tris, spheres, 1500)]
    o, d, maxt = (np.concatenate(x) for x in zip(*parts))
    # A quarter of the rays get a finite maxt.
    short = rng.random(len(maxt)) < 0.25
    maxt = np.where(short, rng.uniform(0.1, 3, len(maxt)), maxt)
    at_vertex = np.zeros(len(maxt), bool)
    at_vertex[3800:4500] = True
    return o, d, maxt, at_vertex


# ---------------------------------------------------------------------------------------------
# References


def brute_force_jit(scene, ray: Ray):
    """Closest hit by testing every primitive in turn, with pbr's own primitive tests.

    Same float32 arithmetic as the BVH, so t must agree exactly; only the BVH differs.
    Degenerate triangles are skipped as in Accel (they can never be hit).
    """
    tris, (centers, radii), disks = scene
    v = tris.astype(np.float32)
    e1, e2 = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
    ok = np.flatnonzero(np.any(np.cross(e1.astype(float), e2.astype(float)) != 0, axis=1))
    tri_data = jt.Float(np.stack([v[ok, 0], e1[ok], e2[ok]], 1).ravel())
    sph = np.concatenate([centers, radii[:, None]], 1).astype(np.float32)
    inv = np.linalg.inv(disks)[:, :3, :].astype(np.float32)
    n_tri, n_sph, n_disk = len(ok), len(sph), len(inv)
    sph_data, disk_data = jt.Float(sph.ravel()), jt.Float(inv.ravel())
    ids = jt.UInt32(np.concatenate([ok, len(tris) + np.arange(n_sph + n_disk)]).astype(np.uint32))

    n = dr.width(ray.o)
    query = TraversalRay.of(ray.o, ray.d)

    def cond(j, t, prim, u, v):
        return j < n_tri + n_sph + n_disk

    def body(j, t, prim, u, v):
        is_tri, is_sph = j < n_tri, (j >= n_tri) & (j < n_tri + n_sph)
        is_disk = j >= n_tri + n_sph
        v0, e1_, e2_ = (dr.gather(jt.Array3f, tri_data, 3 * j + k, is_tri) for k in range(3))
        h_t, t_t, u_t, v_t = ray_triangle(query.o, query.d, v0, e1_, e2_)
        s = dr.gather(jt.Array4f, sph_data, j - n_tri, is_sph)
        h_s, t_s = ray_sphere(query.o, query.d, xyz(s), s.w)
        rows = [dr.gather(jt.Array4f, disk_data, 3 * (j - n_tri - n_sph) + k, is_disk)
                for k in range(3)]
        h_d, t_d = ray_disk(query.o, query.d, *rows)
        hit = dr.select(is_tri, h_t, dr.select(is_sph, h_s, h_d))
        tj = dr.select(is_tri, t_t, dr.select(is_sph, t_s, t_d))
        closer = hit & (tj < t)
        return (j + 1, dr.select(closer, tj, t), dr.select(closer, dr.gather(jt.UInt32, ids, j), prim),
                dr.select(closer, dr.select(is_tri, u_t, 0), u),
                dr.select(closer, dr.select(is_tri, v_t, 0), v))

    state = (dr.zeros(jt.UInt32, n), dr.zeros(jt.Float, n) + ray.maxt, dr.zeros(jt.UInt32, n),
             dr.zeros(jt.Float, n), dr.zeros(jt.Float, n))
    _, t, prim, u, v = dr.while_loop(state, cond, body)
    valid = t < ray.maxt
    return valid.numpy(), dr.select(valid, t, dr.inf).numpy(), prim.numpy(), u.numpy(), v.numpy()


def brute_force_f64(scene, o, d, maxt):
    """Closest hit in float64 numpy over all (ray, primitive) pairs: (t, prim), inf where none."""
    tris, (centers, radii), disks = scene
    o, d = o[:, None], d[:, None]
    v0, e1, e2 = tris[None, :, 0], tris[None, :, 1] - tris[None, :, 0], tris[None, :, 2] - tris[None, :, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        p = np.cross(d, e2)
        det = np.sum(e1 * p, -1)
        s = o - v0
        u = np.sum(s * p, -1) / det
        q = np.cross(s, e1)
        v = np.sum(d * q, -1) / det
        t_tri = np.sum(e2 * q, -1) / det
        ok = (det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1)
        ok &= np.linalg.norm(np.cross(e1, e2), axis=-1) > 0
        t_tri = np.where(ok, t_tri, np.inf)

        f = o - centers[None]
        a = np.sum(d * d, -1)
        b = np.sum(f * d, -1)
        c = np.sum(f * f, -1) - radii[None] ** 2
        disc = b * b - a * c
        root = np.sqrt(np.maximum(disc, 0))
        t0, t1 = (-b - root) / a, (-b + root) / a
        t_sph = np.where(disc >= 0, np.where(t0 > 0, t0, t1), np.inf)

        inv = np.linalg.inv(disks)
        ol = np.einsum("kij,nkj->nki", inv[:, :3, :3], np.broadcast_to(o, (o.shape[0], len(disks), 3)))
        ol += inv[None, :, :3, 3]
        dl = np.einsum("kij,nkj->nki", inv[:, :3, :3], np.broadcast_to(d, (d.shape[0], len(disks), 3)))
        t_disk = -ol[..., 2] / dl[..., 2]
        pl = ol + t_disk[..., None] * dl
        t_disk = np.where((dl[..., 2] != 0) & (np.sum(pl[..., :2] ** 2, -1) <= 1), t_disk, np.inf)

    t_all = np.concatenate([t_tri, t_sph, t_disk], axis=1)
    t_all = np.where((t_all > 0) & (t_all < maxt[:, None]), t_all, np.inf)
    prim = np.argmin(t_all, axis=1)
    return t_all[np.arange(len(prim)), prim], prim


def hit_numpy(h):
    return h.valid.numpy(), h.t.numpy(), h.prim.numpy(), h.u.numpy(), h.v.numpy()


@pytest.fixture(scope="module")
def soup():
    rng = np.random.default_rng(7)
    scene = soup_scene(rng)
    accel = Accel(*scene, max_leaf=4)    # small leaves: a deeper tree and more stack traffic
    o, d, maxt, at_vertex = all_rays(rng, scene)
    return scene, accel, (o, d, maxt), at_vertex


# ---------------------------------------------------------------------------------------------
# Tests


@pytest.mark.slow
def test_closest_hit_matches_brute_force_jit(soup):
    """Same primitive tests without the BVH: t and primitive must agree exactly on every ray."""
    scene, accel, rays, _ = soup
    ray = to_ray(*rays)
    valid, t, prim, u, v = hit_numpy(accel.intersect(ray))
    b_valid, b_t, b_prim, b_u, b_v = brute_force_jit(scene, ray)
    assert valid.mean() > 0.3                      # the rays do hit things
    np.testing.assert_array_equal(valid, b_valid)
    np.testing.assert_array_equal(t, b_t)
    np.testing.assert_array_equal(prim[valid], b_prim[valid])
    np.testing.assert_array_equal(u[valid], b_u[valid])
    np.testing.assert_array_equal(v[valid], b_v[valid])
    assert np.all(prim[valid] < len(scene[0]) + 20 + 12)
    assert not np.any(np.isin(prim[valid], [330, 331, 332])), "a degenerate triangle was hit"


@pytest.mark.slow
def test_closest_hit_matches_float64(soup):
    """float32 vs float64 math: rays that graze an edge or silhouette within rounding may flip
    between hit and miss; we allow 0.1 % of rays to differ, and t to differ by 1e-4 relative.
    Rays through vertices (where hit or miss is decided by rounding) are left out."""
    scene, accel, rays, at_vertex = soup
    o, d, maxt = (x[~at_vertex] for x in rays)
    valid, t, prim, _, _ = hit_numpy(accel.intersect(to_ray(o, d, maxt)))
    tris, spheres, disks = scene
    scene32 = (tris.astype(np.float32).astype(float), spheres, disks)
    ref_t, ref_prim = brute_force_f64(scene32, o.astype(np.float32).astype(float),
                                      d.astype(np.float32).astype(float),
                                      maxt.astype(np.float32).astype(float))
    ref_valid = np.isfinite(ref_t)
    assert np.mean(valid != ref_valid) <= 1e-3
    both = valid & ref_valid
    rel = np.abs(t[both] - ref_t[both]) / ref_t[both]
    assert np.mean(rel <= 1e-4) >= 0.999
    assert np.mean(prim[both] == ref_prim[both]) >= 0.999


@pytest.mark.slow
def test_any_hit_agrees_with_closest_hit(soup):
    scene, accel, rays, _ = soup
    ray = to_ray(*rays)
    closest = accel.intersect(ray)
    occluded = accel.occluded(ray).numpy()
    np.testing.assert_array_equal(occluded, closest.valid.numpy())
    np.testing.assert_array_equal(occluded, (closest.t < ray.maxt).numpy())


@pytest.mark.slow
def test_active_mask_and_broadcast_widths(soup):
    scene, accel, (o, d, maxt), _ = soup
    n = 500
    ray = to_ray(o[:n], d[:n], maxt[:n])
    ref = hit_numpy(accel.intersect(ray))
    mask = np.arange(n) % 3 != 0
    masked = hit_numpy(accel.intersect(ray, jt.Bool(mask)))
    assert not masked[0][~mask].any() and np.all(np.isinf(masked[1][~mask]))
    np.testing.assert_array_equal(masked[1][mask], ref[1][mask])
    assert not accel.occluded(ray, jt.Bool(mask)).numpy()[~mask].any()
    # A width-1 origin with a wide direction: as if the origin were repeated.
    one = Ray(jt.Array3f(*(float(x) for x in o[0].astype(np.float32))), ray.d, jt.Float(np.inf))
    wide = to_ray(np.repeat(o[:1], n, 0), d[:n], np.full(n, np.inf))
    np.testing.assert_array_equal(accel.intersect(one).t.numpy(), accel.intersect(wide).t.numpy())


@pytest.mark.slow
def test_divergent_rays_in_symbolic_loop_debug_mode(soup, capfd):
    """Traversal nested in a caller's symbolic loop, lanes tracing different numbers of rays,
    under JitFlag.Debug (range-checked local memory): the stack index must be per lane."""
    scene, accel, (o, d, maxt), _ = soup
    n, bounces = 256, 4
    o32, d32 = o[:n * bounces].astype(np.float32), d[:n * bounces].astype(np.float32)
    ray_all = to_ray(o32, d32, np.full(n * bounces, np.inf))
    t_ref = accel.intersect(ray_all).t.numpy().reshape(bounces, n)
    t_ref = np.where(np.isfinite(t_ref), t_ref, 0)
    limit = np.random.default_rng(1).integers(0, bounces + 1, n)
    expected = np.where(np.arange(bounces)[:, None] < limit[None], t_ref, 0).sum(axis=0)

    with dr.scoped_set_flag(dr.JitFlag.Debug, True):
        lane = dr.arange(jt.UInt32, n)
        lim = jt.UInt32(limit.astype(np.uint32))
        o_buf = [jt.Float(o32[:, k]) for k in range(3)]
        d_buf = [jt.Float(d32[:, k]) for k in range(3)]

        def cond(i, total):
            return i < lim

        def body(i, total):
            idx = i * n + lane
            ray = Ray(jt.Array3f(*(dr.gather(jt.Float, b, idx) for b in o_buf)),
                      jt.Array3f(*(dr.gather(jt.Float, b, idx) for b in d_buf)), jt.Float(np.inf))
            hit = accel.intersect(ray)
            shadowed = accel.occluded(ray)
            total = total + dr.select(hit.valid & shadowed, hit.t, 0)
            return i + 1, total

        _, total = dr.while_loop((dr.zeros(jt.UInt32, n), dr.zeros(jt.Float, n)), cond, body)
        total = total.numpy()
    err = capfd.readouterr().err
    assert "out-of-bounds" not in err
    np.testing.assert_allclose(total, expected, rtol=1e-6)


def test_empty_and_degenerate_scenes():
    rng = np.random.default_rng(3)
    ray = to_ray(*random_rays(rng, 64))
    degenerate = np.array([[[0, 0, 0], [1, 1, 1], [2, 2, 2]], [[1, 0, 0], [1, 0, 0], [0, 1, 0]]],
                          float)
    for accel in (Accel(None, None, None), Accel(np.zeros((0, 3, 3)), None, None),
                  Accel(degenerate, None, None)):
        hit = accel.intersect(ray)
        assert not hit.valid.numpy().any() and np.all(np.isinf(hit.t.numpy()))
        assert not accel.occluded(ray).numpy().any()
    assert Accel(degenerate, None, None).groups[0].size == 2
    # A ray straight through the collinear triangle's vertices.
    hit = Accel(degenerate, None, None).intersect(to_ray([[-1, -1, -1]], [[1, 1, 1]], [np.inf]))
    assert not hit.valid.numpy().any()


@pytest.mark.slow
def test_single_triangle_barycentrics_and_maxt():
    tri = np.array([[[0, 0, 0], [2, 0, 0], [0, 4, 0]]], float)
    accel = Accel(tri, None, None)
    # The point (0.5, 1, 0) is u v1 + v v2 with u = v = 0.25 (v0 is the origin).
    ray = to_ray([[0.5, 1, 3], [0.5, 1, -3], [0.5, 1, 3]], [[0, 0, -1], [0, 0, 2], [0, 0, -1]],
                 [np.inf, np.inf, 3.0])
    valid, t, prim, u, v = hit_numpy(accel.intersect(ray))
    np.testing.assert_array_equal(valid, [True, True, False])   # maxt = t exactly: no hit
    np.testing.assert_allclose(t[:2], [3, 1.5])
    np.testing.assert_allclose(u[:2], 0.25)
    np.testing.assert_allclose(v[:2], 0.25)
    np.testing.assert_array_equal(accel.occluded(ray).numpy(), [True, True, False])


def test_bvh_structure():
    """Every primitive in exactly one leaf of at most max_leaf, inside all its ancestors' boxes."""
    rng = np.random.default_rng(5)
    tris = soup_scene(rng)[0][:330]
    lo, hi = tris.min(axis=1).astype(np.float32), tris.max(axis=1).astype(np.float32)
    tree = bvh.build(lo, hi, max_leaf=5)
    assert np.array_equal(np.sort(tree.order), np.arange(len(lo)))
    refs = tree.nodes.view(np.uint32)[:, :2, 3]
    seen = np.zeros(len(lo), int)
    stack = [(0, 1)]
    max_depth = 0
    while stack:
        node, depth = stack.pop()
        max_depth = max(max_depth, depth)
        for c in range(2):
            box_lo, box_hi, ref = tree.nodes[node, 2 * c, :3], tree.nodes[node, 2 * c + 1, :3], refs[node, c]
            if ref & bvh.LEAF_BIT:
                first, count = (ref >> bvh.COUNT_BITS) & (bvh.MAX_FIRST - 1), ref & bvh.MAX_LEAF
                assert 1 <= count <= 5
                prims = tree.order[first:first + count]
                seen[prims] += 1
                assert np.all(lo[prims] >= box_lo) and np.all(hi[prims] <= box_hi)
            else:
                leaves = _leaf_prims(tree, ref)
                assert np.all(lo[leaves] >= box_lo) and np.all(hi[leaves] <= box_hi)
                stack.append((ref, depth + 1))
    assert np.all(seen == 1)
    assert max_depth == tree.depth


def _leaf_prims(tree, node):
    refs = tree.nodes.view(np.uint32)[:, :2, 3]
    out, stack = [], [node]
    while stack:
        for ref in refs[stack.pop()]:
            if ref & bvh.LEAF_BIT:
                first, count = (ref >> bvh.COUNT_BITS) & (bvh.MAX_FIRST - 1), ref & bvh.MAX_LEAF
                out.extend(tree.order[first:first + count])
            else:
                stack.append(ref)
    return np.array(out, int)


def _bvh4_walk(tree4):
    """Per 4-wide node visited from the root: (node, depth, [(slot, ref, lo, hi)] of present
    children); and the primitives below each reference, from a recursive walk."""
    refs = tree4.nodes.view(np.uint32)[:, 6]
    lo, hi = tree4.nodes[:, 0:3].transpose(0, 2, 1), tree4.nodes[:, 3:6].transpose(0, 2, 1)

    def prims(ref):
        if ref & bvh.LEAF_BIT:
            first, count = (ref >> bvh.COUNT_BITS) & (bvh.MAX_FIRST - 1), ref & bvh.MAX_LEAF
            return list(tree4.order[first:first + count])
        return [p for r in refs[ref] for p in prims(r)]

    nodes, stack = [], [(0, 1)]
    while stack:
        node, depth = stack.pop()
        kids = [(j, refs[node, j], lo[node, j], hi[node, j]) for j in range(4)
                if refs[node, j] != bvh.EMPTY]
        nodes.append((node, depth, kids))
        stack.extend((ref, depth + 1) for _, ref, _, _ in kids if not ref & bvh.LEAF_BIT)
    return nodes, prims


@pytest.mark.parametrize("n, max_leaf", [(330, 5), (330, 1), (3, 8), (1, 1)])
def test_bvh4_structure(n, max_leaf):
    """The 4-wide tree: every primitive in exactly one leaf and every node reached once; each
    child's box encloses its primitives; inner nodes have 2..4 children (leaves of the binary
    tree, not more); absent children have the empty box; depth as reported."""
    rng = np.random.default_rng(5)
    tris = soup_scene(rng)[0][:n]
    lo, hi = tris.min(axis=1).astype(np.float32), tris.max(axis=1).astype(np.float32)
    tree2 = bvh.build(lo, hi, max_leaf=max_leaf)
    tree4 = bvh.collapse(tree2)
    assert np.array_equal(tree4.order, tree2.order)
    nodes, prims = _bvh4_walk(tree4)
    assert sorted(node for node, _, _ in nodes) == list(range(tree4.n_inner))
    assert max(depth for _, depth, _ in nodes) == tree4.depth
    seen = np.zeros(n, int)
    for node, _, kids in nodes:
        assert 2 <= len(kids) <= 4 or (node == 0 and n <= max_leaf)
        for _, ref, box_lo, box_hi in kids:
            below = np.array(prims(ref), int)
            assert below.size >= 1
            assert np.all(lo[below] >= box_lo) and np.all(hi[below] <= box_hi)
            if ref & bvh.LEAF_BIT:
                assert (ref & bvh.MAX_LEAF) <= max_leaf
                seen[below] += 1
        absent = tree4.nodes.view(np.uint32)[node, 6] == bvh.EMPTY
        assert np.all(tree4.nodes[node, 0:3][:, absent] == np.inf)
        assert np.all(tree4.nodes[node, 3:6][:, absent] == -np.inf)
    assert np.all(seen == 1)
    # Collapsing keeps the binary leaves and about halves the depth.
    leaves2 = np.count_nonzero(tree2.nodes.view(np.uint32)[:, :2, 3] > bvh.EMPTY)
    assert sum(len([k for k in kids if k[1] & bvh.LEAF_BIT]) for _, _, kids in nodes) == leaves2
    assert tree4.depth <= (tree2.depth + 1) // 2 + 1


def test_bvh4_opens_the_largest_child():
    """A spread group of 4 and a tight group of 4 primitives: the root opens the spread group
    (large boxes) and one of its halves, and keeps the tight group as one child."""
    x = np.array([0, 10, 20, 30, 100, 100.1, 100.2, 100.3], np.float32)
    lo = np.stack([x, np.zeros(8), np.zeros(8)], axis=1).astype(np.float32)
    tree4 = bvh.collapse(bvh.build(lo, lo + 0.05, max_leaf=1))
    nodes, prims = _bvh4_walk(tree4)
    below = sorted(sorted(int(p) for p in prims(ref)) for _, ref, _, _ in nodes[0][2])
    assert below in ([[0], [1], [2, 3], [4, 5, 6, 7]], [[0, 1], [2], [3], [4, 5, 6, 7]])


@pytest.mark.slow
def test_bvh_widths_give_identical_hits(soup):
    """The binary and the 4-wide tree over the same primitives: bit-identical closest hits
    (t, primitive, barycentrics) and occlusion, on every ray of the soup."""
    scene, _, rays, _ = soup
    accel2 = Accel(*scene, max_leaf=4, width=2)
    accel4 = Accel(*scene, max_leaf=4, width=4)
    assert isinstance(accel4._trees[0].tree, DeviceBVH4)
    assert not isinstance(accel2._trees[0].tree, DeviceBVH4)
    ray = to_ray(*rays)
    for a, b in zip(hit_numpy(accel4.intersect(ray)), hit_numpy(accel2.intersect(ray))):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(accel4.occluded(ray).numpy(), accel2.occluded(ray).numpy())


def test_bvh_identical_centroids():
    """Many primitives with the same box: split by rank, leaves still at most max_leaf."""
    lo = np.zeros((100, 3), np.float32)
    hi = np.ones((100, 3), np.float32)
    tree = bvh.build(lo, hi, max_leaf=8)
    assert np.array_equal(np.sort(tree.order), np.arange(100))
    refs = tree.nodes.view(np.uint32)[:, :2, 3]
    counts = refs[(refs & bvh.LEAF_BIT) != 0] & bvh.MAX_LEAF
    assert counts.max() <= 8
    assert tree.depth <= 5                  # balanced: 100 -> 50 -> 25 -> 13 -> 7


def test_bad_input_is_named():
    with pytest.raises(ValueError, match=r"triangle 1 has a non-finite vertex"):
        Accel(np.array([np.eye(3), [[0, 0, np.nan], [1, 0, 0], [0, 1, 0]]]), None, None)
    with pytest.raises(ValueError, match=r"sphere 0 has radius -1"):
        Accel(None, (np.zeros((1, 3)), np.array([-1.0])), None)
    with pytest.raises(ValueError, match=r"disk 0 to_world is singular"):
        Accel(None, None, np.diag([1.0, 0.0, 1.0, 1.0])[None])
    with pytest.raises(ValueError, match=r"triangles must have shape"):
        Accel(np.zeros((4, 3)), None, None)
    with pytest.raises(ValueError, match=r"BVH width must be 2 or 4, got 8"):
        Accel(np.eye(3)[None], None, None, width=8)


# ---------------------------------------------------------------------------------------------
# Against Mitsuba's own ray intersection (Embree on the LLVM variants)


@pytest.fixture(scope="module")
def mi():
    import mitsuba
    mitsuba.set_variant("llvm_ad_rgb")
    return mitsuba


def displaced_sphere(rng, n_lat=160, n_lon=160):
    """A closed UV sphere with random radial displacement: 2 n_lat n_lon triangles, of which
    those touching the poles are degenerate (two identical vertices)."""
    theta = np.linspace(0, np.pi, n_lat + 1)[:, None]
    phi = np.linspace(0, 2 * np.pi, n_lon, endpoint=False)[None]
    r = 1 + 0.08 * rng.random((n_lat + 1, n_lon))
    r[0], r[-1] = r[0, 0], r[-1, 0]
    verts = np.stack(np.broadcast_arrays(np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi),
                                         np.cos(theta)), -1) * r[..., None]
    verts[0], verts[-1] = [0, 0, r[0, 0]], [0, 0, -r[-1, 0]]
    i, j = np.meshgrid(np.arange(n_lat), np.arange(n_lon), indexing="ij")
    a, b = i * n_lon + j, (i + 1) * n_lon + j
    c, d = (i + 1) * n_lon + (j + 1) % n_lon, i * n_lon + (j + 1) % n_lon
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return verts.reshape(-1, 3).astype(np.float32), faces.astype(np.uint32)


def mitsuba_mesh(mi, verts, faces):
    mesh = mi.Mesh("mesh", len(verts), len(faces))
    params = mi.traverse(mesh)
    params["vertex_positions"] = mi.Float(verts.ravel())
    params["faces"] = mi.UInt32(faces.ravel())
    params.update()
    return mesh


def mitsuba_hits(mi, scene, o, d, maxt):
    ray = mi.Ray3f(mi.Point3f(*o.astype(np.float32).T), mi.Vector3f(*d.astype(np.float32).T))
    ray.maxt = mi.Float(maxt.astype(np.float32))
    pi = scene.ray_intersect_preliminary(ray)
    return pi.is_valid().numpy(), pi.t.numpy(), pi.prim_index.numpy(), pi.prim_uv.numpy()


@pytest.mark.slow
def test_mesh_matches_mitsuba(mi):
    """50 k triangles (closed, displaced): hit/miss identical, t within 1e-4 relative on
    >= 99.9 % of rays (Embree's watertight test and Moeller-Trumbore may pick different
    triangles at shared edges), and the same triangle and barycentrics on >= 99.9 %."""
    rng = np.random.default_rng(11)
    verts, faces = displaced_sphere(rng)
    accel = Accel(verts[faces], None, None)
    scene = mi.load_dict({"type": "scene", "mesh": mitsuba_mesh(mi, verts, faces)})
    n = 40000
    o = rng.uniform(-1.6, 1.6, (n, 3))                 # about a quarter start inside
    target = rng.uniform(-1.1, 1.1, (n, 3))
    d = target - o
    shadow = np.arange(n) % 4 == 0                     # shadow rays: non-unit d, maxt < 1
    maxt = np.where(shadow, 1 - SHADOW_EPSILON, np.inf)
    d = np.where(shadow[:, None], d, d / np.linalg.norm(d, axis=1, keepdims=True))
    valid, t, prim, u, v = hit_numpy(accel.intersect(to_ray(o, d, maxt)))
    m_valid, m_t, m_prim, m_uv = mitsuba_hits(mi, scene, o, d, maxt)
    assert 0.5 < valid.mean() < 1
    np.testing.assert_array_equal(valid, m_valid)
    rel = np.abs(t[valid] - m_t[valid]) / m_t[valid]
    assert np.mean(rel <= 1e-4) >= 0.999
    same = prim[valid] == m_prim[valid]
    assert np.mean(same) >= 0.999
    np.testing.assert_allclose(u[valid][same], m_uv[0][valid][same], atol=1e-4)
    np.testing.assert_allclose(v[valid][same], m_uv[1][valid][same], atol=1e-4)
    np.testing.assert_array_equal(accel.occluded(to_ray(o, d, maxt)).numpy(), m_valid)


@pytest.mark.slow
def test_spheres_and_disks_match_mitsuba(mi):
    """Spheres (hits from inside count) and disks; t within 1e-4 relative on >= 99.9 %.

    Unit directions: Mitsuba's sphere test moves the origin by (-l.d / |d|) d, which is the
    foot of the perpendicular only for |d| = 1, and loses precision for long d."""
    rng = np.random.default_rng(12)
    centers = rng.uniform(-2, 2, (30, 3))
    radii = rng.uniform(0.1, 0.6, 30)
    disks = np.array([_disk_matrix(rng) for _ in range(10)])
    shapes = {f"s{i}": {"type": "sphere", "center": c.tolist(), "radius": float(r)}
              for i, (c, r) in enumerate(zip(centers, radii))}
    shapes.update({f"d{i}": {"type": "disk", "to_world": mi.ScalarTransform4f(m.tolist())}
                   for i, m in enumerate(disks)})
    scene = mi.load_dict({"type": "scene", **shapes})
    accel = Accel(None, (centers, radii), disks)
    n = 40000
    o, d, maxt = random_rays(rng, n)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    inside = rng.random(n) < 0.2
    k = rng.integers(0, 30, n)
    o = np.where(inside[:, None], centers[k] + 0.5 * radii[k, None] * rng.uniform(-1, 1, (n, 3)), o)
    valid, t, prim, _, _ = hit_numpy(accel.intersect(to_ray(o, d, maxt)))
    m_valid, m_t, _, _ = mitsuba_hits(mi, scene, o, d, maxt)
    assert 0.3 < valid.mean() < 1
    np.testing.assert_array_equal(valid, m_valid)
    rel = np.abs(t[valid] - m_t[valid]) / m_t[valid]
    assert np.mean(rel <= 1e-4) >= 0.999
    assert valid[inside].all(), "rays starting inside a sphere must hit it"


_SMALL_STACK_CHILD = r"""
import sys
import numpy as np
import pbr                                   # before drjit: pbr picks the LLVM
import drjit as dr
from pbr import jit as jt
from pbr.accel import Accel
from pbr.ray import Ray
from pbr.shapes.mesh import MeshGroup

rng = np.random.default_rng(3)
c = rng.uniform(-2, 2, (4000, 1, 3))
tris = (c + rng.normal(size=(4000, 3, 3)) * 0.3).astype(np.float32)
n = 60000
o = rng.uniform(-3, 3, (n, 3)).astype(np.float32)
d = rng.normal(size=(n, 3)).astype(np.float32)
for width in (2, 4):
    accel = Accel([MeshGroup.from_triangles(tris)], width=width, kind="bvh")
    (tree,) = accel._trees
    assert tree.tree.stack_size >= 8, tree.tree.stack_size
    tree.tree.stack_size = 1                 # far below what the traversal pushes
    ray = Ray(jt.Array3f(*o.T), jt.Array3f(*d.T), jt.Float(np.full(n, np.inf, np.float32)))
    for _ in range(3):
        h = accel.intersect(ray)
        s = accel.occluded(ray)
        dr.eval(h.t, h.prim, s)
        dr.sync_thread()
    print(width, int(dr.count(h.valid)[0]), int(dr.count(s)[0]))
print("ok")
"""


def test_traversal_stack_overflow_stays_in_the_stack():
    """Issue 18: a push past the traversal stack landed in the kernel's saved registers. With
    the stack cut to one entry (a 4000-triangle tree pushes ~10), every push and pop past it
    must stay inside the stack (``DeviceBVH._slot``): hits come out wrong, the process lives.
    In a child process, so that a crash fails this test instead of the run."""
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-c", _SMALL_STACK_CHILD], capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, f"exit {out.returncode}\n{out.stderr[-3000:]}"
    assert out.stdout.split()[-1] == "ok", out.stdout
