"""Ctrl-C and SIGTERM stop a render after its current pass: one line, exit 130 or 143, no
traceback, nothing written (tests signal a `pbr render` subprocess at a huge spp)."""
import re
import signal
import time

import pytest

from small_scene import Running, write_cbox

SPP = 1_000_000


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    return write_cbox(tmp_path_factory.mktemp("interrupt"), 24, 24, "gaussian")


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_the_render_within_a_pass(scene, tmp_path, sig, status):
    out = tmp_path / "out.exr"
    run = Running("render", scene, "--spp", SPP, "-o", out)
    run.wait_for_samples()
    time.sleep(1.0)                 # well inside the render loop
    t0 = time.monotonic()
    run.proc.send_signal(sig)
    rc = run.finish()
    elapsed = time.monotonic() - t0
    assert rc == status, run.err
    assert elapsed < 2.0, f"stopped {elapsed:.2f} s after the signal"
    m = re.fullmatch(rf"pbr: interrupted after (\d+) of {SPP} samples", run.last_line())
    assert m, run.err
    assert 0 < int(m.group(1)) < SPP
    assert "Traceback" not in run.err
    assert not out.exists() and not list(tmp_path.iterdir())


def test_a_signal_while_loading_stops_at_once(scene, tmp_path, monkeypatch, capsys):
    """In process: SIGINT arrives while the scene loads; main() returns 130 at once."""
    import os

    import pbr
    from pbr import cli
    real_load = pbr.load_file

    def load_and_signal(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(5)               # the handler raises here, during the load
        return real_load(*args, **kwargs)

    monkeypatch.setattr(pbr, "load_file", load_and_signal)
    out = tmp_path / "out.exr"
    t0 = time.monotonic()
    assert cli.main(["render", str(scene), "--spp", "4", "-o", str(out)]) == 130
    assert time.monotonic() - t0 < 2.0
    assert capsys.readouterr().err == "pbr: interrupted (nothing written)\n"
    assert not out.exists()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler   # restored


def test_the_bar_counts_finished_samples_at_the_final_rate(scene, monkeypatch):
    """Half way through, the bar's rate (samples / its elapsed time) is already the render's
    samples per second: a bar that counted passes as they were queued would be at 100 %
    at once, at a rate many times the real one."""
    import tqdm

    import pbr
    import pbr.renderer
    updates = []
    real_update = tqdm.tqdm.update

    def update(self, n=1):
        real_update(self, n)
        d = self.format_dict
        updates.append((d["n"], d["elapsed"]))

    monkeypatch.setattr(tqdm.tqdm, "update", update)
    loaded = pbr.load_file(str(scene))
    pbr.render(loaded, spp=64, progress=False, max_lanes=8192)          # compile first
    pbr.render(loaded, spp=1500, progress=True, max_lanes=8192)
    stats = pbr.renderer.render.last_stats
    assert stats.passes > 10
    assert updates[-1][0] == stats.samples == 24 * 24 * 1500
    n, elapsed = next(u for u in updates if u[0] >= stats.samples // 2)
    assert n / elapsed == pytest.approx(stats.samples_per_second, rel=0.25)


PEAK_RSS = """
import resource, sys, pbr
scene = pbr.load_file(sys.argv[1])
pbr.render(scene, spp=int(sys.argv[2]), progress=False, max_lanes=1 << 16)
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024)
"""


def test_memory_does_not_grow_with_spp(scene):
    """Peak memory (MiB) of 8× the samples stays within 64 MiB of 1×: passes run one at a
    time (queued passes each hold their ~100 bytes per lane of path state)."""
    import subprocess
    import sys

    from small_scene import ROOT, pbr_env

    def peak(spp):
        r = subprocess.run([sys.executable, "-c", PEAK_RSS, str(scene), str(spp)], capture_output=True,
                           text=True, cwd=ROOT, env=pbr_env(), timeout=300)
        assert r.returncode == 0, r.stderr
        return int(r.stdout.split()[-1])

    small, large = peak(500), peak(4000)      # 0.3 M and 2.3 M samples, passes of 2^16
    assert large < small + 64, (small, large)
