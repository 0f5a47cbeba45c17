"""`pbr reference --cluster` (pbr/distributed_reference.py): the references of one process, bit
for bit, from one task per scene and pass; a scene a worker cannot load, or workers that die,
fail the run with an error, not a hang. Every run is a subprocess with a timeout, so a hang
fails the test instead of blocking."""
import json
import subprocess
import sys

import pytest

pytest.importorskip("dask.distributed", reason="--cluster needs dask[distributed] (pip install '.[distributed]')")

from pbr import reference as ref  # noqa: E402
from small_scene import ROOT, pbr_env, run_pbr, write_cbox  # noqa: E402

TIMEOUT = 150          # seconds a run may take before the test fails
SPP, PASS_SAMPLES = 8, 512      # 16 × 12 pixels: passes of 2 spp, 4 passes


def scene_folders(root, **renderers):
    """A folder per name of a 16×12 box-filtered Cornell box, rendered by ``renderer``."""
    for name, renderer in renderers.items():
        folder = root / name
        folder.mkdir(parents=True)
        write_cbox(folder, 16, 12, "box")
        (folder / ref.SETTINGS_FILE).write_text(json.dumps({"spp": SPP, "renderer": renderer}))
    return root


def reference(root, *more):
    return run_pbr("reference", "--root", root, "--force", "--pass-samples", PASS_SAMPLES, *more, timeout=TIMEOUT)


@pytest.mark.slow
def test_references_on_a_cluster_are_the_local_ones_bit_for_bit(tmp_path):
    alone = scene_folders(tmp_path / "alone", oracle="mitsuba", own="pbr")
    cluster = scene_folders(tmp_path / "cluster", oracle="mitsuba", own="pbr")
    r = reference(alone)
    assert r.returncode == 0, r.stdout + r.stderr
    r = reference(cluster, "--cluster", "local:2")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "oracle: 4/4 passes (2 spp each)" in r.stdout and "own: 4/4 passes" in r.stdout, r.stdout
    for name in ("oracle", "own"):
        for file in (ref.MEAN_FILE, ref.VAR_FILE):
            assert (alone / name / file).read_bytes() == (cluster / name / file).read_bytes(), (name, file)
        metas = [json.loads((root / name / ref.META_FILE).read_text()) for root in (alone, cluster)]
        for meta in metas:
            del meta["seconds"], meta["date"]
        assert metas[0] == metas[1]
        assert metas[0]["pass_spp"] == 2 and metas[0]["spp"] == SPP


@pytest.mark.slow
def test_a_scene_the_workers_cannot_load_fails_with_their_error(tmp_path):
    root = scene_folders(tmp_path, good="mitsuba", bad="mitsuba")
    xml = root / "bad" / ref.SCENE_FILE
    xml.write_text(xml.read_text().replace("</scene>", '<bsdf type="no_such_bsdf"/></scene>'))
    r = reference(root, "--cluster", "local:1")
    assert r.returncode == 1, r.stdout + r.stderr
    last = r.stdout.splitlines()[-1]
    assert last.startswith("pbr reference: error: ") and "bad" in last and "no_such_bsdf" in last, r.stdout
    assert "Traceback" not in r.stdout + r.stderr
    assert not (root / "bad" / ref.MEAN_FILE).exists()


CRASHING = """
import os, sys
from pathlib import Path
import dask
from dask.distributed import WorkerPlugin
from pbr import distributed, distributed_reference, reference

class Crash(WorkerPlugin):
    '''Every worker, restarted ones too, dies as it renders a pass.'''
    def setup(self, worker):
        from pbr import reference
        reference.MitsubaPasses.render = lambda self, i: os._exit(3)

if __name__ == "__main__":
    dask.config.set({"distributed.scheduler.allowed-failures": 1})    # two deaths make a KilledWorker
    with distributed.connect("local:2") as client:
        client.register_plugin(Crash())
        try:
            distributed_reference.generate_many(client, [Path(sys.argv[1])], pass_samples=512)
        except reference.ReferenceError as e:
            print("error:", e)
"""


@pytest.mark.slow
def test_workers_that_die_fail_the_run(tmp_path):
    root = scene_folders(tmp_path / "scenes", dying="mitsuba")
    script = tmp_path / "crash.py"
    script.write_text(CRASHING)
    r = subprocess.run([sys.executable, str(script), str(root / "dying")], capture_output=True, text=True,
                       timeout=TIMEOUT, cwd=ROOT, env=pbr_env())
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("error: ") and "died again and again" in r.stdout, r.stdout
    assert not (root / "dying" / ref.MEAN_FILE).exists()


TWO_THREADS = """
import logging, sys
from pathlib import Path
import dask
from dask.distributed import Client, LocalCluster
from pbr import distributed_reference

if __name__ == "__main__":
    dask.config.set({"distributed.scheduler.allowed-failures": 0})    # a worker that dies fails the run
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=True, dashboard_address=None,
                      silence_logs=logging.CRITICAL + 1) as cluster, Client(cluster) as client:
        distributed_reference.generate_many(client, [Path(p) for p in sys.argv[1:]], pass_samples=512)
    print("done")
"""


@pytest.mark.slow
def test_a_worker_of_two_threads_renders_one_pass_at_a_time(tmp_path):
    """Mitsuba and pbr passes at once in two threads of one process crash it (a segmentation
    fault) or change Mitsuba's bits (3 runs of 3 without the lock); pbr.distributed.ONE_AT_A_TIME
    runs them one after the other."""
    alone = scene_folders(tmp_path / "alone", oracle="mitsuba", own="pbr")
    two = scene_folders(tmp_path / "two", oracle="mitsuba", own="pbr")
    r = reference(alone)
    assert r.returncode == 0, r.stdout + r.stderr
    script = tmp_path / "two_threads.py"
    script.write_text(TWO_THREADS)
    r = subprocess.run([sys.executable, str(script), str(two / "oracle"), str(two / "own")], capture_output=True,
                       text=True, timeout=TIMEOUT, cwd=ROOT, env=pbr_env())
    assert r.returncode == 0 and r.stdout.strip() == "done", r.stdout + r.stderr
    for name in ("oracle", "own"):
        for file in (ref.MEAN_FILE, ref.VAR_FILE):
            assert (alone / name / file).read_bytes() == (two / name / file).read_bytes(), (name, file)
