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


@pytest.mark.slow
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
    before = signal.getsignal(signal.SIGINT)     # Python's default, or SIG_IGN in a background job
    t0 = time.monotonic()
    assert cli.main(["render", str(scene), "--spp", "4", "-o", str(out)]) == 130
    assert time.monotonic() - t0 < 2.0
    assert capsys.readouterr().err == "pbr: interrupted (nothing written)\n"
    assert not out.exists()
    assert signal.getsignal(signal.SIGINT) is before   # restored


@pytest.mark.slow
def test_the_bar_counts_only_samples_whose_pass_has_run(scene, monkeypatch):
    """Every count the bar receives is of passes that were waited for (dr.sync_thread after
    their dr.eval): queued passes are not counted. At its last update the bar's rate is the
    render's samples per second; a bar that counted at dr.eval() would be far ahead."""
    import drjit as dr
    import tqdm

    import pbr
    import pbr.renderer
    events = []
    real_pass, real_sync, real_update = pbr.renderer._render_pass, dr.sync_thread, tqdm.tqdm.update

    def render_pass(scene, cam, sampler, integ, film, p, *args):
        real_pass(scene, cam, sampler, integ, film, p, *args)
        events.append(("queued", p.pixel_count * p.spp))

    def update(self, n=1):
        real_update(self, n)
        d = self.format_dict
        events.append(("counted", n, d["n"] / d["elapsed"]))

    monkeypatch.setattr(pbr.renderer, "_render_pass", render_pass)
    monkeypatch.setattr(dr, "sync_thread", lambda: (real_sync(), events.append(("synced",))))
    monkeypatch.setattr(tqdm.tqdm, "update", update)
    loaded = pbr.load_file(str(scene))
    stats = pbr.render(loaded, spp=1500, progress=True, max_lanes=8192).stats
    assert stats.passes > 10
    queued = finished = counted = 0
    for event in events:
        if event[0] == "queued":
            queued += event[1]
        elif event[0] == "synced":
            finished, queued = finished + queued, 0
        else:
            counted += event[1]
            assert counted <= finished, events
    assert counted == stats.samples == 24 * 24 * 1500
    last_rate = [e for e in events if e[0] == "counted"][-1][2]
    assert last_rate == pytest.approx(stats.samples_per_second, rel=0.05)


GROWTH = """
import sys, pbr
from peak_memory import peak_rss
from pbr.film.hdrfilm import HDRFilm
if sys.argv[2] == "retain":          # the power test: every pass's samples stay alive
    import os
    import drjit as dr
    os.environ["PBR_FREEZE"] = "0"   # every pass traced: a replayed one calls no put
    kept, put = [], HDRFilm.put

    def put_and_keep(self, pos, values, *args, **kwargs):
        put(self, pos, values, *args, **kwargs)
        kept.append([pos.x, pos.y, *values])
        dr.make_opaque(*kept[-1])     # evaluated into buffers: 20 bytes a sample
    HDRFilm.put = put_and_keep
scene = pbr.load_file(sys.argv[1])
peak = lambda: peak_rss() >> 20          # MiB, this child's own (not its parent's: see peak_memory)
pbr.render(scene, spp=500, progress=False, max_lanes=1 << 16)     # compiles the kernel
before = peak()
pbr.render(scene, spp=8000, progress=False, max_lanes=1 << 16)
print(peak() - before)
"""


def peak_growth(scene, retain=False) -> int:
    """Growth of peak resident memory (MiB) from a render of 500 spp to one of 8000."""
    import os
    import subprocess
    import sys

    from small_scene import ROOT, pbr_env
    r = subprocess.run([sys.executable, "-c", GROWTH, str(scene), "retain" if retain else "-"],
                       capture_output=True, text=True, cwd=ROOT, timeout=300,
                       env=pbr_env(PBR_PASS_SECONDS="inf",     # passes of exactly 2^16: one kernel
                                   PYTHONPATH=os.pathsep.join([str(ROOT), str(ROOT / "tests")])))
    assert r.returncode == 0, r.stderr
    return int(r.stdout.split()[-1])


@pytest.mark.slow
def test_memory_does_not_grow_with_spp(scene):
    """16× the samples (0.3 M, then 4.6 M in passes of 2^16 lanes) raise peak memory by less
    than 16 MiB; the same renders holding on to each pass's positions and values (20 bytes a
    sample, what queued passes would hold at least) raise it by more, so the bound can fail."""
    growth, retained = peak_growth(scene), peak_growth(scene, retain=True)
    print(f"peak growth {growth} MiB, holding the samples {retained} MiB")
    assert growth < 16 <= retained, (growth, retained)
