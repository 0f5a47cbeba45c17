"""Smoke test of the benchmark command: it runs and writes well-formed results (no timing is judged)."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    return env


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    proc = subprocess.run([sys.executable, "-m", "pbr", "bench", "--quick", "--scene", "cbox_256_d8",
                           "--output-dir", str(out)], cwd=REPO, env=_env(), capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    return out


@pytest.mark.slow
def test_json_has_every_metric_for_both_renderers(quick_run):
    rep = json.loads((quick_run / "latest.json").read_text())
    for key in ("cpu", "cores", "date", "drjit", "mitsuba", "pbr", "backend"):
        assert rep["machine"][key] not in (None, ""), key
    assert rep["settings"]["quick"] is True
    assert [s["name"] for s in rep["scenes"]] == ["cbox_256_d8"]
    sc = rep["scenes"][0]
    assert (sc["width"], sc["height"], sc["spp"]) == (64, 64, 4)
    for name in ("samples_per_second", "first_image_warm_s", "first_image_cold_s", "load_s", "peak_rss_mib",
                 "equal_time_relmse", "equal_time_relmse_x_s"):
        m = sc["metrics"][name]
        for engine in ("pbr", "mitsuba"):
            s = m[engine]
            assert s is not None and s["n"] >= 1, (name, engine)
            assert math.isfinite(s["median"]) and s["min"] <= s["median"] <= s["max"], (name, engine)
        assert m["ratio"] == pytest.approx(m["pbr"]["median"] / m["mitsuba"]["median"])
    assert sc["metrics"]["bvh_build_s"]["pbr"]["median"] >= 0
    # Both renderers rendered the same scene: their equal-time images are near the same reference.
    for engine in ("pbr", "mitsuba"):
        assert sc["metrics"]["equal_time_relmse"][engine]["median"] < 0.5, engine
    prof = rep["kernel_profile"]
    assert "error" not in prof
    for engine in ("pbr", "mitsuba"):
        assert prof[engine]["totals"]["first_render"]["jit_kernels"] >= 1
        assert prof[engine]["totals"]["first_render"]["compiled"] >= 1   # empty kernel cache


@pytest.mark.slow
def test_markdown_tables(quick_run):
    md = (quick_run / "latest.md").read_text()
    assert md.startswith("# pbr vs Mitsuba benchmarks")
    for heading in ("## Render throughput", "## Time to the first image", "## Scene load and BVH build",
                    "## Peak memory", "## Equal time", "## Where the time goes"):
        assert heading in md, heading
    assert "| cbox_256_d8 | 64×64 | 4 |" in md
    assert "GPU:" in md and "Ratios are pbr / Mitsuba" in md


def test_unknown_scene_is_an_error():
    proc = subprocess.run([sys.executable, "-m", "benchmarks", "--scene", "no_such_scene"], cwd=REPO, env=_env(),
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0 and "unknown scene" in proc.stderr


def test_peak_memory_is_the_processs_own():
    """benchmarks.memory reads VmHWM: a worker started by a parent with a large peak reports
    its own, where ru_maxrss reports the parent's (Linux copies it across fork and exec)."""
    import subprocess
    import sys
    import numpy as np
    big = np.ones(400 * 2 ** 20 // 8)          # 400 MiB, touched: the parent's peak
    code = ("import resource; from benchmarks.memory import peak_rss_mib; "
            "print(peak_rss_mib(), resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    own, inherited = map(float, out.stdout.split())
    assert big.sum() > 0
    assert own < 100 < 400 <= inherited, (own, inherited)


@pytest.mark.parametrize("engine", ["pbr", "mitsuba"])
def test_a_spectral_row_renders_each_engine_in_its_spectral_mode(engine):
    """colour 'spectral': pbr's mode="spectral", Mitsuba's llvm_ad_spectral (the worker says
    which it rendered in); an unknown colour is refused."""
    spec = {"engine": engine, "colour": "spectral", "mode": "run", "spp": 1, "renders": 0,
            "scene": str(REPO / "benchmarks" / "scenes" / "cbox.xml"), "params": {"res": "16"}}
    proc = subprocess.run([sys.executable, "-m", "benchmarks.worker", json.dumps(spec)], cwd=REPO, env=_env(),
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    result = json.loads(proc.stdout.splitlines()[-1][len("@@RESULT "):])
    assert result["colour"] == ("spectral" if engine == "pbr" else "llvm_ad_spectral")
    bad = subprocess.run([sys.executable, "-m", "benchmarks.worker", json.dumps({**spec, "colour": "stokes"})],
                         cwd=REPO, env=_env(), capture_output=True, text=True, timeout=300)
    assert bad.returncode != 0 and "unknown colour mode" in bad.stderr
