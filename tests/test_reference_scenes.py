"""Every reference scene, rendered by pbr, against Mitsuba's reference: Mitsuba's per-pixel
Z-test and the block-mean test (pbr.compare). The power tests show that the suite can fail."""
import json
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest

import pbr
from pbr.accel import embree
from pbr.compare import PixelVariance, compare, pixel_variance, reference_spp, write_diagnostics
from pbr.film.rfilter import SquaredFilter
from pbr.integrators.moment import RGB_TO_XYZ, MomentIntegrator
from pbr.reference import REFERENCE_SCENES, load_reference, scenes_with_reference

ARTIFACTS = Path(__file__).parent / "_artifacts"
DEFAULT_TEST_SPP = 64


def spp_for(name):
    settings = json.loads((REFERENCE_SCENES / name / "settings.json").read_text()) \
        if (REFERENCE_SCENES / name / "settings.json").exists() else {}
    return int(settings.get("test_spp", DEFAULT_TEST_SPP))


class Render(NamedTuple):
    """A render for the tests: its mean RGB image, its per-sample XYZ variance (moment
    integrator), the raw channels, the samples per pixel it actually took (the sampler's
    rounding of the count asked for: orthogonal arrays take p² for a prime p), and, where
    asked for, the variance of each pixel's weighted mean."""
    mean: np.ndarray
    var: np.ndarray
    raw: np.ndarray
    spp: int
    pixel_var: PixelVariance | None = None


def render_with_variance(scene, spp, seed, integrator=None) -> Render:
    """pbr's mean RGB image and its own per-sample XYZ variance (moment integrator)."""
    moment = MomentIntegrator.wrap(integrator or scene.integrator)
    image = pbr.render(scene, spp=spp, seed=seed, integrator=moment)
    img = np.asarray(image, dtype=np.float64)
    mean, m2 = img[..., :3], img[..., 3:6]
    mean_xyz = mean @ np.array(RGB_TO_XYZ).T
    return Render(mean, np.maximum(m2 - mean_xyz ** 2, 0.0), img, int(image.spp))


def render_with_pixel_variance(scene, spp, seed, integrator=None) -> Render:
    """render_with_variance, and the variance of each pixel's weighted mean
    (pbr.compare.pixel_variance) from a second render of the same samples with the
    squared filter w², which accumulates Σw², Σw²·f and Σw²·f²."""
    film = scene.sensors[0].film
    r = render_with_variance(scene, spp, seed, integrator)
    w_sum = film.weights()
    base = film.rfilter
    film.rfilter = SquaredFilter(base)
    try:
        sq = render_with_variance(scene, spp, seed, integrator).raw
        w2_sum = film.weights()
    finally:
        film.rfilter = base
    return r._replace(pixel_var=pixel_variance(r.mean, w_sum, sq[..., :3], sq[..., 3:6], w2_sum))


def check(name, mean, spp, var, label="", pixel_var=None):
    result = compare(mean, spp, REFERENCE_SCENES / name, image_var=var, pixel_var=pixel_var)
    if not result.passed:
        write_diagnostics(result, ARTIFACTS / (name + label))
    return result


SCENES = scenes_with_reference()


@pytest.mark.slow
@pytest.mark.parametrize("accel", ["embree", "bvh"])
@pytest.mark.parametrize("name", SCENES)
def test_matches_mitsuba(name, accel):
    """Each scene with each accelerator: Embree (the default where it loads) and pbr's BVH."""
    if accel == "embree" and not embree.available()[0]:
        pytest.skip(f"Embree unavailable: {embree.available()[1]}")
    scene = pbr.load_file(str(REFERENCE_SCENES / name / "scene.xml"), accel=accel)
    assert scene.accel.kind == accel
    if getattr(scene.integrator, "is_adjoint", False):
        pytest.skip("a particle tracer's pixel variance is not its path reference's: Mitsuba's own "
                    "ptracer fails this Z-test (test_mitsubas_ptracer_fails_the_z_test); judged by "
                    "tests/test_ptracer.py")
    if scene.sensors[0].film.rfilter.has_negative_lobes:     # Mitsuba's Z-test is invalid
        r = render_with_pixel_variance(scene, spp_for(name), seed=7)
    else:
        r = render_with_variance(scene, spp_for(name), seed=7)
    assert np.all(np.isfinite(r.raw)), f"{name}: non-finite pixels"
    result = check(name, r.mean, r.spp, r.var, pixel_var=r.pixel_var)     # at the spp rendered
    print(result)
    assert result.passed, str(result)


