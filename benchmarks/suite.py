"""The benchmark suite: pbr against Mitsuba (``llvm_ad_rgb`` / ``cuda_ad_rgb``) on the same scene files.

For every scene, each measurement runs in its own process (benchmarks/worker.py) and the two
renderers take turns (pbr, Mitsuba, Mitsuba, pbr, ...) so that both see the same load on a
shared machine:

1. warm-up: one run of each, discarded; it fills Dr.Jit's kernel cache (``~/.drjit``, or
   ``$DRJIT_CACHE_DIR``) with every kernel that the measured runs compile (pbr's kernels
   depend on the seed, so it renders every seed that the equal-time loop can reach);
2. ``reps`` measured runs of each: import + parse + BVH + first render (time to the first image,
   warm kernel cache), ``renders`` further renders of the same seed (render only: samples/s),
   renders of new seeds for ``equal_time`` seconds (their mean is compared with a reference),
   and the process' peak resident memory;
3. ``cold_reps`` runs of each with ``DRJIT_CACHE_DIR`` set to a new empty folder (Dr.Jit 1.5
   reads it when it starts; without it the cache is ``$HOME/.drjit``): time to the first image
   when every kernel must be compiled.

The differentiable-rendering rows (``Bench.ad``: 'forward' | 'backward') run the worker's mode
'ad' instead: after the same discarded warm-up process, ``reps`` processes of each engine
(alternating) time ``ad_iterations`` gradient iterations of ``prb`` (a render with the
gradients of ``Bench.ad_key`` enabled, a loss, and dr.forward or dr.backward) after one
untimed iteration, and read the peak memory of the whole process and of those iterations.

Medians over runs are reported with their range, and every ratio is pbr / Mitsuba.

The equal-time error is relMSE = mean over pixels and channels of (x - r)^2 / (r^2 + 0.01)
against a Mitsuba reference r rendered as two independent halves a and b (r = (a + b) / 2,
cached in results/cache). The reference's own noise adds E[(r - truth)^2] = E[(a - b)^2] / 4 to
every measured error; that term is estimated from a and b and subtracted. relMSE x time
(lower is better) is independent of the exact time for an unbiased estimator; it corrects for
the last render overshooting the budget.
"""
from __future__ import annotations

import argparse
import datetime
import hashlib
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable

BENCH_DIR = Path(__file__).resolve().parent
REPO = BENCH_DIR.parent
RESULTS_DIR = BENCH_DIR / "results"
CACHE_DIR = RESULTS_DIR / "cache"
RENDER_LOCK = "/tmp/pbr_render.lock"     # one large Mitsuba render at a time on this machine
RELMSE_EPS = 1e-2
ENGINES = ("pbr", "mitsuba")
VARIANTS = {"llvm": "llvm_ad_rgb", "cuda": "cuda_ad_rgb"}


def _gen(module: str) -> Callable[[], Path]:
    def ensure():
        import importlib
        return importlib.import_module(f"benchmarks.scenes.{module}").ensure()
    ensure.module = module
    return ensure


@dataclass(frozen=True)
class Bench:
    name: str
    xml: Path
    params: dict = field(default_factory=dict)
    spp: int = 16
    ref_spp: int = 1024          # of the cached Mitsuba reference
    equal_time: float = 2.0      # seconds of rendering for the equal-time comparison
    prepare: Callable[[], Path] | None = None
    optional: bool = False       # skipped with a note when the file is missing
    description: str = ""
    committed_reference: Path | None = None   # used instead of a cached one when present
    colour: str = "rgb"          # pbr's mode= and Mitsuba's variant: llvm_ad_<colour>
    ad: str | None = None        # 'forward' | 'backward': a gradient-iteration row (worker mode 'ad')
    ad_key: str = ""             # the parameter differentiated (a key both engines' traverse give)


SCENES_XML = BENCH_DIR / "scenes"
MATERIAL_PREVIEW = REPO / "reference_scenes" / "material_preview"

