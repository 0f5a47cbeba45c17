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


def _ad_worker(spec: dict) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "benchmarks.worker", json.dumps(spec)], cwd=REPO, env=_env(),
                          capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("engine", ["pbr", "mitsuba"])
def test_ad_worker_times_forward_and_backward_iterations_of_prb(engine):
    """Mode 'ad' (the prb rows) at 16² and 1 spp, for each engine: its fields, and reverse mode
    the adjoint of forward mode: the last iterations of the two processes render the same
    seeds, so their losses are equal and dL/dθ along a tangent of ones is the sum of the
    reverse-mode gradient's components (up to float32 summation order)."""
    spec = {"mode": "ad", "engine": engine, "scene": str(REPO / "benchmarks" / "scenes" / "cbox_prb.xml"),
            "params": {"res": "16", "max_depth": "3"}, "spp": 1, "key": "red.reflectance.value",
            "warmup": 1, "iterations": 2}
    results = {}
    for mode in ("forward", "backward"):
        proc = _ad_worker({**spec, "ad": mode})
        assert proc.returncode == 0, proc.stderr[-2000:]
        r = json.loads(proc.stdout.splitlines()[-1][len("@@RESULT "):])
        assert (r["ad"], r["key"], r["integrator"]) == (mode, spec["key"], "PRBIntegrator")
        assert (r["width"], r["height"], r["spp"]) == (16, 16, 1)
        assert len(r["iteration_s"]) == 2 and all(0 < t < 60 for t in r["iteration_s"])
        assert 0 < r["first_iteration_s"] < 300
        assert 0 < r["iteration_peak_rss_mib"] <= r["peak_rss_mib"] < 4096
        assert math.isfinite(r["loss"]) and r["loss"] > 0
        assert len(r["gradient"]) == (1 if mode == "forward" else 3)
        assert all(math.isfinite(g) for g in r["gradient"]) and any(g != 0 for g in r["gradient"])
        results[mode] = r
    assert results["forward"]["loss"] == pytest.approx(results["backward"]["loss"], rel=1e-6)
    assert results["forward"]["gradient"][0] == pytest.approx(sum(results["backward"]["gradient"]), rel=1e-4)


def test_ad_worker_refuses_an_unknown_mode_and_key():
    spec = {"mode": "ad", "engine": "pbr", "scene": str(REPO / "benchmarks" / "scenes" / "cbox_prb.xml"),
            "params": {"res": "8", "max_depth": "2"}, "spp": 1, "key": "red.reflectance.value"}
    bad_mode = _ad_worker({**spec, "ad": "sideways"})
    assert bad_mode.returncode != 0 and "unknown AD mode 'sideways'" in bad_mode.stderr
    bad_key = _ad_worker({**spec, "ad": "forward", "key": "red.no_such.value"})
    assert bad_key.returncode != 0 and "no parameter 'red.no_such.value'" in bad_key.stderr


def test_ad_rows_summarised_and_tabled(monkeypatch):
    """measure_ad over workers' results (stand-ins here: no process is started): medians,
    ratios pbr / Mitsuba, and the report's prb tables beside the unchanged ones."""
    from benchmarks import report, suite
    (b,) = suite.select(["cbox_256_d8_prb_backward"], quick=True)
    assert (b.ad, b.ad_key, b.params["res"], b.spp) == ("backward", "red.reflectance.value", 64, 4)
    per_engine = {"pbr": {"iteration_s": [0.2, 0.4, 0.3], "first_iteration_s": 1.0, "peak_rss_mib": 300.0,
                          "iteration_peak_rss_mib": 250.0},
                  "mitsuba": {"iteration_s": [0.1, 0.2, 0.3], "first_iteration_s": 2.0, "peak_rss_mib": 200.0,
                              "iteration_peak_rss_mib": 100.0}}
    specs = []

    def fake_worker(spec, timeout, **kw):
        specs.append(spec)
        return {**per_engine[spec["engine"]], "width": 64, "height": 64, "spp": spec["spp"]}
    monkeypatch.setattr(suite, "run_worker", fake_worker)
    row = suite.measure_ad(b, suite.Settings(reps=2, ad_iterations=3), lambda msg: None)
    assert [s["engine"] for s in specs] == ["pbr", "mitsuba", "pbr", "mitsuba", "mitsuba", "pbr"]
    assert all(s["mode"] == "ad" and s["ad"] == "backward" for s in specs)
    assert [s["iterations"] for s in specs] == [1, 1, 3, 3, 3, 3]
    m = row["metrics"]
    assert m["iteration_s"]["ratio"] == pytest.approx(0.3 / 0.2)
    assert m["peak_rss_mib"]["ratio"] == pytest.approx(1.5)
    assert m["iteration_peak_rss_mib"]["ratio"] == pytest.approx(2.5)
    assert m["first_iteration_s"]["ratio"] == pytest.approx(0.5)
    rep = {"machine": {"date": "now", "pbr": "0", "git_commit": "", "drjit": "1.5", "mitsuba": "3.9.1",
                       "mitsuba_variant": "llvm_ad_rgb", "python": "3", "cpu": "cpu", "cores": 2,
                       "usable_cores": 2, "memory_gib": 1, "os": "linux", "libllvm": None, "gpu": None,
                       "backend": "llvm", "load_average_start": [0.0]},
           "settings": {"reps": 2, "renders": 1, "cold_reps": 0, "quick": True, "ad_iterations": 3},
           "scenes": [], "ad": [row], "skipped": [], "total_seconds": 1.0}
    md = report.markdown(rep)
    for heading in ("## Render throughput", "## Peak memory", "## Equal time",
                    "## Differentiable rendering: prb gradient iterations"):
        assert heading in md, heading
    peaks = " | ".join(report.cell(m["peak_rss_mib"][e]) for e in ("pbr", "mitsuba"))
    assert ("| cbox_256_d8_prb_backward | 64×64 | 4 | backward | `red.reflectance.value` | 0.3 (0.2–0.4) | "
            f"0.2 (0.1–0.3) | 1.50 | {peaks} | 1.50 |") in md
    assert "| cbox_256_d8_prb_backward | 1 (1–1) | 2 (2–2) | 0.50 |" in md
