"""Renders on a Dask cluster (pbr/distributed.py): the image of one process, bit for bit, for
any chunking and number of workers, with workers lost mid-render; a worker that cannot load
the scene fails the render with its error; checkpoints move between a cluster and one process."""
import hashlib
import os
import signal
import threading
import time

import numpy as np
import pytest

pytest.importorskip("dask.distributed", reason="pbr.distributed needs dask[distributed] (pip install '.[distributed]')")

import pbr  # noqa: E402
from pbr import checkpoint as ck  # noqa: E402
from pbr import distributed as pd  # noqa: E402
from pbr.renderer import Progress, RenderInterrupted  # noqa: E402
from small_scene import run_pbr, write_cbox  # noqa: E402

SPP, SEED = 7, 3          # 7: chunks of odd sample ranges


@pytest.fixture(scope="module")
def client():
    with pd.connect("local:3") as c:
        yield c


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    return write_cbox(tmp_path_factory.mktemp("distributed"), 32, 32, "gaussian")


@pytest.fixture(scope="module")
def reference(scene):
    """The one-process render (passes sized by time, as pbr render sizes them)."""
    return np.asarray(pbr.render(pbr.load_file(str(scene)), spp=SPP, seed=SEED, progress=False))


def workers(client, n):
    return sorted(client.scheduler_info()["workers"])[:n]


# ---------------------------------------------------------------------------------- planning

@pytest.mark.parametrize("n_pixels, row, spp, chunk", [(1024, 32, 7, 1000), (1024, 32, 7, 5), (36, 6, 300, 100),
                                                       (10, 10, 1, 3)])
def test_chunks_cover_every_sample_once(n_pixels, row, spp, chunk):
    seen = np.zeros((n_pixels, spp), int)
    chunks = pd.plan_chunks(n_pixels, row, spp, chunk)
    for c in chunks:
        assert 1 <= c.samples <= max(chunk, spp)       # at least one pixel's samples
        seen[c.pixel_start:c.pixel_start + c.pixel_count, c.sample_start:c.sample_start + c.spp] += 1
    assert (seen == 1).all()
    assert [c.index for c in chunks] == list(range(len(chunks)))


def test_chunks_done_in_order_are_the_renderers_progress():
    """After chunks 0..k, the samples done are Progress's (all pixels to spp_done, pixels
    before sweep_pixels sweep_spp more); chunks planned from that progress cover the rest."""
    n_pixels, row, spp = 60, 10, 9
    chunks = pd.plan_chunks(n_pixels, row, spp, 40)
    done = np.zeros((n_pixels, spp), bool)
    for k, c in enumerate(chunks):
        done[c.pixel_start:c.pixel_start + c.pixel_count, c.sample_start:c.sample_start + c.spp] = True
        p = c.progress_after(n_pixels)
        expected = np.zeros_like(done)
        expected[:, :p.spp_done] = True
        expected[:p.sweep_pixels, p.spp_done:p.spp_done + p.sweep_spp] = True
        assert (done == expected).all(), (k, p)
        rest = np.zeros_like(done)
        for r in pd.plan_chunks(n_pixels, row, spp, 25, p):
            rest[r.pixel_start:r.pixel_start + r.pixel_count, r.sample_start:r.sample_start + r.spp] = True
        assert (rest == ~done).all(), (k, p)
    assert pd.plan_chunks(n_pixels, row, spp, 40, Progress(spp)) == []


def test_chunks_are_whole_rows_or_parts_of_one_row_with_all_their_samples_where_they_fit():
    assert pd.chunk_shape(3840 * 2160, 3840, 16384, 1 << 26) == (3840, 16384)
    assert pd.chunk_shape(3840 * 2160, 3840, 16384, 1 << 24) == (960, 16384)     # a quarter of a row
    assert pd.chunk_shape(1024, 32, 8, 1000) == (96, 8)
    assert pd.chunk_shape(1024, 32, 8, 4) == (1, 4)
    for c in pd.plan_chunks(60, 10, 9, 40, Progress(2, 3, 7)):          # resumed mid-row
        assert c.pixel_start // 10 == (c.pixel_start + c.pixel_count - 1) // 10, c


# -------------------------------------------------------------------------------- bit identity

@pytest.mark.slow
@pytest.mark.parametrize("n_workers, chunk_samples", [(1, 1000), (2, 70), (3, 333), (3, 1 << 20)])
def test_cluster_image_is_the_one_process_image(client, scene, reference, n_workers, chunk_samples):
    img = pbr.render(str(scene), spp=SPP, seed=SEED, client=client, workers=workers(client, n_workers),
                     chunk_samples=chunk_samples, progress=False)
    assert img.stats.passes == len(pd.plan_chunks(32 * 32, 32, SPP, chunk_samples))
    np.testing.assert_array_equal(np.asarray(img), reference)
    assert img.metadata["pbr_spp"] == SPP


