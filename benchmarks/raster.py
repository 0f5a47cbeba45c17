"""pbr.raster timings: the 1 M-triangle terrain at 1024² with MSAA 4, and the Cornell box at 512².

    flock /tmp/pbr/heavy.lock .venv/bin/python -m benchmarks.raster [--repeats 5]

Each case is rendered once to compile its kernels (and build the geometry and shadow maps,
which pbr.raster keeps per scene), then ``repeats`` times; the median wall time of a frame
is reported (dr.sync_thread() before the clock stops). Targets (issue 14): the terrain in
under 1 s, the Cornell box at ≥ 10 frames/s.
"""
from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import pbr  # noqa: F401  (configures Dr.Jit's LLVM before drjit is imported)
import drjit as dr

ROOT = Path(__file__).resolve().parent


def terrain_scene(res: int = 1024):
    from benchmarks.scenes import mesh_1m
    from pbr.core.transform import Transform
    path = mesh_1m.ensure()
    to_world = Transform.scale([1.2, 1.2, 1.2]) @ Transform.rotate([1, 0, 0], -90)
    return pbr.load_dict({
        "type": "scene",
        "sensor": {"type": "perspective", "fov": 45,
                   "to_world": Transform.lookat([0, 1.6, 2.4], [0, 0, 0], [0, 1, 0]).matrix.tolist(),
                   "film": {"type": "hdrfilm", "width": res, "height": res}},
        "terrain": {"type": "ply", "filename": str(path), "to_world": to_world.matrix.tolist(),
                    "bsdf": {"type": "phong", "diffuse_reflectance": {"type": "rgb", "value": [0.5, 0.45, 0.35]},
                             "specular_reflectance": {"type": "rgb", "value": [0.2, 0.2, 0.2]}, "exponent": 40}},
        "sun": {"type": "directional", "direction": [0.5, -1.0, -0.4], "irradiance": {"type": "rgb", "value": [2, 2, 2]}},
    })


def cbox_scene(res: int = 512):
    return pbr.load_file(str(ROOT / "scenes" / "cbox.xml"), res=str(res))


def time_frames(fn, repeats: int) -> list[float]:
    fn()
    dr.sync_thread()
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        dr.sync_thread()
        out.append(time.perf_counter() - t0)
    return out


def run(repeats: int = 5) -> dict:
    from pbr.raster import render
    from pbr.raster.pipeline import rasterize
    results = {}
    t0 = time.perf_counter()
    terrain = terrain_scene()
    results["terrain load (s)"] = time.perf_counter() - t0
    for label, kw in (("terrain 1024² MSAA 4, visibility only", None),
                      ("terrain 1024² MSAA 4, Phong + sun", dict(msaa=4, shading="phong")),
                      ("terrain 1024² MSAA 4, Phong + sun + shadow map", dict(msaa=4, shading="phong", shadows=True))):
        if kw is None:
            def fn():
                f = rasterize(terrain, msaa=4)
                dr.eval(f.zbuffer.keys)
        else:
            def fn(kw=kw):
                render(terrain, **kw)
        results[label] = statistics.median(time_frames(fn, repeats))
    cbox = cbox_scene()
    for label, kw in (("cbox 512² MSAA 1, Phong", dict(msaa=1, ambient=(0.2, 0.2, 0.2))),
                      ("cbox 512² MSAA 4, Phong", dict(msaa=4, ambient=(0.2, 0.2, 0.2)))):
        results[label] = statistics.median(time_frames(lambda kw=kw: render(cbox, **kw), repeats))
    return results


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    for k, v in run(args.repeats).items():
        extra = f"  ({1.0 / v:.1f} frames/s)" if k.startswith("cbox") else ""
        print(f"{k:52s} {v:8.3f} s{extra}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
