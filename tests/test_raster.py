"""pbr.raster against pbr's ray tracer, analytic areas and formulas.

* Visibility: at 1 sample per pixel the rasterizer's (shape, primitive) and depth at each pixel
  centre equal the first hit of the camera ray through that centre (scene.ray_intersect),
  except where the centre lies within 1e-3 pixel of an edge of either triangle (a shared
  edge: which side wins is a float32 tie). Depth: relative 1e-5 on meshes (analytic spheres
  and disks are tessellated, so their depth is only compared to the tessellation error).
* Fill rule: a grid of pixel centres on the shared edges of a fan is covered exactly once.
* MSAA coverage: over uniformly random sub-pixel translations u of a triangle, the covered
  sample count / n is an unbiased estimate of its area (the pattern is the same in every
  pixel, so E_u[count] = n·area); the mean of 64 translations is within 3 standard errors
  of the analytic area, and the per-translation spread shrinks from 1 to 4 samples.
* Lighting: Phong-interpolated diffuse shading with shadow maps (a point light's cube map, a
  spot's perspective map or, beyond 80°, cube map, a directional light's orthographic map)
  equals the `direct` integrator on the ray through each pixel centre within 1e-3 relative,
  except in a band of 2 pixels around the ray-traced shadow boundaries (the map's texels
  and PCF blur the edge) and on pixels whose visible triangle differs.
"""
from __future__ import annotations

import drjit as dr
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.raster import msaa
from pbr.raster.coverage import assemble, draw
from pbr.raster.pipeline import rasterize, render
from pbr.raster.shadowmap import ShadowSettings
from pbr.raster.transforms import View, orthographic_projection, viewport
from pbr.raster.zbuffer import ZBuffer
from pbr.core.transform import Transform

ROOT = __import__("pathlib").Path(__file__).resolve().parent.parent
NO = 0xFFFFFFFF


