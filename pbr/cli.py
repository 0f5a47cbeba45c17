"""Command line: pbr render | compare | reference | figure | bench."""
from __future__ import annotations

import argparse
import hashlib
import itertools
import os
import re
import signal
import sys
import threading
import time
import warnings
from dataclasses import dataclass

import pbr
from pbr import denoise, distributed
from pbr.errors import SceneError
from pbr.renderer import RenderInterrupted, StopRequest


def _parse_defines(items):
    params = {}
    for item in items or []:
        if "=" not in item:
            raise SystemExit(f"pbr: error: -D expects name=value, got {item!r}")
        k, v = item.split("=", 1)
        params[k.strip()] = v
    return params


class _Aborted(Exception):
    """A stop signal before the render loop began (loading): nothing to save."""


class StopSignals:
    """SIGINT and SIGTERM set ``event``, which the renderer checks between passes; before
    the render loop runs they stop at once. Exit status 128 + the signal's number."""

    def __init__(self):
        self.event = StopRequest()
        self.signum = None
        self._previous = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc):
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)

    def _handle(self, signum, frame):
        self.signum = signum
        self.event.set()
        if not self.event.deferring:
            raise _Aborted()

    @property
    def exit_status(self) -> int:
        return 128 + int(self.signum or signal.SIGINT)


class WarningLines:
    """Warnings as one line each, ``pbr: warning: FILE:LINE: <element>: message`` (plugins
    put the location first), each text once, without Python's source line; none if quiet."""

    def __init__(self, quiet: bool):
        self.quiet = quiet
        self.seen = set()

    def show(self, message, category, filename, lineno, file=None, line=None):
        text = str(message)
        if self.quiet or text in self.seen:
            return
        self.seen.add(text)
        print(f"pbr: warning: {text}", file=sys.stderr if file is None else file)


OUTPUT_SUFFIXES = (".exr", ".png")


def cmd_render(args) -> int:
    with StopSignals() as stop, warnings.catch_warnings():
        warnings.simplefilter("always")            # WarningLines shows each text once
        warnings.showwarning = WarningLines(args.quiet).show
        try:
            return _cmd_render(args, stop)
        except _Aborted:
            print("pbr: interrupted (nothing written)", file=sys.stderr)
            return stop.exit_status


@dataclass(frozen=True)
class Job:
    """One image to render: a scene file, its -D parameters and the output file."""
    scene: str
    params: dict
    output: str


RANGE = re.compile(r"^(-?\d+)\.\.(-?\d+)$")


def _jobs(args) -> list[Job]:
    """The scenes × every value of the -D ranges (name=A..B: A to B inclusive), each with its
    output: -o (a pattern such as out_{frame:04d}.exr, with {scene} and the parameters, when
    there are several), else <scene name>[_<name><value>...].exr."""
    fixed, ranges = {}, {}
    for name, value in _parse_defines(args.define).items():
        m = RANGE.match(value.strip())
        if m:
            first, last = int(m.group(1)), int(m.group(2))
            ranges[name] = range(first, last + (1 if last >= first else -1), 1 if last >= first else -1)
        else:
            fixed[name] = value
    combos = [dict(zip(ranges, values)) for values in itertools.product(*ranges.values())]
    several = len(args.scenes) * len(combos) > 1
    if several and args.output and "{" not in args.output:
        raise SystemExit("pbr: error: several images: -o needs a pattern such as 'out_{scene}_{frame:04d}.exr'")
    jobs = []
    for scene in args.scenes:
        stem = os.path.splitext(os.path.basename(scene))[0]
        for combo in combos:
            if args.output:
                try:
                    out = args.output.format(scene=stem, **fixed, **combo) if several else args.output
                except (KeyError, ValueError, IndexError, TypeError) as e:
                    raise SystemExit(f"pbr: error: output pattern {args.output!r}: {e!r}") from None
            else:
                out = stem + "".join(f"_{k}{v}" for k, v in combo.items()) + ".exr"
            jobs.append(Job(scene, {**fixed, **{k: str(v) for k, v in combo.items()}}, out))
    outputs = [j.output for j in jobs]
    twice = sorted({out for out in outputs if outputs.count(out) > 1})
    if twice:
        raise SystemExit(f"pbr: error: several images would be written to {', '.join(twice)}")
    for out in outputs:
        if os.path.splitext(out)[1].lower() not in OUTPUT_SUFFIXES:
            raise SystemExit(f"pbr: error: output {out!r} must end in .exr or .png")
    if args.cluster and args.mode != "rgb":
        raise SystemExit("pbr: error: --mode spectral and mono render here, not with --cluster")
    if args.cluster and (args.time is not None or args.target_error is not None or args.denoise):
        raise SystemExit("pbr: error: --time, --target-error and --denoise render here, not with --cluster")
    if several and (args.checkpoint or args.resume):
        raise SystemExit("pbr: error: --checkpoint and --resume take one image, not several")
    return jobs