SCENES = [
    Bench("cbox_256_d8", SCENES_XML / "cbox.xml", {"res": 256, "max_depth": 8}, spp=16, ref_spp=1024,
          description="Cornell box 256², max_depth 8"),
    Bench("cbox_256_inf", SCENES_XML / "cbox.xml", {"res": 256, "max_depth": -1}, spp=16, ref_spp=1024,
          description="Cornell box 256², unbounded depth (Russian roulette)"),
    Bench("cbox_512_d8", SCENES_XML / "cbox.xml", {"res": 512, "max_depth": 8}, spp=8, ref_spp=512,
          equal_time=3.0, description="Cornell box 512², max_depth 8"),
    Bench("cbox_512_inf", SCENES_XML / "cbox.xml", {"res": 512, "max_depth": -1}, spp=8, ref_spp=512,
          equal_time=3.0, description="Cornell box 512², unbounded depth"),
    Bench("material_preview", MATERIAL_PREVIEW / "scene.xml", {}, spp=16, ref_spp=1024, optional=True,
          committed_reference=MATERIAL_PREVIEW / "reference.exr",
          description="reference_scenes/material_preview (the scene's own resolution and depth)"),
    Bench("mesh_1m", SCENES_XML / "mesh_1m.xml", {"res": 256}, spp=16, ref_spp=1024, prepare=_gen("mesh_1m"),
          description="height field of 1 002 528 triangles, one area light"),
    Bench("many_emitters", SCENES_XML / "many_emitters.xml", {"res": 256}, spp=16, ref_spp=512,
          prepare=_gen("many_emitters"), description="1024 small area lights over three spheres"),
    Bench("many_triangles_1k", SCENES_XML / "many_triangles_1k.xml", {"res": 256}, spp=16, ref_spp=512,
          prepare=_gen("many_triangles"), description="1000 emissive triangles in 10 meshes (light BVH)"),
    Bench("many_triangles_10k", SCENES_XML / "many_triangles_10k.xml", {"res": 256}, spp=16, ref_spp=512,
          prepare=_gen("many_triangles"), description="10 000 emissive triangles in 10 meshes (light BVH)"),
    Bench("many_meshes", SCENES_XML / "many_meshes.xml", {"res": 256}, spp=16, ref_spp=1024,
          prepare=_gen("many_meshes"), description="1000 separate cube meshes, one area light"),
    Bench("veach_mis", SCENES_XML / "veach_mis.xml", {}, spp=16, ref_spp=1024,
          description="Veach's MIS scene: 4 glossy plates, 5 spherical lights, 192x128, depth 3"),
    Bench("medium_cloud", SCENES_XML / "medium_cloud.xml", {"res": 256}, spp=16, ref_spp=1024,
          prepare=_gen("medium_cloud"),
          description="heterogeneous 64³ grid medium in a null cube (volpath, max_depth 16)"),
    Bench("many_bsdfs", SCENES_XML / "many_bsdfs.xml", {"res": 256}, spp=16, ref_spp=256,
          prepare=_gen("many_bsdfs"),
          description="1000 spheres, each with its own BSDF (diffuse, roughplastic, roughconductor)"),
    Bench("cbox_256_spectral", SCENES_XML / "cbox.xml", {"res": 256, "max_depth": 8}, spp=16, ref_spp=1024,
          colour="spectral", description="Cornell box 256², max_depth 8, spectral (llvm_ad_spectral)"),
    Bench("veach_mis_spectral", SCENES_XML / "veach_mis.xml", {}, spp=16, ref_spp=1024, colour="spectral",
          description="Veach's MIS scene, spectral (llvm_ad_spectral)"),
    Bench("curves", SCENES_XML / "curves.xml", {"res": 256}, spp=4, ref_spp=256, prepare=_gen("curves"),
          description="1000 B-spline hairs (hair BSDF) and 2000 linear curves, one area light, 4 spp"),
    Bench("cbox_256_d8_prb_forward", SCENES_XML / "cbox_prb.xml", {"res": 256, "max_depth": 8}, spp=16,
          ad="forward", ad_key="red.reflectance.value",
          description="Cornell box 256², prb max_depth 8: forward-mode gradient of red.reflectance.value"),
    Bench("cbox_256_d8_prb_backward", SCENES_XML / "cbox_prb.xml", {"res": 256, "max_depth": 8}, spp=16,
          ad="backward", ad_key="red.reflectance.value",
          description="Cornell box 256², prb max_depth 8: reverse-mode gradient of red.reflectance.value"),
]


