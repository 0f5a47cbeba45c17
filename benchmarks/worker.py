"""One measured run in a fresh process: ``python -m benchmarks.worker '<json spec>'``.

The parent (benchmarks/suite.py) starts one worker per measurement so that every run pays
the real start-up costs (imports, scene parsing, BVH build, JIT compilation) and so that
its peak resident memory is that of a whole process. The worker prints one line
``@@RESULT <json>`` as its last output.

Spec keys: ``engine`` ('pbr' | 'mitsuba'), ``backend`` ('llvm' | 'cuda'), ``colour`` ('rgb',
the default, | 'spectral' | 'mono': pbr's ``mode=`` and Mitsuba's ``*_ad_<colour>`` variant),
``scene`` (XML path), ``params`` (str -> str, the scene's <default> overrides), ``spp``, and the
mode:

- ``mode='run'``: import, load, first render (seed 0): the time to the first image; then
  ``renders`` more renders of seed 0 (kernels already compiled in memory: render only);
  then, if ``equal_time`` > 0, renders of ``spp`` with seeds 1, 2, ... until ``equal_time``
  seconds have passed, whose mean is saved to ``equal_image`` (.npy). With ``warm_seeds``
  (the warm-up run) it first renders every seed that such a loop can reach, so that the
  measured runs find every kernel those renders launch in the cache (neither engine makes
  the seed a literal: one render kernel serves every seed).
- ``mode='reference'``: Mitsuba only; ``ref_spp`` samples per pixel in two independent halves
  saved to ``ref_out`` (.npz with arrays ``a`` and ``b``), rendered in chunks of at most
  ``max_lanes`` samples.
- ``mode='profile'``: one render with Dr.Jit's kernel history on; the kernels of the scene load,
  of the first render (compiles) and of a second render (execution only).
- ``mode='ad'``: gradient iterations of a differentiable render (the scene's integrator: prb),
  as an optimisation loop runs them. ``key``: the parameter (Mitsuba's name, e.g.
  ``red.reflectance.value``) whose gradients are enabled; ``ad``: 'forward' | 'backward'. One
  iteration of seed i: the image of seed i (``seed_grad`` 1000 + i), the loss
  L = mean((image - target)^2) against a target (a primal render of seed 999), then
  ``dr.forward(params[key])`` and dL/dθ (tangent of ones) or ``dr.backward(L)`` and
  ``dr.grad(params[key])``, evaluated and synchronised. ``warmup`` iterations first (the first
  traces and compiles or loads from the kernel cache; its time is ``first_iteration_s``), then
  ``iterations`` timed ones; ``iteration_peak_rss_mib`` is the peak while those run (VmHWM
  reset before them), ``peak_rss_mib`` the whole process'.

Nothing heavy is imported at module level: the engine's import time is part of the result.
"""
from __future__ import annotations

import time

T_START = time.perf_counter()

import json  # noqa: E402
import math  # noqa: E402
import os  # noqa: E402
import sys  # noqa: E402

from benchmarks.memory import peak_rss_mib, reset_peak  # noqa: E402

RESULT_TAG = "@@RESULT "


class Engine:
    """The few calls a benchmark needs, for pbr or for Mitsuba, on one backend."""

    def __init__(self, name: str, backend: str, colour: str = "rgb"):
        self.name, self.backend, self.colour = name, backend, colour
        if colour not in ("rgb", "spectral", "mono"):
            raise ValueError(f"unknown colour mode {colour!r}")
        if name == "pbr":
            import pbr
            pbr.set_backend(backend)
            self.mod = pbr
        elif name == "mitsuba":
            import mitsuba as mi
            mi.set_variant(f"{backend}_ad_{colour}")
            self.mod = mi
        else:
            raise ValueError(f"unknown engine {name!r}")
        import drjit as dr
        self.dr = dr

    def load(self, path: str, params: dict, emitter_sampler: str | None = None):
        """The scene; ``emitter_sampler``: pbr's emitter choice (suite.Settings.pbr_emitters)."""
        colour = {"mode": self.colour} if self.name == "pbr" and self.colour != "rgb" else {}
        scene = self.mod.load_file(path, **colour, **params)
        if emitter_sampler and self.name == "pbr":
            scene.set_emitter_sampler(emitter_sampler)
        return scene

    def rendered_in(self, scene) -> str:
        """pbr's colour mode of ``scene``, or Mitsuba's variant."""
        return scene.mode.name if self.name == "pbr" else self.mod.variant()

    def bvh_seconds(self, scene) -> float | None:
        """pbr's BVH build time (Accel's own timer); Mitsuba builds Embree's inside load_file."""
        return float(scene.accel.build_seconds) if self.name == "pbr" else None

    def render(self, scene, spp: int, seed: int):
        """Render and wait for the result; returns the image as a numpy-convertible object."""
        if self.name == "pbr":
            return self.mod.render(scene, spp=spp, seed=seed, progress=False)   # synchronises
        img = self.mod.render(scene, spp=spp, seed=seed)
        self.dr.eval(img)
        self.dr.sync_thread()
        return img

    def integrator_name(self, scene) -> str:
        """The class of the scene's integrator (both engines call prb's PRBIntegrator)."""
        integrator = scene.integrator if self.name == "pbr" else scene.integrator()
        return type(integrator).__name__

    def traverse(self, scene):
        """The scene's parameters (pbr.traverse / mi.traverse)."""
        return self.mod.traverse(scene)

    def ad_render(self, scene, params, spp: int, seed: int, seed_grad: int):
        """A differentiable render: the image attached to the AD graph of the enabled parameters."""
        if self.name == "pbr":
            return self.mod.render(scene, params=params, spp=spp, seed=seed, seed_grad=seed_grad)
        return self.mod.render(scene, params, spp=spp, seed=seed, seed_grad=seed_grad)

    @staticmethod
    def to_numpy(img):
        import numpy as np
        a = np.array(img, dtype=np.float32)
        return a[:, :, :3] if a.ndim == 3 else a