def _cmd_render(args, stop: StopSignals) -> int:
    pbr.set_backend(args.backend)
    try:
        jobs = _jobs(args)
    except SystemExit as e:
        print(e, file=sys.stderr)
        return 2
    if args.cluster:
        return _render_on_cluster(args, jobs, stop)
    for job in jobs:
        status = _render_here(args, job, stop)
        if status:
            return status
    return 0


def _render_here(args, job: Job, stop: StopSignals) -> int:
    try:
        t0 = time.perf_counter()
        scene = pbr.load_file(job.scene, accel=args.accel, mode=args.mode, **job.params)
        t1 = time.perf_counter()
        checkpoint = args.checkpoint or args.resume     # a resumed render keeps its checkpoint
        options = {"seed": args.seed, "progress": not args.quiet, "stop": stop.event, "checkpoint": checkpoint,
                   "checkpoint_every": args.checkpoint_every, "resume": args.resume}
        if args.time is not None or args.target_error is not None:   # --spp: the most samples
            options.update(time=args.time, target_error=args.target_error, max_spp=args.spp)
        else:
            options["spp"] = args.spp
        if args.denoise:
            img, denoised = denoise.render(scene, **options)
        else:
            img, denoised = pbr.render(scene, **options), None
    except RenderInterrupted as e:
        saved = f"; checkpoint in {checkpoint} (continue with --resume)" if checkpoint else ""
        print(f"pbr: {e}{saved}", file=sys.stderr)
        return stop.exit_status
    except (SceneError, FileNotFoundError, ValueError, ImportError) as e:
        print(f"pbr: error: {e}", file=sys.stderr)
        return 2
    stats = img.stats
    t2 = time.perf_counter()
    img = scene.sensors[0].film.output(img)      # the film's pixel format (mono: luminance)
    outputs = _write(args, img, job.output)
    if outputs is not None and denoised is not None:
        more = _write(args, denoised, denoised_path(job.output))
        outputs = None if more is None else outputs + more
    if outputs is None:
        return 2
    t3 = time.perf_counter()
    if args.verbose:
        build = getattr(getattr(scene, "accel", None), "build_seconds", None)
        print(f"pbr: load {t1 - t0:.2f} s" + (f" (BVH build {build:.2f} s)" if build is not None else ""),
              file=sys.stderr)
        passes = f"{stats.passes} pass" + ("es" if stats.passes != 1 else "")
        print(f"pbr: render {stats.seconds:.2f} s, {passes} (the first, with the kernel's compilation, "
              f"{stats.first_pass_seconds:.2f} s), {stats.samples_per_second / 1e6:.3g} M samples/s",
              file=sys.stderr)
        print(f"pbr: write {t3 - t2:.2f} s", file=sys.stderr)
    if not args.quiet:
        print(f"loaded in {t1 - t0:.2f} s, rendered {stats.samples / 1e6:.3g} M samples in {stats.seconds:.2f} s "
              f"({stats.samples_per_second / 1e6:.3g} M samples/s, {img.spp} spp) -> {', '.join(outputs)}")
    return 0


def denoised_path(out: str) -> str:
    """NAME.denoised.EXT beside output NAME.EXT."""
    stem, ext = os.path.splitext(out)
    return f"{stem}.denoised{ext}"


def _write(args, img, out: str) -> list[str] | None:
    """Write the image to ``out`` (and a PNG beside it with --png); the files written, or None
    after printing the error. --sha256: print each file's SHA-256."""
    outputs = [out]
    if args.png and not out.lower().endswith(".png"):
        outputs.append(os.path.splitext(out)[0] + ".png")
    try:
        for path in outputs:
            rgb = path.lower().endswith(".png") and img.channels[:3] == ("R", "G", "B")
            (img.rgb() if rgb else img).write(path)
            if args.sha256:
                with open(path, "rb") as f:
                    print(f"{hashlib.sha256(f.read()).hexdigest()}  {path}")
    except (ValueError, OSError) as e:
        print(f"pbr: error: {e}", file=sys.stderr)
        return None
    return outputs


