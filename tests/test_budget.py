"""Budget renders (pbr/budget.py): --time and --target-error stop at a whole spp N, record it,
and give the image of --spp N bit for bit, through checkpoints too; the error estimate is
that of the image against the converged one."""
import time

import numpy as np
import OpenEXR
import pytest

import pbr
import pbr.renderer
from pbr import budget
from pbr.cli import main
from pbr.image import read_exr
from pbr.integrators.moment import MomentIntegrator
from pbr.renderer import RenderInterrupted
from small_scene import write_cbox


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory):
    return write_cbox(tmp_path_factory.mktemp("budget"), 32, 32, "box")


@pytest.fixture(scope="module")
def scene(scene_file):
    return pbr.load_file(scene_file)


def header(path) -> dict:
    with OpenEXR.File(str(path), header_only=True) as f:
        return dict(f.header())   # the file empties its header once closed


def pixels(path) -> bytes:
    return read_exr(path).array.tobytes()


@pytest.mark.slow
def test_time_stops_and_records_spp(scene_file, tmp_path):
    out = tmp_path / "timed.exr"
    t0 = time.perf_counter()
    assert main(["render", str(scene_file), "--time", "1.0", "--spp", "100000", "-q", "-o", str(out)]) == 0
    seconds = time.perf_counter() - t0
    spp = header(out)["pbr_spp"]
    assert 1 <= spp < 100000
    assert 1.0 <= seconds < 20.0
    fixed = tmp_path / "fixed.exr"
    assert main(["render", str(scene_file), "--spp", str(spp), "-q", "-o", str(fixed)]) == 0
    assert pixels(out) == pixels(fixed)


def test_time_zero_renders_one_sweep(scene):
    img = pbr.render(scene, time=0.0, max_spp=64)
    assert 1 <= img.spp <= 64 and img.metadata["pbr_spp"] == img.spp
    assert pbr.render(scene, spp=img.spp).array.tobytes() == img.array.tobytes()


def test_max_spp_bounds_a_budget(scene):
    img = pbr.render(scene, time=1e6, max_spp=8)
    assert img.spp == 8
    assert pbr.render(scene, spp=8).array.tobytes() == img.array.tobytes()


@pytest.mark.slow
def test_target_error_stops_below_target(scene_file, tmp_path, monkeypatch):
    # small passes: decisions every few spp, so the render stops well short of max_spp
    monkeypatch.setattr(pbr.renderer, "PASS_SECONDS", 0.0)
    out = tmp_path / "target.exr"
    target = 0.05
    assert main(["render", str(scene_file), "--target-error", str(target), "--spp", "4096", "-q",
                 "-o", str(out), "--checkpoint", str(tmp_path / "ck.npz")]) == 0
    h = header(out)
    spp, error = h["pbr_spp"], h["pbr_relative_error"]
    assert spp < 4096 and error <= target
    assert read_exr(out).channels == ("R", "G", "B")
    # the error of the N-spp image, from a moment render of its own
    scene = pbr.load_file(scene_file)
    moments = pbr.render(scene, spp=spp, integrator=MomentIntegrator.wrap(scene.integrator))
    a = moments.array
    assert budget.relative_error(a[:, :, :3], a[:, :, moments.channels.index("m2.Y")], spp) == pytest.approx(error)
    fixed = tmp_path / "fixed.exr"
    assert main(["render", str(scene_file), "--spp", str(spp), "-q", "-o", str(fixed)]) == 0
    assert pixels(out) == pixels(fixed)


@pytest.mark.slow
def test_error_estimate_matches_the_actual_error(scene):
    """err² is the expected relMSE against the converged image: check it against a
    4096-spp image (whose own error is 1/64 of the 64-spp one's, in relMSE)."""
    img = pbr.render(scene, target_error=1e-9, max_spp=64)     # never met: 64 spp
    assert img.spp == 64
    ref = pbr.render(scene, spp=4096, seed=1).array
    relmse = np.mean((img.array - ref) ** 2 / (ref ** 2 + budget.ERROR_EPS))
    ratio = np.sqrt(relmse) / img.metadata["pbr_relative_error"]
    assert 0.8 < ratio < 1.25, ratio


@pytest.mark.slow
def test_budget_resumes_from_checkpoint(scene, tmp_path):
    ck = tmp_path / "budget.npz"
    lanes = {"max_lanes": 4 * 32 * 32}      # sweeps of 4 spp
    calls = []

    def stop():
        calls.append(1)
        return len(calls) > 3
    with pytest.raises(RenderInterrupted) as stopped:
        pbr.render(scene, target_error=0.08, max_spp=2048, checkpoint=ck, stop=stop, **lanes)
    assert ck.exists()
    img = pbr.render(scene, target_error=0.08, max_spp=2048, checkpoint=ck, resume=ck, **lanes)
    assert img.metadata["pbr_relative_error"] <= 0.08 and stopped.value.spp_done < img.spp < 2048
    assert pbr.render(scene, spp=img.spp).array.tobytes() == img.array.tobytes()
    # a finished budget render's checkpoint continues to a longer budget
    more = pbr.render(scene, target_error=0.04, max_spp=2048, checkpoint=ck, resume=ck, **lanes)
    assert more.spp > img.spp and more.metadata["pbr_relative_error"] <= 0.04
    assert pbr.render(scene, spp=more.spp).array.tobytes() == more.array.tobytes()


def test_spp_dependent_sampler_refused(scene_file, tmp_path, capsys):
    stratified = tmp_path / "stratified.xml"
    stratified.write_text(scene_file.read_text().replace('sampler type="independent"', 'sampler type="stratified"'))
    with pytest.raises(ValueError, match="independent sampler"):
        pbr.render(pbr.load_file(stratified), time=1.0)
    assert main(["render", str(stratified), "--target-error", "0.1", "-q", "-o", str(tmp_path / "x.exr")]) == 2
    assert "independent sampler" in capsys.readouterr().err
    assert not (tmp_path / "x.exr").exists()


def test_budget_arguments_checked(scene):
    with pytest.raises(ValueError, match="max_spp"):
        pbr.render(scene, spp=4, time=1.0)
    with pytest.raises(ValueError, match="max_spp"):
        pbr.render(scene, max_spp=4)
    with pytest.raises(ValueError, match="target_error"):
        pbr.render(scene, target_error=0.0)
    with pytest.raises(SystemExit):
        main(["render", "x.xml", "--time", "-1"])
