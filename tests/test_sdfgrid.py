"""The sdfgrid shape: hits, normals and shading frames against Mitsuba's sdfgrid for the same
rays and grid, hits against a float64 march along each ray through the trilinear SDF, the
tight voxel boxes, and bad input. (Mitsuba's sdfgrid has no area sampling, so neither has
pbr's: there is no sampling routine to test.)

Mitsuba 3.9.1 decodes a voxel's position with the z resolution in place of the x one
(``to_voxel_position``), so its sdfgrid misses most of the surface unless nx = nz; the
comparison with Mitsuba uses such grids, the march a grid with nx, ny, nz all different."""
import mitsuba as mi
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.errors import SceneError
from pbr.io.vol import write_vol
from pbr.ray import Ray
from pbr.core.transform import Transform
from pbr.shapes.sdfgrid import tight_boxes

mi.set_variant("llvm_ad_rgb")


def sdf_file(path, n=(20, 16, 24)):
    """A rounded box and a sphere, as an SDF on an (nx, ny, nz) grid over the unit cube; the
    box's faces are off the grid planes (a face on a grid plane is a zero set of measure
    zero up to float rounding, where hits are ill-defined)."""
    nx, ny, nz = n
    z, y, x = np.meshgrid(np.linspace(0, 1, nz), np.linspace(0, 1, ny), np.linspace(0, 1, nx), indexing="ij")
    q = np.abs(np.stack([x - 0.3471, y - 0.5132, z - 0.4917])) - np.array([0.1531, 0.2437, 0.1989])[:, None, None, None]
    box = np.linalg.norm(np.maximum(q, 0), axis=0) + np.minimum(q.max(axis=0), 0) - 0.05
    ball = np.sqrt((x - 0.75) ** 2 + (y - 0.45) ** 2 + (z - 0.5) ** 2) - 0.2
    write_vol(path, np.minimum(box, ball)[..., None].astype(np.float32))
    return path


TILTED = Transform.translate([0.3, -0.2, 0.1]) @ Transform.scale([1.3, 0.8, 1.1])


def rays(scene, n, seed=1):
    rng = np.random.default_rng(seed)
    lo, hi = scene.bbox()
    c = 0.5 * (lo + hi)
    o = rng.normal(size=(n, 3))
    o = c + 3 * o / np.linalg.norm(o, axis=1, keepdims=True)
    d = rng.uniform(lo, hi, (n, 3)) - o
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return o.astype(np.float32), d.astype(np.float32)


def trace(scene, o, d):
    n = len(o)
    return scene.ray_intersect(Ray(jt.Array3f(*o.T), jt.Array3f(*d.T), jt.Float(np.full(n, np.inf, np.float32))))


@pytest.mark.slow
@pytest.mark.parametrize("normals", ["analytic", "smooth"])
@pytest.mark.parametrize("to_world", ["identity", "tilted"])
def test_matches_mitsuba(tmp_path, normals, to_world):
    tw = TILTED if to_world == "tilted" else Transform()
    shape = {"type": "sdfgrid", "filename": str(sdf_file(tmp_path / "g.vol", (20, 16, 20))), "normals": normals}
    ours = pbr.load_dict({"type": "scene", "g": {**shape, "to_world": tw}})
    theirs = mi.load_dict({"type": "scene", "g": {**shape, "to_world": mi.ScalarTransform4f(tw.matrix.tolist())}})
    o, d = rays(ours, 6000)
    si = trace(ours, o, d)
    msi = theirs.ray_intersect(mi.Ray3f(mi.Point3f(*o.T), mi.Vector3f(*d.T)))
    t, mt = np.array(si.t, np.float64), np.array(msi.t, np.float64)
    hit, mhit = np.isfinite(t), np.array(msi.is_valid())
    assert 0.2 < hit.mean() < 0.9
    assert np.mean(hit == mhit) > 0.999
    both = hit & mhit
    assert np.mean(np.abs(t[both] - mt[both]) <= 1e-4 * np.maximum(1, mt[both])) > 0.999
    # Mitsuba numbers the occupied voxels by dr::scatter_inc across its threads (sdfgrid.cpp),
    # so its prim_index order varies from run to run: the same voxel must be hit, i.e. pbr's
    # and Mitsuba's indices must map one to one.
    ours_p, theirs_p = np.array(si.prim)[both], np.array(msi.prim_index)[both]
    pairs = np.unique(np.stack([ours_p, theirs_p], 1), axis=0)
    assert len(pairs) <= 1.001 * len(np.unique(ours_p)) and len(pairs) <= 1.001 * len(np.unique(theirs_p))
    assert len(np.unique(ours_p)) > 50
    # the frame's s flips where the shading normal's z changes sign (Duff et al.'s branch)
    away_from_branch = both & (np.abs(np.array(msi.sh_frame.n)[2]) > 1e-3)
    for ours_v, theirs_v, what, lanes in ((si.n, msi.n, "n", both), (si.sh_frame.n, msi.sh_frame.n, "shading n", both),
                                          (si.sh_frame.s, msi.sh_frame.s, "shading s", away_from_branch),
                                          (si.p, msi.p, "p", both)):
        err = np.abs(np.array(ours_v).T[lanes] - np.array(theirs_v).T[lanes]).max(axis=1)
        assert np.mean(err < 2e-4) > 0.999, f"{what}: max error {err.max():.2e}"