def test_mitsubas_ptracer_fails_the_z_test():
    """Why test_matches_mitsuba skips adjoint integrators: the reference of a ptracer scene is
    Mitsuba's path tracer (Mitsuba's moment integrator cannot wrap an adjoint one), whose
    per-pixel variance is not a particle tracer's; Mitsuba's own ptracer passes only ~75 % of
    the pixel-channels (3.9.1, seeds 7 and 8), far below the 99.75 % the Z-test needs."""
    import mitsuba as mi
    previous = mi.variant()
    mi.set_variant("llvm_ad_rgb")
    try:
        folder = REFERENCE_SCENES / "integrator_ptracer"
        scene = mi.load_file(str(folder / "scene.xml"))
        assert "ParticleTracer" in type(scene.integrator()).__name__ + str(scene.integrator())
        spp = spp_for("integrator_ptracer")
        image = np.array(mi.render(scene, seed=7, spp=spp), dtype=np.float64)[..., :3]
    finally:
        if previous is not None:
            mi.set_variant(previous)
    result = compare(image, spp, folder, flip=False)
    print(result)
    assert not result.passed and result.pixel_fraction < 0.9, result


# ----------------------------------------------------------------- power of the tests
@pytest.fixture(scope="module")
def cbox():
    scene = pbr.load_file(str(REFERENCE_SCENES / "cbox" / "scene.xml"))
    r = render_with_variance(scene, spp_for("cbox"), seed=11)
    return scene, r.spp, r.mean, r.var


@pytest.mark.slow
def test_power_scaled_by_1_percent_fails(cbox):
    _, spp, mean, var = cbox
    assert check("cbox", mean, spp, var).passed
    result = check("cbox", mean * 1.01, spp, var * 1.01 ** 2, "_scaled")
    assert not result.passed, "a 1 % brighter image must fail"


@pytest.mark.slow
def test_power_one_bounce_fewer_fails():
    """Mitsuba's cbox_depth3 reference image (max_depth 3) does not pass as the unbounded
    cbox's, and pbr's max_depth 2 render fails against max_depth 3."""
    depth3 = load_reference(REFERENCE_SCENES / "cbox_depth3")
    result = compare(depth3.mean_rgb, reference_spp(depth3), REFERENCE_SCENES / "cbox",
                     image_var=depth3.var_xyz, flip=False)
    assert not result.passed, result
    scene = pbr.load_file(str(REFERENCE_SCENES / "cbox_depth2" / "scene.xml"))
    r = render_with_variance(scene, spp_for("cbox_depth3"), seed=3)
    assert not check("cbox_depth3", r.mean, r.spp, r.var, "_one_bounce_fewer").passed


@pytest.mark.slow
def test_power_dropped_mis_weights_fail(monkeypatch):
    """Without MIS weights, emission is counted by both strategies: the image must fail."""
    import pbr.integrators.path as path
    monkeypatch.setattr(path, "mis_weight", lambda a, b: 1.0 + 0.0 * a)
    name = "sphere_small_light"
    scene = pbr.load_file(str(REFERENCE_SCENES / name / "scene.xml"))
    r = render_with_variance(scene, spp_for(name), seed=5)
    assert not check(name, r.mean, r.spp, r.var, "_no_mis").passed