def quick_variant(b: Bench) -> Bench:
    """Tiny settings for --quick: 64² (the material preview keeps its own size), 4 spp."""
    params = dict(b.params)
    if "res" in params:
        params["res"] = 64
    return replace(b, params=params, spp=4, ref_spp=64, equal_time=0.3,
                   committed_reference=b.committed_reference)


QUICK_SCENES = ("cbox_256_d8", "many_meshes")


@dataclass
class Settings:
    reps: int = 3
    renders: int = 2             # render-only renders per measured process
    cold_reps: int = 2
    backend: str = "llvm"
    quick: bool = False
    timeout: float = 600.0
    profile: bool = True
    #: pbr's sampler in every scene that takes ``$sampler`` (Mitsuba keeps the scene's
    #: ``independent``): "zsobol" measures pbr's best defaults against Mitsuba's own.
    pbr_sampler: str = "independent"
    #: pbr's emitter choice for next-event estimation (pbr.emitters.light_sampler): "uniform"
    #: is Mitsuba's, so that samples/s compare one estimator; "auto", pbr's default, takes the
    #: light BVH above 8 emitters (fewer samples/s, less noise each).
    pbr_emitters: str = "uniform"
    ad_iterations: int = 4       # timed gradient iterations per process of an AD row


class WorkerError(RuntimeError):
    pass


# ---------------------------------------------------------------------------- processes
def _base_env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    env["PBR_PROGRESS"] = "0"
    # As an installed package runs: from bytecode caches (pip writes them; with
    # PYTHONDONTWRITEBYTECODE set, every fresh process compiled pbr's sources: 0.07 s).
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    if "DRJIT_LIBLLVM_PATH" not in env:
        # The same libLLVM for both renderers (pbr picks one >= 16; Mitsuba would take the system's).
        sys.path.insert(0, str(REPO))
        from pbr import _llvm
        env["DRJIT_LIBLLVM_PATH"] = _llvm.find()
    return env


_ENV: dict | None = None


def run_worker(spec: dict, timeout: float, cache_dir: str | None = None, lock: bool = False) -> dict:
    """Run benchmarks.worker in a new process; returns its result plus the process' wall time."""
    global _ENV
    if _ENV is None:
        _ENV = _base_env()
    env = dict(_ENV)
    if cache_dir is not None:
        env["DRJIT_CACHE_DIR"] = cache_dir
    cmd = [sys.executable, "-m", "benchmarks.worker", json.dumps(spec)]
    if lock and shutil.which("flock"):
        cmd = ["flock", RENDER_LOCK] + cmd
    start = time.perf_counter()
    try:
        proc = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as e:
        raise WorkerError(f"{spec['engine']} {spec.get('mode', 'run')} timed out after {timeout:.0f} s") from e
    wall = time.perf_counter() - start
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("@@RESULT ")]
    if proc.returncode != 0 or not lines:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-6:]
        raise WorkerError(f"{spec['engine']} {spec.get('mode', 'run')} failed (exit {proc.returncode}): "
                          + " | ".join(tail))
    result = json.loads(lines[-1][len("@@RESULT "):])
    result["process_wall_s"] = wall
    return result