def _render_on_cluster(args, jobs: list[Job], stop: StopSignals) -> int:
    """Render the jobs on the Dask cluster at args.cluster (or a LocalCluster for local:N)."""
    try:
        from distributed.scheduler import KilledWorker  # optional dependency: the distributed extra
    except ImportError:
        print("pbr: error: --cluster needs Dask: pip install 'pbr[distributed]' (or 'dask[distributed]')",
              file=sys.stderr)
        return 2
    specs = [distributed.RenderSpec(distributed.SceneSource.of(j.scene, j.params, args.accel), args.spp, args.seed)
             for j in jobs]
    checkpoint = args.checkpoint or args.resume
    written = []

    def finished(i: int, img, stats) -> None:
        outputs = _write(args, img, jobs[i].output)
        if outputs is None:
            raise OSError(f"cannot write {jobs[i].output}")
        written.extend(outputs)
        if not args.quiet:
            print(f"rendered {stats.samples / 1e6:.3g} M samples in {stats.seconds:.2f} s "
                  f"({stats.samples_per_second / 1e6:.3g} M samples/s, {stats.passes} chunks) -> {', '.join(outputs)}")
    try:
        with distributed.connect(args.cluster, stop=stop.event) as client:
            options = {"chunk_samples": args.chunk_samples, "progress": not args.quiet, "stop": stop.event,
                       "compress": args.compress}
            if len(specs) == 1:
                img = distributed.render(client, specs[0].source, args.spp, args.seed, checkpoint=checkpoint,
                                         checkpoint_every=args.checkpoint_every, resume=args.resume, **options)
                finished(0, img, img.stats)
            else:
                distributed.render_many(client, specs, on_image=finished, **options)
    except RenderInterrupted as e:
        saved = f"; checkpoint in {checkpoint} (continue with --resume)" if checkpoint else ""
        done = f"; {len(written)} files written" if len(jobs) > 1 else ""
        print(f"pbr: {e}{saved}{done}", file=sys.stderr)
        return stop.exit_status
    except (SceneError, FileNotFoundError, ValueError) as e:
        print(f"pbr: error: {e}", file=sys.stderr)
        return 2
    except (OSError, TimeoutError) as e:
        print(f"pbr: error: cluster {args.cluster}: {e}", file=sys.stderr)
        return 2
    except KilledWorker as e:
        print(f"pbr: error: cluster {args.cluster}: the workers of a chunk died again and again ({e})",
              file=sys.stderr)
        return 2
    return 0


def cmd_compare(args) -> int:
    from pbr.compare import main_compare  # lean start-up: each subcommand imports only its own module
    return main_compare(args.rest)


def cmd_reference(args) -> int:
    from pbr.reference import main_reference  # lean start-up: each subcommand imports only its own module
    return main_reference(args.rest)


def cmd_figure(args) -> int:
    from pbr.figure import main_figure  # lean start-up: each subcommand imports only its own module
    return main_figure(args.rest)


def cmd_bench(args) -> int:
    # benchmarks/ lives beside pbr/ in the source tree and is not installed: find it there.
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    if os.path.isfile(os.path.join(root, "benchmarks", "suite.py")) and root not in sys.path:
        sys.path.insert(0, root)
    try:
        from benchmarks.__main__ import main as bench_main  # not installed: only a source tree has it
    except ImportError as e:
        print(f"pbr: error: pbr bench needs the benchmarks/ folder of pbr's source tree ({e})", file=sys.stderr)
        return 2
    return bench_main(args.rest)


def cmd_raster(args) -> int:
    from pbr.raster.cli import main_raster  # lean start-up: each subcommand imports only its own module
    return main_raster(args.rest)