@pytest.mark.slow
def test_compressed_films_and_a_loaded_scene_give_the_same_image(client, scene, reference):
    loaded = pbr.load_file(str(scene))
    img = pd.render(client, loaded, SPP, SEED, chunk_samples=500, compress=True, progress=False)
    np.testing.assert_array_equal(np.asarray(img), reference)
    other = pd.render(client, loaded, SPP, SEED + 1, chunk_samples=500, progress=False)
    assert not np.array_equal(np.asarray(other), reference)     # the comparison can fail


@pytest.mark.slow
@pytest.mark.parametrize("rfilter, border, integrator", [("box", "false", "path"), ("gaussian", "true", "path"),
                                                       ("tent", "false", "ptracer")])
def test_filters_sample_border_light_tracing_and_parameters(client, tmp_path, rfilter, border, integrator):
    """Box filter (no film border), sample_border (a sample window larger than the crop),
    light tracing (particles reach the whole film) and a $name parameter the workers apply."""
    path = write_cbox(tmp_path, 20, 12, rfilter)
    border_xml = f'<boolean name="sample_border" value="{border}"/>'
    text = path.read_text().replace(f'<rfilter type="{rfilter}"/>', f'<rfilter type="{rfilter}"/>{border_xml}')
    text = text.replace('value="39.3077"', 'value="$fov"')
    text = text.replace('<integrator type="path">', f'<integrator type="{integrator}">')
    path.write_text(text.replace('<scene version="3.0.0">', '<scene version="3.0.0"><default name="fov" value="30"/>'))
    for fov in ("30", "45"):
        local = np.asarray(pbr.render(pbr.load_file(str(path), fov=fov), spp=5, seed=1, progress=False))
        img = pd.render(client, path, 5, 1, params={"fov": fov}, chunk_samples=77, progress=False)
        np.testing.assert_array_equal(np.asarray(img), local)


@pytest.mark.slow
def test_a_scene_file_changed_between_renders_is_loaded_anew(client, tmp_path):
    """The workers keep loaded scenes keyed by the scene's hash, not its path."""
    path = write_cbox(tmp_path, 12, 12)
    first = pd.render(client, path, 3, 0, chunk_samples=100, progress=False)
    path.write_text(path.read_text().replace('value="39.3077"', 'value="25"'))
    second = pd.render(client, path, 3, 0, chunk_samples=100, progress=False)
    local = pbr.render(pbr.load_file(str(path)), spp=3, seed=0, progress=False)
    np.testing.assert_array_equal(np.asarray(second), np.asarray(local))
    assert not np.array_equal(np.asarray(first), np.asarray(second))


@pytest.mark.slow
def test_several_scenes_at_once(client, tmp_path):
    paths = [write_cbox(tmp_path, 16, 16, f, name=f"{f}.xml") for f in ("gaussian", "tent", "box")]
    specs = [pd.RenderSpec(pd.SceneSource.of(p), 4, 2) for p in paths]
    images = pd.render_many(client, specs, chunk_samples=300, progress=False)
    for p, img in zip(paths, images):
        local = pbr.render(pbr.load_file(str(p)), spp=4, seed=2, progress=False)
        np.testing.assert_array_equal(np.asarray(img), np.asarray(local))


# ----------------------------------------------------------------------------------- faults

@pytest.mark.slow
def test_a_missing_asset_fails_the_render_with_the_workers_error(client, tmp_path):
    path = tmp_path / "missing.xml"
    path.write_text(write_cbox(tmp_path, 8, 8).read_text().replace(
        "</scene>", '<shape type="ply"><string name="filename" value="gone.ply"/></shape></scene>'))
    t0 = time.monotonic()
    with pytest.raises(pbr.errors.SceneError, match="gone.ply"):
        pd.render(client, path, 2, progress=False)
    assert time.monotonic() - t0 < 30


def _slow_chunks(log_path):
    """On a worker: every chunk sleeps 0.4 s first and logs its start and end with the pid."""
    from pbr import renderer
    real = renderer.render_block

    def slow(setup, block, max_lanes):
        with open(log_path, "a") as f:
            f.write(f"start {block.index} {os.getpid()}\n")
        time.sleep(0.4)
        n = real(setup, block, max_lanes)
        with open(log_path, "a") as f:
            f.write(f"end {block.index} {os.getpid()}\n")
        return n
    renderer.render_block = slow


