"""Checkpoints: an interrupted render, resumed, ends with the image of an uninterrupted one,
bit for bit; a checkpoint of another scene, seed, spp or pbr version is refused."""
import json
import os
import signal
import time

import numpy as np
import pytest

import pbr
import pbr.renderer
from pbr import checkpoint as ck
from pbr.renderer import RenderInterrupted
from small_scene import Running, run_pbr, write_cbox


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    return write_cbox(tmp_path_factory.mktemp("checkpoint"), 24, 20, "gaussian")


@pytest.fixture(autouse=True)
def passes_of_max_lanes(monkeypatch):
    """Passes of exactly max_lanes (no sizing by time), so that the stops below fall where planned."""
    monkeypatch.setattr(pbr.renderer, "PASS_SECONDS", float("inf"))


def stop_after(n_passes):
    """A stop= function that asks to stop before pass ``n_passes`` (counting from 0)."""
    calls = []

    def stop():
        calls.append(1)
        return len(calls) > n_passes
    return stop


# ------------------------------------------------------------------------------------------ API

@pytest.mark.slow
@pytest.mark.parametrize("max_lanes, stops", [
    (300, (7, 4)),          # pixel blocks of 300 < 24·20 pixels: stops in the middle of sweeps
    (2000, (1, 1)),         # whole sweeps of 4 spp
])
def test_interrupted_and_resumed_twice_equals_uninterrupted(scene, tmp_path, max_lanes, stops):
    loaded = pbr.load_file(str(scene))
    spp, path = 9, tmp_path / "render.ckpt"
    whole = np.asarray(pbr.render(loaded, spp=spp, seed=4, max_lanes=max_lanes))
    progress = []
    resume = None
    for n in stops:
        with pytest.raises(RenderInterrupted) as info:
            pbr.render(loaded, spp=spp, seed=4, max_lanes=max_lanes, checkpoint=path, resume=resume,
                       stop=stop_after(n))
        progress.append(ck.load(path).progress)
        assert info.value.spp_done == progress[-1]["spp_done"] < spp
        resume = path
    if max_lanes == 300:
        assert all(p["sweep_pixels"] > 0 for p in progress)    # a sweep under way was saved
    resumed = pbr.render(loaded, spp=spp, seed=4, max_lanes=max_lanes, resume=path)
    np.testing.assert_array_equal(np.asarray(resumed), whole)
    assert resumed.stats.samples < 24 * 20 * spp     # only what was left


@pytest.mark.slow
def test_checkpoint_every_seconds_saves_less_often(scene, tmp_path, monkeypatch):
    saves = []
    real_save = ck.save
    monkeypatch.setattr(ck, "save", lambda path, c: (saves.append(c.progress["spp_done"]), real_save(path, c)))
    loaded = pbr.load_file(str(scene))
    img = pbr.render(loaded, spp=6, max_lanes=480, checkpoint=tmp_path / "a.ckpt")
    assert img.stats.passes == 6 and len(saves) == 6   # after every pass
    saves.clear()
    pbr.render(loaded, spp=6, max_lanes=480, checkpoint=tmp_path / "b.ckpt", checkpoint_every=3600)
    assert saves == [6]                                                       # at the end only


def test_saving_is_atomic(scene, tmp_path, monkeypatch):
    """A save that fails half way leaves the previous checkpoint whole, and no temporary file."""
    loaded = pbr.load_file(str(scene))
    path = tmp_path / "c.ckpt"
    with pytest.raises(RenderInterrupted):
        pbr.render(loaded, spp=4, max_lanes=480, checkpoint=path, stop=stop_after(2))
    before = path.read_bytes()

    def torn(f, **arrays):
        f.write(b"PK\x03\x04 half an archive")
        raise OSError("disk full")
    monkeypatch.setattr(np, "savez", torn)
    with pytest.raises(OSError, match="disk full"):
        pbr.render(loaded, spp=4, max_lanes=480, checkpoint=path, resume=path)
    assert path.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["c.ckpt"]
    assert ck.load(path).progress["spp_done"] == 2


def test_a_scene_not_loaded_from_a_file_or_dict_needs_a_hash(scene, tmp_path):
    loaded = pbr.load_file(str(scene))
    loaded.load_source = None
    with pytest.raises(ck.CheckpointError, match="scene_hash="):
        pbr.render(loaded, spp=2, checkpoint=tmp_path / "d.ckpt")
    pbr.render(loaded, spp=2, checkpoint=tmp_path / "d.ckpt", scene_hash="mine")
    assert ck.load(tmp_path / "d.ckpt").identity["scene_hash"] == "mine"


# ------------------------------------------------------------------------------------ the hash