# ---------------------------------------------------------------------------- statistics
def summary(values) -> dict | None:
    vals = [float(v) for v in values if v is not None]
    if not vals:
        return None
    return {"median": statistics.median(vals), "min": min(vals), "max": max(vals), "n": len(vals),
            "values": vals}


def ratio(a: dict | None, b: dict | None) -> float | None:
    if not a or not b or not b["median"]:
        return None
    return a["median"] / b["median"]


def relmse(x, r, eps: float = RELMSE_EPS) -> float:
    import numpy as np
    x = np.nan_to_num(np.asarray(x, np.float64))
    return float(np.mean((x - r) ** 2 / (r ** 2 + eps)))


# ---------------------------------------------------------------------------- references
def _digest(b: Bench, backend: str) -> str:
    h = hashlib.sha256()
    for p in (b.xml, *( [SCENES_XML / f"{b.prepare.module}.py"] if b.prepare else [])):
        h.update(Path(p).read_bytes())
    import mitsuba
    h.update(json.dumps([sorted((k, str(v)) for k, v in b.params.items()), b.ref_spp, VARIANTS[backend],
                         mitsuba.__version__] + ([b.colour] if b.colour != "rgb" else [])).encode())
    return h.hexdigest()[:16]


def load_reference(b: Bench, settings: Settings, log) -> tuple:
    """(r, ref_noise_relmse, source): the Mitsuba reference of ``b``, rendered once and cached."""
    import numpy as np
    if b.committed_reference is not None and b.committed_reference.is_file() and not b.params:
        sys.path.insert(0, str(REPO))
        from pbr.image import read_exr
        r = np.asarray(read_exr(b.committed_reference).rgb(), np.float64)
        # 16384 spp or more: its noise is negligible against a few seconds of rendering.
        return r, 0.0, str(b.committed_reference.relative_to(REPO))
    path = CACHE_DIR / f"ref_{b.name}_{_digest(b, settings.backend)}.npz"
    if not path.is_file():
        CACHE_DIR.mkdir(parents=True, exist_ok=True)
        log(f"  reference: Mitsuba {b.ref_spp} spp -> {path.relative_to(REPO)}")
        tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}.npz")
        spec = {"mode": "reference", "engine": "mitsuba", "backend": settings.backend, "scene": str(b.xml),
                "params": {k: str(v) for k, v in b.params.items()}, "ref_spp": b.ref_spp, "spp": 1,
                "ref_out": str(tmp), "colour": b.colour}
        res = run_worker(spec, timeout=3 * settings.timeout, lock=True)
        os.replace(tmp, path)
        log(f"  reference took {res['seconds']:.1f} s")
    with np.load(path) as z:
        a, bb = z["a"].astype(np.float64), z["b"].astype(np.float64)
    r = 0.5 * (a + bb)
    noise = float(np.mean((a - bb) ** 2 / 4 / (r ** 2 + RELMSE_EPS)))
    return r, noise, str(path.relative_to(REPO))