@pytest.mark.slow
def test_a_worker_killed_mid_render_loses_only_its_chunk(scene, reference, tmp_path):
    import sys

    import cloudpickle
    log = tmp_path / "chunks.log"
    with pd.connect("local:2") as c:
        cloudpickle.register_pickle_by_value(sys.modules[__name__])   # the workers cannot import this file
        try:
            c.run(_slow_chunks, str(log))
        finally:
            cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
        result = []
        thread = threading.Thread(target=lambda: result.append(
            pd.render(c, scene, SPP, SEED, chunk_samples=1200, progress=False)))
        thread.start()
        victim = None
        deadline = time.monotonic() + 60
        while victim is None and time.monotonic() < deadline:
            busy = [w for w, keys in c.processing().items() if any("pbr-chunk" in str(k) for k in keys)]
            if busy and log.exists() and log.read_text().count("end") >= 1:
                victim = busy[0]
            time.sleep(0.05)
        assert victim is not None, "no chunk ran"
        pid = c.run(os.getpid, workers=[victim])[victim]
        os.kill(pid, signal.SIGKILL)
        thread.join(120)
        assert result, "the render did not finish"
    np.testing.assert_array_equal(np.asarray(result[0]), reference)
    events = [line.split() for line in log.read_text().splitlines()]
    lost = {i for what, i, p in events if what == "start" and int(p) == pid} - \
        {i for what, i, p in events if what == "end" and int(p) == pid}
    assert lost, events          # the killed worker was rendering a chunk: it ran again elsewhere


# ------------------------------------------------------------------------------- checkpoints

def _holds_chunks(path) -> bool:
    return path.exists() and ck.load(path).progress["sweep_pixels"] > 0


def _stop_after(n):
    calls = []
    return lambda: calls.append(1) or len(calls) > n


@pytest.mark.slow
def test_stopped_on_a_cluster_resumed_alone_and_the_other_way(client, scene, reference, tmp_path):
    path = tmp_path / "c.ckpt"
    with pytest.raises(RenderInterrupted):
        # chunks of 2 pixels on one worker: hundreds, so that the stop comes before the last
        pd.render(client, scene, SPP, SEED, chunk_samples=2 * SPP, checkpoint=path, workers=workers(client, 1),
                  stop=lambda: _holds_chunks(path), progress=False)
    saved = ck.load(path).progress
    assert 0 < Progress(**saved).samples(32 * 32) < 32 * 32 * SPP, saved
    loaded = pbr.load_file(str(scene))
    resumed = pbr.render(loaded, spp=SPP, seed=SEED, resume=path, progress=False)
    np.testing.assert_array_equal(np.asarray(resumed), reference)

    alone = tmp_path / "a.ckpt"
    with pytest.raises(RenderInterrupted):
        pbr.render(loaded, spp=SPP, seed=SEED, max_lanes=300, checkpoint=alone, stop=_stop_after(5), progress=False)
    assert ck.load(alone).progress["sweep_pixels"] > 0                    # mid-sweep
    img = pd.render(client, scene, SPP, SEED, chunk_samples=500, resume=alone, checkpoint=alone, progress=False)
    np.testing.assert_array_equal(np.asarray(img), reference)
    assert ck.load(alone).progress["spp_done"] == SPP
    with pytest.raises(ck.CheckpointError, match="seed 3, this render's is 4"):
        pd.render(client, scene, SPP, SEED + 1, resume=alone, progress=False)



@pytest.mark.slow
def test_light_tracing_parts_add_on_the_workers_and_checkpoint_by_group(client, tmp_path):
    """Light tracing: every chunk's part is the whole film, so groups of consecutive chunks add
    on the workers (merge_parts) and the client gets one part a group; stopped after a group,
    the checkpoint resumes alone to the one-process image."""
    path = write_cbox(tmp_path, 32, 32, "gaussian")
    path.write_text(path.read_text().replace('<integrator type="path">', '<integrator type="ptracer">'))
    loaded = pbr.load_file(str(path))
    local = np.asarray(pbr.render(loaded, spp=SPP, seed=SEED, progress=False))
    ckpt = tmp_path / "p.ckpt"
    with pytest.raises(RenderInterrupted):
        pd.render(client, path, SPP, SEED, chunk_samples=112, checkpoint=ckpt, stop=lambda: _holds_chunks(ckpt),
                  progress=False)
    saved = Progress(**ck.load(ckpt).progress)
    assert saved.sweep_pixels % (8 * 16) == 0, saved        # groups of 8 chunks of 16 pixels
    resumed = pbr.render(loaded, spp=SPP, seed=SEED, resume=ckpt, progress=False)
    np.testing.assert_array_equal(np.asarray(resumed), local)
    np.testing.assert_array_equal(np.asarray(pd.render(client, path, SPP, SEED, chunk_samples=112, compress=True,
                                                       progress=False)), local)


