"""pbr's `depth` integrator against Mitsuba's on the scene of test_aov (box filter).

Mitsuba's depth (src/integrators/depth.cpp) returns the ray parameter t of the first hit as
a Spectrum, so (t, t, t) in RGB, and 0 where the ray misses. The statistics are test_aov's:
K independent passes per renderer, Welch's t per pixel-channel and on the image mean,
Sidak-corrected, with a float32 rounding floor. The power test shows a 0.2 % longer depth
fails, and a near clip plane of 0.5 (the ray starts there, so t shrinks by 0.5/cos θ) is
matched too.
"""
from __future__ import annotations

import numpy as np
import pytest

import pbr
from test_aov import (ALPHA, HEIGHT, PASS_SPP, PASSES, WIDTH, for_mitsuba, ply_path,  # noqa: F401
                      scene_dict, sidak, welch_p)

import mitsuba as mi
mi.set_variant("llvm_ad_rgb")


def depth_dict(ply, near_clip=None) -> dict:
    d = scene_dict(ply)
    d["integrator"] = {"type": "depth"}
    if near_clip is not None:
        d["sensor"]["near_clip"] = near_clip
    return d


def pbr_passes(d) -> np.ndarray:
    scene = pbr.load_dict(d)
    out = []
    for k in range(PASSES):
        img = pbr.render(scene, spp=PASS_SPP, seed=k)
        assert list(img.channels) == ["R", "G", "B"]
        out.append(np.asarray(img, dtype=np.float64))
    return np.stack(out)


def mitsuba_passes(d) -> np.ndarray:
    scene = mi.load_dict(for_mitsuba(d))
    return np.stack([np.array(mi.render(scene, seed=k, spp=PASS_SPP), dtype=np.float64)
                     for k in range(PASSES)])


def compare(a, b) -> tuple[bool, str]:
    p_pix = welch_p(a, b)
    p_img = welch_p(a.mean((1, 2)), b.mean((1, 2)))
    a_pix, a_img = sidak(ALPHA, p_pix.size), sidak(ALPHA, p_img.size)
    bad = np.argwhere(p_pix < a_pix)
    lines = [f"pixels: {len(bad)} of {p_pix.size} pixel-channels fail (alpha {a_pix:.2e}), "
             f"min p {p_pix.min():.3g}"]
    lines += [f"  ({x}, {y}) {'RGB'[c]}: pbr {a[:, y, x, c].mean():.6g} mitsuba {b[:, y, x, c].mean():.6g}"
              for y, x, c in bad[:10]]
    lines.append("image means: " + ", ".join(f"{'RGB'[c]} p={p_img[c]:.3g}" for c in range(3)))
    return bool(len(bad) == 0 and (p_img >= a_img).all()), "\n".join(lines)


@pytest.fixture(scope="module")
def renders(ply_path):  # noqa: F811
    d = depth_dict(ply_path)
    return pbr_passes(d), mitsuba_passes(d)


@pytest.mark.slow
def test_depth_channels_equal(renders):
    pbr_k, mi_k = renders
    assert np.array_equal(pbr_k[..., 0], pbr_k[..., 1]) and np.array_equal(pbr_k[..., 0], pbr_k[..., 2])
    assert (mi_k[..., 0].mean(0) > 0).mean() > 0.5          # most pixels hit something
    assert 0.05 < (mi_k.var(0) > 0).mean() < 0.9            # edges are noisy, faces are not


def test_depth_is_the_distance_from_the_near_plane_and_zero_on_a_miss():
    """Orthographic camera at z = 5 looking down -z at a square of half-width 0.5 on a film
    2 units wide (8 pixels): the 4 middle columns and rows see it at t = 5 - near_clip, all
    others see nothing (0), exactly; Mitsuba gives the same."""
    from pbr.core.transform import Transform
    d = {"type": "scene", "integrator": {"type": "depth"},
         "sensor": {"type": "orthographic", "near_clip": 0.25,
                    "to_world": Transform.lookat([0, 0, 5], [0, 0, 0], [0, 1, 0]).matrix.tolist(),
                    "film": {"type": "hdrfilm", "width": 8, "height": 8, "rfilter": {"type": "box"}},
                    "sampler": {"type": "independent", "sample_count": 4}},
         "square": {"type": "rectangle", "to_world": np.diag([0.5, 0.5, 1.0, 1.0]).tolist()}}
    img = np.asarray(pbr.render(pbr.load_dict(d), spp=16), dtype=np.float64)
    expected = np.zeros((8, 8, 3))
    expected[2:6, 2:6] = np.float32(5.0 - 0.25)
    assert np.allclose(img, expected, rtol=1e-6, atol=0), img[..., 0]
    ref = np.array(mi.render(mi.load_dict(for_mitsuba(d)), spp=16), dtype=np.float64)
    assert np.allclose(ref, expected, rtol=1e-6, atol=0), ref[..., 0]


def test_depth_matches_mitsuba(renders):
    passed, report = compare(*renders)
    print(report)
    assert passed, report


def test_power_depth_scaled_by_0_2_percent_fails(renders):
    pbr_k, mi_k = renders
    passed, report = compare(pbr_k * 1.002, mi_k)
    assert not passed, "a 0.2 % longer depth must fail:\n" + report


@pytest.mark.slow
def test_depth_from_the_near_clip_plane(ply_path, renders):  # noqa: F811
    """With near_clip 0.5 the ray starts 0.5/cos θ further along: matched, and unlike the default."""
    d = depth_dict(ply_path, near_clip=0.5)
    pbr_k, mi_k = pbr_passes(d), mitsuba_passes(d)
    passed, report = compare(pbr_k, mi_k)
    assert passed, report
    assert not compare(renders[0], mi_k)[0], "the near clip plane must change the depth"
