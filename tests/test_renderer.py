"""Render passes: any resolution and sample count in passes of bounded width.

The planner is checked on the sizes the issue names (4096² at 1024 spp, beyond 2^32 samples);
real renders cut into many small passes must give the image of a single pass.
"""
import numpy as np
import pytest

import pbr
import pbr.renderer
from pbr.compare import compare
from pbr.reference import REFERENCE_SCENES
from pbr.renderer import DEFAULT_MAX_LANES, plan_passes


def covered(passes, n_pixels, spp):
    """Samples per pixel that the passes give each pixel."""
    counts = np.zeros(n_pixels, np.int64)
    for p in passes:
        counts[p.pixel_start:p.pixel_start + p.pixel_count] += p.spp
    return counts


@pytest.mark.parametrize("n_pixels, spp, max_lanes", [
    (4096 * 4096, 1024, DEFAULT_MAX_LANES),   # 2^34 samples: many passes, none over 2^22 lanes
    (128 * 128, 16384, DEFAULT_MAX_LANES),
    (1000, 7, 33),                            # neither divides the other
    (5, 3, 1),
    (1, 1, DEFAULT_MAX_LANES),
])
def test_passes_cover_every_sample_once_within_the_lane_limit(n_pixels, spp, max_lanes):
    passes = plan_passes(n_pixels, spp, max_lanes)
    assert all(p.pixel_count * p.spp <= max_lanes for p in passes)
    assert all(p.pixel_count >= 1 and p.spp >= 1 for p in passes)
    assert [p.index for p in passes] == list(range(len(passes)))   # distinct random streams
    if n_pixels * spp <= 1 << 28:
        assert np.all(covered(passes, n_pixels, spp) == spp)
    else:   # pixel blocks tile [0, n_pixels) and each block gets spp samples in total
        blocks = {}
        for p in passes:
            blocks[p.pixel_start] = blocks.get(p.pixel_start, 0) + p.spp
            assert p.pixel_start + p.pixel_count <= n_pixels
        assert set(blocks.values()) == {spp}
        assert sum(next(q.pixel_count for q in passes if q.pixel_start == s) for s in blocks) == n_pixels


@pytest.mark.parametrize("bad", [(0, 4), (4, 0), (-1, 4)])
def test_nothing_to_render_is_an_error(bad):
    with pytest.raises(ValueError, match="nothing to render"):
        plan_passes(*bad)


def uniform_sky(rfilter, width=13, height=7):
    return pbr.load_dict({
        "type": "scene",
        "integrator": {"type": "path"},
        "sky": {"type": "constant", "radiance": {"type": "rgb", "value": [0.25, 0.5, 2.0]}},
        "sensor": {"type": "perspective", "fov": 60,
                   "film": {"type": "hdrfilm", "width": width, "height": height,
                            "rfilter": {"type": rfilter}}},
    })


@pytest.mark.slow
@pytest.mark.parametrize("rfilter", ["box", "gaussian", "tent"])
@pytest.mark.parametrize("max_lanes", [1, 17, 91, DEFAULT_MAX_LANES])
def test_many_small_passes_give_exactly_the_uniform_radiance(rfilter, max_lanes):
    """Every sample is exactly L: whatever the passes and the filter weights, each pixel is L."""
    scene = uniform_sky(rfilter)
    rendered = pbr.render(scene, spp=5, seed=3, max_lanes=max_lanes)
    img = np.asarray(rendered)
    assert img.shape == (7, 13, 3)
    np.testing.assert_allclose(img, np.broadcast_to([0.25, 0.5, 2.0], img.shape), rtol=2e-6)
    assert rendered.stats.passes == len(plan_passes(
        scene.sensors[0].film.sample_window()[1][0] * scene.sensors[0].film.sample_window()[1][1],
        5, max_lanes))


