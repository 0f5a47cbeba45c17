"""Analytic checks of the transport: closed furnace, directly seen emitters, diffuse energy conservation."""
import math

import drjit as dr
import numpy as np
import pytest

import pbr
from pbr import jit as jt


def camera(fov=60.0, origin=(0, 0, 0), target=(0, 0, 1), up=(0, 1, 0), res=32, filt="box", spp=16):
    from pbr.core.transform import Transform
    return {"type": "perspective", "fov": fov,
            "to_world": Transform.lookat(origin, target, up),
            "film": {"type": "hdrfilm", "width": res, "height": res, "rfilter": {"type": filt}},
            "sampler": {"type": "independent", "sample_count": spp}}


def furnace_scene(albedo, Le, max_depth=-1):
    return pbr.load_dict({
        "type": "scene",
        "integrator": {"type": "path", "max_depth": max_depth},
        "sensor": camera(),
        "shell": {"type": "sphere", "radius": 2.0, "flip_normals": True,
                  "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": albedo}},
                  "emitter": {"type": "area", "radiance": {"type": "rgb", "value": Le}}},
    })


@pytest.mark.parametrize("albedo", [0.0, 0.5, 0.8])
def test_closed_furnace(albedo):
    """Inside a closed diffuse shell of albedo a emitting Le: L = Le / (1 − a) everywhere."""
    Le = np.array([1.0, 0.5, 2.0])
    scene = furnace_scene([albedo] * 3, Le.tolist())
    spp = 64
    img = np.asarray(pbr.render(scene, spp=spp, seed=1))
    expected = Le / (1 - albedo)
    mean = img.reshape(-1, 3).mean(0)
    # standard error of the image mean from the pixel-to-pixel spread (pixels are independent)
    se = img.reshape(-1, 3).std(0) / math.sqrt(img.shape[0] * img.shape[1])
    assert np.all(np.isfinite(img))
    if albedo == 0:
        assert np.allclose(img, Le, rtol=1e-6)
    else:
        assert np.all(np.abs(mean - expected) < 4 * se + 1e-6), (mean, expected, se)
        assert np.all(np.abs(mean / expected - 1) < 0.01)


@pytest.mark.slow
def test_furnace_truncated_depth():
    """With max_depth = k, the shell gives Le · Σ_{j<k} a^j (geometric series, no RR bias)."""
    a, k = 0.5, 3
    scene = furnace_scene([a] * 3, [1.0] * 3, max_depth=k)
    img = np.asarray(pbr.render(scene, spp=64, seed=2))
    expected = sum(a ** j for j in range(k))
    assert abs(img.mean() / expected - 1) < 0.01


def test_emitter_seen_directly_is_exact():
    """A rectangle emitter filling the view returns exactly its radiance at every sample."""
    from pbr.core.transform import Transform
    Le = [3.0, 2.0, 0.25]
    scene = pbr.load_dict({
        "type": "scene", "integrator": {"type": "path"}, "sensor": camera(fov=30),
        "wall": {"type": "rectangle", "to_world": Transform.translate([0, 0, 2]) @ Transform.scale(10)
                 @ Transform.rotate([0, 1, 0], 180),
                 "emitter": {"type": "area", "radiance": {"type": "rgb", "value": Le}},
                 "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0, 0, 0]}}},
    })
    img = np.asarray(pbr.render(scene, spp=4))
    assert np.allclose(img, np.array(Le, np.float32), rtol=1e-6)


def test_one_sided_emitter_is_black_from_behind():
    from pbr.core.transform import Transform
    scene = pbr.load_dict({
        "type": "scene", "integrator": {"type": "path"}, "sensor": camera(fov=30),
        "wall": {"type": "rectangle", "to_world": Transform.translate([0, 0, 2]) @ Transform.scale(10),
                 "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [1, 1, 1]}},
                 "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0, 0, 0]}}},
    })
    img = np.asarray(pbr.render(scene, spp=4))
    assert np.all(img == 0)


def test_diffuse_sample_weight_conserves_energy():
    """f·cos/pdf of the diffuse BSDF equals its reflectance (≤ 1) for every sample."""
    from pbr.frame import Frame
    from pbr.interaction import SurfaceInteraction
    from pbr.bsdfs.base import BSDFContext
    scene = furnace_scene([0.7, 0.2, 1.0], [1, 1, 1])
    bsdf = scene.bsdfs[0]
    n = 10000
    rng = jt.PCG32(n)
    wi = dr.normalize(jt.Array3f(rng.next_float32() - 0.5, rng.next_float32() - 0.5, rng.next_float32() + 0.01))
    z3 = dr.zeros(jt.Array3f, n)
    si = SurfaceInteraction(dr.zeros(jt.Float, n), z3, jt.Array3f(0, 0, 1), Frame.from_normal(jt.Array3f(0, 0, 1)),
                            dr.zeros(jt.Array2f, n), z3, wi, dr.zeros(jt.UInt32, n), dr.zeros(jt.UInt32, n))
    bs, w = bsdf.sample(BSDFContext(), si, rng.next_float32(), jt.Array2f(rng.next_float32(), rng.next_float32()))
    w = np.array(w)
    assert np.all(w <= 1.0 + 1e-6)
    assert np.allclose(w, np.array([[0.7], [0.2], [1.0]]), atol=1e-6)
    f, pdf = bsdf.eval_pdf(BSDFContext(), si, bs.wo)
    assert np.allclose(np.array(f) / np.array(pdf), w, rtol=1e-5)