def run(spec: dict) -> dict:
    eng = Engine(spec["engine"], spec.get("backend", "llvm"), spec.get("colour", "rgb"))
    t_import = time.perf_counter()
    scene = eng.load(spec["scene"], spec.get("params", {}), spec.get("emitter_sampler"))
    t_load = time.perf_counter()
    spp = int(spec["spp"])
    img = eng.render(scene, spp, 0)
    t_first = time.perf_counter()
    shape = list(eng.to_numpy(img).shape)
    out = {"import_s": t_import - T_START, "load_s": t_load - t_import, "bvh_s": eng.bvh_seconds(scene),
           "first_render_s": t_first - t_load, "first_image_s": t_first - T_START,
           "height": shape[0], "width": shape[1], "spp": spp, "render_s": [], "colour": eng.rendered_in(scene)}
    for _ in range(int(spec.get("renders", 0))):
        t = time.perf_counter()
        eng.render(scene, spp, 0)
        out["render_s"].append(time.perf_counter() - t)
    budget = float(spec.get("equal_time", 0.0))
    if budget > 0 and spec.get("warm_seeds"):
        # Seeds 1..K with K above what the loop below reaches at this render time.
        fastest = min(out["render_s"] or [out["first_render_s"]])
        out["warmed_seeds"] = min(64, math.ceil(1.5 * budget / fastest) + 2)
        for seed in range(1, out["warmed_seeds"] + 1):
            eng.render(scene, spp, seed)
    if budget > 0:
        import numpy as np
        acc, total, seed = None, 0, 1
        start = time.perf_counter()
        while True:
            a = eng.to_numpy(eng.render(scene, spp, seed)).astype(np.float64)
            acc = a * spp if acc is None else acc + a * spp
            total, seed = total + spp, seed + 1
            if time.perf_counter() - start >= budget:
                break
        out["equal_time_s"] = time.perf_counter() - start
        out["equal_time_spp"] = total
        np.save(spec["equal_image"], (acc / total).astype(np.float32))
    out["peak_rss_mib"] = peak_rss_mib()
    return out