PASSTHROUGH = {"compare": cmd_compare, "reference": cmd_reference, "figure": cmd_figure, "bench": cmd_bench,
               "raster": cmd_raster}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in PASSTHROUGH:        # these parse their own arguments
        return PASSTHROUGH[argv[0]](argparse.Namespace(rest=argv[1:]))
    ap = argparse.ArgumentParser(prog="pbr", description="pbr: a physically based renderer in Dr.Jit")
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("render", help="render a Mitsuba-format XML scene to EXR")
    r.add_argument("scenes", nargs="+", metavar="scene", help="scene files (several: one image each)")
    r.add_argument("-o", "--output", help="output .exr or .png (default: <scene name>.exr); for several "
                   "images a pattern with {scene} and the -D names, e.g. out_{frame:04d}.exr")
    r.add_argument("--spp", type=int, help="samples per pixel (default: the scene's sampler); with --time or "
                   "--target-error the most samples per pixel (default 65536)")
    r.add_argument("--time", type=float, metavar="SECONDS",
                   help="render whole-spp sweeps until SECONDS have passed; the spp reached is in the EXR "
                        "header (pbr_spp) and the image is that of --spp N, bit for bit (independent sampler)")
    r.add_argument("--target-error", type=float, metavar="E",
                   help="render until the estimated relative standard error sqrt(mean over pixels of "
                        "Var[mean Y] / (Y^2 + 0.01)), from the samples' second moments, is at most E "
                        "(header pbr_relative_error); with --time, whichever comes first")
    r.add_argument("--denoise", action="store_true",
                   help="also write NAME.denoised.exr: Open Image Denoise with albedo and normal guides "
                        "from the path integrator (the image itself is unchanged); pip install 'pbr[denoise]'")
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("-D", "--define", action="append", metavar="NAME=VALUE",
                   help="override a <default> parameter; NAME=A..B renders every integer from A to B")
    r.add_argument("--backend", choices=("llvm", "cuda"), default="llvm")
    r.add_argument("--mode", choices=("rgb", "spectral", "mono"), default="rgb",
                   help="colour mode: rgb (default), spectral (4 wavelengths a path, as Mitsuba's "
                        "*_spectral variants) or mono (luminance, as *_mono); docs/spectral.md")
    r.add_argument("--accel", choices=("auto", "bvh", "embree"), default="auto",
                   help="trace with Embree (LLVM only), pbr's own BVH, or Embree where it loads")
    r.add_argument("--png", action="store_true", help="also write an sRGB PNG beside the EXR")
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bar, summary or warnings")
    r.add_argument("-v", "--verbose", action="store_true", help="timings of load, BVH build, render, write")
    r.add_argument("--checkpoint", metavar="FILE",
                   help="keep the accumulated film in FILE (atomically; on interruption too)")
    r.add_argument("--checkpoint-every", type=float, default=0.0, metavar="SECONDS",
                   help="save the checkpoint at most every SECONDS (default 0: after every pass)")
    r.add_argument("--resume", metavar="FILE",
                   help="continue the render saved in checkpoint FILE (same scene, seed, spp)")
    r.add_argument("--cluster", metavar="ADDRESS",
                   help="render on the Dask scheduler at ADDRESS (tcp://host:8786), or on a new local "
                        "cluster of N worker processes (local:N); needs pip install 'pbr[distributed]'")
    r.add_argument("--chunk-samples", type=int, metavar="N",
                   help="samples per cluster task (default: 4 tasks per worker, 2^20 to 2^24)")
    r.add_argument("--compress", action="store_true", help="workers send their films zlib-compressed")
    r.add_argument("--sha256", action="store_true", help="print the SHA-256 of every file written")
    r.set_defaults(func=cmd_render)
    for name, helptext in (("compare", "compare an image with a reference (Z-test)"),
                           ("reference", "regenerate Mitsuba references"),
                           ("figure", "side-by-side pbr | Mitsuba | z-score figure"),
                           ("bench", "benchmarks against Mitsuba"),
                           ("raster", "rasterize a scene: z-buffer, MSAA, Blinn-Phong, shadow maps")):
        sub.add_parser(name, help=helptext + f" (pbr {name} --help)")
    args = ap.parse_args(argv)
    if args.command == "render" and args.spp is not None and args.spp <= 0:
        ap.error(f"--spp must be positive, got {args.spp}")
    if args.command == "render" and args.time is not None and not args.time >= 0:
        ap.error(f"--time must be >= 0 seconds, got {args.time}")
    if args.command == "render" and args.target_error is not None and not args.target_error > 0:
        ap.error(f"--target-error must be positive, got {args.target_error}")
    if args.command == "render" and args.chunk_samples is not None and args.chunk_samples <= 0:
        ap.error(f"--chunk-samples must be positive, got {args.chunk_samples}")
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
