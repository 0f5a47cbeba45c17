"""Every reference scene, rendered by pbr, against Mitsuba's reference: Mitsuba's per-pixel
Z-test and the block-mean test (pbr.compare). The power tests show that the suite can fail."""
import json
from pathlib import Path

import numpy as np
import pytest

import pbr
from pbr.accel import embree
from pbr.compare import compare, pixel_variance, write_diagnostics
from pbr.film.rfilter import SquaredFilter
from pbr.integrators.moment import RGB_TO_XYZ, MomentIntegrator
from pbr.reference import REFERENCE_SCENES, scenes_with_reference

ARTIFACTS = Path(__file__).parent / "_artifacts"
DEFAULT_TEST_SPP = 64


def spp_for(name):
    settings = json.loads((REFERENCE_SCENES / name / "settings.json").read_text()) \
        if (REFERENCE_SCENES / name / "settings.json").exists() else {}
    return int(settings.get("test_spp", DEFAULT_TEST_SPP))


def render_with_variance(scene, spp, seed, integrator=None):
    """pbr's mean RGB image and its own per-sample XYZ variance (moment integrator)."""
    moment = MomentIntegrator.wrap(integrator or scene.integrator)
    img = np.asarray(pbr.render(scene, spp=spp, seed=seed, integrator=moment), dtype=np.float64)
    mean, m2 = img[..., :3], img[..., 3:6]
    mean_xyz = mean @ np.array(RGB_TO_XYZ).T
    return mean, np.maximum(m2 - mean_xyz ** 2, 0.0), img


def render_with_pixel_variance(scene, spp, seed, integrator=None):
    """render_with_variance, and the variance of each pixel's weighted mean
    (pbr.compare.pixel_variance) from a second render of the same samples with the
    squared filter w², which accumulates Σw², Σw²·f and Σw²·f²."""
    film = scene.sensors[0].film
    mean, var, img = render_with_variance(scene, spp, seed, integrator)
    w_sum = film.weights()
    base = film.rfilter
    film.rfilter = SquaredFilter(base)
    try:
        _, _, sq = render_with_variance(scene, spp, seed, integrator)
        w2_sum = film.weights()
    finally:
        film.rfilter = base
    return mean, var, img, pixel_variance(mean, w_sum, sq[..., :3], sq[..., 3:6], w2_sum)


def check(name, mean, spp, var, label="", pixel_var=None):
    result = compare(mean, spp, REFERENCE_SCENES / name, image_var=var, pixel_var=pixel_var)
    if not result.passed:
        write_diagnostics(result, ARTIFACTS / (name + label))
    return result


SCENES = scenes_with_reference()


@pytest.mark.parametrize("accel", ["embree", "bvh"])
@pytest.mark.parametrize("name", SCENES)
def test_matches_mitsuba(name, accel):
    """Each scene with each accelerator: Embree (the default where it loads) and pbr's BVH."""
    if accel == "embree" and not embree.available()[0]:
        pytest.skip(f"Embree unavailable: {embree.available()[1]}")
    scene = pbr.load_file(str(REFERENCE_SCENES / name / "scene.xml"), accel=accel)
    assert scene.accel.kind == accel
    if getattr(scene.integrator, "is_adjoint", False):
        pytest.skip("a particle tracer's pixel variance is not its path reference's (Mitsuba's own "
                    "ptracer passes 46 % of this Z-test): judged by tests/test_ptracer.py")
    spp = spp_for(name)
    pixel_var = None
    if scene.sensors[0].film.rfilter.has_negative_lobes:     # Mitsuba's Z-test is invalid
        mean, var, raw, pixel_var = render_with_pixel_variance(scene, spp, seed=7)
    else:
        mean, var, raw = render_with_variance(scene, spp, seed=7)
    assert np.all(np.isfinite(raw)), f"{name}: non-finite pixels"
    result = check(name, mean, spp, var, pixel_var=pixel_var)
    print(result)
    assert result.passed, str(result)


# ----------------------------------------------------------------- power of the tests
@pytest.fixture(scope="module")
def cbox():
    scene = pbr.load_file(str(REFERENCE_SCENES / "cbox" / "scene.xml"))
    spp = spp_for("cbox")
    mean, var, _ = render_with_variance(scene, spp, seed=11)
    return scene, spp, mean, var


def test_power_scaled_by_1_percent_fails(cbox):
    _, spp, mean, var = cbox
    assert check("cbox", mean, spp, var).passed
    result = check("cbox", mean * 1.01, spp, var * 1.01 ** 2, "_scaled")
    assert not result.passed, "a 1 % brighter image must fail"


def test_power_one_bounce_fewer_fails():
    """cbox_depth3's image (max_depth 3) must not pass as the unbounded cbox's reference... and
    the max_depth 2 render must fail against max_depth 3."""
    scene = pbr.load_file(str(REFERENCE_SCENES / "cbox_depth2" / "scene.xml"))
    spp = spp_for("cbox_depth3")
    mean, var, _ = render_with_variance(scene, spp, seed=3)
    assert not check("cbox_depth3", mean, spp, var, "_one_bounce_fewer").passed


def test_power_dropped_mis_weights_fail(monkeypatch):
    """Without MIS weights, emission is counted by both strategies: the image must fail."""
    import pbr.integrators.path as path
    monkeypatch.setattr(path, "mis_weight", lambda a, b: 1.0 + 0.0 * a)
    name = "sphere_small_light" if "sphere_small_light" in SCENES else "cbox"
    scene = pbr.load_file(str(REFERENCE_SCENES / name / "scene.xml"))
    spp = spp_for(name)
    mean, var, _ = render_with_variance(scene, spp, seed=5)
    assert not check(name, mean, spp, var, "_no_mis").passed
