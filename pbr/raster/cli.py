"""``pbr raster SCENE.xml -o OUT.exr|OUT.png [--msaa 4] [--shading flat|gouraud|phong] [--shadows]
[--shadow-resolution N] [--ambient L] [--texture-filter ewa]``."""
from __future__ import annotations

import argparse
import sys
import time

import pbr
from pbr.errors import SceneError
from pbr.raster import ShadowSettings, render


def main_raster(argv) -> int:
    ap = argparse.ArgumentParser(prog="pbr raster", description="rasterize a scene (pbr.raster.render)")
    ap.add_argument("scene")
    ap.add_argument("-o", "--output", required=True, help="output image, .exr or .png")
    ap.add_argument("--msaa", type=int, default=1, choices=(1, 4, 8), help="samples per pixel")
    ap.add_argument("--shading", default="phong", choices=("flat", "gouraud", "phong"))
    ap.add_argument("--shadows", action="store_true", help="shadow maps for point, spot and directional lights")
    ap.add_argument("--shadow-resolution", type=int, default=1024)
    ap.add_argument("--ambient", type=float, default=0.0, help="ambient radiance (grey)")
    ap.add_argument("--texture-filter", default="trilinear", choices=("none", "nearest", "bilinear", "trilinear", "ewa"),
                    help="bitmap filtering on mip pyramids ('none': the bitmap's own lookup)")
    ap.add_argument("-D", "--define", action="append", metavar="NAME=VALUE", help="override a <default> parameter")
    ap.add_argument("-q", "--quiet", action="store_true")
    args = ap.parse_args(argv)
    out = args.output
    if not out.lower().endswith((".exr", ".png")):
        print(f"pbr: error: output {out!r} must end in .exr or .png", file=sys.stderr)
        return 2
    params = {}
    for item in args.define or []:
        if "=" not in item:
            print(f"pbr: error: -D expects name=value, got {item!r}", file=sys.stderr)
            return 2
        k, v = item.split("=", 1)
        params[k.strip()] = v
    try:
        scene = pbr.load_file(args.scene, **params)
        t0 = time.perf_counter()
        img = render(scene, msaa=args.msaa, shading=args.shading, shadows=args.shadows,
                     ambient=(args.ambient,) * 3, shadow_settings=ShadowSettings(resolution=args.shadow_resolution),
                     texture_filter=args.texture_filter)
    except (SceneError, FileNotFoundError, ValueError) as e:
        print(f"pbr: error: {e}", file=sys.stderr)
        return 2
    seconds = time.perf_counter() - t0
    img.write(out)
    if not args.quiet:
        print(f"rasterized in {seconds:.2f} s -> {out}")
    return 0
