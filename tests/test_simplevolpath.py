"""simplevolpath, the reference volumetric path tracer, against closed forms (Beer–Lambert,
the white furnace), against volpath on a lit scattering ball, and against Mitsuba's volpath
references (block means: its per-pixel variance is not volpath's, so Mitsuba's per-pixel
Z-test, which takes the reference's, does not apply).

Estimates are checked within three standard errors, the standard error from the samples'
spread (pbr.integrators.simplevolpath returns 3 L_c in one channel c per sample, so the
spread is larger than volpath's)."""
import math

import numpy as np
import pytest

import pbr
from pbr.reference import REFERENCE_SCENES
from pbr.core.transform import Transform
from test_volpath import ENV, FURNACE_MEDIA, radiance_samples, scene_of, slab, within_3_se


def test_beer_lambert_spectral():
    """σt = (0.2, 1, 3), no scattering: each channel's analog tracking gives exp(-τ_c)."""
    tau = np.array([0.2, 1.0, 3.0])
    medium = {"type": "homogeneous", "sigma_t": {"type": "rgb", "value": tau.tolist()}, "albedo": 0.0}
    x = radiance_samples(scene_of("simplevolpath", ENV, slab(medium)), (0, 0, 0), (0, 0, 1), n=1 << 19, seed=3)
    ok, mean, se = within_3_se(x, np.exp(-tau))
    assert ok, (mean, np.exp(-tau), se)
    assert not within_3_se(x, 1.03 * np.exp(-tau))[0]     # the check can fail


def test_beer_lambert_heterogeneous_constvolume():
    """A constvolume σt = 1.5 over the slab's box, tracked against its majorant: exp(-τ)."""
    box = Transform.translate([-10, -10, 2.0]) @ Transform.scale([20, 20, 1.0])
    medium = {"type": "heterogeneous", "albedo": 0.0,
              "sigma_t": {"type": "constvolume", "value": 1.5, "to_world": box}}
    x = radiance_samples(scene_of("simplevolpath", ENV, slab(medium)), (0, 0, 0), (0, 0, 1), seed=5)
    ok, mean, se = within_3_se(x, math.exp(-1.5))
    assert ok, (mean, math.exp(-1.5), se)


@pytest.mark.slow
@pytest.mark.parametrize("medium", sorted(FURNACE_MEDIA))
def test_white_furnace(medium, tmp_path):
    """An albedo-1 ball (isotropic, HG, a grid with null collisions) in a uniform environment:
    L = Le along every ray."""
    Le = np.array([0.5, 1.0, 2.0])
    env = {"type": "constant", "radiance": {"type": "rgb", "value": Le.tolist()}}
    ball = {"type": "sphere", "radius": 1.0, "center": [0, 0, 0], "bsdf": {"type": "null"},
            "interior": FURNACE_MEDIA[medium](tmp_path)}
    scene = scene_of("simplevolpath", env, ball)
    for k, d in enumerate([(0, 0, 1), (0.3, 0.1, 1)]):
        d = np.array(d) / np.linalg.norm(d)
        ok, mean, se = within_3_se(radiance_samples(scene, (0, 0, -3), d, n=1 << 18, seed=10 + k), Le)
        assert ok, (d, mean, Le, se)


@pytest.mark.slow
def test_agrees_with_volpath_on_a_lit_ball():
    """A ball of spectral σt and albedo (HG g = 0.4) on a diffuse floor under an environment:
    simplevolpath and volpath agree within three standard errors of their difference."""
    medium = {"type": "homogeneous", "sigma_t": {"type": "rgb", "value": [2.0, 1.0, 0.5]},
              "albedo": {"type": "rgb", "value": [0.9, 0.7, 0.5]}, "phase": {"type": "hg", "g": 0.4}}
    ball = {"type": "sphere", "radius": 1.0, "bsdf": {"type": "dielectric", "int_ior": 1.3}, "interior": medium}
    floor = {"type": "rectangle", "bsdf": {"type": "diffuse"},
             "to_world": Transform.translate([0, -1, 0]) @ Transform.rotate([1, 0, 0], -90) @ Transform.scale(5)}
    d = np.array([0.1, -0.3, 1.0]) / np.linalg.norm([0.1, -0.3, 1.0])
    a, b = (radiance_samples(scene_of(t, ENV, ball, floor, max_depth=8), (0, 0.2, -3), d, n=1 << 19, seed=21)
            for t in ("simplevolpath", "volpath"))
    se = np.sqrt(a.var(0, ddof=1) / len(a) + b.var(0, ddof=1) / len(b))
    assert np.all(np.abs(a.mean(0) - b.mean(0)) <= 3 * se), (a.mean(0), b.mean(0), se)
    assert np.all(b.mean(0) > 0.05)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["medium_envmap", "medium_dielectric", "medium_emitter_inside"])
def test_block_means_match_mitsuba(name):
    """Mitsuba's volpath references (where all light can be reached by BSDF and phase sampling:
    no delta lights, no environment behind an unbounded medium): the block and whole-image
    means of pbr.compare pass."""
    from test_reference_scenes import check, render_with_variance
    scene = pbr.load_file(str(REFERENCE_SCENES / name / "scene.xml"))
    md = scene.integrator.max_depth
    integ = pbr.load_dict({"type": "simplevolpath", "max_depth": -1 if md == 0xFFFFFFFF else md})
    r = render_with_variance(scene, 256, seed=11, integrator=integ)
    result = check(name, r.mean, r.spp, r.var, "_simplevolpath")
    assert np.all(np.isfinite(r.raw))
    assert result.block_p_min > result.block_alpha, result


@pytest.mark.slow
def test_delta_lights_are_not_seen():
    """A point light cannot be reached by phase or BSDF sampling: on medium_spectral (a point
    light and an environment) the same check fails (so the one above can)."""
    from test_reference_scenes import check, render_with_variance
    name = "medium_spectral"
    scene = pbr.load_file(str(REFERENCE_SCENES / name / "scene.xml"))
    integ = pbr.load_dict({"type": "simplevolpath", "max_depth": scene.integrator.max_depth})
    r = render_with_variance(scene, 256, seed=11, integrator=integ)
    result = check(name, r.mean, r.spp, r.var, "_simplevolpath")
    assert not result.block_p_min > result.block_alpha, result


def test_hide_emitters():
    """hide_emitters: the environment seen along the camera ray is black, and stays lit
    behind a scattering event: through the diameter of an albedo-1 ball (optical depth
    τ = 4) in a unit environment, only the unscattered part is hidden, L = 1 - exp(-τ)."""
    ball = {"type": "sphere", "radius": 1.0, "bsdf": {"type": "null"},
            "interior": {"type": "homogeneous", "sigma_t": 2.0, "albedo": 1.0}}
    hidden = pbr.load_dict({"type": "scene", "integrator": {"type": "simplevolpath", "hide_emitters": True},
                            "env": ENV, "ball": ball})
    assert np.all(radiance_samples(hidden, (0, 0, -3), (0, 1, 0), n=1 << 12) == 0)
    x = radiance_samples(hidden, (0, 0, -3), (0, 0, 1), n=1 << 18, seed=2)
    assert not within_3_se(x, 1.0)[0]          # the unscattered part is hidden
    ok, mean, se = within_3_se(x, 1.0 - math.exp(-4.0))
    assert ok, (mean, 1.0 - math.exp(-4.0), se)
