"""Rendering: camera rays for every pixel and sample, integrated and splatted, pass by pass.

The work is cut into passes of at most ``max_lanes`` samples so that indices stay within
32 bits and memory stays bounded whatever the resolution and sample count. Each pass is
waited for before the next is traced (Dr.Jit's ``eval`` only queues it): the progress bar
counts finished samples, at most one pass is in flight, and a stop request (Ctrl-C,
``stop=``) is honoured between passes. Passes are sized to take about ``PASS_SECONDS``.

Passes run in sweeps: a sweep adds the same number of samples to every pixel, in blocks of
pixels when one pass cannot hold them all. Sample j of pixel q draws from the same random
stream whatever pass it falls in, and the film sums in fixed point, so the image does not
depend on the passes. For the same reason any block of pixels × a sample range can be rendered
on its own into a film of its own (render_block), and such films add up exactly to the
whole render's (pbr.film.hdrfilm.add_state): pbr/distributed.py renders on a cluster so.

A pass is traced once per process (FrozenPass, Dr.Jit's ``dr.freeze``): a later pass of the
same size and seed, in this render or the next, replays the recorded kernels with the new
pass parameters and film, without tracing the integrator in Python again. What the pass
reads (pbr.freeze.state) is its key: an edited scene or another integrator records anew.
Embree scenes freeze too (their entry points and scene handles are arrays the state holds,
pbr.accel.embree). Light tracing is not frozen (see _freezable), nor the passes of a
scene whose state is large (MAX_FROZEN_ENTRIES: walking it would cost more than tracing),
nor any pass when the environment variable ``PBR_FREEZE=0`` is set (for debugging: every
pass traced). Freezing never changes an image: it replays the kernels tracing would give.
"""
from __future__ import annotations

import gc
import os
import sys
import threading
import time
import warnings
from contextlib import contextmanager
from dataclasses import dataclass

import drjit as dr

from . import __version__
from . import checkpoint as ck
from . import heap
from . import jit as jt
from .checkpoint import CheckpointError
from .errors import SceneError
from .film.hdrfilm import develop_state
from .freeze import host_bytes, state as freeze_state
from .image import Image
from .integrators.base import next_1d, next_2d

DEFAULT_MAX_LANES = int(os.environ.get("PBR_MAX_LANES", 1 << 22))
PASS_SECONDS = float(os.environ.get("PBR_PASS_SECONDS", 0.5))   # target wall time of a pass
FIRST_PASS_LANES = 1 << 16
# FrozenPass freezes the passes of a scene whose state (pbr.freeze) has at most MAX_FROZEN_ENTRIES
# entries and MAX_FROZEN_HOST_BYTES of numpy arrays to digest: walking it costs less than tracing
# (veach_mis: 758 entries, 1.2 ms; many_emitters: 56777, 72 ms; mesh_1m: 0.26 s of digests)
MAX_FROZEN_ENTRIES = 4096
MAX_FROZEN_HOST_BYTES = 1 << 20


@dataclass(frozen=True)
class Pass:
    index: int
    pixel_start: int   # first pixel (row-major in the crop window)
    pixel_count: int
    spp: int           # samples per pixel in this pass
    sample_start: int = 0   # index (within its pixel) of the pass's first sample of each pixel


