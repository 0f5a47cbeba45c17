"""Scene loading: pbr's ``load_file`` against Mitsuba's (``llvm_ad_rgb``), time and peak memory.

    python -m benchmarks.load [--reps 5] [--accel embree] [scene ...]

Per scene of benchmarks/suite.py (the generated ones are written first), each engine runs in
its own process (so that memory is not shared) and reports:

* ``cold_s``: the first ``load_file`` of the process (after ``import`` and variant selection);
* ``warm_s``: the median of ``reps`` further loads in the same process (the previous scene
  released first), whose modules, parsed plugins and Dr.Jit kernels are in memory;
* ``hwm_load``: peak resident memory (VmHWM of /proc/self/status, MiB) after the first load;
* ``hwm_render``: VmHWM after one render of 1 spp at the scene's resolution.

A warm-up process of each engine runs first (discarded) so that the measured one finds its
kernels in Dr.Jit's cache: compiling them (LLVM) costs up to ~100 MiB more, e.g. for the
kernel of 1024 emitters.

On a shared machine the times are noisy (medians, and say so); VmHWM is not affected by load.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

RESULT_TAG = "@@LOAD "


def vm_hwm_mib() -> float:
    """Peak resident set size of this process so far (VmHWM), MiB."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def measure(engine: str, scene: str, params: dict, reps: int, accel: str) -> dict:
    """One engine in this process: cold load, VmHWM, a 1 spp render, warm loads."""
    if engine == "pbr":
        import pbr           # before drjit: pbr chooses the libLLVM that Dr.Jit maps
        pbr.set_backend("llvm")

        def load():
            return pbr.load_file(scene, accel=accel, **params)

        def render(s):
            pbr.render(s, spp=1, seed=0, progress=False)
    else:
        import mitsuba as mi
        mi.set_variant("llvm_ad_rgb")

        def load():
            return mi.load_file(scene, **params)

        def render(s):
            dr.eval(mi.render(s, spp=1, seed=0))
    import drjit as dr      # after pbr (above): the libLLVM is chosen by then
    out = {}

    def timed():
        start = time.perf_counter()
        s = load()
        dr.sync_thread()
        return s, time.perf_counter() - start

    s, out["cold_s"] = timed()
    out["hwm_load"] = vm_hwm_mib()
    render(s)
    dr.sync_thread()
    out["hwm_render"] = vm_hwm_mib()
    warm = []
    for _ in range(reps):
        del s
        dr.sync_thread()
        s, t = timed()
        warm.append(t)
    out["warm_s"] = statistics.median(warm) if warm else float("nan")
    out["warm_all"] = warm
    return out


def run_engine(engine: str, scene: str, params: dict, reps: int, accel: str, repo: str | None) -> dict:
    from benchmarks.suite import _base_env
    spec = json.dumps({"engine": engine, "scene": scene, "params": params, "reps": reps, "accel": accel})
    env = _base_env()
    if repo:                     # another pbr tree (e.g. an older commit's) first on the path
        env["PYTHONPATH"] = os.pathsep.join([repo, env["PYTHONPATH"]])
    proc = subprocess.run([sys.executable, "-m", "benchmarks.load", "--worker", spec],
                          capture_output=True, text=True, env=env, cwd=repo)   # -m: cwd first
    for line in proc.stdout.splitlines():
        if line.startswith(RESULT_TAG):
            return json.loads(line[len(RESULT_TAG):])
    raise RuntimeError(f"{engine} on {scene} failed:\n{proc.stderr[-3000:]}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenes", nargs="*", help="benchmark names (default: one per scene file)")
    ap.add_argument("--reps", type=int, default=5, help="warm loads per process (median)")
    ap.add_argument("--accel", default="embree", help="pbr's accelerator (auto, embree, bvh)")
    ap.add_argument("--json", help="also write the results to this file")
    ap.add_argument("--repo", help="the pbr tree to measure (default: this checkout's); it needs "
                                   "this benchmarks/ folder (e.g. a symbolic link)")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        spec = json.loads(args.worker)
        res = measure(spec["engine"], spec["scene"], spec["params"], spec["reps"], spec["accel"])
        print(RESULT_TAG + json.dumps(res), flush=True)
        return
    from benchmarks.suite import SCENES
    seen, benches = set(), []
    for b in SCENES:
        if (args.scenes and b.name not in args.scenes) or (not args.scenes and b.xml in seen):
            continue
        seen.add(b.xml)
        benches.append(b)
    rows = {}
    print(f"{'scene':18s} {'engine':8s} {'cold s':>8s} {'warm s':>8s} {'HWM load':>9s} {'HWM render':>10s}")
    for b in benches:
        if b.prepare is not None:
            b.prepare()
        if not b.xml.is_file():
            print(f"{b.name}: {b.xml} missing, skipped")
            continue
        params = {k: str(v) for k, v in b.params.items()}
        rows[b.name] = {}
        for engine in ("pbr", "mitsuba"):
            run_engine(engine, str(b.xml), params, 0, args.accel, args.repo)   # fills the kernel cache
            r = run_engine(engine, str(b.xml), params, args.reps, args.accel, args.repo)
            rows[b.name][engine] = r
            print(f"{b.name:18s} {engine:8s} {r['cold_s']:8.3f} {r['warm_s']:8.3f} "
                  f"{r['hwm_load']:9.0f} {r['hwm_render']:10.0f}", flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