def test_only_consecutive_parts_of_one_window_merge(scene):
    spec = pd.RenderSpec(pd.SceneSource.of(scene), SPP, SEED)
    a, b, c = (pd.render_chunk(spec, pd.Chunk(k, 0, 32, k, 1)) for k in range(3))
    ab = pd.merge_parts(a, b, compress=True)
    assert (ab.first_chunk, ab.chunk) == (0, 1)
    abc = pd.merge_parts(ab, c)
    for word in ("hi", "lo", "counts"):
        np.testing.assert_array_equal(abc.state[word], a.state[word] + b.state[word] + c.state[word])
    with pytest.raises(ValueError, match="not consecutive"):
        pd.merge_parts(a, c)
    row = pd.render_chunk(spec, pd.Chunk(1, 32, 32, 0, 1))
    with pytest.raises(ValueError, match="not consecutive"):
        pd.merge_parts(a, row)

# ------------------------------------------------------------------------------ command line

def _sha(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.slow
def test_cli_on_a_local_cluster_writes_the_same_exr(scene, tmp_path):
    alone, on_cluster = tmp_path / "alone.exr", tmp_path / "cluster.exr"
    r = run_pbr("render", scene, "--spp", SPP, "--seed", SEED, "-o", alone, "-q", "--sha256")
    assert r.returncode == 0, r.stderr
    r2 = run_pbr("render", scene, "--spp", SPP, "--seed", SEED, "-o", on_cluster, "-q", "--sha256",
                 "--cluster", "local:2", "--chunk-samples", 900)
    assert r2.returncode == 0, r2.stderr
    assert r.stdout.split()[0] == r2.stdout.split()[0] == _sha(alone) == _sha(on_cluster)


@pytest.mark.slow
def test_cli_sweeps_a_parameter_over_the_cluster(tmp_path):
    path = write_cbox(tmp_path, 12, 12)
    path.write_text(path.read_text().replace('value="39.3077"', 'value="$fov"').replace(
        '<scene version="3.0.0">', '<scene version="3.0.0"><default name="fov" value="30"/>'))
    r = run_pbr("render", path, "--spp", 3, "-D", "fov=30..32", "-o", tmp_path / "f{fov:03d}.exr", "-q",
                "--sha256", "--cluster", "local:2")
    assert r.returncode == 0, r.stderr
    digests = dict(reversed(line.split()) for line in r.stdout.splitlines())
    assert sorted(digests) == [str(tmp_path / f"f0{v}.exr") for v in (30, 31, 32)]
    for v in (30, 31, 32):
        local = tmp_path / f"local{v}.exr"
        pbr.render(pbr.load_file(str(path), fov=v), spp=3, progress=False).write(local)   # as pbr render does
        assert digests[str(tmp_path / f"f0{v}.exr")] == _sha(local)


@pytest.mark.slow
def test_cli_reports_a_worker_that_cannot_load_the_scene(tmp_path):
    path = tmp_path / "bad.xml"
    path.write_text('<scene version="3.0.0"><shape type="ply"><string name="filename" value="gone.ply"/>'
                    '</shape></scene>')
    r = run_pbr("render", path, "--cluster", "local:1", "-q", "-o", tmp_path / "bad.exr")
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith("pbr: error: ") and "gone.ply" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "bad.exr").exists()


@pytest.mark.slow
def test_cli_ctrl_c_on_a_cluster_saves_a_checkpoint_that_resumes_alone(tmp_path):
    from small_scene import Running
    scene = write_cbox(tmp_path, 32, 32, "gaussian")
    spp, whole, out, path = 1000, tmp_path / "whole.exr", tmp_path / "out.exr", tmp_path / "c.ckpt"
    r = run_pbr("render", scene, "--spp", spp, "-o", whole, "-q")
    assert r.returncode == 0, r.stderr
    run = Running("render", scene, "--spp", spp, "-o", out, "--checkpoint", path, "--cluster", "local:2",
                  "--chunk-samples", 4000)
    run.wait_for_samples()
    deadline = time.monotonic() + 60
    while not _holds_chunks(path) and time.monotonic() < deadline:
        time.sleep(0.05)            # until the checkpoint holds chunks (those done in order)
    run.proc.send_signal(signal.SIGINT)
    assert run.finish() == 130, run.err
    assert run.last_line().startswith("pbr: interrupted after ") and f"checkpoint in {path}" in run.last_line()
    assert "Traceback" not in run.err and not out.exists()
    assert 0 < Progress(**ck.load(path).progress).samples(32 * 32) < 32 * 32 * spp
    r = run_pbr("render", scene, "--spp", spp, "-o", out, "--resume", path, "-q")
    assert r.returncode == 0, r.stderr
    assert out.read_bytes() == whole.read_bytes()