@pytest.mark.slow
def test_a_render_in_many_passes_matches_mitsuba():
    """The Cornell box in passes of 3000 lanes (pixel blocks and spp chunks) passes the Z-test."""
    scene = pbr.load_file(str(REFERENCE_SCENES / "cbox" / "scene.xml"))
    img = pbr.render(scene, spp=8, seed=5, max_lanes=3000)
    assert img.stats.passes > 40
    result = compare(np.asarray(img), 8, REFERENCE_SCENES / "cbox")
    assert result.passed, str(result)


def test_render_records_its_spp():
    img = pbr.render(uniform_sky("box"), spp=3)
    assert img.metadata["pbr_spp"] == 3


@pytest.mark.slow
def test_pass_size_ignores_tracing_time(monkeypatch):
    """Tracing a pass (Python) costs about the same at any pass size (seconds for a scene with
    1024 emitters); sized by wall time, passes shrank 4x a pass towards 1 lane and such a
    render crawled (1.2 k samples/s). Passes are sized by the kernel's time and never drop
    below the first pass's lanes."""
    import time as _time
    from pbr import renderer
    original = renderer._render_pass

    def slow_tracing(*args, **kwargs):
        _time.sleep(0.3)
        return original(*args, **kwargs)

    monkeypatch.setattr(renderer, "_render_pass", slow_tracing)
    scene = pbr.load_dict({"type": "scene", "s": {"type": "sphere"},
                           "sensor": {"type": "perspective", "film": {"type": "hdrfilm", "width": 64, "height": 64}}})
    stats = pbr.render(scene, spp=64, progress=False, stop=lambda: False).stats   # adaptive: a stop to check
    assert stats.passes <= 64 * 64 * 64 // renderer.FIRST_PASS_LANES, stats


def test_a_render_starts_at_the_pass_size_the_last_one_reached():
    """Where passes grow (a stop is checked between them), the second render of a sensor and
    integrator starts at the lanes the first one's passes reached (a small render: one
    kernel), and its image is the same bit for bit."""
    scene = pbr.load_dict({"type": "scene", "s": {"type": "sphere"},
                           "sensor": {"type": "perspective", "film": {"type": "hdrfilm", "width": 64, "height": 64}}})
    first = pbr.render(scene, spp=64, progress=False, stop=lambda: False)
    reached = scene.pass_lanes[(0, id(scene.integrator))]
    assert first.stats.first_pass_lanes == pbr.renderer.FIRST_PASS_LANES
    assert reached >= pbr.renderer.FIRST_PASS_LANES
    second = pbr.render(scene, spp=64, progress=False, stop=lambda: False)
    assert second.stats.first_pass_lanes == reached
    assert second.stats.passes == -(-64 * 64 * 64 // reached), second.stats
    np.testing.assert_array_equal(first.numpy(), second.numpy())


def test_a_render_with_nothing_between_passes_is_one_kernel_per_max_lanes():
    """No bar, stop, checkpoint or budget: passes of max_lanes from the first, as Mitsuba renders
    a whole image in one kernel; the image equals the adaptive render's bit for bit."""
    scene = pbr.load_dict({"type": "scene", "s": {"type": "sphere"},
                           "sensor": {"type": "perspective", "film": {"type": "hdrfilm", "width": 64, "height": 64}}})
    quiet = pbr.render(scene, spp=64, progress=False)
    assert quiet.stats.passes == 1 and quiet.stats.first_pass_lanes == pbr.renderer.DEFAULT_MAX_LANES
    split = pbr.render(scene, spp=64, progress=False, max_lanes=100_000)
    assert split.stats.passes == -(-64 * 64 * 64 // 100_000)
    adaptive = pbr.render(scene, spp=64, progress=False, stop=lambda: False)
    assert adaptive.stats.first_pass_lanes == pbr.renderer.FIRST_PASS_LANES
    np.testing.assert_array_equal(quiet.numpy(), adaptive.numpy())
    np.testing.assert_array_equal(quiet.numpy(), split.numpy())