# ---------------------------------------------------------------------------- one scene
def measure(b: Bench, settings: Settings, log) -> dict:
    import numpy as np
    if b.prepare is not None:
        b.prepare()
    ref, ref_noise, ref_source = load_reference(b, settings, log)
    params = {k: str(v) for k, v in b.params.items()}
    tmp = Path(tempfile.mkdtemp(prefix="pbr_bench_"))
    runs = {e: [] for e in ENGINES}
    cold = {e: [] for e in ENGINES}
    equal = {e: [] for e in ENGINES}

    def spec(engine, renders, equal_time, tag, warm_seeds=False):
        p = params
        if engine == "pbr" and settings.pbr_sampler != "independent" and "$sampler" in b.xml.read_text():
            p = {**params, "sampler": settings.pbr_sampler}
        return {"mode": "run", "engine": engine, "backend": settings.backend, "scene": str(b.xml),
                "colour": b.colour, "params": p, "emitter_sampler": settings.pbr_emitters if engine == "pbr" else None,
                "spp": b.spp, "renders": renders, "equal_time": equal_time,
                "equal_image": str(tmp / f"{engine}_{tag}.npy"), "warm_seeds": warm_seeds}

    def order(i):
        return ENGINES if i % 2 == 0 else ENGINES[::-1]

    try:
        for e in ENGINES:                                   # warm-up, discarded
            run_worker(spec(e, 1, b.equal_time, "warmup", warm_seeds=True), settings.timeout)
        for i in range(settings.reps):
            for e in order(i):
                res = run_worker(spec(e, settings.renders, b.equal_time, f"rep{i}"), settings.timeout)
                img = np.load(tmp / f"{e}_rep{i}.npy").astype(np.float64)
                if img.shape != ref.shape:
                    raise WorkerError(f"{e} image {img.shape} and the reference {ref.shape} differ in size")
                err = relmse(img, ref) - ref_noise
                res["relmse"] = err
                res["relmse_x_time"] = err * res["equal_time_s"]
                runs[e].append(res)
                log(f"  rep {i + 1}/{settings.reps} {e:8s} first image {res['first_image_s']:6.2f} s, "
                    f"render {min(res['render_s'] or [float('nan')]):6.3f} s, relMSE {err:.3e} "
                    f"at {res['equal_time_spp']} spp, {res['peak_rss_mib']:.0f} MiB")
        for i in range(settings.cold_reps):
            for e in order(i + 1):
                cache = tempfile.mkdtemp(prefix="drjit_cold_", dir=tmp)
                res = run_worker(spec(e, 0, 0.0, f"cold{i}"), settings.timeout, cache_dir=cache)
                shutil.rmtree(cache, ignore_errors=True)
                cold[e].append(res)
                log(f"  cold {i + 1}/{settings.cold_reps} {e:8s} first image {res['first_image_s']:6.2f} s")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    first = runs["pbr"][0]
    pixels = first["width"] * first["height"]
    samples = pixels * b.spp
    metrics = {}

    def add(name, unit, per_engine, better):
        m = {e: summary(per_engine(e)) for e in ENGINES}
        m["ratio"] = ratio(m["pbr"], m["mitsuba"])
        m["unit"], m["better"] = unit, better
        metrics[name] = m

    add("samples_per_second", "samples/s", lambda e: [samples / t for r in runs[e] for t in r["render_s"]], "higher")
    add("first_image_warm_s", "s", lambda e: [r["first_image_s"] for r in runs[e]], "lower")
    add("first_image_cold_s", "s", lambda e: [r["first_image_s"] for r in cold[e]], "lower")
    add("first_render_cold_s", "s", lambda e: [r["first_render_s"] for r in cold[e]], "lower")
    add("import_s", "s", lambda e: [r["import_s"] for r in runs[e]], "lower")
    add("load_s", "s", lambda e: [r["load_s"] for r in runs[e]], "lower")
    add("peak_rss_mib", "MiB", lambda e: [r["peak_rss_mib"] for r in runs[e]], "lower")
    add("equal_time_relmse", "", lambda e: [r["relmse"] for r in runs[e]], "lower")
    add("equal_time_relmse_x_s", "s", lambda e: [r["relmse_x_time"] for r in runs[e]], "lower")
    add("equal_time_spp", "spp", lambda e: [r["equal_time_spp"] for r in runs[e]], "higher")
    bvh = summary(r["bvh_s"] for r in runs["pbr"])
    metrics["bvh_build_s"] = {"pbr": bvh, "mitsuba": None, "unit": "s", "better": "lower",
                              "ratio_to_mitsuba_load": ratio(bvh, metrics["load_s"]["mitsuba"])}
    return {"name": b.name, "description": b.description, "scene": str(b.xml.relative_to(REPO)),
            "params": b.params, "spp": b.spp, "width": first["width"], "height": first["height"],
            "equal_time_budget_s": b.equal_time, "reference": ref_source, "reference_spp": b.ref_spp,
            "reference_noise_relmse": ref_noise, "metrics": metrics, "runs": runs, "cold_runs": cold}


