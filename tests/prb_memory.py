"""Child process for tests/test_prb.py: the peak memory of a backward pass of a `prb` render.

    python tests/prb_memory.py MAX_DEPTH SIZE SPP  ->  prints "peak_mib rendered_mib"

The scene is tests/ad_scenes.py's inside a closed diffuse sphere, so that paths run to the
depth limit; the peak is this process's VmHWM (benchmarks.memory), read after the primal
render (rendered_mib: imports, scene, compiled kernels) and after the backward pass.
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path[:0] = [str(Path(__file__).resolve().parent.parent), str(Path(__file__).resolve().parent)]

import pbr  # noqa: E402  (before drjit: pbr chooses the libLLVM)
import drjit as dr  # noqa: E402
from ad_scenes import KEYS, scene_dict  # noqa: E402
from benchmarks.memory import peak_rss_mib  # noqa: E402
from pbr.core.transform import Transform  # noqa: E402


def main(max_depth: int, size: int, spp: int) -> None:
    d = scene_dict(Transform, "prb", max_depth=max_depth, size=size, spp=spp)
    d["shell"] = {"type": "sphere", "radius": 6.0,
                  "bsdf": {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": 0.8}}}
    scene = pbr.load_dict(d)
    params = pbr.traverse(scene)
    key = KEYS["albedo"]
    dr.enable_grad(params[key])
    params.update()
    image = pbr.render(scene, params=params, seed=1)
    dr.eval(image)
    rendered = peak_rss_mib()
    dr.backward(dr.sum(image, axis=None))
    g = dr.grad(params[key])
    dr.eval(g)
    print(f"{peak_rss_mib():.1f} {rendered:.1f}")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:4]))
