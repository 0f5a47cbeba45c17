"""Renders on a Dask cluster: one image from many workers, bit for bit the one-process image.

A render's samples (the pixels of the sample window × the samples per pixel) are cut into
chunks (Chunk): blocks of pixels (whole rows, or equal parts of one row) each with a range of
samples. The cut depends only on the render's size and ``chunk_samples``, never on timings.
Every chunk is a Dask task: the worker loads the scene itself (SceneSource: a file every
worker reads, with its $name parameters; loaded once per worker), adds the chunk's samples
to a film of its own (pbr.renderer.render_block) and returns the window of the film those
samples can reach (FilmPart). The client adds the parts up (pbr.film.hdrfilm.add_state).

Why the image is the one-process image, bit for bit, for any chunking and number of workers:
sample j of pixel q draws from the random stream of (q, j) whatever pass or chunk it falls
in, the worker prepares its film for the whole render's spp (the same fixed-point range and
clamping), and the films sum in integers, which add exactly in any order.

Faults: a worker that dies loses only the tasks it held; Dask runs them again on another.
A task that raises (a worker that cannot load the scene) fails the render with that error.
A stop request (``stop=``, Ctrl-C in ``pbr render``) cancels the tasks left; a checkpoint
(pbr/checkpoint.py's format) then holds the chunks done, and the one-process renderer or a
cluster resumes it. For that the chunks run sweep by sweep (every pixel block of one sample
range, then the next range): the chunks up to the first one missing are a renderer.Progress;
parts that come back ahead of a missing one wait for it before they are added.

Transfer: a part holds the int64 words hi and lo of its window (16 bytes per pixel entry:
channels + weight), so chunks of few pixels and many samples move the fewest bytes; with
``compress`` the words go byte-shuffled through zlib. Where every part is the whole film
(light tracing), groups of max(TREE_LEAVES, workers) consecutive chunks add up on the
workers in a tree of pairwise merges (merge_parts) and the client receives one part a group:
the bytes into the client fall by the group's size, and a group is the unit of progress and
checkpoints (see benchmarks/PERFORMANCE.md).
"""
from __future__ import annotations

import dataclasses
import functools
import logging
import math
import os
import threading
import time
import uuid
import zlib
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

import pbr
from . import checkpoint as ck, jit as jt, renderer
from .checkpoint import loaded_from, scene_hash
from .film.hdrfilm import Window, add_state
from .renderer import DEFAULT_MAX_LANES, Pass, Progress, RenderInterrupted, RenderStats

CHUNK_SAMPLES = 1 << 24       # the largest default chunk (~2-4 s of a simple scene on one core)
MIN_CHUNK_SAMPLES = 1 << 20   # the smallest default chunk: its overhead stays < 5 % (benchmark)
CHUNKS_PER_WORKER = 4         # default chunks: at least this many per worker, for load balance
POLL_SECONDS = 0.05           # how often the client looks at stop requests
TREE_LEAVES = 8               # whole-film parts add on the workers in groups of max(this, workers)

# A worker renders one task at a time, whatever its thread count: two Dr.Jit renders at once
# in one process (a Mitsuba reference pass beside a pbr pass, on a 2-thread worker) crash it
# or change Mitsuba's bits. Each render uses all of Dr.Jit's threads anyway.
ONE_AT_A_TIME = threading.Lock()


@dataclass(frozen=True)
class SceneSource:
    """A scene file that every worker reads at ``path``, with $name ``params`` (name, value)."""
    path: str
    params: tuple = ()
    accel: str = "auto"
    backend: str = "llvm"

    @classmethod
    def of(cls, scene, params: dict | None = None, accel: str = "auto") -> SceneSource:
        """The source of a file path, of a scene pbr.load_file loaded, or ``scene`` itself."""
        if isinstance(scene, SceneSource):
            return scene
        if not isinstance(scene, (str, os.PathLike)):
            kind, path, params = loaded_from(scene) or ("", None, None)
            if kind != "file":
                raise TypeError("a cluster render needs a scene file (workers load it): pass its path, "
                                "or a scene loaded with pbr.load_file")
            scene = path
        params = tuple(sorted((str(k), str(v)) for k, v in (params or {}).items()))
        return cls(os.path.abspath(os.fspath(scene)), params, accel, jt.backend)

    def load(self):
        if jt.backend != self.backend:
            pbr.set_backend(self.backend)
        return pbr.load_file(self.path, accel=self.accel, **dict(self.params))


