"""The ellipsoids and ellipsoidsmesh shapes against Mitsuba's: ray hits (t, p, n, uv, primitive)
on random ellipsoid sets, bounds, attributes read through mesh_attribute, the PLY loaders
(3D Gaussian splatting and generic), adaptive extents; analytic cases (a round ellipsoid is a
sphere; back faces culled); bad input."""
import math

import mitsuba as mi
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.errors import SceneError
from pbr.io.meshdata import MeshData
from pbr.io.ply import write_ply
from pbr.ray import Ray
from pbr.core.transform import Transform
from pbr.shapes.ellipsoidsmesh import ico_sphere

mi.set_variant("llvm_ad_rgb")


def random_set(seed, n=16):
    """(n, 10) float32 rows: centers in [-2, 2]³, scales in [0.1, 0.6], unit quaternions."""
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return np.concatenate([rng.uniform(-2, 2, (n, 3)), rng.uniform(0.1, 0.6, (n, 3)), q], 1).astype(np.float32)


def random_rays(seed, centers, n=4000, spread=2.5):
    """From a sphere of radius 3 spread about the centers' mean towards points within spread
    of it; a tenth from ellipsoid centers (inside: culled)."""
    rng = np.random.default_rng(seed)
    mid = centers.mean(axis=0)
    o = rng.normal(size=(n, 3))
    o = mid + 2.4 * spread * o / np.linalg.norm(o, axis=1, keepdims=True)
    o[: n // 10] = centers[rng.integers(0, len(centers), n // 10)]
    d = mid + rng.uniform(-spread, spread, (n, 3)) - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return o.astype(np.float32), d.astype(np.float32)


def mi_dict(shape: dict) -> dict:
    return {k: mi.TensorXf(v) if isinstance(v, np.ndarray) else v for k, v in shape.items()}


def trace_both(shape: dict, o, d, accel="auto"):
    """pbr's and Mitsuba's hits: dicts of t, p, n, uv (N, k) and prim. A rectangle far out of
    the rays' way puts triangles into pbr's scene (Embree's, with accel auto)."""
    far = {"type": "rectangle", "to_world": Transform.translate([1e4, 1e4, 1e4])}
    ours = pbr.load_dict({"type": "scene", "e": shape, "far": far}, accel=accel)
    theirs = mi.load_dict({"type": "scene", "e": mi_dict(shape)})
    n = len(o)
    si = ours.ray_intersect(Ray(jt.Array3f(*o.T), jt.Array3f(*d.T), jt.Float(np.full(n, np.inf, np.float32))))
    msi = theirs.ray_intersect(mi.Ray3f(mi.Point3f(*o.T), mi.Vector3f(*d.T)))
    a = {"t": np.array(si.t), "p": np.array(si.p).T, "n": np.array(si.n).T, "uv": np.array(si.uv).T,
         "prim": np.array(si.prim)}
    b = {"t": np.array(msi.t), "p": np.array(msi.p).T, "n": np.array(msi.n).T, "uv": np.array(msi.uv).T,
         "prim": np.array(msi.prim_index)}
    return a, b, ours, theirs


def float64_hits(data, extent, o, d):
    """Nearest t > 0 of rays from outside each ellipsoid, float64 (inf on a miss or from inside)."""
    best = np.full(len(o), np.inf)
    o, d = o.astype(np.float64), d.astype(np.float64)
    for row in data.astype(np.float64):
        c, s, (x, y, z, w) = row[:3], row[3:6] * extent, row[6:]
        rot = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        ol, dl = ((o - c) @ rot) / s, (d @ rot) / s
        a, b, cc = (dl * dl).sum(1), 2 * (ol * dl).sum(1), (ol * ol).sum(1) - 1
        disc = b * b - 4 * a * cc
        with np.errstate(invalid="ignore"):
            t0 = (-b - np.sqrt(disc)) / (2 * a)
        ok = (disc >= 0) & (t0 > 0)
        best = np.where(ok & (t0 < best), t0, best)
    return best


def assert_hits_agree(a, b, rel_t, rel_p, tol_n, tol_uv=None):
    """Same hit masks and primitives; t, p, n (and uv) agree within the tolerances at the
    median, within 50 times them on 99 % of the common hits (grazing rays amplify float32
    rounding in both renderers: test_ellipsoids_hits_match_mitsuba shows Mitsuba's own error
    against float64 there to be as large)."""
    hit_a, hit_b = np.isfinite(a["t"]), np.isfinite(b["t"])
    assert 0.3 < hit_a.mean() < 0.95
    assert np.mean(hit_a == hit_b) >= 0.999
    both = hit_a & hit_b
    assert np.array_equal(a["prim"][both], b["prim"][both])
    scale = np.maximum(1.0, b["t"][both])
    checks = [("t", np.abs(a["t"][both] - b["t"][both]) / scale, rel_t),
              ("p", np.abs(a["p"][both] - b["p"][both]).max(1) / scale, rel_p),
              ("n", np.abs(a["n"][both] - b["n"][both]).max(1), tol_n)]
    if tol_uv is not None:
        checks.append(("uv", np.abs(a["uv"][both] - b["uv"][both]).max(1), tol_uv))
    for name, err, tol in checks:
        assert np.median(err) <= tol, (name, np.median(err))
        assert np.quantile(err, 0.99) <= 50 * tol, (name, np.quantile(err, 0.99))


@pytest.mark.slow
@pytest.mark.parametrize("seed, accel", [(1, "bvh"), (2, "auto")])
def test_ellipsoids_hits_match_mitsuba(seed, accel):
    data = random_set(seed)
    o, d = random_rays(seed + 10, data[:, :3])
    a, b, ours, theirs = trace_both({"type": "ellipsoids", "data": data, "extent": 1.5}, o, d, accel)
    assert_hits_agree(a, b, rel_t=2e-6, rel_p=2e-6, tol_n=2e-5)
    assert np.all(a["uv"] == 0) and np.all(b["uv"] == 0)
    # no ray from a center hits its own ellipsoid (culled); and pbr is as close to float64 as Mitsuba
    t64 = float64_hits(data, 1.5, o, d)
    both = np.isfinite(a["t"]) & np.isfinite(t64)
    assert np.mean(np.isfinite(a["t"]) == np.isfinite(t64)) >= 0.999
    err_a = np.abs(a["t"][both] - t64[both])
    err_b = np.abs(b["t"][both] - t64[both])
    for q in (0.5, 0.99, 1.0):
        assert np.quantile(err_a, q) <= 2.0 * np.quantile(err_b, q) + 1e-6, q
    lo, hi = ours.shapes[0].bbox()
    box = theirs.shapes()[0].bbox()
    assert ours.shapes[0].kind == "ellipsoids"
    assert np.allclose(lo, np.array(box.min), atol=1e-5) and np.allclose(hi, np.array(box.max), atol=1e-5)


@pytest.mark.slow
@pytest.mark.parametrize("shell, rel_t, accel", [("box", 2e-6, "bvh"), ("uv_sphere", 2e-6, "auto"),
                                                  ("ico_sphere", 2e-5, "auto")])
def test_ellipsoidsmesh_hits_match_mitsuba(shell, rel_t, accel):
    """Built-in shells: pbr computes the vertices that Mitsuba lists to six digits (ico_sphere's
    differ by up to 1e-5 of the radius, whence its looser bounds) and builds their triangles by
    rule: the same surfaces, so t, p, n and the ellipsoid index agree; the barycentric uv is
    of pbr's own triangles (compared on a nested mesh shell below)."""
    data = random_set(3)
    o, d = random_rays(13, data[:, :3])
    a, b, ours, theirs = trace_both({"type": "ellipsoidsmesh", "data": data, "extent": 2.0, "shell": shell},
                                    o, d, accel)
    assert_hits_agree(a, b, rel_t=rel_t, rel_p=rel_t, tol_n=10 * rel_t)
    lo, hi = ours.shapes[0].bbox()
    box = theirs.shapes()[0].bbox()
    assert np.allclose(lo, np.array(box.min), atol=1e-4) and np.allclose(hi, np.array(box.max), atol=1e-4)


@pytest.mark.slow
def test_ellipsoidsmesh_with_a_mesh_shell_matches_mitsuba(tmp_path):
    """A nested mesh as the shell: the same vertices in both, so t, p, n and uv (barycentrics)
    agree to float32 rounding."""
    v, f = ico_sphere()
    path = tmp_path / "shell.ply"
    write_ply(path, MeshData((1.3 * v).astype(np.float32), f.astype(np.uint32), None, None, "shell"))
    data = random_set(4)
    o, d = random_rays(14, data[:, :3])
    a, b, _, _ = trace_both({"type": "ellipsoidsmesh", "data": data, "extent": 1.0,
                             "shell": {"type": "ply", "filename": str(path)}}, o, d)
    assert_hits_agree(a, b, rel_t=1e-6, rel_p=1e-6, tol_n=1e-6, tol_uv=1e-6)


CENTER = np.array([[0.2, -0.1, 0.3]])


def one_ellipsoid(scale, kind="ellipsoids", extent=1.0, **more):
    data = np.array([[0.2, -0.1, 0.3, *scale, 0.0, 0.0, 0.0, 1.0]], np.float32)
    return pbr.load_dict({"type": "scene", "e": {"type": kind, "data": data, "extent": extent, **more}})


def trace(scene, o, d):
    n = len(o)
    si = scene.ray_intersect(Ray(jt.Array3f(*o.T), jt.Array3f(*d.T), jt.Float(np.full(n, np.inf, np.float32))))
    return np.array(si.t), np.array(si.n).T, np.array(si.prim)


@pytest.mark.slow
def test_round_ellipsoid_is_a_sphere():
    """scale (r, r, r), extent e: the sphere of radius r e, by the sphere shape and in closed form;
    bounds c ± r e; rays from inside miss (back faces culled)."""
    r, e = 0.4, 1.5
    ell = one_ellipsoid((r, r, r), extent=e)
    sph = pbr.load_dict({"type": "scene", "s": {"type": "sphere", "center": [0.2, -0.1, 0.3], "radius": r * e}})
    o, d = random_rays(7, CENTER, 2000, spread=0.6)
    outside = np.linalg.norm(o - [0.2, -0.1, 0.3], axis=1) > r * e
    t_e, n_e, prim = trace(ell, o, d)
    t_s, n_s, _ = trace(sph, o, d)
    assert np.all(np.isinf(t_e[~outside])) and np.all(np.isfinite(t_s[~outside]))
    hit = np.isfinite(t_s) & outside
    assert np.array_equal(np.isfinite(t_e), hit)
    assert np.allclose(t_e[hit], t_s[hit], rtol=1e-5, atol=1e-5)
    assert np.allclose(n_e[hit], n_s[hit], atol=1e-4)
    assert np.all(prim[hit] == 0)
    # closed form: |o + t d − c| = R
    f = o[hit].astype(np.float64) - [0.2, -0.1, 0.3]
    dd = d[hit].astype(np.float64)
    b = (f * dd).sum(1)
    t64 = -b - np.sqrt(b * b - (f * f).sum(1) + (r * e) ** 2)
    assert np.allclose(t_e[hit], t64, rtol=1e-5, atol=1e-5)
    lo, hi = ell.shapes[0].bbox()
    assert np.allclose(lo, np.array([0.2, -0.1, 0.3]) - r * e, atol=1e-6)
    assert np.allclose(hi, np.array([0.2, -0.1, 0.3]) + r * e, atol=1e-6)


def test_extent_scales_the_ellipsoid():
    o, d = random_rays(8, CENTER, 2000, spread=0.6)
    t1, n1, _ = trace(one_ellipsoid((0.2, 0.5, 0.3), extent=2.0), o, d)
    t2, n2, _ = trace(one_ellipsoid((0.4, 1.0, 0.6), extent=1.0), o, d)
    assert np.array_equal(np.isfinite(t1), np.isfinite(t2)) and np.isfinite(t1).mean() > 0.3
    hit = np.isfinite(t1)
    assert np.allclose(t1[hit], t2[hit], rtol=1e-6, atol=1e-6)


def test_mesh_shell_encloses_the_ellipsoid():
    """Every vertex and face centroid of the shell lies on or outside the ellipsoid, the nearest
    ones on it; the icosphere, whose faces are nearest at their centroids, then encloses the
    ellipsoid: its hits lie on or before the analytic ones. (The box's faces, nearest on an
    edge, cut into it, as in Mitsuba.)"""
    scale = (0.3, 0.5, 0.2)
    o, d = random_rays(9, CENTER, 2000, spread=0.6)
    t_a, _, _ = trace(one_ellipsoid(scale), o, d)
    for shell in ("box", "ico_sphere", "uv_sphere"):
        shape = one_ellipsoid(scale, "ellipsoidsmesh", shell=shell).shapes[0]
        p = shape.positions.astype(np.float64)
        u = (p - [0.2, -0.1, 0.3]) / scale
        centroids = u[shape.faces].mean(axis=1)
        assert np.linalg.norm(u, axis=1).min() >= 1 - 1e-6
        assert abs(min(np.linalg.norm(u, axis=1).min(), np.linalg.norm(centroids, axis=1).min()) - 1) < 1e-6
        if shell != "ico_sphere":
            continue
        t_m, _, _ = trace(one_ellipsoid(scale, "ellipsoidsmesh", shell=shell), o, d)
        both = np.isfinite(t_a)
        assert np.all(np.isfinite(t_m[both]))
        assert np.all(t_m[both] <= t_a[both] * (1 + 1e-6) + 1e-6)


@pytest.mark.slow
def test_attributes_read_through_mesh_attribute_match_mitsuba():
    """face_w (1 component) by eval_1, face_c (3) by eval_3, at the hits of both renderers;
    a texture eval (colour) is refused, where Mitsuba's ellipsoids give 0."""
    data = random_set(5)
    rng = np.random.default_rng(5)
    w = rng.uniform(0, 1, (len(data), 1)).astype(np.float32)
    c = rng.uniform(0, 1, (len(data), 3)).astype(np.float32)
    bsdf = {"type": "blendbsdf", "weight": {"type": "mesh_attribute", "name": "face_w"},
            "a": {"type": "diffuse", "reflectance": {"type": "mesh_attribute", "name": "face_c"}},
            "b": {"type": "diffuse"}}
    o, d = random_rays(15, data[:, :3], 2000)
    for kind in ("ellipsoids", "ellipsoidsmesh"):
        shape = {"type": kind, "data": data, "face_w": w, "face_c": c, "bsdf": bsdf}
        ours = pbr.load_dict({"type": "scene", "e": shape})
        theirs = mi.load_dict({"type": "scene", "e": mi_dict({k: v for k, v in shape.items() if k != "bsdf"})})
        n = len(o)
        si = ours.ray_intersect(Ray(jt.Array3f(*o.T), jt.Array3f(*d.T), jt.Float(np.full(n, np.inf, np.float32))))
        msi = theirs.ray_intersect(mi.Ray3f(mi.Point3f(*o.T), mi.Vector3f(*d.T)))
        ms = theirs.shapes()[0]
        hit = np.isfinite(np.array(si.t)) & np.isfinite(np.array(msi.t))
        assert hit.mean() > 0.3
        ours_w = np.array(si.eval_attribute_1("face_w", si.is_valid()))
        ours_c = np.array(si.eval_attribute_3("face_c", si.is_valid())).T
        theirs_w = np.array(ms.eval_attribute_1("face_w", msi, msi.is_valid()))
        theirs_c = np.array(ms.eval_attribute_3("face_c", msi, msi.is_valid())).T
        assert np.array_equal(ours_w[hit], theirs_w[hit]) and np.array_equal(ours_c[hit], theirs_c[hit])
        assert np.array_equal(ours_w[hit], w[np.array(si.prim)[hit], 0])
        assert np.all(np.array(ms.eval_attribute("face_c", msi, msi.is_valid())) == 0)
        with pytest.raises(SceneError, match="face_c.*colour"):
            si.eval_attribute("face_c", si.is_valid())


def write_3dg_ply(path, rows: np.ndarray, names):
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {len(rows)}"]
    header += [f"property float {n}" for n in names] + ["end_header"]
    path.write_bytes(("\n".join(header) + "\n").encode() + rows.astype("<f4").tobytes())


def gaussian_ply(path, rng, n=12):
    """A 3D Gaussian splatting PLY of n splats with SH degree 1 (f_dc 3, f_rest 9)."""
    names = (["x", "y", "z", "nx", "ny", "nz"] + [f"f_dc_{i}" for i in range(3)] + [f"f_rest_{i}" for i in range(9)]
             + ["opacity"] + [f"scale_{i}" for i in range(3)] + [f"rot_{i}" for i in range(4)])
    rows = np.concatenate([rng.uniform(-1, 1, (n, 3)), np.zeros((n, 3)), rng.normal(size=(n, 12)),
                           rng.normal(size=(n, 1)) * 3, np.log(rng.uniform(0.05, 0.3, (n, 3))),
                           rng.normal(size=(n, 4))], axis=1)
    rows[0, 18] = -6.0          # opacity 0.0025 < 0.01: no adaptive extent
    write_3dg_ply(path, rows, names)


def test_gaussian_splatting_ply_matches_mitsuba(tmp_path):
    """Centers, scales and quaternions (with scale_factor and a rotating, scaling to_world), the
    reordered sh_coeffs, sigmoid opacities, adaptive extents and the bounds, as Mitsuba loads them."""
    path = tmp_path / "splats.ply"
    gaussian_ply(path, np.random.default_rng(6))
    to_world = Transform.translate([0.3, 0.1, -0.2]) @ Transform.rotate(
        np.array([1.0, 2.0, 0.5]) / math.sqrt(5.25), 35) @ Transform.scale(1.7)
    shape = {"type": "ellipsoids", "filename": str(path), "scale_factor": 0.8, "extent_adaptive_clamping": True}
    ours = pbr.load_dict({"type": "scene", "e": {**shape, "to_world": to_world}}).shapes[0]
    theirs = mi.load_dict({"type": "scene", "e": {**shape, "to_world": mi.ScalarTransform4f(to_world.matrix.tolist())}})
    params = mi.traverse(theirs.shapes()[0])
    e = ours.ellipsoids
    mine = np.concatenate([e.centers, e.scales, e.quats], axis=1)
    theirs_data = np.array(params["data"]).reshape(-1, 10)
    assert np.allclose(mine[:, :6], theirs_data[:, :6], rtol=1e-5, atol=1e-6)
    q_sign = np.sign((mine[:, 6:] * theirs_data[:, 6:]).sum(1, keepdims=True))
    assert np.allclose(mine[:, 6:] * q_sign, theirs_data[:, 6:], atol=1e-5)
    assert np.array_equal(e.attributes["sh_coeffs"].ravel(), np.array(params["sh_coeffs"]))
    assert np.allclose(e.attributes["opacities"].ravel(), np.array(params["opacities"]), rtol=1e-6)
    lo, hi = ours.bbox()
    box = theirs.shapes()[0].bbox()
    assert np.allclose(lo, np.array(box.min), atol=1e-4) and np.allclose(hi, np.array(box.max), atol=1e-4)
    assert not e.valid().all() and e.valid().any()       # some opacities < 0.01: extents NaN


def test_generic_ply_attributes_match_mitsuba(tmp_path):
    rng = np.random.default_rng(7)
    names = ["x", "y", "z", "nx", "ny", "nz", "face_mix_0", "face_rgb_0", "face_rgb_1", "face_rgb_2",
             "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"]
    rows = np.concatenate([rng.normal(size=(5, 10)), np.log(rng.uniform(0.1, 0.5, (5, 3))),
                           rng.normal(size=(5, 4))], axis=1)
    path = tmp_path / "generic.ply"
    write_3dg_ply(path, rows, names)
    ours = pbr.load_dict({"type": "scene", "e": {"type": "ellipsoidsmesh", "filename": str(path)}}).shapes[0]
    params = mi.traverse(mi.load_dict({"type": "scene", "e": {"type": "ellipsoidsmesh", "filename": str(path)}}).shapes()[0])
    attrs = ours.ellipsoids.attributes
    assert sorted(attrs) == ["face_mix", "face_rgb"]
    for k in attrs:
        assert np.array_equal(attrs[k].ravel(), np.array(params[k]))


DATA = random_set(11, 3)
BAD = {
    "data_width": ({"data": DATA[:, :9]}, "'data'.*shape", True),
    "data_flat": ({"data": DATA.ravel()[:25]}, "'data'.*multiple of 10", True),
    "centers_width": ({"centers": DATA[:, :2], "scales": DATA[:, 3:6], "quaternions": DATA[:, 6:]}, "'centers'", True),
    "quats_width": ({"centers": DATA[:, :3], "scales": DATA[:, 3:6], "quaternions": DATA[:, 6:9]}, "'quaternions'", True),
    "rows": ({"centers": DATA[:2, :3], "scales": DATA[:, 3:6], "quaternions": DATA[:, 6:]}, "same number of rows", True),
    "both": ({"data": DATA, "centers": DATA[:, :3]}, "both 'data' and 'centers'", True),
    "none": ({"extent": 2.0}, "must specify either", True),
    "scale_factor": ({"data": DATA, "scale_factor": 2.0}, "'scale_factor'", True),
    "attribute_1d": ({"data": DATA, "face_x": np.ones(5, np.float32)}, "'face_x'.*2-dimensional", True),
    "attribute_rows": ({"data": DATA, "face_x": np.ones((4, 1), np.float32)}, "'face_x'.*same number", True),
    "negative_scale": ({"data": DATA * np.array([1, 1, 1, 1, -1, 1, 1, 1, 1, 1], np.float32)}, "columns 3-5.*> 0", False),
    "zero_quaternion": ({"data": DATA * np.array([1] * 6 + [0] * 4, np.float32)}, "quaternion.*norm 0", False),
    "non_unit_quaternion": ({"data": DATA * np.array([1] * 6 + [2] * 4, np.float32)}, "quaternion.*norm 2", False),
    "extent": ({"data": DATA, "extent": 0.0}, "'extent' must be > 0", False),
}


@pytest.mark.parametrize("kind", ["ellipsoids", "ellipsoidsmesh"])
@pytest.mark.parametrize("case", BAD)
def test_bad_input(kind, case):
    params, message, mitsuba_refuses = BAD[case]
    with pytest.raises(SceneError, match=message):
        pbr.load_dict({"type": "scene", "e": {"type": kind, **params}})
    if mitsuba_refuses:
        with pytest.raises(Exception):
            mi.load_dict({"type": "scene", "e": mi_dict({"type": kind, **params})})


def test_bad_shell_and_emitter():
    with pytest.raises(SceneError, match="'shell' must be one of"):
        pbr.load_dict({"type": "scene", "e": {"type": "ellipsoidsmesh", "data": DATA, "shell": "cube"}})
    with pytest.raises(SceneError, match="cannot be an area emitter"):
        pbr.load_dict({"type": "scene", "e": {"type": "ellipsoids", "data": DATA,
                                              "emitter": {"type": "area"}}})
    film = {"type": "hdrfilm", "width": 1, "height": 1, "rfilter": {"type": "box"}}
    with pytest.raises(SceneError, match="cannot be a sensor's shape"):
        pbr.load_dict({"type": "scene", "e": {"type": "ellipsoidsmesh", "data": DATA,
                                              "sensor": {"type": "irradiancemeter", "film": film}}})


def test_mitsuba_tensors_are_tensor_parameters():
    """A scene dict may give mi.TensorXf (a JIT variant's) as Mitsuba's load_dict takes it."""
    a = pbr.load_dict({"type": "scene", "e": {"type": "ellipsoids", "data": DATA}}).shapes[0]
    b = pbr.load_dict({"type": "scene", "e": {"type": "ellipsoids", "data": mi.TensorXf(DATA),
                                              "face_a": mi.TensorXf(DATA[:, :2])}}).shapes[0]
    assert np.array_equal(a.ellipsoids.centers, b.ellipsoids.centers)
    assert np.array_equal(b.attributes["face_a"], DATA[:, :2])
