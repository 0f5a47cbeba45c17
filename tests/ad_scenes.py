"""Small scenes for the differentiable-rendering tests, as dicts for pbr and for Mitsuba.

``scene_dict(T, integrator, ...)``: T builds the transforms (pbr.core.transform.Transform, or
mi.ScalarTransform4f): one dict, loaded by pbr.load_dict and mi.load_dict alike.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

SIZE = 12


#: The textured variant's texels: the floor's bitmap and the environment map.
FLOOR_TEXELS = (0.2 + 0.6 * np.abs(np.sin(np.arange(4 * 4 * 3, dtype=np.float32)))).reshape(4, 4, 3)
ENV_TEXELS = (0.3 + 0.5 * np.abs(np.cos(np.arange(4 * 8 * 3, dtype=np.float32)))).reshape(4, 8, 3)


def textured(d: dict, folder, floor=FLOOR_TEXELS, env_texels=ENV_TEXELS, tag="") -> dict:
    """d with the floor's albedo a bitmap and an environment map (EXR files in ``folder``)."""
    from pbr.image import write_exr
    tex, env = Path(folder) / f"floor{tag}.exr", Path(folder) / f"env{tag}.exr"
    write_exr(tex, np.asarray(floor, np.float32))
    write_exr(env, np.asarray(env_texels, np.float32))
    d["floor"]["bsdf"]["reflectance"] = {"type": "bitmap", "filename": str(tex)}
    d["env"] = {"type": "envmap", "filename": str(env), "scale": 0.5}
    return d


def scene_dict(T, integrator="prb", max_depth=3, size=SIZE, rfilter="box", spp=16, **integ):
    """A diffuse red floor and a rough metal sphere under a rectangular light."""
    lookat = T.look_at if hasattr(T, "look_at") else T.lookat
    return {
        "type": "scene",
        "integrator": {"type": integrator, "max_depth": max_depth, **integ},
        "sensor": {"type": "perspective", "fov": 40.0,
                   "to_world": lookat([0.0, 1.2, 3.5], [0.0, -0.3, 0.0], [0.0, 1.0, 0.0]),
                   "film": {"type": "hdrfilm", "width": size, "height": size, "rfilter": {"type": rfilter}},
                   "sampler": {"type": "independent", "sample_count": spp}},
        "floor": {"type": "rectangle",
                  "to_world": T.translate([0.0, -1.0, 0.0]) @ T.rotate([1.0, 0.0, 0.0], -90.0)
                  @ T.scale([2.0, 2.0, 2.0]),
                  "bsdf": {"type": "diffuse", "id": "red",
                           "reflectance": {"type": "rgb", "value": [0.7, 0.25, 0.15]}}},
        "ball": {"type": "sphere", "center": [0.2, -0.4, 0.0], "radius": 0.6,
                 "bsdf": {"type": "roughconductor", "id": "metal", "alpha": 0.3,
                          "distribution": "ggx"}},
        "light": {"type": "rectangle",
                  "to_world": T.translate([0.0, 1.5, 0.5]) @ T.rotate([1.0, 0.0, 0.0], 90.0)
                  @ T.scale([0.6, 0.6, 0.6]),
                  "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [6.0, 5.0, 4.0]}}},
    }


#: Where scene_dict holds each parameter's value (for scenes loaded with an edit).
PLACES = {"albedo": ("floor", "bsdf", "reflectance", "value"),
          "roughness": ("ball", "bsdf", "alpha"),
          "radiance": ("light", "emitter", "radiance", "value")}


def edited(d: dict, name: str, value) -> dict:
    """d with parameter ``name`` (PLACES) set to value."""
    *path, last = PLACES[name]
    node = d
    for k in path:
        node = node[k]
    node[last] = value
    return d


#: The parameters the gradient tests differentiate, and what they are.
KEYS = {"albedo": "floor.bsdf.reflectance.value",
        "roughness": "ball.bsdf.alpha.value",
        "radiance": "light.emitter.radiance.value"}
#: ... and of the textured variant.
TEXEL_KEYS = {"bitmap": "floor.bsdf.reflectance.data", "envmap": "env.data"}


def block_sums(images, block=4):
    """(n, H/block, W/block, C) sums over block × block pixels of (n, H, W, C) images."""
    a = np.asarray(images, np.float64)
    n, h, w, c = a.shape
    return a.reshape(n, h // block, block, w // block, block, c).sum(axis=(2, 4))


def z_scores(a, b, block=4):
    """Welch z of the block sums' means of two sets of independent images (seeds × H × W × C),
    flattened; blocks where neither set varies are left out."""
    sa, sb = block_sums(a, block), block_sums(b, block)
    var = sa.var(axis=0, ddof=1) / len(sa) + sb.var(axis=0, ddof=1) / len(sb)
    keep = var > 0
    return ((sa.mean(axis=0) - sb.mean(axis=0))[keep] / np.sqrt(var[keep])).ravel()


def consistent(z, p_min=1e-3) -> bool:
    """Whether z scores are standard normal draws: Σ z² against χ² with len(z) degrees of
    freedom (its upper tail above p_min)."""
    from scipy import stats
    return bool(stats.chi2.sf(float(np.sum(np.square(z))), len(z)) > p_min)