@dataclass(frozen=True)
class RenderSpec:
    """One render: the scene, its spp (None: the sampler's), seed and sensor. ``scene_hash``:
    the scene's (pbr.checkpoint.scene_hash) when the render began, which keys the workers'
    loaded scenes: a scene file or asset changed since is loaded anew."""
    source: SceneSource
    spp: int | None = None
    seed: int = 0
    sensor: int = 0
    max_lanes: int = DEFAULT_MAX_LANES
    scene_hash: str = ""


@dataclass(frozen=True)
class Layout:
    """A render's shape as a worker loaded it: what the client plans and merges by."""
    size: tuple          # the crop (width, height)
    window: tuple        # the sample window (sw, sh)
    spp: int             # the sampler's spp (rounded as the renderer rounds it)
    channels: tuple
    max_value: float     # the film's fixed-point range
    identity: dict       # what a checkpoint of this render records (renderer.checkpoint_identity)
    whole_film_parts: bool = False      # every chunk reaches the whole film (light tracing)

    @property
    def n_pixels(self) -> int:
        return self.window[0] * self.window[1]

    @property
    def entries(self) -> int:
        return self.size[0] * self.size[1] * (len(self.channels) + 1)


@dataclass(frozen=True)
class Chunk:
    """Samples [sample_start, + spp) of the pixels [pixel_start, + pixel_count) of the sample
    window (row-major): the same samples, from the same streams, as a pass of the renderer."""
    index: int
    pixel_start: int
    pixel_count: int
    sample_start: int
    spp: int

    @property
    def samples(self) -> int:
        return self.pixel_count * self.spp

    def progress_after(self, n_pixels: int) -> Progress:
        """The renderer's progress once this chunk and every one before it are done."""
        end = self.pixel_start + self.pixel_count
        if end == n_pixels:
            return Progress(self.sample_start + self.spp)
        return Progress(self.sample_start, self.spp, end)


@dataclass
class FilmPart:
    """What chunks ``first`` to ``chunk`` add to the film (one chunk, or consecutive ones added
    on the workers): the state of the pixels they reach (``window``; hi and lo packed if
    ``packed``)."""
    chunk: int
    window: Window
    state: dict = field(repr=False)
    seconds: float = 0.0       # the workers' render time
    packed: bool = False
    first: int | None = None   # None: ``chunk``

    @property
    def first_chunk(self) -> int:
        return self.chunk if self.first is None else self.first

    def unpacked(self) -> dict:
        if not self.packed:
            return self.state
        return {"hi": _unshuffle(self.state["hi"]), "lo": _unshuffle(self.state["lo"]),
                "counts": self.state["counts"]}


# ------------------------------------------------------------------------------ planning