@dataclass
class Progress:
    """Samples done: every pixel has ``spp_done``; pixels [0, sweep_pixels) of the sweep under
    way (``sweep_spp`` samples per pixel; 0: none under way) have sweep_spp more."""
    spp_done: int = 0
    sweep_spp: int = 0
    sweep_pixels: int = 0

    def next_pass(self, index: int, n_pixels: int, spp: int, lanes: int) -> Pass:
        """The next pass of at most ``lanes`` samples (at least one pixel's sweep chunk)."""
        if self.sweep_spp == 0:
            block = min(n_pixels, lanes)
            self.sweep_spp = max(1, min(spp - self.spp_done, lanes // block))
        count = max(1, min(n_pixels - self.sweep_pixels, lanes // self.sweep_spp))
        return Pass(index, self.sweep_pixels, count, self.sweep_spp, self.spp_done)

    def advance(self, p: Pass, n_pixels: int) -> None:
        self.sweep_pixels += p.pixel_count
        if self.sweep_pixels == n_pixels:
            self.spp_done += self.sweep_spp
            self.sweep_spp = self.sweep_pixels = 0

    def samples(self, n_pixels: int) -> int:
        return n_pixels * self.spp_done + self.sweep_pixels * self.sweep_spp


def _check_plan(n_pixels: int, spp: int, max_lanes: int) -> None:
    if n_pixels <= 0 or spp <= 0:
        raise ValueError(f"nothing to render: {n_pixels} pixels × {spp} spp")
    if max_lanes < 1 or max_lanes >= 1 << 32:
        raise ValueError(f"max_lanes must be in [1, 2^32), got {max_lanes}")


def plan_passes(n_pixels: int, spp: int, max_lanes: int = DEFAULT_MAX_LANES) -> list[Pass]:
    """The passes of ≤ max_lanes lanes (sweeps of pixel blocks × spp chunks) that render
    n_pixels × spp samples when every pass may take max_lanes."""
    _check_plan(n_pixels, spp, max_lanes)
    progress, passes = Progress(), []
    while progress.spp_done < spp:
        passes.append(progress.next_pass(len(passes), n_pixels, spp, max_lanes))
        progress.advance(passes[-1], n_pixels)
    return passes


def next_lanes(lanes: int, seconds: float, max_lanes: int) -> int:
    """Lanes for the next pass so that it takes about PASS_SECONDS: ∝ 1/seconds, changed by
    at most 4× a pass (the first pass includes compiling the kernel), within [1, max_lanes]."""
    factor = 4.0 if seconds <= 0 else min(4.0, max(0.25, PASS_SECONDS / seconds))
    return max(1, min(max_lanes, int(lanes * factor)))


@dataclass
class PassSizer:
    """The lanes of the next pass: from ``start`` (default FIRST_PASS_LANES), sized by the
    kernel's wall time (next_lanes, coarse), never below FIRST_PASS_LANES: tracing a pass costs about
    the same at any size (0.8 s with 1024 emitters), so slow tracing must not shrink passes."""
    max_lanes: int
    start: int = FIRST_PASS_LANES
    lanes: int = 0

    def __post_init__(self):
        self.lanes = min(self.max_lanes, max(FIRST_PASS_LANES, self.start))

    def update(self, p: Pass, seconds: float) -> None:
        n = p.pixel_count * p.spp
        if 2 * n >= self.lanes:            # a sweep's small remainder says little
            self.lanes = max(min(self.max_lanes, FIRST_PASS_LANES),
                             coarse(next_lanes(self.lanes, seconds * self.lanes / n, self.max_lanes)))


def coarse(lanes: int) -> int:
    """``lanes`` rounded down to 4, 5, 6 or 7 times a power of two: a render's passes take few
    sizes, each traced once (FrozenPass records a pass per size)."""
    shift = max(0, lanes.bit_length() - 3)
    return (lanes >> shift) << shift


class RenderInterrupted(Exception):
    """The render stopped at a stop request, after ``spp_done`` of ``spp`` samples per pixel
    (a checkpoint, if asked for, holds them)."""

    def __init__(self, spp_done: int, spp: int):
        super().__init__(f"interrupted after {spp_done} of {spp} samples")
        self.spp_done, self.spp = spp_done, spp


@dataclass
class RenderStats:
    seconds: float
    samples: int       # rendered by this call
    passes: int
    nonfinite: int
    spp: int = 0       # samples per pixel of the image
    first_pass_seconds: float = 0.0   # includes compiling the kernel (if not cached)
    first_pass_lanes: int = 0         # the lanes the first pass could take (PassSizer.lanes)

    @property
    def samples_per_second(self) -> float:
        return self.samples / self.seconds if self.seconds > 0 else float("nan")


class StopRequest:
    """A request to stop, passed as render's ``stop=`` (threading.Event's set and is_set).
    ``deferring`` is true while a render loop runs (this module's or pbr.distributed's) or a
    cluster closes: a signal handler then only sets the request, which the loop reads between
    passes, instead of aborting at once."""

    def __init__(self):
        self._event = threading.Event()
        self.deferring = False

    def set(self) -> None:
        self._event.set()

    def is_set(self) -> bool:
        return self._event.is_set()


@contextmanager
def stops_deferred(stop):
    """Mark ``stop`` (a StopRequest; other stop objects carry no mark) as deferring inside."""
    if not isinstance(stop, StopRequest):
        yield
        return
    previous, stop.deferring = stop.deferring, True
    try:
        yield
    finally:
        stop.deferring = previous


def stop_requested(stop) -> bool:
    if stop is None:
        return False
    return bool(stop.is_set() if hasattr(stop, "is_set") else stop())


def render(scene, spp: int | None = None, seed: int = 0, sensor: int = 0, progress: bool | None = None,
           max_lanes: int = DEFAULT_MAX_LANES, integrator=None, stop=None, checkpoint=None,
           checkpoint_every: float = 0.0, resume=None, scene_hash: str | None = None, until=None):
    """Render ``scene`` with its integrator; returns a pbr.image.Image (channels from the integrator).

    spp defaults to the sensor's sampler ``sample_count``; ``seed`` decorrelates renders.
    ``stop``: a threading.Event (or a function) checked between passes; once set, render
    raises RenderInterrupted. ``checkpoint``: a file (pbr/checkpoint.py) written after a
    pass once ``checkpoint_every`` seconds have passed since the last (0: after every pass),
    on interruption and at the end. ``resume``: a checkpoint to continue from; it must be of
    this scene (``scene_hash``, default: the hash of what pbr.load_file/load_dict read),
    seed, spp, sensor, channels, backend and pbr version (else CheckpointError).
    ``until``: a function of (spp done, film) called whenever every pixel has the same
    number of samples (between sweeps, see above, and at a resumed checkpoint's whole spp);
    True stops the render there, with an image of the spp done (pbr/budget.py).
    The image's ``stats`` (a RenderStats) say what the render did.
    """
    with stops_deferred(stop):
        try:
            return _render(scene, spp, seed, sensor, progress, max_lanes, integrator, stop,
                           checkpoint, checkpoint_every, resume, scene_hash, until)
        except RuntimeError as e:
            # A plugin that refuses to be evaluated (e.g. a spectral-only spectrum) raises
            # SceneError while the kernel is traced; Dr.Jit's loops wrap it in a RuntimeError.
            cause = _scene_error_in(e)
            if cause is None:
                raise
            raise cause from None


def _scene_error_in(e: BaseException):
    """The SceneError that caused ``e`` (through its __cause__ chain), or None."""
    seen = set()
    while e is not None and id(e) not in seen:
        if isinstance(e, SceneError):
            return e
        seen.add(id(e))
        e = e.__cause__
    return None


@dataclass
class RenderSetup:
    """What every pass of one render shares: the sensor, its sampler set to the render's spp,
    the integrator, the film (prepared for the channels and spp) and the sample window."""
    scene: object
    cam: object
    integ: object
    sampler: object
    film: object
    spp: int
    seed: int
    sensor: int
    channels: tuple
    offset: tuple      # (ox, oy): the sample window's corner in crop pixels
    window: tuple      # (sw, sh): its size

    @property
    def n_pixels(self) -> int:
        return self.window[0] * self.window[1]

    def identity(self) -> dict:
        """What a checkpoint of this render records besides the scene hash, backend and version."""
        mode = self.scene.mode.name
        return {"seed": self.seed, "spp": self.spp, "sensor": self.sensor, "channels": list(self.channels),
                **({} if mode == "rgb" else {"mode": mode})}


def prepare(scene, spp: int | None = None, seed: int | None = 0, sensor: int = 0, integrator=None,
            max_lanes: int = DEFAULT_MAX_LANES) -> RenderSetup:
    """Check the render's parameters and zero the film for it (see render())."""
    if not 0 <= sensor < len(scene.sensors):
        raise IndexError(f"sensor index {sensor} out of range: the scene has {len(scene.sensors)} sensors")
    cam = scene.sensors[sensor]
    integ = integrator if integrator is not None else scene.integrator
    spp = int(spp if spp is not None else cam.sampler.sample_count)
    if spp <= 0:
        raise ValueError(f"spp must be positive, got {spp}")
    sampler = cam.sampler.with_sample_count(spp)   # as Mitsuba's set_sample_count: rounded if need be
    spp = sampler.sample_count
    seed = int(seed) if seed is not None else int(getattr(cam.sampler, "seed", 0))
    scene.light_sampler                    # made now, outside any recording of a frozen pass
    film = cam.film
    offset, window = film.sample_window()     # crop, grown by the filter border if sample_border
    _check_plan(window[0] * window[1], spp, max_lanes)
    channels = film.channels_for(integ)
    film.prepare(len(channels), spp)
    if getattr(integ, "is_adjoint", False):   # light tracing: n_pixels·spp particles, splatted
        integ.prepare(scene, cam, spp, window[0] * window[1] * spp)
    return RenderSetup(scene, cam, integ, sampler, film, spp, seed, sensor, channels, offset, window)


def render_block(setup: RenderSetup, block: Pass, max_lanes: int = DEFAULT_MAX_LANES) -> int:
    """Add the samples [block.sample_start, + block.spp) of the pixels [block.pixel_start,
    + block.pixel_count) to setup.film, in passes of at most max_lanes sized by wall time;
    returns the passes run. Sample j of pixel q is the one a whole render draws, so blocks
    that tile the pixels × samples give the whole render's film, whatever the tiling."""
    done, sizer, n_passes = Progress(), PassSizer(max_lanes), 0
    while done.spp_done < block.spp:
        p = done.next_pass(n_passes, block.pixel_count, block.spp, sizer.lanes)
        t_pass = time.perf_counter()
        _run_pass(setup, Pass(p.index, block.pixel_start + p.pixel_start, p.pixel_count, p.spp,
                              block.sample_start + p.sample_start))
        sizer.update(p, time.perf_counter() - t_pass)
        done.advance(p, block.pixel_count)
        n_passes += 1
    return n_passes


def _run_pass(setup: RenderSetup, p: Pass) -> None:
    """Render pass ``p`` and wait for it: its samples are done. No AD graph: a scene's
    differentiated parameters (pbr.differentiable) are AD leaves, which a render only reads."""
    with dr.suspend_grad():
        _render_pass(setup.scene, setup.cam, setup.sampler, setup.integ, setup.film, p, setup.seed,
                     setup.offset, setup.window, setup.film.rfilter.is_box)
    dr.sync_thread()


def image_of(state: dict, size: tuple, channels: tuple, spp: int, max_value: float):
    """The developed pbr.Image of a film state (HDRFilm.state()), warning of the samples its
    counters say were dropped (non-finite) or clamped."""
    return _image(develop_state(state, size, len(channels)), state["counts"], channels, spp, max_value)


def _image(array, counts, channels: tuple, spp: int, max_value: float):
    """pbr.Image of a developed film, warning of the samples ``counts`` (HDRFilm.counts())
    say were dropped (non-finite) or clamped."""
    nonfinite, clamped = (int(c) for c in counts)
    if nonfinite:
        warnings.warn(f"{nonfinite} non-finite sample values were dropped from the film", RuntimeWarning)
    if clamped:
        warnings.warn(f"{clamped} samples had a value beyond the film's fixed-point range "
                      f"±{max_value:g} and were clamped to it", RuntimeWarning)
    img = Image(array, tuple(channels), metadata={"pbr_spp": int(spp)})
    img.spp = spp
    return img


def _render(scene, spp, seed, sensor, progress, max_lanes, integrator, stop,
            checkpoint, checkpoint_every, resume, scene_hash, until=None):
    setup = prepare(scene, spp, seed, sensor, integrator, max_lanes)
    spp, n_pixels, film = setup.spp, setup.n_pixels, setup.film
    done = Progress()
    saver = None
    if checkpoint is not None or resume is not None:
        saver = _Checkpointer(scene, scene_hash, film, setup.identity())
        if resume is not None:
            done = saver.resume(resume, n_pixels)
        saver.path, saver.every = checkpoint, float(checkpoint_every)
    total = n_pixels * spp
    first = done.samples(n_pixels)
    bar = progress_bar(progress, total, first, until is None)
    # Passes grow from a small first one only where something happens between passes (a
    # progress bar, a stop request, a checkpoint, a budget); otherwise each is max_lanes, so
    # a render of up to max_lanes samples is one kernel, as Mitsuba's (cbox 512², 8 spp: 4
    # passes of 3 sizes -> 1). An adaptive render starts at the pass size the last one of this
    # sensor and integrator reached.
    adaptive = bar is not None or saver is not None or stop is not None or until is not None
    key = (sensor, id(setup.integ))
    if key not in scene.pass_lanes:
        heap.release_free_memory()      # what the load freed, before the passes add their own
    sizer = PassSizer(max_lanes, scene.pass_lanes.get(key, FIRST_PASS_LANES) if adaptive else max_lanes)
    first_lanes = sizer.lanes
    n_passes, first_pass = 0, 0.0
    t0 = time.perf_counter()
    try:
        while done.spp_done < spp:
            if until is not None and done.sweep_spp == 0 and done.spp_done > 0 and until(done.spp_done, film):
                break
            if stop_requested(stop):
                if saver is not None:
                    saver.save(done)
                raise RenderInterrupted(done.spp_done, spp)
            p = done.next_pass(n_passes, n_pixels, spp, sizer.lanes)
            t_pass = time.perf_counter()
            _run_pass(setup, p)
            seconds = time.perf_counter() - t_pass
            if n_passes == 0:
                first_pass = seconds
            done.advance(p, n_pixels)
            n_passes += 1
            if adaptive:
                sizer.update(p, seconds)
            if bar is not None:
                bar.update(p.pixel_count * p.spp)
            if saver is not None and saver.due():
                saver.save(done)
    finally:
        if bar is not None:
            bar.close()
    seconds = time.perf_counter() - t0
    if adaptive:
        scene.pass_lanes[key] = sizer.lanes
    if saver is not None:
        saver.save(done)
    # developed from the accumulator itself: state()'s hi and lo copies would add to the peak
    counts = film.counts()
    image = _image(film.develop(), counts, setup.channels, done.spp_done, film.max_value)
    image.stats = RenderStats(seconds, done.samples(n_pixels) - first, n_passes, int(counts[0]),
                              done.spp_done, first_pass, first_lanes)
    return image


def progress_bar(progress: bool | None, total: int, first: int, known: bool = True):
    """A tqdm bar of samples (None if ``progress`` is false, or nothing is left to render);
    ``progress`` None: a bar for a render of over 4·FIRST_PASS_LANES samples where stderr is a
    terminal, or ``PBR_PROGRESS=1`` asks for one (``0``: never). ``known`` false: the render
    may stop before ``total``, so the bar counts samples without a total."""
    if progress is None:
        wanted = os.environ.get("PBR_PROGRESS", "")
        progress = total > 4 * FIRST_PASS_LANES and (wanted == "1" or (wanted != "0" and _interactive()))
    if not progress or first >= total:
        return None
    from tqdm import tqdm  # lean start-up: tqdm takes 0.1 s to import, only progress bars use it
    # smoothing 0: the rate shown is samples done / time, as in the final statistics
    return tqdm(total=total if known else None, initial=first, unit="spl", unit_scale=True, desc="render",
                leave=False, smoothing=0)


def _interactive() -> bool:
    return sys.stderr is not None and sys.stderr.isatty()


def checkpoint_identity(scene_hash: str, identity: dict) -> dict:
    """What a checkpoint must match: the scene hash, RenderSetup.identity(), backend, version."""
    return {"scene_hash": scene_hash, **identity, "backend": jt.backend, "version": __version__}


def checkpoint_progress(state, path, n_pixels: int, spp: int) -> Progress:
    """The progress in checkpoint ``state`` (pbr.checkpoint.Checkpoint) of a render of
    n_pixels × spp samples; CheckpointError if it cannot be one of its."""
    try:
        done = Progress(**{k: int(state.progress[k]) for k in ("spp_done", "sweep_spp", "sweep_pixels")})
    except (KeyError, TypeError, ValueError) as e:
        raise CheckpointError(f"{path}: damaged checkpoint ({e})") from None
    if not (0 <= done.spp_done <= spp and 0 <= done.sweep_pixels < n_pixels
            and 0 <= done.sweep_spp <= spp - done.spp_done):
        raise CheckpointError(f"{path}: damaged checkpoint (progress {state.progress})")
    return done


class _Checkpointer:
    """Saves the film and progress to ``path`` (pbr/checkpoint.py), and resumes from one."""

    def __init__(self, scene, scene_hash, film, identity: dict):
        self.ck, self.film = ck, film
        self.identity = checkpoint_identity(scene_hash or ck.scene_hash_of(scene), identity)
        self.path, self.every = None, 0.0
        self.last_time, self.last_saved = time.perf_counter(), None   # (file, progress) saved last

    def resume(self, path, n_pixels: int) -> Progress:
        state = self.ck.load(path)
        state.check(path, self.identity)
        done = checkpoint_progress(state, path, n_pixels, self.identity["spp"])
        try:
            self.film.restore(state.film)
        except (KeyError, TypeError, ValueError) as e:
            raise self.ck.CheckpointError(f"{path}: damaged checkpoint ({e})") from None
        self.last_saved = (os.path.abspath(path), (done.spp_done, done.sweep_spp, done.sweep_pixels))
        return done

    def due(self) -> bool:
        return self.path is not None and time.perf_counter() - self.last_time >= self.every

    def save(self, done: Progress) -> None:
        if self.path is None:
            return
        saved = (os.path.abspath(self.path), (done.spp_done, done.sweep_spp, done.sweep_pixels))
        if saved == self.last_saved:
            return
        self.ck.save(self.path, self.ck.Checkpoint(self.identity, {
            "spp_done": done.spp_done, "sweep_spp": done.sweep_spp, "sweep_pixels": done.sweep_pixels},
            self.film.state()))
        self.last_time, self.last_saved = time.perf_counter(), saved


def _render_pass(scene, cam, sampler, integ, film, p: Pass, seed: int, offset, window, box: bool) -> None:
    """Trace, integrate and splat the samples of pass ``p`` (queued: runs at the dr.eval())."""
    # opaque: kernel parameters, so that every pass runs the same compiled kernel
    params = tuple(dr.opaque(jt.UInt32, v) for v in (p.spp, p.pixel_start, p.sample_start))
    objs = (scene, cam, sampler, integ, film, offset, window, box)
    n, coalesce = p.pixel_count * p.spp, p.spp >= 4
    if not 0 <= seed < 2 ** 32:
        raise ValueError(f"seed must be in [0, 2^32), got {seed}")
    # the seed as an input too: another seed replays the recording of a frozen pass
    seed = dr.opaque(jt.UInt32, seed)
    if not _freezable(scene, integ):
        _trace_pass(objs, n, coalesce, seed, *params)
        return
    film.adopt(*_frozen_passes(scene)(objs, n, coalesce, seed, *params))


def _freezable(scene, integ) -> bool:
    """Whether a pass may be replayed from a recording (FrozenPass); PBR_FREEZE=0: never."""
    if os.environ.get("PBR_FREEZE", "1") == "0":
        return False
    # light tracing: not recorded yet (its per-render state from integ.prepare is untested frozen);
    # AD-attached parameters (pbr.differentiable): kernel inputs with AD edges, not frozen
    return not getattr(integ, "is_adjoint", False) and not scene.ad_values


def _frozen_passes(scene):
    """The scene's FrozenPass, made at its first render."""
    if scene.frozen_pass is None:
        scene.frozen_pass = FrozenPass()
    return scene.frozen_pass


class FrozenPass:
    """_trace_pass under dr.freeze: a pass whose inputs match a recorded one launches the
    recorded kernels without tracing. Its inputs, and the key of its recordings, are every
    Dr.Jit array and Python value reachable from the scene, sensor, sampler, integrator and
    film (pbr.freeze.state), not the objects themselves: a render's sampler is a new copy
    (RenderSetup), whose id Dr.Jit would take as a new key."""

    def __init__(self):
        self.objs = None
        self.run = dr.freeze(self._run, state_fn=lambda *_: freeze_state(self.objs), warn_after=100, limit=64)
        self.traced = None      # True: every pass traced (decided at the first pass or a failed recording)

    def __call__(self, objs, *args):
        # Every call walks the state, then dr.freeze its entries: 758 entries (veach_mis) cost
        # 2.2 ms a pass against 15 ms of tracing, 56777 (many_emitters) 310 ms against 17 ms
        if self.traced is None:
            entries = freeze_state(objs)
            self.traced = len(entries) > MAX_FROZEN_ENTRIES or host_bytes(entries) > MAX_FROZEN_HOST_BYTES
        if not self.traced:
            try:
                return self._frozen(objs, args)
            except RuntimeError as e:
                if _scene_error_in(e) is not None:
                    raise
                # dr.freeze refused to record it (an input it cannot see, a pointer it cannot
                # map), checked before it launched the pass's kernels: traced from now on
                self.traced = True
        return _trace_pass(objs, *args)

    def _frozen(self, objs, args):
        # No garbage collection while recording: an Embree scene freed then queues its release
        # (jit_enqueue_host_func), which a recording cannot hold, and Dr.Jit aborts.
        self.objs, collecting = objs, gc.isenabled()
        gc.disable()
        try:
            return self.run(*args)
        finally:
            self.objs = None
            if collecting:
                gc.enable()

    def _run(self, *args):
        return _trace_pass(self.objs, *args)


def _trace_pass(objs, n: int, coalesce: bool, seed, chunk, first_pixel, first_sample):
    """Pass of n samples: ``chunk`` samples per pixel from sample ``first_sample`` of pixels from
    ``first_pixel``; returns the film's accumulators (HDRFilm.adopt)."""
    scene, cam, sampler, integ, film, _, _, box = objs
    if getattr(integ, "is_adjoint", False):
        rng, _ = pass_samples(objs, n, seed, chunk, first_pixel, first_sample)
        integ.trace(scene, cam, rng, film, n)
        dr.eval()
        return film.accumulators()
    cs = camera_samples(objs, n, seed, chunk, first_pixel, first_sample)
    values = film.sample_values(integ, scene, cs.rng, cs.ray, cs.weight)
    # a box filter only needs the pixel: integer positions avoid x + u rounding into the next pixel
    film.put(cs.pixel if box else cs.pos, values, coalesce=coalesce)
    dr.eval()
    return film.accumulators()


@dataclass
class CameraSamples:
    """A pass's lanes up to the integrator: their streams, film positions and camera rays."""
    rng: object
    pixel: object       # jt.Array2f: the lane's pixel corner (crop units)
    pos: object         # jt.Array2f: its film position, pixel + the first 2D sample
    ray: object
    weight: object      # the ray's importance (× the wavelengths' weights in spectral mode)


def pass_samples(objs, n: int, seed, chunk, first_pixel, first_sample):
    """(rng, pos) of a pass's lanes: lane idx is sample first_sample + idx % chunk of pixel
    first_pixel + idx // chunk; pos its film position (the stream's first 2D sample)."""
    _, _, sampler, _, _, (ox, oy), (sw, sh), _ = objs
    idx = dr.arange(jt.UInt32, n)
    pixel = first_pixel + idx // chunk
    row = pixel // sw
    x = jt.Float(pixel - row * sw) + ox
    y = jt.Float(row) + oy
    # sample j of pixel q draws from stream j·(pixels) + q, whatever pass it falls in
    sample = first_sample + (idx - (pixel - first_pixel) * chunk)
    # pixel, sample: for the stratifying and pixel samplers; resolution: the pixel samplers'
    rng = sampler.rng(n, seed, 0, lanes=jt.UInt64(sample) * (sw * sh) + jt.UInt64(pixel),
                      pixel=pixel, sample=sample, resolution=(sw, sh))
    corner = jt.Array2f(x, y)
    return rng, (corner, corner + next_2d(rng))


def camera_samples(objs, n: int, seed, chunk, first_pixel, first_sample) -> CameraSamples:
    """The camera rays of a pass's lanes (pass_samples), drawn as Mitsuba's render_sample."""
    scene, cam, _, _, film, _, _, _ = objs
    width, height = film.size
    rng, (corner, pos) = pass_samples(objs, n, seed, chunk, first_pixel, first_sample)
    aperture = next_2d(rng)
    ray, weight = cam.sample_ray(jt.Array2f(pos.x / width, pos.y / height), aperture)
    ray.time = cam.sample_time(rng)      # after the aperture sample, as Mitsuba's render_sample
    if scene.mode.is_spectral:           # after the time sample, as Mitsuba's render_sample
        ray.wavelengths, wavelength_weight = film.sample_wavelengths(scene.mode, next_1d(rng))
        weight = weight * wavelength_weight
    return CameraSamples(rng, corner, pos, ray, weight)
