"""Kernel sizes of pbr and Mitsuba on the benchmark scenes: IR operations of the largest kernel
of a render, how many kernels a render launches, and the lanes of the largest one.

    python -m benchmarks.opcounts [--scene NAME]... [--spp N] [--out benchmarks/results/opcounts.md]

Each engine renders each scene once in its own process (benchmarks/worker.py, mode 'profile',
the second render: its kernels are the render's own, none of them compiled or traced for the
scene's load); the counts are Dr.Jit's ``operation_count`` (``dr.JitFlag.KernelHistory``).
Counts do not depend on the machine's load, so this table is refreshed with the benchmarks.
"""
from __future__ import annotations

import argparse
import datetime
import json
import subprocess
import sys
from pathlib import Path

from .suite import REPO, RESULTS_DIR, SCENES, _base_env

OUT = RESULTS_DIR / "opcounts.md"


def _profile(engine: str, bench, spp: int, emitters: str) -> dict:
    if bench.prepare:
        bench.prepare()                  # writes the files the scene includes
    scene = bench.xml
    spec = {"engine": engine, "backend": "llvm", "scene": str(scene), "mode": "profile", "colour": bench.colour,
            "params": {k: str(v) for k, v in bench.params.items()}, "spp": spp,
            "emitter_sampler": emitters}
    out = subprocess.run([sys.executable, "-m", "benchmarks.worker", json.dumps(spec)],
                         capture_output=True, text=True, env=_base_env(), timeout=900)
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("@@RESULT ")]
    if out.returncode or not lines:
        raise RuntimeError(f"{engine} on {bench.name} failed:\n{out.stderr[-2000:]}")
    return json.loads(lines[-1][len("@@RESULT "):])


def kernel_summary(result: dict) -> dict:
    """Largest kernel's operations and lanes, and the number of kernels, of the second render."""
    kernels = [k for k in result["phases"]["second_render"] if "operations" in k]
    if not kernels:
        return {"ops": 0, "kernels": 0, "lanes": 0}
    big = max(kernels, key=lambda k: k["operations"])
    return {"ops": big["operations"], "kernels": len(kernels), "lanes": big["size"]}


def git_revision() -> str:
    out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True,
                         text=True, timeout=30)
    return out.stdout.strip()


def table(rows: list[tuple[str, dict, dict]]) -> str:
    lines = ["| scene | pbr ops | Mitsuba ops | ratio | pbr kernels | Mitsuba kernels | "
             "pbr lanes (largest) | Mitsuba lanes |",
             "|---|---|---|---|---|---|---|---|"]
    for name, p, m in rows:
        ratio = p["ops"] / m["ops"] if m["ops"] else float("nan")
        lines.append(f"| {name} | {p['ops']} | {m['ops']} | {ratio:.2f} | {p['kernels']} | "
                     f"{m['kernels']} | {p['lanes']} | {m['lanes']} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", action="append", help="benchmark scene (default: all)")
    ap.add_argument("--spp", type=int, default=4)
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--pbr-emitters", default="uniform", choices=("auto", "uniform", "power", "bvh"),
                    help="pbr's emitter choice, as in python -m benchmarks (default: Mitsuba's)")
    args = ap.parse_args(argv)
    benches = [b for b in SCENES if not args.scene or b.name in args.scene]
    rows = []
    for b in benches:
        if b.optional and not b.xml.exists():
            continue
        p, m = (kernel_summary(_profile(e, b, args.spp, args.pbr_emitters)) for e in ("pbr", "mitsuba"))
        rows.append((b.name, p, m))
        print(f"{b.name}: pbr {p['ops']} ops in {p['kernels']} kernels, "
              f"Mitsuba {m['ops']} in {m['kernels']}", flush=True)
    text = (f"# Kernel sizes, pbr vs Mitsuba\n\n{datetime.date.today()}, pbr at git "
            f"{git_revision()}, {args.spp} spp, LLVM backend, pbr's emitter choice "
            f"`{args.pbr_emitters}` (Mitsuba: uniform); largest kernel of the second "
            f"render (`python -m benchmarks.opcounts`).\n\n" + table(rows) + "\n")
    args.out.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