def reference(spec: dict) -> dict:
    import numpy as np
    eng = Engine("mitsuba", spec.get("backend", "llvm"), spec.get("colour", "rgb"))
    scene = eng.load(spec["scene"], spec.get("params", {}))
    first = eng.to_numpy(eng.render(scene, 1, 999_999))
    pixels = first.shape[0] * first.shape[1]
    half = int(spec["ref_spp"]) // 2
    chunk = max(1, min(half, int(spec.get("max_lanes", 1 << 22)) // pixels))
    halves, start = [], time.perf_counter()
    for h in range(2):
        acc, done, seed = np.zeros(first.shape, np.float64), 0, 1_000_000 * (h + 1)
        while done < half:
            n = min(chunk, half - done)
            acc += eng.to_numpy(eng.render(scene, n, seed)) * n
            done, seed = done + n, seed + 1
        halves.append((acc / half).astype(np.float32))
    np.savez(spec["ref_out"], a=halves[0], b=halves[1])
    return {"ref_spp": 2 * half, "seconds": time.perf_counter() - start}


AD_MODES = ("forward", "backward")


def _gradient_step(eng: Engine, scene, params, key: str, target, spp: int, seed: int, ad: str) -> tuple:
    """(loss, gradient as a list) of one iteration (see mode 'ad'), evaluated and synchronised."""
    dr = eng.dr
    image = eng.ad_render(scene, params, spp, seed, 1000 + seed)
    loss = dr.mean(dr.square(image - target), axis=None)
    if ad == "forward":
        dr.forward(params[key])
        grad = dr.grad(loss)
    else:
        dr.backward(loss)
        grad = dr.grad(params[key])
    dr.eval(loss, grad)
    dr.sync_thread()
    if ad == "backward":
        dr.set_grad(params[key], 0)          # as an optimiser's step leaves it
    import numpy as np
    return float(np.ravel(loss.numpy())[0]), np.ravel(np.asarray(grad, np.float64)).tolist()


def ad(spec: dict) -> dict:
    """Time and memory of gradient iterations of a differentiable render (module docstring)."""
    mode, key = spec["ad"], spec["key"]
    if mode not in AD_MODES:
        raise ValueError(f"unknown AD mode {mode!r}: expected one of {', '.join(AD_MODES)}")
    eng = Engine(spec["engine"], spec.get("backend", "llvm"), spec.get("colour", "rgb"))
    dr = eng.dr
    t_import = time.perf_counter()
    scene = eng.load(spec["scene"], spec.get("params", {}), spec.get("emitter_sampler"))
    params = eng.traverse(scene)
    t_load = time.perf_counter()
    if key not in params:
        raise KeyError(f"{eng.name}: the scene has no parameter {key!r}")
    spp = int(spec["spp"])
    target = dr.detach(eng.ad_render(scene, params, spp, 999, 1999))
    dr.eval(target)
    dr.enable_grad(params[key])
    params.update()
    out = {"import_s": t_import - T_START, "load_s": t_load - t_import, "height": target.shape[0],
           "width": target.shape[1], "spp": spp, "ad": mode, "key": key, "iteration_s": [],
           "integrator": eng.integrator_name(scene)}
    seed = 0
    for i in range(max(1, int(spec.get("warmup", 1)))):
        t = time.perf_counter()
        _gradient_step(eng, scene, params, key, target, spp, seed, mode)
        if i == 0:
            out["first_iteration_s"] = time.perf_counter() - t
        seed += 1
    before = peak_rss_mib()                  # the peak so far: load, target, warm-up (compiles)
    reset = reset_peak()
    for _ in range(max(1, int(spec.get("iterations", 1)))):
        t = time.perf_counter()
        out["loss"], out["gradient"] = _gradient_step(eng, scene, params, key, target, spp, seed, mode)
        out["iteration_s"].append(time.perf_counter() - t)
        seed += 1
    during = peak_rss_mib()
    out["iteration_peak_rss_mib"] = during if reset else None
    out["peak_rss_mib"] = max(before, during)
    return out


def _kernels(dr, history) -> list[dict]:
    rows = []
    for k in history:
        row = {"type": str(k["type"]).split(".")[-1], "size": int(k.get("size", 0)),
               "execution_ms": float(k.get("execution_time", 0.0))}
        if "hash" in k:
            row.update(hash=str(k["hash"])[:8], operations=int(k.get("operation_count", 0)),
                       codegen_ms=float(k.get("codegen_time", 0.0)), backend_ms=float(k.get("backend_time", 0.0)),
                       cache_hit=bool(k.get("cache_hit", 0)), cache_disk=bool(k.get("cache_disk", 0)))
        rows.append(row)
    return rows


def profile(spec: dict) -> dict:
    """Kernel history of one scene load and render (run it with an empty kernel cache)."""
    eng = Engine(spec["engine"], spec.get("backend", "llvm"), spec.get("colour", "rgb"))
    dr = eng.dr
    t_import = time.perf_counter()
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    dr.kernel_history()                       # discard anything from the import
    scene = eng.load(spec["scene"], spec.get("params", {}), spec.get("emitter_sampler"))
    t_load = time.perf_counter()
    phases = {"load": _kernels(dr, dr.kernel_history())}
    spp = int(spec["spp"])
    walls = {"import_s": t_import - T_START, "load_s": t_load - t_import}
    for phase, seed in (("first_render", 0), ("second_render", 0), ("new_seed_render", 1)):
        t = time.perf_counter()
        eng.render(scene, spp, seed)
        walls[phase + "_s"] = time.perf_counter() - t
        phases[phase] = _kernels(dr, dr.kernel_history())
    return {"walls": walls, "phases": phases, "peak_rss_mib": peak_rss_mib(),
            "bvh_s": eng.bvh_seconds(scene)}


def main(argv: list[str]) -> int:
    spec = json.loads(argv[0])
    mode = spec.get("mode", "run")
    result = {"run": run, "reference": reference, "profile": profile, "ad": ad}[mode](spec)
    sys.stdout.flush()
    print(RESULT_TAG + json.dumps(result), flush=True)
    return 0


if __name__ == "__main__":
    # Leave without tearing down Dr.Jit's and Mitsuba's state: the result is out and the
    # process' exit is not part of any measurement.
    code = main(sys.argv[1:])
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
