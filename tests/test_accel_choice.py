"""Choosing the accelerator: load_file/load_dict's accel=, the CLI's --accel, the fallback
to pbr's BVH, and both accelerators' hits on a whole scene."""
import subprocess
import sys

import drjit as dr
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.accel import embree, resolve_kind
from pbr.ray import Ray
from pbr.reference import REFERENCE_SCENES

needs_embree = pytest.mark.skipif(not embree.available()[0], reason=f"Embree: {embree.available()[1]}")


@needs_embree
def test_scene_hits_agree_between_accelerators():
    """shape_meshes (meshes, spheres, disks, cube): >= 99.9 % of random rays agree on whether
    and where (t to 1e-4 relative) they hit, and on what except at ties (the cube stands
    on the floor: both surfaces at the same t, either is right); occlusion likewise."""
    path = str(REFERENCE_SCENES / "shape_meshes" / "scene.xml")
    a, b = pbr.load_file(path, accel="embree"), pbr.load_file(path, accel="bvh")
    assert a.accel.kind == "embree" and b.accel.kind == "bvh"
    rng = np.random.default_rng(4)
    n = 100_000
    lo, hi = a.bbox()
    o = rng.uniform(lo - 1, hi + 1, (n, 3)).astype(np.float32)
    d = (rng.uniform(lo, hi, (n, 3)) - o).astype(np.float32)
    ray = Ray(jt.Array3f(*o.T), jt.Array3f(*d.T), jt.Float(np.full(n, np.inf, np.float32)))
    sa, sb = a.ray_intersect(ray), b.ray_intersect(ray)
    ta, tb = np.array(sa.t), np.array(sb.t)
    hit = np.isfinite(ta)
    with np.errstate(invalid="ignore"):
        close = np.abs(ta - tb) <= 1e-4 * np.maximum(tb, 1e-3)
        tie = np.abs(ta - tb) <= 1e-6 * tb
    same = (hit == np.isfinite(tb)) & (~hit | close)
    assert hit.mean() > 0.3
    assert same.mean() >= 0.999, same.mean()
    other_shape = hit & (np.array(sa.shape) != np.array(sb.shape))
    assert np.all(tie[other_shape]), "a different shape hit away from a tie"
    short = Ray(ray.o, ray.d, jt.Float(np.full(n, 0.5, np.float32)))
    oa, ob = np.array(a.ray_test(short)), np.array(b.ray_test(short))
    assert np.mean(oa == ob) >= 0.999


def test_bad_kind_and_fallback():
    with pytest.raises(ValueError, match="unknown accelerator 'kd'"):
        resolve_kind("kd")
    assert resolve_kind("bvh") == "bvh"
    assert resolve_kind("auto") == ("embree" if embree.available()[0] else "bvh")
    scene = pbr.load_dict({"type": "scene", "s": {"type": "sphere"}}, accel="bvh")
    assert scene.accel.kind == "bvh"
    dr.sync_thread()


@pytest.mark.slow
def test_cli_accel_option(tmp_path):
    out = tmp_path / "c.exr"
    for kind in ("bvh", "auto"):
        r = subprocess.run([sys.executable, "-m", "pbr", "render", str(REFERENCE_SCENES / "cbox" / "scene.xml"),
                            "-o", str(out), "--spp", "1", "-q", "--accel", kind], capture_output=True, text=True,
                           timeout=300)
        assert r.returncode == 0, r.stderr[-2000:]
        assert out.exists()
    r = subprocess.run([sys.executable, "-m", "pbr", "render", "x.xml", "--accel", "kd"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 2 and "--accel" in r.stderr