def chunk_shape(n_pixels: int, row_pixels: int, spp: int, chunk_samples: int) -> tuple[int, int]:
    """(pixels, spp) of the chunks: as few pixels as hold chunk_samples with all their samples
    (the film a chunk returns is its pixels and the filter's border): whole rows where one
    fits, else an equal split of a row."""
    pixels = max(1, min(n_pixels, chunk_samples // spp))
    if pixels >= row_pixels:
        pixels -= pixels % row_pixels
    else:
        pixels = -(-row_pixels // -(-row_pixels // pixels))    # ceil(row / ceil(row / pixels))
    return pixels, max(1, min(spp, chunk_samples // pixels))


def plan_chunks(n_pixels: int, row_pixels: int, spp: int, chunk_samples: int,
                done: Progress | None = None) -> list[Chunk]:
    """The chunks of the samples left after ``done``, sweep by sweep: every pixel block of a
    sample range (blocks of less than a row within one row), then the next range; the sweep
    under way in ``done`` first."""
    if chunk_samples < 1:
        raise ValueError(f"chunk_samples must be positive, got {chunk_samples}")
    done = done or Progress()
    block, height = chunk_shape(n_pixels, row_pixels, spp, chunk_samples)
    chunks: list[Chunk] = []

    def sweep(sample_start: int, sweep_spp: int, pixel: int) -> None:
        while pixel < n_pixels:
            end = min(n_pixels, pixel + block)
            if block < row_pixels:
                end = min(end, (pixel // row_pixels + 1) * row_pixels)
            chunks.append(Chunk(len(chunks), pixel, end - pixel, sample_start, sweep_spp))
            pixel = end

    start = done.spp_done
    if done.sweep_spp:
        sweep(start, done.sweep_spp, done.sweep_pixels)
        start += done.sweep_spp
    while start < spp:
        sweep(start, min(height, spp - start), 0)
        start += min(height, spp - start)
    return chunks


def default_chunk_samples(total: int, n_workers: int) -> int:
    """CHUNKS_PER_WORKER chunks per worker, within [MIN_CHUNK_SAMPLES, CHUNK_SAMPLES]."""
    return max(MIN_CHUNK_SAMPLES, min(CHUNK_SAMPLES, math.ceil(total / (CHUNKS_PER_WORKER * max(1, n_workers)))))


# ------------------------------------------------------------------------- on the workers

@functools.lru_cache(maxsize=4)
def _scene(source: SceneSource, scene_hash: str):
    """The worker's scene of ``source`` (as hashed), loaded on its first task and kept."""
    return source.load()


def describe(spec: RenderSpec) -> Layout:
    """The render's layout, as the worker that runs this loads the scene."""
    digest = scene_hash(spec.source.path, dict(spec.source.params))
    with ONE_AT_A_TIME:
        setup = renderer.prepare(_scene(spec.source, digest), spec.spp, spec.seed, spec.sensor, None,
                                 spec.max_lanes)
    return Layout(tuple(setup.film.size), tuple(setup.window), setup.spp, setup.channels, setup.film.max_value,
                  renderer.checkpoint_identity(digest, setup.identity()),
                  bool(getattr(setup.integ, "is_adjoint", False)))


def render_chunk(spec: RenderSpec, chunk: Chunk, compress: bool = False) -> FilmPart:
    """Render ``chunk`` of ``spec`` into a zeroed film; the window its samples reach."""
    with ONE_AT_A_TIME:
        scene = _scene(spec.source, spec.scene_hash)
        setup = renderer.prepare(scene, spec.spp, spec.seed, spec.sensor, None, spec.max_lanes)
        t0 = time.perf_counter()
        renderer.render_block(setup, Pass(chunk.index, chunk.pixel_start, chunk.pixel_count, chunk.spp,
                                          chunk.sample_start), spec.max_lanes)
        seconds = time.perf_counter() - t0
        window = _window_reached(setup, chunk)
        state = setup.film.state(window)
    return FilmPart(chunk.index, window, _pack(state) if compress else state, seconds, compress)


def merge_parts(a: FilmPart, b: FilmPart, compress: bool = False) -> FilmPart:
    """Parts of the same window and consecutive chunks, added on a worker (integer sums: the
    order does not matter): what a tree of them sends the client instead of each."""
    if a.window != b.window or a.chunk + 1 != b.first_chunk:
        raise ValueError(f"parts of chunks {a.first_chunk}..{a.chunk} and {b.first_chunk}..{b.chunk} "
                         "are not consecutive parts of one window")
    total = {k: np.array(v, copy=True) for k, v in a.unpacked().items()}
    add_state(total, b.unpacked())
    return FilmPart(b.chunk, a.window, _pack(total) if compress else total, a.seconds + b.seconds, compress,
                    a.first_chunk)


def _pack(state: dict) -> dict:
    return {"hi": _shuffle(state["hi"]), "lo": _shuffle(state["lo"]), "counts": state["counts"]}


def _window_reached(setup, chunk: Chunk) -> Window:
    """The film pixels the chunk's samples reach: its pixels (in crop pixels) and the
    filter's border; the whole film for light tracing (particles land anywhere)."""
    (w, h), (sw, _), (ox, oy) = setup.film.size, setup.window, setup.offset
    if getattr(setup.integ, "is_adjoint", False):
        return Window(range(h), range(w))
    first, last = chunk.pixel_start, chunk.pixel_start + chunk.pixel_count - 1
    rows = range(first // sw + oy, last // sw + oy + 1)
    cols = range(first % sw + ox, last % sw + ox + 1) if len(rows) == 1 else range(ox, sw + ox)
    return setup.film.window_reached(rows, cols)


def _shuffle(words: np.ndarray) -> bytes:
    """int64 words, byte-shuffled (the k-th bytes of all words together) and zlib'd: the high
    bytes of sums of a chunk are mostly 0 or 0xff."""
    return zlib.compress(np.ascontiguousarray(words.view(np.uint8).reshape(-1, 8).T).tobytes(), 1)


def _unshuffle(data: bytes) -> np.ndarray:
    planes = np.frombuffer(zlib.decompress(data), np.uint8).reshape(8, -1)
    return np.ascontiguousarray(planes.T).view(np.int64).reshape(-1)


# ----------------------------------------------------------------------------- on the client

class _Render:
    """One render's film on the client: parts added in chunk order, a checkpoint of the chunks
    up to the first one missing."""

    def __init__(self, spec: RenderSpec, layout: Layout, checkpoint=None, checkpoint_every: float = 0.0,
                 resume=None):
        self.spec = dataclasses.replace(spec, scene_hash=layout.identity["scene_hash"])
        self.layout, self.identity = layout, layout.identity
        self.path, self.every = checkpoint, float(checkpoint_every)
        self.total = None                   # the whole film's state, from the first part on
        self.saved = None                   # (file, progress) saved last
        self.progress = self._resume(resume) if resume is not None else Progress()
        self.first_samples = self.progress.samples(layout.n_pixels)
        self.chunks: list[Chunk] = []
        self.merged, self.waiting = 0, {}
        self.t0 = self.last_save = time.perf_counter()

    def plan(self, chunk_samples: int) -> list[Chunk]:
        lay = self.layout
        self.chunks = plan_chunks(lay.n_pixels, lay.window[0], lay.spp, chunk_samples, self.progress)
        return self.chunks

    def _resume(self, path) -> Progress:
        state = ck.load(path)
        state.check(path, self.identity)
        done = renderer.checkpoint_progress(state, path, self.layout.n_pixels, self.layout.spp)
        film = state.film
        if film["hi"].shape != (self.layout.entries,) or film["lo"].shape != film["hi"].shape \
                or film["counts"].shape != (2,):
            raise ck.CheckpointError(f"{path}: damaged checkpoint (a film of {film['hi'].shape} entries, "
                                     f"this render's has {self.layout.entries})")
        self.total = {"hi": film["hi"].astype(np.int64), "lo": film["lo"].astype(np.int64),
                      "counts": film["counts"].astype(np.uint32)}
        self.saved = (os.path.abspath(path), self.progress_key(done))
        return done

    def _zeros(self) -> dict:
        n = self.layout.entries
        return {"hi": np.zeros(n, np.int64), "lo": np.zeros(n, np.int64), "counts": np.zeros(2, np.uint32)}

    @staticmethod
    def progress_key(p: Progress) -> tuple:
        return (p.spp_done, p.sweep_spp, p.sweep_pixels)

    @property
    def done(self) -> bool:
        return self.merged == len(self.chunks)

    def add(self, part: FilmPart) -> None:
        """Take a part; add it and the waiting ones that follow it, in chunk order."""
        self.waiting[part.first_chunk] = part
        if self.total is None:
            self.total = self._zeros()
        while self.merged in self.waiting:
            p = self.waiting.pop(self.merged)
            add_state(self.total, p.unpacked(), p.window, self.layout.size[0], len(self.layout.channels) + 1)
            self.progress = self.chunks[p.chunk].progress_after(self.layout.n_pixels)
            self.merged = p.chunk + 1
        if self.path is not None and time.perf_counter() - self.last_save >= self.every:
            self.save()

    def save(self) -> None:
        """Write the checkpoint of the chunks merged (unless it holds them already)."""
        if self.path is None:
            return
        if self.total is None:
            self.total = self._zeros()
        key = (os.path.abspath(self.path), self.progress_key(self.progress))
        if key == self.saved:
            return
        p = self.progress
        ck.save(self.path, ck.Checkpoint(self.identity, {
            "spp_done": p.spp_done, "sweep_spp": p.sweep_spp, "sweep_pixels": p.sweep_pixels}, self.total))
        self.last_save, self.saved = time.perf_counter(), key

    def image(self):
        if self.total is None:
            self.total = self._zeros()
        lay = self.layout
        return renderer.image_of(self.total, lay.size, lay.channels, lay.spp, lay.max_value)

    def stats(self) -> RenderStats:
        samples = self.layout.n_pixels * self.layout.spp - self.first_samples
        return RenderStats(time.perf_counter() - self.t0, samples, len(self.chunks),
                           int(self.total["counts"][0]), self.layout.spp)


@dataclass(frozen=True)
class _Task:
    """What a future the client gathers brings: a part of render ``render`` of ``samples``."""
    render: int
    samples: int


class _Cluster:
    """The client's side of renders: tasks submitted (on ``workers``, or any), results collected."""

    def __init__(self, client, workers=None, compress: bool = False, stop=None):
        self.client, self.workers, self.compress, self.stop = client, workers, compress, stop
        self.token = uuid.uuid4().hex[:12]

    def n_workers(self) -> int:
        return len(self.workers) if self.workers else len(self.client.scheduler_info()["workers"])

    def describe(self, specs: list[RenderSpec]) -> list[Layout]:
        """The layouts of the renders, from workers (their error if they cannot load a scene)."""
        futures = [self.client.submit(describe, s, key=f"pbr-describe-{self.token}-{i}", workers=self.workers,
                                      pure=False) for i, s in enumerate(specs)]
        try:
            return self.client.gather(futures)
        finally:
            self.client.cancel(futures)

    def run(self, renders: list[_Render], chunk_samples: int | None, progress, finished) -> None:
        """Render every chunk of ``renders``, earlier renders and chunks first; finished(i, r)
        as render i is complete. A stop request raises RenderInterrupted (checkpoints saved)."""
        futures, order = {}, 0
        for i, r in enumerate(renders):
            total = r.layout.n_pixels * r.layout.spp
            chunks = r.plan(chunk_samples or default_chunk_samples(total, self.n_workers()))
            # parts of the whole film add on the workers, a group of chunks into one
            group = max(TREE_LEAVES, self.n_workers()) if r.layout.whole_film_parts else 1
            for start in range(0, len(chunks), group):
                batch = chunks[start:start + group]
                parts = [self.client.submit(render_chunk, r.spec, c, self.compress, workers=self.workers,
                                            key=f"pbr-chunk-{self.token}-{i}-{c.index}", priority=-order - k,
                                            pure=False) for k, c in enumerate(batch)]
                f = self._tree(parts, f"pbr-merge-{self.token}-{i}-{start}", -order)
                futures[f] = _Task(i, sum(c.samples for c in batch))
                order += len(batch)
        total = sum(r.layout.n_pixels * r.layout.spp for r in renders)
        bar = renderer.progress_bar(progress, total, sum(r.first_samples for r in renders))
        try:
            with renderer.stops_deferred(self.stop):
                for i, r in enumerate(renders):
                    if r.done:                      # a resumed render with nothing left
                        finished(i, r)
                self._collect(futures, renders, bar, finished)
        finally:
            self.client.cancel(list(futures))
            if bar is not None:
                bar.close()

    def _tree(self, parts: list, key: str, priority: int):
        """The future of the parts' sum: pairwise merges on the workers, consecutive chunks
        together (the part itself if one). Only the sum's future is kept: Dask keeps the parts
        until their merges have run, and runs them again if a worker holding one dies."""
        level = 0
        while len(parts) > 1:
            pairs = zip(parts[0::2], parts[1::2])
            parts = [self.client.submit(merge_parts, a, b, self.compress, key=f"{key}-{level}-{j}",
                                        workers=self.workers, priority=priority, pure=False)
                     for j, (a, b) in enumerate(pairs)] + parts[len(parts) - len(parts) % 2:]
            level += 1
        return parts[0]

    def _collect(self, futures: dict, renders: list[_Render], bar, finished) -> None:
        from dask.distributed import as_completed  # optional dependency: the distributed extra
        completed = as_completed(list(futures))
        while futures:
            if renderer.stop_requested(self.stop):
                self._interrupt(futures, renders)
            batch = completed.next_batch(block=False) if completed.has_ready() else []
            if not batch:
                time.sleep(POLL_SECONDS)
                continue
            for f in batch:
                task = futures.pop(f)
                i, r = task.render, renders[task.render]
                r.add(f.result())           # the worker's error, if it raised
                if bar is not None:
                    bar.update(task.samples)
                if r.done:
                    r.save()
                    finished(i, r)

    def _interrupt(self, futures: dict, renders: list[_Render]) -> None:
        self.client.cancel(list(futures))
        futures.clear()
        left = [r for r in renders if not r.done]
        for r in left:
            r.save()
        r = left[0]
        raise RenderInterrupted(r.progress.spp_done, r.layout.spp)


def render(client, scene, spp: int | None = None, seed: int = 0, *, params: dict | None = None, sensor: int = 0,
           accel: str = "auto", chunk_samples: int | None = None, progress: bool | None = None, stop=None,
           checkpoint=None, checkpoint_every: float = 0.0, resume=None, workers=None, compress: bool = False,
           max_lanes: int = DEFAULT_MAX_LANES):
    """Render ``scene`` (a file path every worker reads, a scene loaded by pbr.load_file, or a
    SceneSource; ``params``: its $name values) on the cluster of ``client``, a
    dask.distributed.Client; returns the pbr.Image of pbr.render with the same spp and seed.

    ``chunk_samples``: samples per task (default: 4 chunks per worker, 2^20..2^24);
    ``workers``: the workers to use (default: all); ``compress``: zlib the films workers send.
    ``stop``, ``checkpoint``, ``checkpoint_every``, ``resume`` as pbr.render's (a checkpoint
    written here resumes in pbr.render, and the other way round). The image's ``stats`` say
    what the render did (``passes``: the chunks).
    """
    spec = RenderSpec(SceneSource.of(scene, params, accel), spp, seed, sensor, max_lanes)
    cluster = _Cluster(client, workers, compress, stop)
    r = _Render(spec, cluster.describe([spec])[0], checkpoint, checkpoint_every, resume)
    cluster.run([r], chunk_samples, progress, lambda i, r: None)
    image = r.image()
    image.stats = r.stats()
    return image


def render_many(client, specs: list[RenderSpec], *, chunk_samples: int | None = None, progress: bool | None = None,
                stop=None, workers=None, compress: bool = False, on_image=None) -> list:
    """Render several scenes at once, one task per scene and chunk; returns their images in
    order. ``on_image(i, image, stats)``: called as render i completes, which then keeps
    nothing of it (its place in the list is None)."""
    cluster = _Cluster(client, workers, compress, stop)
    renders = [_Render(s, layout) for s, layout in zip(specs, cluster.describe(list(specs)))]
    images = [None] * len(renders)

    def finished(i: int, r: _Render) -> None:
        image, stats = r.image(), r.stats()
        r.total = None                      # its film is no longer needed
        if on_image is None:
            images[i] = image
        else:
            on_image(i, image, stats)

    cluster.run(renders, chunk_samples, progress, finished)
    return images


@contextmanager
def connect(address: str, stop=None):
    """A Client of the scheduler at ``address`` ('tcp://host:8786'), or for 'local:N' of a new
    LocalCluster of N single-threaded worker processes on this machine (localhost only, no
    dashboard), each with 1/N of its cores for Dr.Jit unless DRJIT_NUM_THREADS says otherwise.
    Closing is not interrupted by stop signals (``stop``: the renderer.StopRequest that they
    set)."""
    from dask.distributed import Client  # optional dependency: the distributed extra
    cluster = _local_cluster(address) if address.startswith("local:") else None
    try:
        client = Client(cluster if cluster is not None else address)
        try:
            yield client
        finally:
            with renderer.stops_deferred(stop):
                client.close()
    finally:
        if cluster is not None:
            with renderer.stops_deferred(stop):
                cluster.close()


def _local_cluster(address: str):

    from dask.distributed import LocalCluster  # optional dependency: the distributed extra
    n = address.removeprefix("local:")
    if not n.isdigit() or int(n) < 1:
        raise ValueError(f"--cluster local:N needs a positive number of workers, got {address!r}")
    n = int(n)
    threads = os.environ.get("DRJIT_NUM_THREADS") or str(max(1, (os.cpu_count() or 1) // n))
    # No dashboard; the scheduler's HTTP routes (health, metrics) on a free localhost port. No
    # logs: errors come back through the tasks, and closing after a stop logs the releases of
    # results still under way as CRITICAL ("Closed comm while trying to write").
    # The workers ignore SIGINT (a preload, run as each starts): Ctrl-C in a terminal reaches
    # the whole process group, and this process stops the render and closes them.
    return LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                        dashboard_address=None, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                        silence_logs=logging.CRITICAL + 1, env={"DRJIT_NUM_THREADS": threads},
                        preload=["import signal; signal.signal(signal.SIGINT, signal.SIG_IGN)"])