def test_scene_hash_follows_the_scene_not_its_formatting(tmp_path):
    a = write_cbox(tmp_path, 24, 20, "gaussian", name="a.xml")
    text = a.read_text()
    (tmp_path / "b.xml").write_text("<!-- a comment -->\n" + text.replace("    ", "  "))
    (tmp_path / "c.xml").write_text(text.replace('value="20"', 'value="21"'))
    h = ck.scene_hash(a)
    assert ck.scene_hash(tmp_path / "b.xml") == h
    assert ck.scene_hash(tmp_path / "c.xml") != h


def test_scene_hash_covers_parameters_and_the_files_named(tmp_path):
    ply = tmp_path / "tri.ply"
    ply.write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                   "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                   "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    xml = tmp_path / "s.xml"
    xml.write_text('<scene version="3.0.0"><default name="r" value="0.5"/>'
                   '<shape type="ply"><string name="filename" value="tri.ply"/>'
                   '<bsdf type="diffuse"><rgb name="reflectance" value="$r"/></bsdf></shape></scene>')
    h = ck.scene_hash(xml)
    assert ck.scene_hash(xml, {"r": 0.5}) == h
    assert ck.scene_hash(xml, {"r": 0.25}) != h
    ply.write_text(ply.read_text().replace("0 1 0\n3", "0 2 0\n3"))
    assert ck.scene_hash(xml) != h


# ------------------------------------------------------------------------- command line

@pytest.mark.slow
def test_cli_interrupted_then_resumed_gives_the_same_exr_bytes(scene, tmp_path):
    spp = 20000      # several seconds with Embree: time to interrupt it
    whole = tmp_path / "whole.exr"
    r = run_pbr("render", scene, "--spp", spp, "-o", whole, "-q", PBR_MAX_LANES=20000)
    assert r.returncode == 0, r.stderr
    out, path = tmp_path / "out.exr", tmp_path / "render.ckpt"
    run = Running("render", scene, "--spp", spp, "-o", out, "--checkpoint", path)
    run.wait_for_samples()
    time.sleep(0.5)
    run.proc.send_signal(signal.SIGINT)
    assert run.finish() == 130, run.err
    assert run.last_line().startswith("pbr: interrupted after "), run.err
    assert f"checkpoint in {path}" in run.last_line()
    assert "Traceback" not in run.err and not out.exists()
    assert 0 < ck.load(path).progress["spp_done"] < spp
    r = run_pbr("render", scene, "--spp", spp, "-o", out, "--resume", path, "-q")
    assert r.returncode == 0, r.stderr
    assert out.read_bytes() == whole.read_bytes()
    assert ck.load(path).progress["spp_done"] == spp     # the resumed render kept saving


@pytest.fixture
def saved(scene, tmp_path):
    path = tmp_path / "s.ckpt"
    r = run_pbr("render", scene, "--spp", 3, "--seed", 5, "-o", tmp_path / "first.exr", "-q",
                "--checkpoint", path)
    assert r.returncode == 0, r.stderr
    return path


def refused(scene, saved, tmp_path, *args):
    out = tmp_path / "refused.exr"
    r = run_pbr("render", scene, "-o", out, "-q", "--resume", saved, *args)
    assert r.returncode == 2, r.stderr
    assert not out.exists()
    assert r.stderr.startswith(f"pbr: error: {saved}: ") and r.stderr.count("\n") == 1
    return r.stderr


@pytest.mark.slow
def test_cli_refuses_another_seed_spp_or_scene(scene, saved, tmp_path):
    assert "seed 5, this render's is 6" in refused(scene, saved, tmp_path, "--spp", 3, "--seed", 6)
    assert "spp 3, this render's is 4" in refused(scene, saved, tmp_path, "--spp", 4, "--seed", 5)
    other = write_cbox(tmp_path, 24, 20, "tent", name="other.xml")
    assert "another scene" in refused(other, saved, tmp_path, "--spp", 3, "--seed", 5)


@pytest.mark.slow
def test_cli_refuses_another_version_and_damaged_files(scene, saved, tmp_path):
    c = ck.load(saved)
    c.identity["version"] = "0.0.1"
    ck.save(saved, c)
    assert "written by pbr 0.0.1, this is pbr" in refused(scene, saved, tmp_path, "--spp", 3, "--seed", 5)
    saved.write_bytes(b"\x00" * 100)
    assert "not a pbr checkpoint" in refused(scene, saved, tmp_path, "--spp", 3, "--seed", 5)
    meta = {"format": 1, "identity": c.identity, "progress": {"spp_done": 9, "sweep_spp": 0, "sweep_pixels": 0}}
    c.identity["version"] = pbr.__version__
    with open(saved, "wb") as f:
        np.savez(f, meta=np.frombuffer(json.dumps(meta).encode(), np.uint8), **c.film)
    assert "damaged checkpoint" in refused(scene, saved, tmp_path, "--spp", 3, "--seed", 5)