# ---------------------------------------------------------------------------- gradient iterations
def measure_ad(b: Bench, settings: Settings, log) -> dict:
    """Time per gradient iteration and peak memory of ``b``'s differentiable render, both engines."""
    runs = {e: [] for e in ENGINES}

    def spec(engine, iterations):
        return {"mode": "ad", "engine": engine, "backend": settings.backend, "scene": str(b.xml),
                "colour": b.colour, "params": {k: str(v) for k, v in b.params.items()}, "spp": b.spp,
                "ad": b.ad, "key": b.ad_key, "warmup": 1, "iterations": iterations,
                "emitter_sampler": settings.pbr_emitters if engine == "pbr" else None}

    for e in ENGINES:                                       # warm-up (fills the kernel cache), discarded
        run_worker(spec(e, 1), settings.timeout)
    for i in range(settings.reps):
        for e in (ENGINES if i % 2 == 0 else ENGINES[::-1]):
            res = run_worker(spec(e, settings.ad_iterations), settings.timeout)
            runs[e].append(res)
            log(f"  rep {i + 1}/{settings.reps} {e:8s} {b.ad} iteration {min(res['iteration_s']):6.3f} s, "
                f"first {res['first_iteration_s']:6.2f} s, peak {res['peak_rss_mib']:.0f} MiB "
                f"(iterating {res['iteration_peak_rss_mib'] or float('nan'):.0f} MiB)")
    metrics = {}

    def add(name, unit, values):
        m = {e: summary(values(e)) for e in ENGINES}
        m["ratio"], m["unit"], m["better"] = ratio(m["pbr"], m["mitsuba"]), unit, "lower"
        metrics[name] = m

    add("iteration_s", "s", lambda e: [t for r in runs[e] for t in r["iteration_s"]])
    add("first_iteration_s", "s", lambda e: [r["first_iteration_s"] for r in runs[e]])
    add("peak_rss_mib", "MiB", lambda e: [r["peak_rss_mib"] for r in runs[e]])
    add("iteration_peak_rss_mib", "MiB", lambda e: [r["iteration_peak_rss_mib"] for r in runs[e]])
    first = runs["pbr"][0]
    return {"name": b.name, "description": b.description, "scene": str(b.xml.relative_to(REPO)),
            "params": b.params, "spp": b.spp, "width": first["width"], "height": first["height"],
            "ad": b.ad, "key": b.ad_key, "iterations": settings.ad_iterations, "metrics": metrics, "runs": runs}


# ---------------------------------------------------------------------------- kernel profile
def kernel_profile(b: Bench, settings: Settings, log) -> dict:
    """Dr.Jit kernel history of a load and render of ``b`` with an empty kernel cache, both engines."""
    out = {"scene": b.name, "params": b.params, "spp": b.spp}
    for e in ENGINES:
        cache = tempfile.mkdtemp(prefix="drjit_profile_")
        try:
            spec = {"mode": "profile", "engine": e, "backend": settings.backend, "scene": str(b.xml),
                    "colour": b.colour, "params": {k: str(v) for k, v in b.params.items()}, "spp": b.spp,
                    "emitter_sampler": settings.pbr_emitters}
            res = run_worker(spec, settings.timeout, cache_dir=cache)
        finally:
            shutil.rmtree(cache, ignore_errors=True)
        res["totals"] = {phase: _totals(rows) for phase, rows in res["phases"].items()}
        out[e] = res
        t = res["totals"]["first_render"]
        log(f"  profile {e:8s}: first render {res['walls']['first_render_s']:.2f} s = codegen "
            f"{t['codegen_ms']:.0f} ms + LLVM {t['backend_ms']:.0f} ms + execution {t['execution_ms']:.0f} ms "
            f"({t['jit_kernels']} JIT kernels)")
    return out


