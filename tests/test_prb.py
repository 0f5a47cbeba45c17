"""The `prb` and `prb_basic` integrators: their primal images, parameters and memory.

`prb`'s primal pass is `path`'s estimator draw for draw (the same image, bit for bit);
`prb_basic`'s (BSDF sampling only) has `path`'s expectation: block sums of independent
renders agree by a χ² test of their z scores. The backward pass keeps its memory constant
in the path depth (path replay): a child process's peak for max_depth 16 is that of
max_depth 2.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pbr
from pbr.core.transform import Transform
from pbr.errors import SceneError

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ad_scenes import consistent, scene_dict, z_scores  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def _render(integrator, seed, spp=16, **kw):
    return pbr.render(pbr.load_dict(scene_dict(Transform, integrator, spp=spp, **kw)), seed=seed).array


@pytest.mark.parametrize("kw", [dict(max_depth=3), dict(max_depth=8, rr_depth=2),
                                dict(max_depth=4, hide_emitters=True)])
def test_prb_primal_is_path_bit_for_bit(kw):
    assert np.array_equal(_render("prb", 3, **kw), _render("path", 3, **kw))


def test_prb_basic_has_paths_expectation_and_differs_from_a_wrong_one():
    """6 × 6 blocks: BSDF sampling finds small, rare contributions (light reaching the
    sphere's top through one bounce) that smaller blocks see as zero-variance outliers."""
    basic_scene = pbr.load_dict(scene_dict(Transform, "prb_basic"))
    path_scene = pbr.load_dict(scene_dict(Transform, "path"))
    basic = np.array([pbr.render(basic_scene, spp=1024, seed=2 * s + 1).array for s in range(16)])
    path = np.array([pbr.render(path_scene, spp=1024, seed=2 * s + 2).array for s in range(16)])
    assert consistent(z_scores(basic, path, block=6))
    assert not consistent(z_scores(1.05 * basic, path, block=6))      # the test sees a 5 % error
    assert basic.mean() > 0.01


def test_parameters_as_mitsubas():
    scene = pbr.load_dict(scene_dict(Transform, "prb"))
    assert (scene.integrator.max_depth, scene.integrator.rr_depth) == (3, 5)
    d = scene_dict(Transform, "prb_basic")
    del d["integrator"]["max_depth"]
    assert pbr.load_dict(d).integrator.max_depth == 6      # Mitsuba's ADIntegrator default
    with pytest.raises(SceneError, match="rr_depth"):
        pbr.load_dict(scene_dict(Transform, "prb", rr_depth=0))
    with pytest.raises(SceneError, match="max_depth"):
        pbr.load_dict(scene_dict(Transform, "prb", max_depth=-2))


@pytest.mark.parametrize("integrator", ["prb", "prb_basic"])
def test_rgb_mode_only(integrator):
    with pytest.raises(SceneError, match="not yet supported in spectral mode"):
        pbr.load_dict(scene_dict(Transform, integrator), mode="spectral")


def _peak(max_depth: int) -> tuple[float, float]:
    out = subprocess.run([sys.executable, str(ROOT / "tests" / "prb_memory.py"), str(max_depth), "128", "16"],
                         capture_output=True, text=True, timeout=300, check=True)
    peak, rendered = (float(v) for v in out.stdout.split()[-2:])
    return peak, rendered


def test_backward_memory_is_constant_in_depth():
    """128 × 128 × 16 = 262144 lanes. A backward pass that kept each vertex (a tape) would
    need at least a Spectrum β, L and a ray a vertex (≥ 48 bytes): 14 vertices more than
    max_depth 2 take ≥ 176 MiB. Measured (this machine): 132.4 MiB at both depths, 4 MiB
    above the primal render's peak."""
    shallow, deep = _peak(2), _peak(16)
    assert deep[0] - shallow[0] < 16.0, (shallow, deep)
    assert deep[0] - deep[1] < 32.0, deep
