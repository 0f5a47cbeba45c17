"""Fuzz pbr's readers for a while: the targets of tests/fuzz_targets.py with fresh random seeds.

    python benchmarks/fuzz.py --seconds 600            # all targets, time shared equally
    python benchmarks/fuzz.py --seconds 60 --target ply --target obj
    python benchmarks/fuzz.py --seconds 300 --out fuzz_failures/

Each input must load or raise SceneError naming the file, within 10 s and 2 GiB (see
tests/fuzz_targets.py). Hypothesis generates in rounds of ``--batch`` inputs per target
without shrinking; a failing input is written to ``--out`` (the bytes, or the dict's repr)
with the message, and fuzzing goes on. Prints inputs tried, how many loaded, how many
raised SceneError, and the failures, per target; exit status 1 if any failed.
"""
from __future__ import annotations

import argparse
import hashlib
import os
import reprlib
import sys
import tempfile
import time
import traceback

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, REPO)
sys.path.insert(0, os.path.join(REPO, "tests"))

import pbr  # noqa: E402,F401  (selects libLLVM before drjit loads)
from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402

import fuzz_targets as fz  # noqa: E402
from benchmarks.memory import peak_rss_mib  # noqa: E402


def _round(name: str, strategy, run_one, batch: int, tally: dict, out: str | None):
    """One hypothesis round of ``batch`` inputs; a failure is recorded, not raised."""
    failing = []

    @settings(max_examples=batch, deadline=None, database=None, derandomize=False,
              phases=[Phase.generate], report_multiple_bugs=False,
              suppress_health_check=list(HealthCheck))
    @given(strategy)
    def run(case):
        try:
            tally[run_one(case)] += 1
        except fz.Failure as e:
            cause = e.__cause__
            trace = "".join(traceback.format_exception(cause)[-12:]) if cause is not None else ""
            failing.append((case, str(e).splitlines()[0], trace))
            raise

    try:
        run()
    except Exception:   # the Failure, or hypothesis's wrapping of it (flaky, exception groups)
        if not failing:
            raise
    for case, message, trace in failing[-1:]:
        tally["failed"] += 1
        key = hashlib.sha1(message.encode()).hexdigest()[:10]
        tally.setdefault("messages", {}).setdefault(message, 0)
        tally["messages"][message] += 1
        if out:
            os.makedirs(out, exist_ok=True)
            data = case[1] if isinstance(case, tuple) else reprlib.repr(case).encode()
            with open(os.path.join(out, f"{name}_{key}.bin"), "wb") as f:
                f.write(data)
            with open(os.path.join(out, f"{name}_{key}.txt"), "w") as f:
                f.write(f"{message}\nseed file: {case[0] if isinstance(case, tuple) else 'dict'}\n\n{trace}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=300.0, help="total fuzzing time (default 300)")
    ap.add_argument("--target", action="append", help="fuzz only these targets (repeatable)")
    ap.add_argument("--batch", type=int, default=200, help="inputs per hypothesis round")
    ap.add_argument("--out", help="folder for failing inputs")
    args = ap.parse_args(argv)

    files = fz.file_targets()
    names = args.target or [*files, "dict"]
    unknown = set(names) - {*files, "dict"}
    if unknown:
        ap.error(f"unknown target(s) {', '.join(sorted(unknown))}; known: {', '.join([*files, 'dict'])}")
    tallies = {n: {"loaded": 0, "SceneError": 0, "failed": 0} for n in names}
    start, rss0 = time.monotonic(), peak_rss_mib()
    with tempfile.TemporaryDirectory(prefix="pbr_fuzz_") as seeds:
        strategies = {}
        for n in names:
            if n == "dict":
                pbr.load_dict(fz.seed_dict())
                strategies[n] = (fz.mutated_dict(), fz.check_dict)
            else:
                folder = os.path.join(seeds, n)
                os.mkdir(folder)
                target = files[n]
                for path in target.seeds(folder):      # warm up: imports, first kernels
                    target.load(path)
                strategies[n] = (target.inputs(folder),
                                 lambda case, t=target: fz.check_file(t, case[0], case[1]))
        spent = {n: 0.0 for n in names}
        while time.monotonic() - start < args.seconds:
            n = min(names, key=spent.get)          # the target with the least time so far
            t0 = time.monotonic()
            _round(n, *strategies[n], args.batch, tallies[n], args.out)
            spent[n] += time.monotonic() - t0
    elapsed = time.monotonic() - start
    fz.stop_tracing()
    grown = peak_rss_mib() - rss0

    total = sum(t["loaded"] + t["SceneError"] + t["failed"] for t in tallies.values())
    print(f"pbr fuzz: {total} inputs in {elapsed:.0f} s, peak RSS growth {grown:.0f} MiB")
    print(f"{'target':<11}{'inputs':>8}{'loaded':>8}{'SceneError':>12}{'failed':>8}{'s':>6}")
    for n in names:
        t = tallies[n]
        print(f"{n:<11}{t['loaded'] + t['SceneError'] + t['failed']:>8}{t['loaded']:>8}"
              f"{t['SceneError']:>12}{t['failed']:>8}{spent[n]:>6.0f}")
        for message, count in t.get("messages", {}).items():
            print(f"    {count} x {message}")
    return 1 if any(t["failed"] for t in tallies.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