def centre_rays(scene):
    cam = scene.sensors[0]
    W, H = cam.film.size
    i = dr.arange(jt.UInt32, W * H)
    x, y = (jt.Float(i % W) + 0.5) / W, (jt.Float(i // W) + 0.5) / H
    ray, _ = cam.sample_ray(jt.Array2f(x, y))
    return ray


def edge_distance(frame, tri_ids):
    """Per pixel: distance (pixels) from its centre to the nearest edge of the given source triangle."""
    g, v = frame.geometry, frame.view
    W, H = v.width, v.height
    P = g.positions_np.astype(np.float64)
    h = np.c_[P, np.ones(len(P))] @ v.world_to_clip.T
    ax, bx, ay, by = v.viewport
    w = np.where(np.abs(h[:, 3]) > 1e-12, h[:, 3], 1e-12)
    xy = np.c_[h[:, 0] / w * ax + bx, h[:, 1] / w * ay + by]
    yy, xx = np.mgrid[0:H, 0:W]
    c = np.c_[xx.ravel() + 0.5, yy.ravel() + 0.5]
    out = np.full(W * H, np.inf)
    ok = tri_ids != NO
    f = g.faces_np[tri_ids[ok]]
    for k in range(3):
        a, b = xy[f[:, k]], xy[f[:, (k + 1) % 3]]
        d = b - a
        t = np.clip(np.einsum("ij,ij->i", c[ok] - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-30), 0, 1)
        dist = np.linalg.norm(c[ok] - (a + t[:, None] * d), axis=1)
        out[ok] = np.minimum(out[ok], dist)
    return out


def source_triangle_of_hit(frame, shape, prim):
    """Global triangle index of a ray hit (shape, prim) in the rasterizer's geometry."""
    g = frame.geometry
    ts, tp = np.asarray(g.tri_shape), np.asarray(g.tri_prim)
    lookup = {(int(s), int(p)): i for i, (s, p) in enumerate(zip(ts, tp))}
    return np.array([lookup.get((int(s), int(p)), NO) for s, p in zip(shape, prim)], np.int64)


SCENES = ["cbox", "shape_meshes", "sensor_orthographic", "tex_bitmap"]


@pytest.mark.parametrize("name", SCENES)
def test_visibility_equals_ray_traced_primary_hits(name):
    scene = pbr.load_file(str(ROOT / "reference_scenes" / name / "scene.xml"))
    frame = rasterize(scene, msaa=1)
    shape, prim = (np.asarray(a) for a in frame.shape_and_prim())
    depth = np.asarray(frame.depth())
    si = scene.ray_intersect(centre_rays(scene))
    s_rt, p_rt = np.asarray(si.shape), np.asarray(si.prim)
    mesh = np.array([s.kind == "mesh" for s in scene.shapes] + [False])
    is_mesh_rt = mesh[np.minimum(s_rt, len(scene.shapes))]
    is_mesh_r = mesh[np.minimum(shape, len(scene.shapes))]
    both_meshes_or_miss = (is_mesh_rt | (s_rt == NO)) & (is_mesh_r | (shape == NO))
    same = (shape == s_rt) & ((prim == p_rt) | (s_rt == NO) | ~is_mesh_rt)
    t_r = np.asarray(frame.source_triangle())
    t_rt = source_triangle_of_hit(frame, s_rt, p_rt)
    near_edge = (edge_distance(frame, t_r.astype(np.int64)) < 1e-3) | \
        (edge_distance(frame, np.where(t_rt == NO, NO, t_rt)) < 1e-3)
    wrong = both_meshes_or_miss & ~same & ~near_edge
    assert wrong.sum() == 0, f"{wrong.sum()} pixels differ: {np.nonzero(wrong)[0][:10]}"
    assert (both_meshes_or_miss & ~same).mean() < 0.01          # shared-edge ties are rare
    # depth along the view axis, against the ray's hit point
    m = scene.sensors[0].to_world_matrix
    axis = m[:3, 2] / np.linalg.norm(m[:3, 2])
    z_rt = (np.c_[[np.asarray(c) for c in (si.p.x, si.p.y, si.p.z)]].T - m[:3, 3]) @ axis
    ok = same & is_mesh_rt & (s_rt != NO)
    assert ok.mean() > 0.1
    assert np.abs(depth[ok] / z_rt[ok] - 1).max() < 1e-5
    sph = same & ~is_mesh_rt & (s_rt != NO)                     # tessellated spheres, disks: within ~1 %
    if sph.any():
        assert np.abs(depth[sph] / z_rt[sph] - 1).max() < 0.02
    assert np.all(np.isinf(depth[(shape == NO)]))


def _ortho_view(W, H, extent=1.0):
    """Camera at z = −1 looking along +z, x_ndc = −x/extent: the plane z = 0 maps
    (x, y) → pixel ((1 − x/extent)/2·W, (1 − y/extent)/2·H)."""
    view = np.eye(4)
    view[2, 3] = 1.0
    return View(view, orthographic_projection(1.0 / extent, 1.0 / extent, 0.5, 2.0), W, H,
                viewport(W, H), True, 0.5, 2.0)


def _triangles_scene(tris):
    """A scene of one mesh with the given world triangles (F, 3, 3) in the z = 0 plane."""
    from pbr.raster.geometry import Geometry
    P = np.asarray(tris, np.float64).reshape(-1, 3)
    F = np.arange(len(P)).reshape(-1, 3).astype(np.uint32)

    def f32(a):
        return jt.Float(np.ascontiguousarray(a, np.float32))
    n = len(F)
    return Geometry(jt.Array3f(f32(P[:, 0]), f32(P[:, 1]), f32(P[:, 2])), dr.zeros(jt.Array3f, len(P)),
                    dr.zeros(jt.Array2f, len(P)), jt.UInt32(F.ravel()), jt.UInt32(np.zeros(n, np.uint32)),
                    jt.UInt32(np.arange(n, dtype=np.uint32)), jt.Bool(np.zeros(n, bool)),
                    jt.Bool(np.zeros(n, bool)), jt.Bool(np.zeros(n, bool)), len(P), n, F, P.astype(np.float32))


def _draw(geom, view, samples):
    tris = assemble(geom, view)
    zb = ZBuffer(view.width, view.height, samples, view.reversed_depth)
    draw(tris, zb, msaa.pattern(samples), view.z_range)
    return zb


def test_top_left_rule_covers_shared_edges_exactly_once():
    # a fan of 8 triangles around the image centre with vertices on pixel-centre lattice points
    W = H = 16
    view = _ortho_view(W, H, extent=1.0)

    def world(px, py):     # pixel position → world point on z = 0
        return [1.0 - 2.0 * px / W, 1.0 - 2.0 * py / H, 0.0]
    c = (8.5, 8.5)
    ring = [(2.5, 2.5), (8.5, 1.5), (14.5, 2.5), (14.5, 8.5), (14.5, 14.5), (8.5, 14.5), (2.5, 14.5), (2.5, 8.5)]
    tris = [[world(*c), world(*ring[k]), world(*ring[(k + 1) % 8])] for k in range(8)]
    zb = _draw(_triangles_scene(tris), view, 1)
    hits = np.zeros(W * H, int)
    for t in range(8):                 # count coverage per triangle, drawing each alone
        zt = _draw(_triangles_scene([tris[t]]), view, 1)
        hits += np.asarray(zt.covered())
    assert hits.max() == 1                            # no sample is covered twice
    assert np.array_equal(hits == 1, np.asarray(zb.covered()))
    # inside the fan's hull every centre is covered (no cracks along the 8 shared edges)
    yy, xx = np.mgrid[0:H, 0:W] + 0.5
    inner = (xx > 2.5) & (xx < 14.5) & (yy > 2.5) & (yy < 14.5) & (np.abs(xx - 8.5) + 0 < 6)
    assert np.all(hits.reshape(H, W)[inner & (yy > 3) & (yy < 14) & (xx > 3) & (xx < 14)] == 1)


@pytest.mark.parametrize("samples", [1, 4, 8])
def test_msaa_coverage_matches_the_analytic_area(samples):
    W = H = 32
    view = _ortho_view(W, H)
    rng = np.random.default_rng(5)
    tri_px = np.array([[4.3, 5.1], [27.7, 9.8], [11.2, 26.4]])     # pixel coordinates
    e1, e2 = tri_px[1] - tri_px[0], tri_px[2] - tri_px[0]
    area = 0.5 * abs(e1[0] * e2[1] - e1[1] * e2[0])
    counts = []
    for _ in range(64):
        u = rng.random(2)
        p = tri_px + u
        world = [[1.0 - 2.0 * x / W, 1.0 - 2.0 * y / H, 0.0] for x, y in p]
        zb = _draw(_triangles_scene([world]), view, samples)
        cov = np.asarray(msaa.coverage(zb.covered(), samples))
        counts.append(cov.sum())
    counts = np.array(counts)
    se = counts.std(ddof=1) / np.sqrt(len(counts))
    assert abs(counts.mean() - area) < 3 * se + 1e-9, (counts.mean(), area, se)
    test_msaa_coverage_matches_the_analytic_area.spread[samples] = counts.std()
    if samples == 4 and 1 in test_msaa_coverage_matches_the_analytic_area.spread:
        assert counts.std() < 0.6 * test_msaa_coverage_matches_the_analytic_area.spread[1]


test_msaa_coverage_matches_the_analytic_area.spread = {}


def test_near_plane_clipping_matches_ray_tracing():
    """A floor that extends behind the camera (clipped against the near plane)."""
    scene = pbr.load_dict({
        "type": "scene",
        "sensor": {"type": "perspective", "fov": 70, "near_clip": 0.05,
                   "to_world": Transform.lookat([0, 0.3, 0], [0, 0.1, -3], [0, 1, 0]).matrix.tolist(),
                   "film": {"type": "hdrfilm", "width": 48, "height": 32}},
        "floor": {"type": "rectangle",
                  "to_world": (Transform.rotate([1, 0, 0], -90) @ Transform.scale([5, 5, 1])).matrix.tolist()},
        "wall": {"type": "cube", "to_world": (Transform.translate([0.5, 0.5, -2.0])
                                              @ Transform.rotate([0, 1, 0], 30)).matrix.tolist()},
    })
    frame = rasterize(scene)
    assert frame.triangles.source is not None and dr.width(frame.triangles.source) > 0   # pieces exist
    shape, prim = (np.asarray(a) for a in frame.shape_and_prim())
    si = scene.ray_intersect(centre_rays(scene))
    same = (shape == np.asarray(si.shape)) & ((prim == np.asarray(si.prim)) | (shape == NO))
    t_r = np.asarray(frame.source_triangle()).astype(np.int64)
    t_rt = source_triangle_of_hit(frame, np.asarray(si.shape), np.asarray(si.prim))
    near = (edge_distance(frame, t_r) < 1e-3) | (edge_distance(frame, t_rt) < 1e-3)
    assert np.all(same | near), np.nonzero(~(same | near))[0][:10]
    assert same.mean() > 0.98 and (shape != NO).mean() > 0.5


def lit_scene(integrator="direct"):
    return pbr.load_dict(lit_scene_dict(integrator))


def lit_scene_dict(integrator="direct"):
    def m(t):
        return t.matrix.tolist()
    return {
        "type": "scene",
        "integrator": {"type": integrator},
        "sensor": {"type": "perspective", "fov": 45,
                   "to_world": m(Transform.lookat([2.5, 3.0, 4.5], [0, 0.4, 0], [0, 1, 0])),
                   "film": {"type": "hdrfilm", "width": 64, "height": 48, "rfilter": {"type": "box"}}},
        "floor": {"type": "rectangle", "to_world": m(Transform.rotate([1, 0, 0], -90) @ Transform.scale([3, 3, 1])),
                  "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.7, 0.6, 0.5]}}},
        "box": {"type": "cube", "to_world": m(Transform.translate([0, 0.5, 0]) @ Transform.rotate([0, 1, 0], 25)
                                              @ Transform.scale([0.5, 0.5, 0.5])),
                "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.3, 0.5, 0.8]}}},
        "panel": {"type": "rectangle", "to_world": m(Transform.translate([-1.2, 1.6, 0.6])
                                                     @ Transform.rotate([1, 0, 0], 70) @ Transform.scale([0.4, 0.3, 1])),
                  "bsdf": {"type": "diffuse"}},
        "light": {"type": "point", "position": [-0.8, 3.0, 1.2], "intensity": {"type": "rgb", "value": [8, 8, 8]}},
    }


LIGHTS = {
    "point": {"type": "point", "position": [-0.8, 3.0, 1.2], "intensity": {"type": "rgb", "value": [8, 8, 8]}},
    "spot": {"type": "spot", "to_world": Transform.lookat([-1.0, 3.2, 1.5], [0.0, 0.0, 0.0], [0, 1, 0]).matrix.tolist(),
             "cutoff_angle": 40, "intensity": {"type": "rgb", "value": [10, 10, 10]}},
    "wide spot (cube map)": {"type": "spot", "to_world": Transform.lookat([-0.6, 2.6, 1.0], [0.0, 0.0, 0.0],
                                                                          [0, 1, 0]).matrix.tolist(),
                             "cutoff_angle": 85, "intensity": {"type": "rgb", "value": [6, 6, 6]}},
    "directional": {"type": "directional", "direction": [0.5, -1.0, -0.35], "irradiance": {"type": "rgb", "value": [1.5, 1.5, 1.5]}},
}


@pytest.mark.parametrize("light", list(LIGHTS))
def test_shadow_mapped_diffuse_lighting_equals_direct_integrator(light):
    d = lit_scene_dict()
    d["light"] = LIGHTS[light]
    scene = pbr.load_dict(d)
    W, H = scene.sensors[0].film.size
    img = np.asarray(render(scene, msaa=1, shading="phong", shadows=True,
                            shadow_settings=ShadowSettings(resolution=1024, bias=1.0, slope_bias=1.5, pcf=1)))
    ray = centre_rays(scene)
    rng = scene.sensors[0].sampler.rng(W * H, 0, 0)
    L, _ = scene.integrator.sample(scene, rng, ray, True)
    ref = np.stack([np.asarray(c) for c in (L.x, L.y, L.z)], -1).reshape(H, W, 3)
    # ray-traced visibility of the light per pixel, and the band of 2 px around its boundaries
    si = scene.ray_intersect(ray)
    light = scene.emitters[0]
    it = si.interaction()
    ds, _ = light.sample_direction(it, dr.zeros(jt.Array2f, W * H), True)
    lit = ~np.asarray(scene.ray_test(it.spawn_ray_to(ds.p), si.is_valid())).reshape(H, W)
    band = np.zeros_like(lit)
    for dy in range(-2, 3):
        for dx in range(-2, 3):
            band |= np.roll(np.roll(lit, dy, 0), dx, 1) != lit
    frame = rasterize(scene)
    shape, prim = (np.asarray(a) for a in frame.shape_and_prim())
    same = ((shape == np.asarray(si.shape)) & ((prim == np.asarray(si.prim)) | (shape == NO))).reshape(H, W)
    check = same & ~band
    assert check.mean() > 0.8
    err = np.abs(img - ref) / np.maximum(np.abs(ref), 1e-3)
    assert err[check].max() < 1e-3, (err[check].max(), np.argwhere(check & (err.max(-1) > 1e-3))[:5])
    # and the shadows are there: without shadow maps the check fails on every shadowed pixel
    no_sh = np.asarray(render(scene, msaa=1, shading="phong", shadows=False))
    shadowed = check & ~lit & (no_sh.max(-1) > 1e-2)
    assert shadowed.sum() >= 5
    assert np.all(np.abs(no_sh - ref).max(-1)[shadowed] > 1e-2)


def test_shading_models_and_msaa_render():
    scene = lit_scene()
    imgs = {s: np.asarray(render(scene, shading=s, shadows=True)) for s in ("flat", "gouraud", "phong")}
    for s, a in imgs.items():
        assert np.isfinite(a).all() and a.mean() > 0.01, s
    assert np.abs(imgs["flat"] - imgs["phong"]).max() > 0.01
    m4 = np.asarray(render(scene, msaa=4, shading="phong"))
    m1 = np.asarray(render(scene, msaa=1, shading="phong"))
    assert abs(m4.mean() - m1.mean()) < 0.05 * m1.mean()
    with pytest.raises(ValueError):
        render(scene, msaa=3)


def test_mip_level_selection_and_trilinear_weights_follow_their_formulas():
    from pbr.textures.mipmap import mip_level, pyramid, trilinear_weights
    # λ = log2 max(|(W,H)·∂uv/∂x|, |(W,H)·∂uv/∂y|), clamped to [0, levels − 1]
    W, H, L = 64, 32, 7
    dx = jt.Array2f([1 / 64, 4 / 64, 0.0, 1e-4, 2.0], [0.0, 0.0, 3 / 32, 0.0, 0.0])
    dy = jt.Array2f([0.0, 1 / 64, 0.0, 0.0, 0.0], [1 / 32, 0.0, 1 / 32, 1e-4, 0.0])
    lam = np.asarray(mip_level(dx, dy, W, H, L))
    expect = np.clip(np.log2([1.0, 4.0, 3.0, max(1e-4 * 64, 1e-4 * 32), 128.0]), 0, L - 1)
    assert np.allclose(lam, expect, atol=1e-6), (lam, expect)
    lo, w0, w1 = trilinear_weights(jt.Float([0.0, 0.25, 1.5, 2.75]))
    assert np.array_equal(np.asarray(lo), [0, 0, 1, 2])
    assert np.allclose(np.asarray(w0), [1.0, 0.75, 0.5, 0.25]) and np.allclose(np.asarray(w1), [0.0, 0.25, 0.5, 0.75])
    # the pyramid: 2×2 box means down to 1×1, the mean preserved on power-of-two sizes
    tex = np.random.default_rng(1).random((16, 8, 3)).astype(np.float32)
    levels = pyramid(tex)
    assert [lv.shape[:2] for lv in levels] == [(16, 8), (8, 4), (4, 2), (2, 1), (1, 1)]
    assert np.allclose(levels[1][2, 3], tex[4:6, 6:8].mean((0, 1)), atol=1e-6)
    assert np.allclose(levels[-1][0, 0], tex.mean((0, 1)), atol=1e-5)


def test_trilinear_lookup_mixes_two_levels_of_a_checkerboard(tmp_path):
    """A 1-texel checkerboard: level 0 alternates 0/1, every coarser level is 0.5, so at a
    texel centre the trilinear value is (1 − f)·texel + f·0.5 with f the level's fraction."""
    from PIL import Image as PILImage
    from pbr.textures.mipmap import MipMap
    N = 16
    img = ((np.indices((N, N)).sum(0) % 2) * 255).astype(np.uint8)
    PILImage.fromarray(img).save(tmp_path / "check.png")
    tex = pbr.load_dict({"type": "bitmap", "filename": str(tmp_path / "check.png"), "raw": True})
    mm = MipMap(tex)
    u = jt.Float([(3 + 0.5) / N, (4 + 0.5) / N, (4 + 0.5) / N])
    v = jt.Float([(3 + 0.5) / N, (3 + 0.5) / N, (3 + 0.5) / N])
    lam = np.array([0.0, 0.5, 0.25])
    d = jt.Float((2.0 ** lam / N).astype(np.float32))
    out = mm.lookup(jt.Array2f(u, v), jt.Array2f(d, 0 * d), jt.Array2f(0 * d, d), "trilinear")
    texel = np.array([0.0, 1.0, 1.0])          # (3,3) even → 0, (4,3) odd → 1
    expect = (1 - lam) * texel + lam * 0.5
    assert np.allclose(np.asarray(out.x), expect, atol=1e-5), (np.asarray(out.x), expect)


def _ewa_reference(levels, uv, dx, dy, wrap="repeat"):
    """pbrt-v4's MIPMap::EWA in float64 numpy, for one lookup."""
    import math
    L = len(levels)
    a, b = np.asarray(dx, float), np.asarray(dy, float)
    if a @ a < b @ b:
        a, b = b, a
    la, lb = np.linalg.norm(a), np.linalg.norm(b)
    if lb * 8 < la and lb > 0:
        b = b * la / (lb * 8)
        lb = la / 8
    lam = max(0.0, L - 1 + math.log2(lb))
    lo = min(int(math.floor(lam)), L - 1)
    f = 0.0 if lo >= L - 1 else lam - math.floor(lam)

    def level(k):
        tex = levels[k]
        h, w = tex.shape[:2]
        sx, sy = uv[0] * w - 0.5, uv[1] * h - 0.5
        aa, bb = a * [w, h], b * [w, h]
        A, B, C = aa[1] ** 2 + bb[1] ** 2 + 1, -2 * (aa[0] * aa[1] + bb[0] * bb[1]), aa[0] ** 2 + bb[0] ** 2 + 1
        F = A * C - B * B / 4
        A, B, C = A / F, B / F, C / F
        det = 4 * A * C - B * B
        us, vs = 2 / det * math.sqrt(det * C), 2 / det * math.sqrt(det * A)
        tot, ws = np.zeros(tex.shape[2]), 0.0
        for it in range(math.ceil(sy - vs), math.floor(sy + vs) + 1):
            for is_ in range(math.ceil(sx - us), math.floor(sx + us) + 1):
                ss, tt = is_ - sx, it - sy
                q = A * ss * ss + B * ss * tt + C * tt * tt
                if q < 1:
                    wgt = math.exp(-2 * q) - math.exp(-2)
                    tot += wgt * tex[it % h, is_ % w]
                    ws += wgt
        return tot / ws
    first = level(lo)
    return first if f == 0 else (1 - f) * first + f * level(min(lo + 1, L - 1))


def test_ewa_filter_equals_pbrt_formula(tmp_path):
    from PIL import Image as PILImage
    from pbr.textures.mipmap import MipMap
    rng = np.random.default_rng(3)
    img = (rng.random((32, 64, 3)) * 255).astype(np.uint8)
    PILImage.fromarray(img).save(tmp_path / "noise.png")
    tex = pbr.load_dict({"type": "bitmap", "filename": str(tmp_path / "noise.png"), "raw": True})
    mm = MipMap(tex)
    cases = [((0.31, 0.62), (0.02, 0.003), (-0.001, 0.015)),     # anisotropic, rotated
             ((0.9, 0.1), (0.2, 0.0), (0.0, 0.004)),            # clamped to 8:1
             ((0.5, 0.5), (0.004, 0.0), (0.0, 0.004)),          # about a texel: level 0
             ((0.05, 0.95), (0.0, 0.03), (0.03, 0.0))]          # wraps around the corner
    uv = jt.Array2f(*[[c[0][k] for c in cases] for k in range(2)])
    dx = jt.Array2f(*[[c[1][k] for c in cases] for k in range(2)])
    dy = jt.Array2f(*[[c[2][k] for c in cases] for k in range(2)])
    got = np.stack([np.asarray(v) for v in mm.ewa(uv, dx, dy)], -1)
    for i, (u, a, b) in enumerate(cases):
        ref = _ewa_reference(mm.levels, u, a, b)
        assert np.allclose(got[i], ref, atol=2e-5), (i, got[i], ref)
    # a constant texture stays constant under any footprint
    PILImage.fromarray(np.full((8, 8, 3), 128, np.uint8)).save(tmp_path / "grey.png")
    grey = MipMap(pbr.load_dict({"type": "bitmap", "filename": str(tmp_path / "grey.png"), "raw": True}))
    v = np.asarray(grey.ewa(uv, dx, dy)[0])
    assert np.allclose(v, 128 / 255, atol=1e-6)


@pytest.mark.slow
def test_phong_bsdf_shading_equals_direct_integrator():
    """The rasterizer's Blinn–Phong is the `phong` BSDF's lobe: with a point light and no
    occluder in the way, Phong interpolation equals `direct` at pixel centres (1e-3 relative)."""
    def m(t):
        return t.matrix.tolist()
    scene = pbr.load_dict({
        "type": "scene", "integrator": {"type": "direct"},
        "sensor": {"type": "perspective", "fov": 40,
                   "to_world": m(Transform.lookat([0.0, 2.0, 3.0], [0, 0, 0], [0, 1, 0])),
                   "film": {"type": "hdrfilm", "width": 48, "height": 36}},
        "floor": {"type": "rectangle", "to_world": m(Transform.rotate([1, 0, 0], -90) @ Transform.scale([2, 2, 1])),
                  "bsdf": {"type": "phong", "diffuse_reflectance": {"type": "rgb", "value": [0.5, 0.4, 0.3]},
                           "specular_reflectance": {"type": "rgb", "value": [0.3, 0.3, 0.4]}, "exponent": 25}},
        "light": {"type": "point", "position": [0.3, 1.0, 0.6], "intensity": {"type": "rgb", "value": [3, 3, 3]}},
    })
    W, H = 48, 36
    img = np.asarray(render(scene, shading="phong"))
    ray = centre_rays(scene)
    L, _ = scene.integrator.sample(scene, scene.sensors[0].sampler.rng(W * H, 0, 0), ray, True)
    ref = np.stack([np.asarray(c) for c in (L.x, L.y, L.z)], -1).reshape(H, W, 3)
    hit = np.asarray(scene.ray_intersect(ray).is_valid()).reshape(H, W)
    assert hit.mean() > 0.5 and ref.max() > 0.3           # a highlight is in view
    err = np.abs(img - ref) / np.maximum(ref, 1e-3)
    assert err[hit].max() < 1e-3, err[hit].max()


def _one_triangle_scene(tmp_path, normals):
    from pbr.io import MeshData, write_ply
    P = np.array([[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [-1.0, 1.0, 0.0]], np.float32)
    write_ply(tmp_path / "tri.ply", MeshData(P, np.array([[0, 1, 2]], np.uint32),
                                             np.asarray(normals, np.float32), None, "tri"))
    return pbr.load_dict({
        "type": "scene",
        "sensor": {"type": "orthographic", "to_world": Transform.lookat([0, 0, 3], [0, 0, 0], [0, 1, 0]).matrix.tolist(),
                   "film": {"type": "hdrfilm", "width": 32, "height": 32}},
        "tri": {"type": "ply", "filename": str(tmp_path / "tri.ply"),
                "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.6, 0.6, 0.6]}}},
        "sun": {"type": "directional", "direction": [0.0, 0.0, -1.0], "irradiance": {"type": "rgb", "value": [1, 1, 1]}},
    }), P


def test_flat_and_gouraud_shading_follow_their_definitions(tmp_path):
    """One triangle facing the camera (orthographic, so screen interpolation is affine) under a
    directional light along −z: flat = ρ/π·E·(n_face·l) everywhere; Gouraud = the barycentric
    interpolation of ρ/π·E·(n_k·l) from the vertex normals n_k; Phong = ρ/π·E·(n(p)·l) with the
    normalised interpolated normal."""
    t = 0.6
    normals = [[np.sin(t), 0, np.cos(t)], [0, 0, 1], [0, np.sin(t), np.cos(t)]]
    scene, P = _one_triangle_scene(tmp_path, normals)
    imgs = {s: np.asarray(render(scene, shading=s))[..., 0] for s in ("flat", "gouraud", "phong")}
    frame = rasterize(scene)
    inside = np.asarray(frame.zbuffer.covered()).reshape(32, 32)
    # barycentrics of the pixel centres: looking down −z with up +y, camera left (+x) is world
    # −x, so image right is world +x and image down is world −y (orthographic extent ±1)
    yy, xx = np.mgrid[0:32, 0:32] + 0.5
    wx, wy = xx / 16 - 1, 1 - yy / 16
    b1, b2 = (wx + 1) / 2, (wy + 1) / 2
    b0 = 1 - b1 - b2
    cos = np.array([n[2] for n in normals])
    k = 0.6 / np.pi
    assert inside.sum() > 100
    assert np.allclose(imgs["flat"][inside], k, rtol=1e-5)
    gouraud = k * (b0 * cos[0] + b1 * cos[1] + b2 * cos[2])
    assert np.allclose(imgs["gouraud"][inside], gouraud[inside], rtol=1e-4, atol=1e-6)
    N = b0[..., None] * np.array(normals[0]) + b1[..., None] * np.array(normals[1]) + b2[..., None] * np.array(normals[2])
    phong = k * N[..., 2] / np.linalg.norm(N, axis=-1)
    assert np.allclose(imgs["phong"][inside], phong[inside], rtol=1e-4, atol=1e-6)
    assert np.abs(imgs["gouraud"] - imgs["phong"])[inside].max() > 1e-3     # the models differ here


@pytest.mark.slow
def test_crop_window_is_the_same_region_of_the_full_frame():
    def scene(crop):
        film = {"type": "hdrfilm", "width": 64, "height": 48}
        if crop:
            film.update(crop_offset_x=20, crop_offset_y=10, crop_width=24, crop_height=16)
        return pbr.load_dict({**{k: v for k, v in lit_scene_dict().items() if k != "sensor"},
                              "sensor": {**lit_scene_dict()["sensor"], "film": film}})
    full = np.asarray(render(scene(False), shadows=True))
    crop = np.asarray(render(scene(True), shadows=True))
    assert crop.shape == (16, 24, 3)
    assert np.allclose(crop, full[10:26, 20:44], atol=1e-6)


def test_cli_raster_writes_png_and_exr_and_rejects_bad_input(tmp_path):
    from pbr.cli import main
    xml = str(ROOT / "reference_scenes" / "emitter_point" / "scene.xml")
    assert main(["raster", xml, "-o", str(tmp_path / "a.png"), "--msaa", "4", "--shading", "gouraud",
                 "--shadows", "-q"]) == 0
    assert (tmp_path / "a.png").stat().st_size > 0
    assert main(["raster", xml, "-o", str(tmp_path / "a.exr"), "-q"]) == 0
    from pbr.image import read_image
    assert read_image(str(tmp_path / "a.exr")).array.max() > 0
    assert main(["raster", xml, "-o", str(tmp_path / "a.tif")]) == 2
    assert main(["raster", str(tmp_path / "missing.xml"), "-o", str(tmp_path / "b.png")]) == 2
    assert not (tmp_path / "b.png").exists()


def test_twosided_bsdf_is_shaded_from_behind():
    d = lit_scene_dict()
    d["panel"]["bsdf"] = {"type": "twosided", "bsdf": {"type": "diffuse"}}
    d["floor"]["bsdf"] = {"type": "twosided", "bsdf": d["floor"]["bsdf"]}
    d["floor"]["flip_normals"] = True          # the camera sees the floor's back side
    one_sided = np.asarray(render(lit_scene(), shadows=True))
    two = np.asarray(render(pbr.load_dict(d), shadows=True))
    assert np.allclose(two, one_sided, atol=1e-6)


def test_mip_filters_reduce_aliasing_of_a_minified_texture(tmp_path):
    """A 1-texel checkerboard bitmap on a floor seen at a grazing angle: against the pixel
    averages of an 8×8-supersampled render, trilinear and EWA filtering have a smaller error
    than the unfiltered bilinear lookup (which aliases): here 0.034 and 0.036 against 0.16."""
    from PIL import Image as PILImage
    N = 256
    PILImage.fromarray(((np.indices((N, N)).sum(0) % 2) * 255).astype(np.uint8)).save(tmp_path / "c.png")

    def scene(w, h):
        return pbr.load_dict({
            "type": "scene",
            "sensor": {"type": "perspective", "fov": 50,
                       "to_world": Transform.lookat([0, 0.6, 3.0], [0, 0.0, -2.0], [0, 1, 0]).matrix.tolist(),
                       "film": {"type": "hdrfilm", "width": w, "height": h}},
            "floor": {"type": "rectangle",
                      "to_world": (Transform.rotate([1, 0, 0], -90) @ Transform.scale([4, 4, 1])).matrix.tolist(),
                      "bsdf": {"type": "diffuse", "reflectance": {"type": "bitmap", "filename": str(tmp_path / "c.png"),
                                                                  "raw": True}}},
        })
    W, H, K = 48, 32, 8
    amb = (1.0, 1.0, 1.0)
    truth = np.asarray(render(scene(W * K, H * K), ambient=amb, texture_filter="none"))[..., 0]
    truth = truth.reshape(H, K, W, K).mean((1, 3))
    hit = np.asarray(rasterize(scene(W, H)).zbuffer.covered()).reshape(H, W)
    err = {}
    for f in ("none", "trilinear", "ewa"):
        img = np.asarray(render(scene(W, H), ambient=amb, texture_filter=f))[..., 0]
        err[f] = np.sqrt(np.mean((img - truth)[hit] ** 2))
    assert err["trilinear"] < 0.5 * err["none"] and err["ewa"] < 0.5 * err["none"], err


def test_background_is_the_environment_seen_through_the_sample():
    d = lit_scene_dict()
    d["env"] = {"type": "constant", "radiance": {"type": "rgb", "value": [0.2, 0.3, 0.4]}}
    scene = pbr.load_dict(d)
    img = np.asarray(render(scene, msaa=4))
    cov = np.asarray(msaa.coverage(rasterize(scene, msaa=4).zbuffer.covered(), 4)).reshape(img.shape[:2])
    empty = cov == 0
    assert empty.sum() > 100
    assert np.allclose(img[empty], [0.2, 0.3, 0.4], atol=1e-6)
    # at silhouettes the box resolve mixes surface and background by coverage
    base = np.asarray(render(lit_scene(), msaa=4))
    part = (cov > 0) & (cov < 1)
    assert np.allclose(img[part], base[part] + (1 - cov[part])[:, None] * [0.2, 0.3, 0.4], atol=1e-5)


def test_cylinder_is_tessellated_with_its_uv_map():
    scene = pbr.load_dict({
        "type": "scene",
        "sensor": {"type": "perspective", "fov": 45,
                   "to_world": Transform.lookat([3, 1.0, 2.5], [0, 0, 0.5], [0, 0, 1]).matrix.tolist(),
                   "film": {"type": "hdrfilm", "width": 48, "height": 48}},
        "cyl": {"type": "cylinder", "radius": 0.5, "p0": [0, 0, 0], "p1": [0, 0, 1.2]},
    })
    frame = rasterize(scene)
    si = scene.ray_intersect(centre_rays(scene))
    hit_r, hit_rt = np.asarray(frame.zbuffer.covered()), np.asarray(si.is_valid())
    assert hit_rt.mean() > 0.1
    assert (hit_r != hit_rt).mean() < 0.03          # the 64-gon's silhouette differs by < 1 px
    both = hit_r & hit_rt
    depth, m = np.asarray(frame.depth()), scene.sensors[0].to_world_matrix
    z_rt = (np.stack([np.asarray(c) for c in (si.p.x, si.p.y, si.p.z)], -1) - m[:3, 3]) @ m[:3, 2]
    assert np.abs(depth[both] / z_rt[both] - 1).max() < 0.01


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_visibility_of_random_triangle_soups_equals_ray_tracing(tmp_path, seed):
    """200 random, intersecting triangles (some crossing the near plane) from a random camera."""
    from pbr.io import MeshData, write_ply
    rng = np.random.default_rng(seed)
    P = rng.uniform(-1, 1, (200, 3, 3)).astype(np.float32)
    P += rng.uniform(-0.2, 0.2, (200, 1, 3)).astype(np.float32)
    write_ply(tmp_path / "soup.ply", MeshData(P.reshape(-1, 3), np.arange(600, dtype=np.uint32).reshape(-1, 3),
                                              None, None, "soup"))
    eye = rng.normal(size=3)
    eye = (eye / np.linalg.norm(eye) * 0.9).tolist()          # inside the soup: the near plane cuts
    scene = pbr.load_dict({
        "type": "scene",
        "sensor": {"type": "perspective", "fov": 60, "near_clip": 0.3,
                   "to_world": Transform.lookat(eye, [0, 0, 0], [0, 1, 0]).matrix.tolist(),
                   "film": {"type": "hdrfilm", "width": 64, "height": 48}},
        "soup": {"type": "ply", "filename": str(tmp_path / "soup.ply"), "face_normals": True},
    })
    frame = rasterize(scene)
    shape, prim = (np.asarray(a) for a in frame.shape_and_prim())
    si = scene.ray_intersect(centre_rays(scene))
    s_rt, p_rt = np.asarray(si.shape), np.asarray(si.prim)
    same = (shape == s_rt) & ((prim == p_rt) | (s_rt == NO))
    t_r = np.asarray(frame.source_triangle()).astype(np.int64)
    t_rt = source_triangle_of_hit(frame, s_rt, p_rt)
    near = (edge_distance(frame, t_r) < 1e-3) | (edge_distance(frame, t_rt) < 1e-3)
    # where two triangles intersect, the visible one flips along the intersection line: allow
    # pixels whose two candidate depths agree to 1e-5 (a float32 tie of the depth test)
    depth = np.asarray(frame.depth())
    m = scene.sensors[0].to_world_matrix
    z_rt = (np.stack([np.asarray(c) for c in (si.p.x, si.p.y, si.p.z)], -1) - m[:3, 3]) @ m[:3, 2]
    tie = np.isfinite(depth) & (np.abs(depth / np.where(s_rt == NO, np.inf, z_rt) - 1) < 1e-5)
    assert np.all(same | near | tie), np.nonzero(~(same | near | tie))[0][:10]
    assert same.mean() > 0.97 and (shape != NO).mean() > 0.3
    assert frame.triangles.source is not None and dr.width(frame.triangles.source) > 0   # near-plane pieces


def test_every_shape_kind_rasterizes_or_its_plugin_refuses(tmp_path):
    """The rasterizer asks each shape for its triangles (Shape.tessellation); a kind without
    them (here a linear curve) is refused by its own plugin, named in the warning, and the
    rest of the scene still rasterizes."""
    from pbr.raster.geometry import collect
    from pbr.shapes.base import NotRasterizable
    curve = tmp_path / "hair.txt"
    curve.write_text("0 0 0 0.05\n0 0 1 0.05\n")
    scene = pbr.load_dict({
        "type": "scene",
        "ball": {"type": "sphere", "radius": 0.5},
        "floor": {"type": "rectangle"},
        "hair": {"type": "linearcurve", "filename": str(curve)},
    })
    kinds = {}
    for s in scene.shapes:
        try:
            kinds[s.kind] = len(s.tessellation().faces)
        except NotRasterizable as e:
            kinds[s.kind] = str(e)
    assert kinds["sphere"] > 0 and kinds["mesh"] == 2
    assert "linearcurve" in kinds["linearcurve"]
    with pytest.warns(UserWarning, match="1 shape.*linearcurve"):
        g = collect(scene)
    assert g.n_triangles == kinds["sphere"] + 2

