"""Bit-identical images: the same scene, seed and spp give the same EXR bytes whatever the
process, the number of threads and the cut of the render into passes.

The film sums in fixed point (integers, order-independent) and every sample draws from a
stream keyed by its pixel and index, not by its pass; these tests would fail on float atomics
(order of thread arrival) and on pass-keyed random streams.
"""
import hashlib

import numpy as np
import pytest

import pbr
from pbr.film.hdrfilm import FRACTION_BITS
from small_scene import run_pbr, write_cbox

SPP = 6


@pytest.mark.slow
def test_drjit_num_threads_sets_the_worker_threads():
    """Dr.Jit 1.5 ignores DRJIT_NUM_THREADS; pbr applies it, so the runs below differ in threads."""
    from small_scene import ROOT, pbr_env
    import subprocess
    import sys
    for n in (1, 2):
        r = subprocess.run([sys.executable, "-c", "import pbr, drjit; print(drjit.thread_count())"],
                           capture_output=True, text=True, cwd=ROOT, env=pbr_env(DRJIT_NUM_THREADS=n))
        assert r.stdout.strip() == str(n), r.stderr


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    return write_cbox(tmp_path_factory.mktemp("determinism"), 24, 20, "gaussian")


def render_bytes(scene, out, **env) -> bytes:
    r = run_pbr("render", scene, "--spp", SPP, "--seed", 7, "-o", out, "-q", **env)
    assert r.returncode == 0, r.stderr
    return out.read_bytes()


@pytest.mark.slow
def test_exr_bytes_equal_across_threads_pass_sizes_and_processes(scene, tmp_path):
    runs = {
        "1 thread": {"DRJIT_NUM_THREADS": 1},
        "2 threads": {"DRJIT_NUM_THREADS": 2},
        "2 threads again": {"DRJIT_NUM_THREADS": 2},
        # 1000 lanes: pixel blocks of 1000 × 1 spp; 3000: blocks of 1000 pixels × 3 spp
        "passes of 1000 lanes": {"PBR_MAX_LANES": 1000, "DRJIT_NUM_THREADS": 2},
        "passes of 3000 lanes": {"PBR_MAX_LANES": 3000, "DRJIT_NUM_THREADS": 1},
    }
    digests = {name: hashlib.sha256(render_bytes(scene, tmp_path / f"{i}.exr", **env)).hexdigest()
               for i, (name, env) in enumerate(runs.items())}
    assert len(set(digests.values())) == 1, digests


@pytest.mark.slow
def test_another_seed_gives_another_image(scene, tmp_path):
    """The comparison above can fail: a different seed changes the bytes."""
    a = render_bytes(scene, tmp_path / "a.exr")
    r = run_pbr("render", scene, "--spp", SPP, "--seed", 8, "-o", tmp_path / "b.exr", "-q")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "b.exr").read_bytes() != a


@pytest.mark.slow
@pytest.mark.parametrize("rfilter", ["box", "tent"])
def test_in_process_pass_sizes_give_identical_arrays(tmp_path, rfilter):
    """Passes of 1, 2 or all samples per pixel (coalesced splats or not), pixel blocks of
    any size: the same float32 image, bit for bit."""
    scene = pbr.load_file(str(write_cbox(tmp_path, 10, 9, rfilter)))
    images = [np.asarray(pbr.render(scene, spp=5, seed=3, max_lanes=m)) for m in (37, 200, 1 << 22)]
    for img in images[1:]:
        np.testing.assert_array_equal(img, images[0])


def test_fixed_point_sum_is_within_its_resolution_of_the_exact_sum(tmp_path):
    """Each contribution is rounded to 2^-40: a pixel mean of n samples in [0, 1) stays within
    2^-41 of the float64 mean (plus the float32 rounding of the developed value)."""
    film = pbr.load_dict({"type": "hdrfilm", "width": 4, "height": 1, "rfilter": {"type": "box"}})
    rng = np.random.default_rng(0)
    n = 4000
    pos = np.stack([rng.integers(0, 4, n) + 0.5, np.full(n, 0.5)], 1).astype(np.float32)
    vals = (rng.uniform(0, 1, n) * 10.0 ** rng.uniform(-9, 0, n)).astype(np.float32)
    film.prepare(1, spp=n)
    from pbr import jit as jt
    film.put(jt.Array2f(pos[:, 0], pos[:, 1]), [jt.Float(vals)])
    image = film.develop()[0, :, 0]
    px = pos[:, 0].astype(int)
    exact = np.array([vals[px == i].astype(np.float64).mean() for i in range(4)])
    err = np.abs(image.astype(np.float64) - exact)
    assert np.all(err <= 2.0 ** -(FRACTION_BITS + 1) + np.abs(exact) * 2.0 ** -24), err
    assert film.clamped_count == 0


def test_values_beyond_the_range_are_clamped_and_counted():
    film = pbr.load_dict({"type": "hdrfilm", "width": 2, "height": 1, "rfilter": {"type": "box"}})
    film.prepare(1, spp=16)       # N = 16 samples per pixel: X = 2^(54 - 4) = 2^50
    assert film.max_value == 2.0 ** 50
    from pbr import jit as jt
    film.put(jt.Array2f([0.5, 1.5, 1.5], [0.5, 0.5, 0.5]), [jt.Float([3e15, -1e20, 1.0])])
    assert film.clamped_count == 2
    image = film.develop()[0, :, 0]
    assert image[0] == np.float32(2.0 ** 50)
    assert image[1] == np.float32((1.0 - 2.0 ** 50) / 2)


def test_too_many_samples_for_the_fixed_point_range_is_an_error():
    film = pbr.load_dict({"type": "hdrfilm", "width": 2, "height": 2, "rfilter": {"type": "gaussian"}})
    with pytest.raises(ValueError, match="over the film's limit"):
        film.prepare(3, spp=2 ** 28)