def _totals(rows: list[dict]) -> dict:
    jit = [r for r in rows if "hash" in r]
    return {"kernels": len(rows), "jit_kernels": len(jit), "compiled": sum(not r["cache_hit"] and not r["cache_disk"]
                                                                         for r in jit),
            "codegen_ms": sum(r["codegen_ms"] for r in jit), "backend_ms": sum(r["backend_ms"] for r in jit),
            "execution_ms": sum(r["execution_ms"] for r in rows)}


# ---------------------------------------------------------------------------- machine
def machine(settings: Settings) -> dict:
    cpu = platform.processor() or "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    gpu = None
    if shutil.which("nvidia-smi"):
        try:
            gpu = subprocess.run(["nvidia-smi", "--query-gpu=name", "--format=csv,noheader"], capture_output=True,
                                 text=True, timeout=30).stdout.strip() or None
        except (OSError, subprocess.SubprocessError):
            gpu = None
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True,
                                text=True, timeout=30).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit = ""
    sys.path.insert(0, str(REPO))
    import pbr              # first: it chooses the libLLVM that Dr.Jit maps as it is imported
    import drjit
    import mitsuba
    mem = None
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal"):
                mem = round(int(line.split()[1]) / 1024 ** 2, 1)
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "usable_cores": usable, "memory_gib": mem, "gpu": gpu,
            "os": platform.platform(), "python": platform.python_version(), "drjit": drjit.__version__,
            "mitsuba": mitsuba.__version__, "pbr": pbr.__version__, "git_commit": commit,
            "backend": settings.backend, "mitsuba_variant": VARIANTS[settings.backend],
            "libllvm": (_ENV or _base_env()).get("DRJIT_LIBLLVM_PATH"),
            "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "load_average_start": list(os.getloadavg())}


