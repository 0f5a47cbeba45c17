"""Ray-differential uv footprints (pbr.textures.differentials) and bitmap's 'trilinear'/'ewa'.

* ∂p/∂x, ∂p/∂y at a camera ray's hit on a plane equal the differences of the hit points of the
  camera rays one pixel over (the offset rays are those rays), to float32 rounding (1e-3
  relative), for a perspective and an orthographic camera;
* the least-squares uv derivatives reproduce the finite differences of the hits' uv when ∂p/∂x is
  exact (the plane is affine in uv);
* a bitmap with filter_type 'trilinear' or 'ewa' equals its mip pyramid's lookup when
  si.duv_dxy is set and its bilinear lookup when it is not.
"""
from __future__ import annotations

import drjit as dr
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.core.transform import Transform
from pbr.textures.differentials import camera_differentials, dp_dxy, uv_derivatives

W, H = 64, 48


def plane_scene(kind="perspective"):
    look = Transform.lookat([0.4, 1.5, 3.0], [0, 0, 0], [0, 1, 0])
    sensor = {"type": "perspective", "fov": 40} if kind == "perspective" else \
        {"type": "orthographic"}
    if kind != "perspective":
        look = look @ Transform.scale([1.5, 1.5, 1.0])
    return pbr.load_dict({
        "type": "scene",
        "sensor": {**sensor, "to_world": look.matrix.tolist(),
                   "film": {"type": "hdrfilm", "width": W, "height": H}},
        "floor": {"type": "rectangle",
                  "to_world": (Transform.rotate([1, 0, 0], -75) @ Transform.scale([6, 6, 1])).matrix.tolist()},
    })


def hits(scene, x, y):
    cam = scene.sensors[0]
    ray, _ = cam.sample_ray(jt.Array2f(jt.Float(x) / W, jt.Float(y) / H))
    return scene.ray_intersect(ray)


@pytest.mark.parametrize("kind", ["perspective", "orthographic"])
def test_dp_dxy_matches_neighbouring_camera_rays(kind):
    scene = plane_scene(kind)
    cd = camera_differentials(scene.sensors[0])
    yy, xx = np.mgrid[4:H - 4:4, 4:W - 4:4]
    x, y = xx.ravel() + 0.5, yy.ravel() + 0.5
    si, sx, sy = hits(scene, x, y), hits(scene, x + 1, y), hits(scene, x, y + 1)
    assert np.all(np.asarray(si.is_valid() & sx.is_valid() & sy.is_valid()))
    dpdx, dpdy = dp_dxy(cd, si.p, si.n, spp=1)
    for approx, nb in ((dpdx, sx), (dpdy, sy)):
        a = np.stack([np.asarray(c) for c in approx], -1)
        fd = np.stack([np.asarray(c) for c in (nb.p - si.p)], -1)
        rel = np.linalg.norm(a - fd, axis=1) / np.linalg.norm(fd, axis=1)
        assert rel.max() < 1e-3, rel.max()
    # samples per pixel shrink the footprint: 1/√spp, at least 1/8
    d16, _ = dp_dxy(cd, si.p, si.n, spp=16)
    assert np.allclose(np.asarray(d16.x), 0.25 * np.asarray(dpdx.x), rtol=1e-5, atol=1e-9)


def test_uv_derivatives_by_least_squares_match_finite_differences():
    scene = plane_scene()
    yy, xx = np.mgrid[4:H - 4:5, 4:W - 4:5]
    x, y = xx.ravel() + 0.5, yy.ravel() + 0.5
    si, sx, sy = hits(scene, x, y), hits(scene, x + 1, y), hits(scene, x, y + 1)
    du_dx, du_dy = uv_derivatives(si.dp_du, si.dp_dv, sx.p - si.p, sy.p - si.p)
    for got, nb in ((du_dx, sx), (du_dy, sy)):
        fd = np.stack([np.asarray(nb.uv.x - si.uv.x), np.asarray(nb.uv.y - si.uv.y)], -1)
        g = np.stack([np.asarray(got.x), np.asarray(got.y)], -1)
        assert np.allclose(g, fd, rtol=1e-3, atol=1e-7)


@pytest.mark.parametrize("filter_type", ["trilinear", "ewa"])
def test_bitmap_mip_filters_use_the_footprint(tmp_path, filter_type):
    from PIL import Image as PILImage
    from pbr.textures.mipmap import MipMap
    rng = np.random.default_rng(2)
    PILImage.fromarray((rng.random((32, 32, 3)) * 255).astype(np.uint8)).save(tmp_path / "n.png")
    tex = pbr.load_dict({"type": "bitmap", "filename": str(tmp_path / "n.png"), "filter_type": filter_type})
    plain = pbr.load_dict({"type": "bitmap", "filename": str(tmp_path / "n.png")})
    scene = plane_scene()
    si = hits(scene, np.array([10.5, 30.5, 50.5]), np.array([40.5, 20.5, 10.5]))
    base = np.asarray(tex.eval(si).x)
    assert np.allclose(base, np.asarray(plain.eval(si).x))             # no footprint: bilinear
    si.duv_dxy = (jt.Array2f([0.05, 0.01, 0.2], [0.0, 0.02, 0.01]), jt.Array2f([0.0, 0.01, 0.0], [0.05, 0.0, 0.03]))
    got = np.asarray(tex.eval(si).x)
    ref = np.asarray(MipMap(plain).lookup(si.uv, si.duv_dxy[0], si.duv_dxy[1], filter_type).x)
    assert np.allclose(got, ref, atol=1e-6)
    assert np.abs(got - base).max() > 1e-3                             # the footprint blurs
    dr.sync_thread()
