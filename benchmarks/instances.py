"""Instancing: 10 000 instances of one mesh, pbr against Mitsuba, in fresh processes.

    flock /tmp/pbr/heavy.lock .venv/bin/python -m benchmarks.instances [--reps 2] [--count 10000]

Scenes over the same mesh (a bumpy icosphere, 20 480 triangles, PLY without normals: both
renderers compute the same angle-weighted vertex normals) on a floor under a constant sky:

- ``one``: the mesh once, no instancing (the memory of one copy);
- ``instances``: a shapegroup holding the mesh, placed by ``--count`` instances on a grid, each
  with its own scale and turn (205 M triangles for 10 000);
- ``instances_small``: the first ``--small`` of those instances (Mitsuba renders these);
- ``copies``: ``--copies`` separate meshes of the same file at the first instances' places (what
  the geometry costs when it is copied; too slow and large to build for 10 000 copies).

Each (scene, renderer) run is a new process (``--worker``: import, load, first render with its
JIT compilation, then ``--renders`` renders), alternating pbr and Mitsuba; reported: load time,
first render, median later render, peak resident memory (VmHWM) of the process.
Mitsuba's LLVM variant makes every instance a target of the kernel's virtual call to
compute_surface_interaction (about 100 IR operations each): it compiles and traces a kernel
that grows with the instance count (30 k operations for 300 instances; 88 s and 680 MiB for
the first render of 1000; past 10 GiB after 7 minutes for 10 000), so on ``instances`` it is
only loaded (``load_only``). Results go to benchmarks/results/instances.json and a Markdown
table on stdout.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from .memory import peak_rss_mib
from .scenes._common import cache_path, fmt, write_xml

RESULTS_DIR = Path(__file__).resolve().parent / "results"
REPO = RESULTS_DIR.parent.parent

MESH = "instances_mesh.ply"
SUBDIVISIONS = 5          # 20 480 triangles
SPACING = 0.5


def write_mesh() -> Path:
    from pbr.io import generate, write_ply
    mesh = generate.icosphere(SUBDIVISIONS, radius=1.0)
    p = np.asarray(mesh.positions, np.float64)
    bump = 1.0 + 0.15 * np.sin(3 * p[:, 0]) * np.sin(3 * p[:, 1]) * np.sin(3 * p[:, 2])
    mesh.positions = (p * bump[:, None]).astype(np.float32)
    mesh.normals, mesh.uvs = None, None
    path = cache_path(MESH)
    write_ply(path, mesh)
    return path


def placements(count: int, seed: int = 3) -> list[tuple[float, float, tuple[float, float, float]]]:
    """(scale, turn about y in degrees, translation) of each instance on a square grid."""
    rng = np.random.default_rng(seed)
    side = int(np.ceil(np.sqrt(count)))
    out = []
    for k in range(count):
        i, j = divmod(k, side)
        s = float(rng.uniform(0.12, 0.2))
        x, z = (i - side / 2) * SPACING, (j - side / 2) * SPACING
        out.append((s, float(rng.uniform(0, 360)), (x, s, z)))
    return out


def header(side: float) -> list[str]:
    far = max(2.0, 0.55 * side)
    return ['<default name="spp" value="16"/>',
            '<integrator type="path"><integer name="max_depth" value="3"/></integrator>',
            '<sensor type="perspective">',
            '    <float name="fov" value="50"/>',
            f'    <transform name="to_world"><lookat origin="{fmt((0.3 * far, 0.45 * far, 0.9 * far))}" '
            'target="0, 0, 0" up="0, 1, 0"/></transform>',
            '    <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>',
            '    <film type="hdrfilm"><integer name="width" value="128"/><integer name="height" value="96"/>',
            '        <string name="pixel_format" value="rgb"/><rfilter type="box"/></film>',
            '</sensor>',
            '<emitter type="constant"><rgb name="radiance" value="1, 1, 1"/></emitter>',
            '<bsdf type="diffuse" id="grey"><rgb name="reflectance" value="0.6, 0.55, 0.5"/></bsdf>',
            '<shape type="rectangle">',
            f'    <transform name="to_world"><rotate x="1" angle="-90"/><scale value="{fmt([side])}"/></transform>',
            '    <bsdf type="diffuse"><rgb name="reflectance" value="0.4, 0.4, 0.4"/></bsdf>',
            '</shape>']


def transform(s, angle, t) -> str:
    return (f'<transform name="to_world"><scale value="{s:.7g}"/><rotate y="1" angle="{angle:.7g}"/>'
            f'<translate value="{fmt(t)}"/></transform>')


def write_scenes(count: int, small: int, copies: int, mesh: Path) -> dict[str, Path]:
    """The scene files, all with the camera and floor of the full grid."""
    side = SPACING * np.ceil(np.sqrt(count)) / 2 + 1
    ply = f'<string name="filename" value="{mesh}"/><ref id="grey"/>'
    where = placements(count)
    group = [f'<shape type="shapegroup" id="obj"><shape type="ply">{ply}</shape></shape>']
    bodies = {
        "one": header(side) + [f'<shape type="ply">{ply}</shape>'],
        "instances": header(side) + group + [f'<shape type="instance"><ref id="obj"/>{transform(*p)}</shape>'
                                             for p in where],
        "instances_small": header(side) + group + [f'<shape type="instance"><ref id="obj"/>{transform(*p)}</shape>'
                                                   for p in where[:small]],
        "copies": header(side) + [f'<shape type="ply">{ply}{transform(*p)}</shape>' for p in where[:copies]],
    }
    return {name: write_xml(cache_path(f"instances_{name}.xml"), f"benchmarks/instances.py: {name}", body)
            for name, body in bodies.items()}


def measure(spec: dict) -> dict:
    """One run in this (fresh) process: import, load, first render, more renders; peak RSS."""
    t0 = time.perf_counter()
    if spec["engine"] == "pbr":
        import pbr as mod

        def render(scene, seed):
            return mod.render(scene, spp=spec["spp"], seed=seed, progress=False)   # synchronises
    else:
        import pbr  # noqa: F401  (selects the libLLVM that Dr.Jit loads)
        import mitsuba as mod
        import drjit as dr
        mod.set_variant("llvm_ad_rgb")

        def render(scene, seed):
            img = mod.render(scene, spp=spec["spp"], seed=seed)
            dr.eval(img)
            dr.sync_thread()
    t1 = time.perf_counter()
    scene = mod.load_file(spec["scene"])
    t2 = time.perf_counter()
    out = {"import_s": t1 - t0, "load_s": t2 - t1, "rss_after_load_mib": peak_rss_mib(),
           "first_render_s": None, "render_s": []}
    if not spec.get("load_only"):
        render(scene, 0)
        out["first_render_s"] = time.perf_counter() - t2
        for _ in range(spec["renders"]):
            t = time.perf_counter()
            render(scene, 0)
            out["render_s"].append(time.perf_counter() - t)
    out["peak_rss_mib"] = peak_rss_mib()
    return out


def run_measure(spec: dict, timeout: float) -> dict:
    cmd = [sys.executable, "-m", "benchmarks.instances", "--worker", json.dumps(spec)]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=timeout)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("@@RESULT ")]
    if proc.returncode != 0 or not lines:
        raise RuntimeError(f"{spec} failed: {proc.stderr.strip().splitlines()[-5:]}")
    return json.loads(lines[-1][len("@@RESULT "):])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=10_000)
    ap.add_argument("--small", type=int, default=300, help="instances in instances_small")
    ap.add_argument("--copies", type=int, default=50)
    ap.add_argument("--reps", type=int, default=2)
    ap.add_argument("--renders", type=int, default=2)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--timeout", type=float, default=900.0)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        result = measure(json.loads(args.worker))
        print("@@RESULT " + json.dumps(result), flush=True)
        sys.stdout.flush()
        os._exit(0)      # the process' teardown is not part of any measurement

    mesh = write_mesh()
    scenes = write_scenes(args.count, args.small, args.copies, mesh)
    results: dict[str, dict[str, list[dict]]] = {name: {"pbr": [], "mitsuba": []} for name in scenes}
    for rep in range(args.reps):
        for name, path in scenes.items():
            order = ("pbr", "mitsuba") if rep % 2 == 0 else ("mitsuba", "pbr")
            for engine in order:
                spec = {"engine": engine, "scene": str(path), "spp": args.spp, "renders": args.renders,
                        "load_only": engine == "mitsuba" and name == "instances"}
                r = run_measure(spec, args.timeout)
                results[name][engine].append(r)
                first = r["first_render_s"]
                print(f"{name:15s} {engine:7s} load {r['load_s']:6.2f} s  first render "
                      f"{first if first is None else round(first, 2)}  render {r['render_s']}  "
                      f"peak RSS {r['peak_rss_mib']:7.0f} MiB", file=sys.stderr, flush=True)

    def med(runs, key):
        vals = [statistics.median(r[key]) if isinstance(r[key], list) else r[key] for r in runs
                if r[key] not in (None, [])]
        return statistics.median(vals) if vals else None

    def cell(v, digits=2):
        return "–" if v is None else f"{v:.{digits}f}"

    counts = {"one": 1, "instances": args.count, "instances_small": args.small, "copies": args.copies}
    rows = ["| scene | triangles (copies held) | engine | load s | first render s | render s | "
            "RSS after load MiB | peak RSS MiB |", "|---|---|---|---|---|---|---|---|"]
    summary = {}
    for name in scenes:
        held = args.copies if name == "copies" else 1
        for engine in ("pbr", "mitsuba"):
            runs = results[name][engine]
            row = {k: med(runs, k) for k in ("load_s", "first_render_s", "render_s", "rss_after_load_mib",
                                             "peak_rss_mib")}
            summary.setdefault(name, {})[engine] = row
            rows.append(f"| {name} | {20480 * counts[name]:,} ({held}) | {engine} | {cell(row['load_s'])} | "
                        f"{cell(row['first_render_s'])} | {cell(row['render_s'])} | "
                        f"{cell(row['rss_after_load_mib'], 0)} | {cell(row['peak_rss_mib'], 0)} |")
    out = {"count": args.count, "small": args.small, "copies": args.copies, "spp": args.spp,
           "reps": args.reps, "summary": summary, "runs": results}
    (RESULTS_DIR / "instances.json").write_text(json.dumps(out, indent=1))
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())