def trilinear(grid, g):
    """float64 trilinear interpolation of grid (nz, ny, nx) at grid coordinates g (k, 3), clamped."""
    nz, ny, nx = grid.shape
    res = np.array([nx, ny, nz])
    base = np.floor(g)
    w = g - base
    i0 = np.clip(base.astype(int), 0, res - 1)
    i1 = np.clip(base.astype(int) + 1, 0, res - 1)
    out = 0.0
    for c in range(8):
        b = [(c >> a) & 1 for a in range(3)]
        idx = [i1[:, a] if b[a] else i0[:, a] for a in range(3)]
        wt = np.prod([w[:, a] if b[a] else 1 - w[:, a] for a in range(3)], axis=0)
        out = out + grid[idx[2], idx[1], idx[0]] * wt
    return out


@pytest.mark.slow
def test_hits_match_a_march_through_the_sdf(tmp_path):
    """First sign change of the SDF along each ray (steps of 1/50 voxel, then bisection, in
    float64) against pbr's hit distance, for the tilted grid."""
    path = sdf_file(tmp_path / "g.vol")
    scene = pbr.load_dict({"type": "scene", "g": {"type": "sdfgrid", "filename": str(path), "to_world": TILTED}})
    grid = scene.shapes[0].grid.astype(np.float64)
    o, d = rays(scene, 1500, seed=4)
    t = np.array(trace(scene, o, d).t, np.float64)
    nz, ny, nx = grid.shape
    to_grid = np.diag([nx - 1.0, ny - 1.0, nz - 1.0, 1.0]) @ np.linalg.inv(TILTED.matrix)
    go = o.astype(np.float64) @ to_grid[:3, :3].T + to_grid[:3, 3]
    gd = d.astype(np.float64) @ to_grid[:3, :3].T
    ts = np.arange(0, 8, 1 / (50 * max(nx, ny, nz)))
    t_ref = np.full(len(o), np.inf)
    for i in range(len(o)):
        g = go[i] + ts[:, None] * gd[i]
        inside = np.all((g >= 0) & (g <= np.array([nx, ny, nz]) - 1), axis=1)
        f = np.where(inside, trilinear(grid, g), 1.0)
        k = np.flatnonzero(f <= 0)
        if k.size == 0:
            continue
        a, b = ts[max(k[0] - 1, 0)], ts[k[0]]
        for _ in range(40):
            m = 0.5 * (a + b)
            fm = trilinear(grid, (go[i] + m * gd[i])[None])[0]
            a, b = (m, b) if fm > 0 else (a, m)
        t_ref[i] = b
    hit, ref = np.isfinite(t), np.isfinite(t_ref)
    assert hit.mean() > 0.2
    assert np.mean(hit == ref) > 0.995          # rays grazing the surface may differ
    both = hit & ref
    assert np.mean(np.abs(t[both] - t_ref[both]) < 1e-3) > 0.995


def test_tight_boxes_contain_the_surface():
    """Each occupied voxel's box holds the zero crossings of its edges; voxels of one sign are empty."""
    rng = np.random.default_rng(0)
    f = rng.normal(size=(5000, 8)).astype(np.float32)
    f[:100] = np.abs(f[:100])
    occupied, lo, hi = tight_boxes(f)
    assert not occupied[:100].any() and occupied[100:].mean() > 0.9
    pos = np.array([[i & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], float)
    for v in np.flatnonzero(occupied)[:500]:
        for c1 in range(8):
            for s in range(3):
                c2 = c1 | (1 << s)
                if c1 == c2 or f[v, c1] * f[v, c2] > 0 or f[v, c1] == f[v, c2]:
                    continue
                x = pos[c1] + f[v, c1] / (f[v, c1] - f[v, c2]) * (pos[c2] - pos[c1])
                assert np.all(x >= lo[v] - 1e-6) and np.all(x <= hi[v] + 1e-6)
    assert np.all(lo[occupied] >= 0) and np.all(hi[occupied] <= 1)


def test_bad_input_is_named(tmp_path):
    good = str(sdf_file(tmp_path / "g.vol", (4, 4, 4)))
    three = tmp_path / "rgb.vol"
    write_vol(three, np.ones((4, 4, 4, 3), np.float32))
    positive = tmp_path / "pos.vol"
    write_vol(positive, np.ones((4, 4, 4, 1), np.float32))
    flat = tmp_path / "flat.vol"
    write_vol(flat, -np.ones((1, 4, 4, 1), np.float32))

    def load(**kw):
        return pbr.load_dict({"type": "scene", "g": {"type": "sdfgrid", **kw}})

    with pytest.raises(SceneError, match=r"rgb\.vol.*has 3 channels, expected 1"):
        load(filename=str(three))
    with pytest.raises(SceneError, match=r"non-empty voxel"):
        load(filename=str(positive))
    with pytest.raises(SceneError, match=r"at least 2 values"):
        load(filename=str(flat))
    with pytest.raises(SceneError, match=r"invalid normals mode 'bumpy'"):
        load(filename=good, normals="bumpy")
    with pytest.raises(SceneError, match=r"filename"):
        load()
    with pytest.raises(SceneError, match=r"area emitter"):
        load(filename=good, emitter={"type": "area", "radiance": 1.0})
