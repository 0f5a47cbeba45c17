"""latest.json (everything measured) and latest.md (tables) from a benchmark report."""
from __future__ import annotations

import json
import os
from pathlib import Path


def _fmt(x, digits=3) -> str:
    if x is None:
        return "–"
    if x == 0:
        return "0"
    mag = abs(x)
    if mag >= 1000 or mag < 1e-3:
        return f"{x:.{digits - 1}e}"
    return f"{x:.{digits}g}"


def _start_up_ratio(sc: dict) -> float | None:
    """Median over runs of import + load, pbr's over Mitsuba's (None without runs)."""
    import statistics
    med = {e: [r["import_s"] + r["load_s"] for r in sc.get("runs", {}).get(e, [])] for e in ("pbr", "mitsuba")}
    if not med["pbr"] or not med["mitsuba"]:
        return None
    return statistics.median(med["pbr"]) / statistics.median(med["mitsuba"])


def cell(s: dict | None, scale: float = 1.0, digits: int = 3) -> str:
    """'median (min–max)' of a summary; just the median for one value."""
    if not s:
        return "–"
    med = _fmt(s["median"] * scale, digits)
    if s["n"] == 1:
        return med
    return f"{med} ({_fmt(s['min'] * scale, 2)}–{_fmt(s['max'] * scale, 2)})"


def _ratio(x) -> str:
    return "–" if x is None else f"{x:.2f}"


def table(header: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|",
            *("| " + " | ".join(r) + " |" for r in rows)]


def _ad_tables(rows: list[dict], iterations) -> list[str]:
    """The differentiable-rendering rows (prb): time per gradient iteration and peak memory."""
    if not rows:
        return []
    out = ["", "## Differentiable rendering: prb gradient iterations", "",
           "One iteration: a render with the gradients of one parameter enabled, the loss mean((image − "
           "target)²), and `dr.forward` of the parameter (forward mode: dL/dθ) or `dr.backward` of the loss "
           "(reverse mode: the parameter's gradient), evaluated; each of a new seed, as an optimisation loop "
           f"runs them. {iterations} timed iterations per process after an untimed one (it traces, and "
           "compiles or loads the kernels). Peak: the whole process' (VmHWM); iterating: the peak while the "
           "timed iterations run (VmHWM reset before them).", ""]
    out += table(["row", "image", "spp", "mode", "parameter", "pbr (s/iteration)", "Mitsuba (s/iteration)",
                  "pbr/Mitsuba", "pbr peak (MiB)", "Mitsuba peak (MiB)", "pbr/Mitsuba"],
                 [[sc["name"], f"{sc['width']}×{sc['height']}", str(sc["spp"]), sc["ad"], f"`{sc['key']}`",
                   cell(x["iteration_s"]["pbr"]), cell(x["iteration_s"]["mitsuba"]), _ratio(x["iteration_s"]["ratio"]),
                   cell(x["peak_rss_mib"]["pbr"]), cell(x["peak_rss_mib"]["mitsuba"]),
                   _ratio(x["peak_rss_mib"]["ratio"])] for sc in rows for x in [sc["metrics"]]])
    out += ["", "First iteration (tracing, kernel cache) and the peak while iterating:", ""]
    out += table(["row", "first pbr (s)", "first Mitsuba (s)", "pbr/Mitsuba", "iterating pbr (MiB)",
                  "iterating Mitsuba (MiB)", "pbr/Mitsuba"],
                 [[sc["name"], cell(x["first_iteration_s"]["pbr"]), cell(x["first_iteration_s"]["mitsuba"]),
                   _ratio(x["first_iteration_s"]["ratio"]), cell(x["iteration_peak_rss_mib"]["pbr"]),
                   cell(x["iteration_peak_rss_mib"]["mitsuba"]), _ratio(x["iteration_peak_rss_mib"]["ratio"])]
                  for sc in rows for x in [sc["metrics"]]])
    return out


