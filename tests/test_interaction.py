"""Surface interactions against Mitsuba's for the same shapes and rays: position, normals, uv,
the uv parameterisation (∂p/∂u, ∂p/∂v, which anisotropic BSDFs and bumpmap read) and the
shading frame.

Each shape is loaded by both renderers from the same dict; rays from a sphere of radius 6 aim
at points inside the shape's bounds. Lanes where both hit, at the same distance, are compared;
on spheres, lanes within 1e-3 of the uv seam or a pole are left out (there u or ∂p/∂v jumps).
"""
import mitsuba as mi
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.io import generate, write_obj, write_ply
from pbr.ray import Ray
from pbr.core.transform import Transform

mi.set_variant("llvm_ad_rgb")

N_RAYS = 4000
AXIS = np.array([1.0, 2.0, 0.5]) / np.linalg.norm([1.0, 2.0, 0.5])
TILTED = Transform.translate([0.3, -0.2, 0.1]) @ Transform.rotate(AXIS, 40) @ Transform.scale([1.3, 0.8, 1.1])
SIMILAR = Transform.translate([0.3, -0.2, 0.1]) @ Transform.rotate(AXIS, 40) @ Transform.scale(1.1)   # spheres


def mesh_files(tmp_path):
    sphere = generate.uv_sphere(12, 16, radius=1.0)            # normals and uvs
    write_obj(tmp_path / "uv_sphere.obj", sphere)
    ico = generate.icosphere(1, radius=1.0)
    ico.normals = None
    ico.uvs = None                                               # barycentric parameterisation
    write_ply(tmp_path / "ico.ply", ico)
    return tmp_path / "uv_sphere.obj", tmp_path / "ico.ply"


def cases(tmp_path):
    obj, ply = mesh_files(tmp_path)
    return {
        "sphere": {"type": "sphere", "center": [0.2, 0.1, -0.3], "radius": 1.2},
        "sphere_to_world": {"type": "sphere", "to_world": SIMILAR},
        "disk": {"type": "disk", "to_world": TILTED},
        "rectangle": {"type": "rectangle", "to_world": TILTED},
        "cube": {"type": "cube", "to_world": TILTED},
        "obj_uv_normals": {"type": "obj", "filename": str(obj), "to_world": TILTED},
        "ply_barycentric": {"type": "ply", "filename": str(ply), "to_world": TILTED, "face_normals": True},
        "cylinder": {"type": "cylinder", "p0": [0.1, -0.8, 0.2], "p1": [-0.3, 0.9, -0.1], "radius": 0.7},
        "cylinder_to_world": {"type": "cylinder", "radius": 0.6, "to_world": SIMILAR, "flip_normals": True},
    }


def rays(n, seed=3):
    rng = np.random.default_rng(seed)
    o = rng.normal(size=(n, 3))
    o = 6.0 * o / np.linalg.norm(o, axis=1, keepdims=True)
    target = rng.uniform(-1.2, 1.2, (n, 3))
    d = target - o
    return o.astype(np.float32), (d / np.linalg.norm(d, axis=1, keepdims=True)).astype(np.float32)


def for_mitsuba(shape: dict) -> dict:
    return {k: mi.ScalarTransform4f(v.matrix.tolist()) if isinstance(v, Transform) else v for k, v in shape.items()}


def np3(v):
    return np.array(v, dtype=np.float64).T


@pytest.mark.slow
@pytest.mark.parametrize("name", ["sphere", "sphere_to_world", "disk", "rectangle", "cube",
                                  "obj_uv_normals", "ply_barycentric", "cylinder", "cylinder_to_world"])
def test_interaction_matches_mitsuba(tmp_path, name):
    shape = cases(tmp_path)[name]
    ours = pbr.load_dict({"type": "scene", "s": shape})
    theirs = mi.load_dict({"type": "scene", "s": for_mitsuba(shape)})
    o, d = rays(N_RAYS)
    si = ours.ray_intersect(Ray(jt.Array3f(*o.T), jt.Array3f(*d.T), jt.Float(np.full(N_RAYS, np.inf, np.float32))))
    msi = theirs.ray_intersect(mi.Ray3f(mi.Point3f(*o.T), mi.Vector3f(*d.T)))

    t, mt = np.array(si.t, np.float64), np.array(msi.t, np.float64)
    hit, mhit = np.isfinite(t), np.array(msi.is_valid())
    assert np.mean(hit == mhit) > 0.999
    both = hit & mhit
    both[both] = np.abs(t[both] - mt[both]) <= 1e-4 * np.maximum(1.0, mt[both])
    assert both.sum() > N_RAYS // 10, f"{name}: only {both.sum()} rays hit"
    uv, muv = np3(si.uv), np3(msi.uv)
    if name.startswith("sphere"):   # u jumps at the seam, ∂p/∂v at the poles
        both &= (np.minimum(muv[:, 0], 1 - muv[:, 0]) > 1e-3) & (np.minimum(muv[:, 1], 1 - muv[:, 1]) > 1e-3)

    def close(a, b, what, tol=2e-4):
        a, b = a[both], b[both]
        scale = np.maximum(np.linalg.norm(b, axis=-1, keepdims=True) if b.ndim == 2 else np.abs(b), 1.0)
        err = np.abs(a - b) / scale
        bad = (err > tol).any(axis=-1) if err.ndim == 2 else err > tol
        assert bad.mean() < 1e-3, f"{name}: {what} differs on {bad.sum()} of {both.sum()} hits, max error {err.max():.2e}"

    close(np3(si.p), np3(msi.p), "p")
    close(np3(si.n), np3(msi.n), "geometric normal")
    close(np3(si.sh_frame.n), np3(msi.sh_frame.n), "shading normal")
    close(uv, muv, "uv")
    close(np3(si.dp_du), np3(msi.dp_du), "dp_du")
    close(np3(si.dp_dv), np3(msi.dp_dv), "dp_dv")
    close(np3(si.sh_frame.s), np3(msi.sh_frame.s), "shading tangent s")