# ---------------------------------------------------------------------------- command line
def select(names: list[str] | None, quick: bool) -> list[Bench]:
    known = {b.name: b for b in SCENES}
    wanted = names or (list(QUICK_SCENES) if quick else [b.name for b in SCENES])
    unknown = [n for n in wanted if n not in known]
    if unknown:
        raise SystemExit(f"pbr bench: unknown scene(s) {', '.join(unknown)}; known: {', '.join(known)}")
    out = [known[n] for n in wanted]
    return [quick_variant(b) for b in out] if quick else out


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="python -m benchmarks",
                                 description="pbr against Mitsuba on the same scenes: samples/s, time to the "
                                             "first image (warm and cold kernel cache), scene load and BVH "
                                             "build, peak memory, equal-time error.")
    ap.add_argument("--quick", action="store_true", help="tiny settings (64², 4 spp, 1 rep; under 2 minutes)")
    ap.add_argument("--scene", action="append", metavar="NAME",
                    help="only this scene (repeatable; comma-separated lists too); --list shows the names")
    ap.add_argument("--reps", type=int, help="measured runs per renderer and scene (default 3, quick 1)")
    ap.add_argument("--cold-reps", type=int, help="cold-cache runs per renderer and scene (default 2, quick 1)")
    ap.add_argument("--renders", type=int, help="render-only renders per run (default 2, quick 1)")
    ap.add_argument("--backend", choices=("llvm", "cuda"), default="llvm",
                    help="pbr's backend; Mitsuba runs llvm_ad_rgb or cuda_ad_rgb to match")
    ap.add_argument("--output-dir", type=Path, default=RESULTS_DIR, help="where latest.json/latest.md go")
    ap.add_argument("--no-profile", action="store_true", help="skip the kernel-history profile of the cbox")
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds allowed to one process")
    ap.add_argument("--pbr-sampler", default="independent", metavar="NAME",
                    help="pbr's sampler where a scene takes $sampler (e.g. zsobol: pbr's best defaults "
                         "against Mitsuba's independent); default %(default)s")
    ap.add_argument("--pbr-emitters", default="uniform", metavar="NAME",
                    choices=("auto", "uniform", "power", "bvh"),
                    help="pbr's emitter choice for next-event estimation: uniform (Mitsuba's, the "
                         "default: one estimator, so samples/s compare engines) or auto (pbr's "
                         "default: the light BVH above 8 emitters), power, bvh")
    ap.add_argument("--ad-iterations", type=int,
                    help="timed gradient iterations per process of the prb rows (default 4, quick 2)")
    ap.add_argument("--list", action="store_true", help="list the scenes and exit")
    args = ap.parse_args(argv)
    for name in ("reps", "cold_reps", "renders", "ad_iterations"):
        v = getattr(args, name)
        if v is not None and v < (0 if name == "cold_reps" else 1):
            ap.error(f"--{name.replace('_', '-')} must be positive, got {v}")
    return args


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else list(argv))
    if args.list:
        for b in SCENES:
            print(f"{b.name:24s} {b.description}")
        return 0
    names = [n.strip() for item in (args.scene or []) for n in item.split(",") if n.strip()] or None
    benches = select(names, args.quick)
    d = Settings(reps=1, renders=1, cold_reps=1, ad_iterations=2) if args.quick else Settings()
    settings = Settings(reps=args.reps or d.reps, renders=args.renders or d.renders,
                        cold_reps=d.cold_reps if args.cold_reps is None else args.cold_reps,
                        backend=args.backend, quick=args.quick, timeout=args.timeout, profile=not args.no_profile,
                        pbr_sampler=args.pbr_sampler, pbr_emitters=args.pbr_emitters,
                        ad_iterations=args.ad_iterations or d.ad_iterations)
    if settings.backend == "cuda" and not shutil.which("nvidia-smi"):
        print("pbr bench: warning: --backend cuda without nvidia-smi on PATH; the runs will likely fail",
              file=sys.stderr)

    def log(msg):
        print(msg, flush=True)

    start = time.perf_counter()
    info = machine(settings)
    log(f"pbr bench on {info['cpu']} ({info['usable_cores']} usable cores), backend {settings.backend}, "
        f"{settings.reps} reps")
    results, ad_results, skipped = [], [], []
    for b in benches:
        if not b.xml.is_file() and b.prepare is None:
            note = f"{b.xml.relative_to(REPO)} does not exist" + (" (yet)" if b.optional else "")
            skipped.append({"name": b.name, "reason": note})
            log(f"{b.name}: skipped, {note}")
            continue
        log(f"{b.name}: {b.description}")
        try:
            if b.ad:
                ad_results.append(measure_ad(b, settings, log))
            else:
                results.append(measure(b, settings, log))
        except WorkerError as e:
            skipped.append({"name": b.name, "reason": str(e)})
            log(f"{b.name}: FAILED, {e}")
    profile = None
    if settings.profile:
        cbox = quick_variant(SCENES[0]) if settings.quick else SCENES[0]
        log(f"kernel profile: {cbox.name}, empty kernel cache")
        try:
            profile = kernel_profile(cbox, settings, log)
        except WorkerError as e:
            profile = {"error": str(e)}
            log(f"kernel profile FAILED: {e}")
    info["load_average_end"] = list(os.getloadavg())
    report = {"machine": info, "settings": {"reps": settings.reps, "renders": settings.renders,
                                            "cold_reps": settings.cold_reps, "quick": settings.quick,
                                            "backend": settings.backend, "relmse_eps": RELMSE_EPS,
                                            "pbr_sampler": settings.pbr_sampler,
                                            "pbr_emitters": settings.pbr_emitters,
                                            "ad_iterations": settings.ad_iterations},
              "scenes": results, "ad": ad_results, "skipped": skipped, "kernel_profile": profile,
              "total_seconds": time.perf_counter() - start}
    from .report import write
    json_path, md_path = write(report, args.output_dir)
    log(f"wrote {json_path} and {md_path} in {report['total_seconds']:.0f} s")
    return 0 if results or ad_results else 1