def markdown(rep: dict) -> str:
    m, s = rep["machine"], rep["settings"]
    gpu = m["gpu"] or "none available: no GPU on this machine, so no CUDA numbers (run with `--backend cuda` " \
                      "where there is one)"
    out = ["# pbr vs Mitsuba benchmarks", "",
           f"- Date: {m['date']}; pbr {m['pbr']} (git {m['git_commit'] or '?'}), Dr.Jit {m['drjit']}, "
           f"Mitsuba {m['mitsuba']} (`{m['mitsuba_variant']}`), Python {m['python']}",
           f"- CPU: {m['cpu']}, {m['cores']} cores ({m['usable_cores']} usable), {m['memory_gib']} GiB; "
           f"{m['os']}; libLLVM {os.path.basename(m['libllvm'] or '?')}",
           f"- GPU: {gpu}",
           f"- Backend: pbr `{m['backend']}` vs Mitsuba `{m['mitsuba_variant']}`. Load average "
           f"{m['load_average_start'][0]:.1f} at the start, {m.get('load_average_end', [float('nan')])[0]:.1f} "
           f"at the end (a shared machine: numbers are noisy).",
           f"- {s['reps']} measured runs per renderer and scene after a warm-up run, {s['renders']} render-only "
           f"renders in each, {s['cold_reps']} cold-cache runs; pbr and Mitsuba runs alternate, each in a fresh "
           f"process. Cells: median (min–max). **Ratios are pbr / Mitsuba.**"
           + (" **Quick mode: tiny settings, not representative.**" if s["quick"] else ""),
           f"- Samplers: pbr `{s.get('pbr_sampler', 'independent')}`, Mitsuba the scenes' `independent`; "
           f"emitters: pbr `{s.get('pbr_emitters', 'auto')}`, Mitsuba `uniform` (its only choice)"
           + (" (one estimator: samples/s compare the engines)." if s.get("pbr_emitters") == "uniform"
              else " (pbr's own choice: fewer samples/s, less noise each)."),
           f"- Total time {rep['total_seconds'] / 60:.1f} min.", ""]
    scenes = rep["scenes"]

    def rows(fn):
        return [fn(sc, sc["metrics"]) for sc in scenes]

    def size(sc):
        return f"{sc['width']}×{sc['height']}"

    out += ["## Render throughput (render only, kernels compiled)", "",
            "Samples per second of a render at the given spp with the same seed as the first render, "
            "so no kernel is compiled or loaded.", ""]
    out += table(["scene", "image", "spp", "pbr (M samples/s)", "Mitsuba (M samples/s)", "pbr/Mitsuba"],
                 rows(lambda sc, x: [sc["name"], size(sc), str(sc["spp"]), cell(x["samples_per_second"]["pbr"], 1e-6),
                                     cell(x["samples_per_second"]["mitsuba"], 1e-6),
                                     _ratio(x["samples_per_second"]["ratio"])]))
    out += ["", "## Time to the first image (fresh process: imports, parse, BVH, JIT, render)", "",
            "Warm: Dr.Jit's kernel cache holds every kernel. Cold: `DRJIT_CACHE_DIR` points at an empty "
            "folder, so every kernel is compiled.", ""]
    out += table(["scene", "warm pbr (s)", "warm Mitsuba (s)", "pbr/Mitsuba", "cold pbr (s)", "cold Mitsuba (s)",
                  "pbr/Mitsuba"],
                 rows(lambda sc, x: [sc["name"], cell(x["first_image_warm_s"]["pbr"]),
                                     cell(x["first_image_warm_s"]["mitsuba"]), _ratio(x["first_image_warm_s"]["ratio"]),
                                     cell(x["first_image_cold_s"]["pbr"]), cell(x["first_image_cold_s"]["mitsuba"]),
                                     _ratio(x["first_image_cold_s"]["ratio"])]))
    out += ["", "## Scene load and BVH build", "",
            "Load: `pbr.load_file` / `mi.load_file` (parse, meshes, acceleration structure; Mitsuba builds "
            "Embree's BVH inside), the first of a fresh process. BVH: pbr's `Accel` construction alone "
            "(`scene.accel.build_seconds`). Import + load: where each engine pays its start-up (pbr "
            "imports a plugin's module and starts Embree at its first load; Mitsuba at its import).", ""]
    out += table(["scene", "pbr load (s)", "pbr BVH (s)", "Mitsuba load (s)", "pbr load / Mitsuba load",
                  "pbr BVH / Mitsuba load", "import pbr (s)", "import Mitsuba (s)", "import + load pbr / Mitsuba"],
                 rows(lambda sc, x: [sc["name"], cell(x["load_s"]["pbr"]), cell(x["bvh_build_s"]["pbr"]),
                                     cell(x["load_s"]["mitsuba"]), _ratio(x["load_s"]["ratio"]),
                                     _ratio(x["bvh_build_s"]["ratio_to_mitsuba_load"]),
                                     cell(x["import_s"]["pbr"]), cell(x["import_s"]["mitsuba"]),
                                     _ratio(_start_up_ratio(sc))]))
    out += ["", "## Peak memory (resident set of the whole process)", ""]
    out += table(["scene", "pbr (MiB)", "Mitsuba (MiB)", "pbr/Mitsuba"],
                 rows(lambda sc, x: [sc["name"], cell(x["peak_rss_mib"]["pbr"]), cell(x["peak_rss_mib"]["mitsuba"]),
                                     _ratio(x["peak_rss_mib"]["ratio"])]))
    out += ["", "## Equal time: error after the same rendering time", "",
            "Each renderer renders seeds 1, 2, … at the scene's spp until the budget has passed (the last render "
            "may overshoot it); relMSE = mean (x − r)² / (r² + 0.01) against the reference r, minus the "
            "reference's own noise (estimated from its two independent halves). relMSE × time is the "
            "overshoot-free figure of merit (lower is better; its ratio is the ratio of the times needed for equal "
            "error).", ""]
    out += table(["scene", "budget (s)", "reference", "pbr spp", "Mitsuba spp", "pbr relMSE", "Mitsuba relMSE",
                  "relMSE pbr/Mitsuba", "relMSE×t pbr/Mitsuba"],
                 rows(lambda sc, x: [sc["name"], f"{sc['equal_time_budget_s']:g}",
                                     f"{sc['reference_spp']} spp" if "cache" in sc["reference"] else sc["reference"],
                                     cell(x["equal_time_spp"]["pbr"]), cell(x["equal_time_spp"]["mitsuba"]),
                                     cell(x["equal_time_relmse"]["pbr"]), cell(x["equal_time_relmse"]["mitsuba"]),
                                     _ratio(x["equal_time_relmse"]["ratio"]),
                                     _ratio(x["equal_time_relmse_x_s"]["ratio"])]))
    out += _ad_tables(rep.get("ad") or [], rep["settings"].get("ad_iterations"))
    if rep["skipped"]:
        out += ["", "## Skipped", ""] + [f"- {k['name']}: {k['reason']}" for k in rep["skipped"]]
    prof = rep.get("kernel_profile")
    if prof and "error" not in prof:
        out += ["", f"## Where the time goes: Dr.Jit kernel history ({prof['scene']}, {prof['spp']} spp, "
                    "empty kernel cache)", "",
                "codegen: Dr.Jit's IR → LLVM IR; LLVM: compiling that (0 when the kernel comes from the "
                "cache); execution: running the kernels; rest: the wall time of the call less these (Python, "
                "tracing the computation into Dr.Jit's IR, parsing, kernel-cache look-ups, copies).", ""]
        hdr = ["engine", "phase", "wall (s)", "kernels (JIT / compiled)", "codegen (ms)", "LLVM (ms)",
               "execution (ms)", "rest (ms)"]
        body = []
        for e in ("pbr", "mitsuba"):
            p = prof[e]
            for phase in ("load", "first_render", "second_render", "new_seed_render"):
                t = p["totals"][phase]
                wall = p["walls"].get(phase + "_s")
                body.append([e, phase.replace("_", " "), _fmt(wall), f"{t['kernels']} ({t['jit_kernels']} / "
                             f"{t['compiled']})", f"{t['codegen_ms']:.0f}", f"{t['backend_ms']:.0f}",
                             f"{t['execution_ms']:.0f}",
                             f"{1e3 * wall - t['codegen_ms'] - t['backend_ms'] - t['execution_ms']:.0f}"])
        out += table(hdr, body)
        out += ["", "JIT kernels of pbr's first render:", ""]
        rows_k = [r for r in prof["pbr"]["phases"]["first_render"] if "hash" in r]
        out += table(["hash", "lanes", "operations", "codegen (ms)", "LLVM (ms)", "execution (ms)"],
                     [[r["hash"], str(r["size"]), str(r["operations"]), f"{r['codegen_ms']:.1f}",
                       f"{r['backend_ms']:.1f}", f"{r['execution_ms']:.1f}"] for r in rows_k])
    return "\n".join(out) + "\n"


def write(rep: dict, out_dir: Path) -> tuple[Path, Path]:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    json_path, md_path = out_dir / "latest.json", out_dir / "latest.md"
    for path, text in ((json_path, json.dumps(rep, indent=1, allow_nan=False) + "\n"), (md_path, markdown(rep))):
        tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
        tmp.write_text(text)
        os.replace(tmp, path)
    return json_path, md_path
