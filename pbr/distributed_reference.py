"""References (pbr/reference.py) of many scenes on a Dask cluster: one task per scene and pass.

A reference is rendered in passes (reference.pass_spp samples per pixel each, pass i with
its own seed); every pass is a Dask task. A worker loads the scene folder itself, from the
same path (``ReferenceJob``; loaded once per worker and kept), renders the pass with the
renderer the folder's settings name (Mitsuba, the oracle, or pbr for a "pbr" reference) and
returns its raw layers (reference.PassLayers). The client adds them in pass order, exactly
as ``pbr reference`` alone does (reference.MomentSums), and writes the files
(reference.write_reference): reference.exr and reference_var.exr are those of one process,
bit for bit, wherever a pass gives the same bits on any worker (pbr's fixed-point film
always; Mitsuba with the box filter, whose samples of a pixel all fall in one block of
Dr.Jit's threads, as all but seven reference scenes use; a wider filter's float atomics are
not repeatable in one process either).

A worker renders one task at a time (pbr.distributed.ONE_AT_A_TIME), whatever its thread
count: Mitsuba's variant belongs to the process, and a Mitsuba pass beside a pbr pass in two
threads of one process crashes it (a segmentation fault; Dask then runs the task again, on a
worker that may crash again) or changes Mitsuba's bits. A task that raises (a scene or asset the
worker cannot load) or whose workers keep dying fails the run with a ReferenceError naming
the scene; the tasks left are cancelled.
"""
from __future__ import annotations

import functools
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from . import reference as ref
from .distributed import ONE_AT_A_TIME


@dataclass(frozen=True)
class ReferenceJob:
    """The reference of the folder ``scene_dir`` (a path every worker reads) as the client
    planned it; ``digest``: reference.input_digest then, which keys the workers' loaded scenes
    (a scene changed since is loaded anew)."""
    scene_dir: str
    settings: ref.Settings
    spp: int
    seed: int
    pass_samples: int | None
    digest: str

    @classmethod
    def of(cls, scene_dir: Path, spp: int | None, seed: int, pass_samples: int | None) -> ReferenceJob:
        settings, spp = ref.reference_settings(Path(scene_dir), spp)
        return cls(str(Path(scene_dir).resolve()), settings, spp, seed, pass_samples, ref.input_digest(scene_dir))


# ------------------------------------------------------------------------- on the workers

@functools.lru_cache(maxsize=2)
def _passes(job: ReferenceJob):
    return ref.open_passes(Path(job.scene_dir), job.settings, job.spp, job.seed, job.pass_samples)


def describe(job: ReferenceJob) -> ref.PassPlan:
    """The reference's passes, as the worker that runs this loads the scene."""
    with ONE_AT_A_TIME:
        return _passes(job).plan


def render_pass(job: ReferenceJob, index: int) -> ref.PassLayers:
    with ONE_AT_A_TIME:
        return _passes(job).render(index)


# ----------------------------------------------------------------------------- on the client

@dataclass
class _Reference:
    """One reference on the client: passes added in pass order as they come."""
    job: ReferenceJob
    plan: ref.PassPlan
    sums: ref.MomentSums
    waiting: dict
    received: int = 0

    def add(self, layers: ref.PassLayers) -> int:
        """Take a pass; add it and the waiting ones that follow it. The passes received so far."""
        self.waiting[layers.index] = layers
        self.received += 1
        while self.sums.passes in self.waiting:
            self.sums.add(self.waiting.pop(self.sums.passes))
        return self.received

    @property
    def done(self) -> bool:
        return self.sums.passes == self.plan.count


def generate_many(client, scene_dirs: list, spp: int | None = None, seed: int = 0, *,
                  pass_samples: int | None = None, workers=None,
                  log: Callable[[str], None] | None = None) -> list[dict]:
    """Render the references of ``scene_dirs`` on the cluster of ``client`` (a
    dask.distributed.Client), one task per scene and pass, earlier scenes first; write each
    one's files as its last pass is added, as reference.generate(force=True) does. Returns
    their meta, in order. ``log``: a line as each pass is added."""
    log = log or (lambda message: None)
    jobs = [ReferenceJob.of(Path(d), spp, seed, pass_samples) for d in scene_dirs]
    token = uuid.uuid4().hex[:12]
    start = time.perf_counter()
    plans = _gather(client, jobs, [client.submit(describe, j, key=f"pbr-reference-describe-{token}-{k}",
                                                 workers=workers, pure=False) for k, j in enumerate(jobs)])
    refs = [_Reference(j, p, ref.MomentSums(), {}) for j, p in zip(jobs, plans)]
    futures, order = {}, 0
    for k, r in enumerate(refs):
        for i in range(r.plan.count):
            f = client.submit(render_pass, r.job, i, key=f"pbr-reference-pass-{token}-{k}-{i}", workers=workers,
                              priority=-order, pure=False)
            futures[f] = k
            order += 1
    metas: list = [None] * len(refs)
    from dask.distributed import as_completed  # optional dependency: the distributed extra
    try:
        for f in as_completed(list(futures)):
            k = futures.pop(f)
            r = refs[k]
            received = r.add(_result(f, r.job))
            name, plan = Path(r.job.scene_dir).name, r.plan
            log(f"{name}: {received}/{plan.count} passes ({plan.per_pass} spp each), "
                f"{time.perf_counter() - start:.1f} s")
            if r.done and metas[k] is None:
                metas[k] = ref.write_reference(Path(r.job.scene_dir), r.job.settings, plan, r.sums, r.job.spp,
                                               r.job.seed, time.perf_counter() - start)
                r.sums.m1 = r.sums.m2 = None        # no longer needed
    finally:
        client.cancel(list(futures))
    return metas


def _gather(client, jobs: list[ReferenceJob], futures: list) -> list:
    try:
        return [_result(f, j) for f, j in zip(futures, jobs)]
    finally:
        client.cancel(futures)


def _result(future, job: ReferenceJob):
    """The task's result; its error (or its workers' deaths) as a ReferenceError naming the scene."""
    from distributed.scheduler import KilledWorker  # optional dependency: the distributed extra
    try:
        return future.result()
    except KilledWorker as e:
        raise ref.ReferenceError(f"{job.scene_dir}: the workers rendering it died again and again ({e})") from None
    except Exception as e:      # the worker's own error: Mitsuba's RuntimeError, pbr's SceneError, ...
        raise ref.ReferenceError(f"{job.scene_dir}: {type(e).__name__}: {e}") from None
