"""The criterion that judges the reference scenes of filters with negative lobes
(filter_mitchell, filter_catmullrom, filter_lanczos): the per-pixel Z-test with the variance
of a weighted mean, Σw²(f - I)² / (Σw)² (pbr.compare.pixel_variance), instead of Mitsuba's
reference variance / spp. Shown to hold its level and to have power:

* Mitsuba's own render of the scene at other seeds passes it (with pbr's estimate of the
  pixel variance at the same spp; it depends on the scene and the sample count, not on the
  renderer), while Mitsuba's Z-test on the same image is not reliable (printed);
* pbr's render with the box filter in place of the scene's filter fails it, and so do
  renders with Mitchell's B and C swapped, with its default B = C = 1/3 instead of
  (0.2, 0.4), and with Lanczos' 2 lobes instead of 3.
"""
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.compare import compare, pixel_variance
from pbr.film.rfilter import BoxFilter
from pbr.reference import REFERENCE_SCENES, RGB_TO_XYZ
from test_reference_scenes import render_with_pixel_variance, spp_for

import mitsuba as mi
mi.set_variant("llvm_ad_rgb")

SCENES = ["filter_mitchell", "filter_catmullrom", "filter_lanczos"]      # (their references: test_reference_files)
MITSUBA_SEEDS = (1001, 2002)


@pytest.fixture(scope="module", params=SCENES)
def filtered(request):
    name = request.param
    scene = pbr.load_file(str(REFERENCE_SCENES / name / "scene.xml"))
    r = render_with_pixel_variance(scene, spp_for(name), seed=7)
    return name, scene, r.spp, r.mean, r.var, r.pixel_var


@pytest.mark.slow
def test_scene_filter_has_negative_lobes(filtered):
    name, scene, *_ = filtered
    assert scene.sensors[0].film.rfilter.has_negative_lobes, name


@pytest.mark.slow
def test_mitsuba_at_other_seeds_passes(filtered):
    name, _, spp, _, _, pixel_var = filtered
    mi_scene = mi.load_file(str(REFERENCE_SCENES / name / "scene.xml"))
    for seed in MITSUBA_SEEDS:
        image = np.array(mi.render(mi_scene, seed=seed, spp=spp), dtype=np.float64)
        weighted = compare(image, spp, REFERENCE_SCENES / name, pixel_var=pixel_var, flip=False)
        plain = compare(image, spp, REFERENCE_SCENES / name, flip=False)
        print(f"{name}, Mitsuba seed {seed}: weighted-mean Z-test {100 * weighted.pixel_fraction:.3f} % "
              f"pass; Mitsuba's Z-test {100 * plain.pixel_fraction:.3f} %")
        assert weighted.passed, f"Mitsuba at seed {seed}:\n{weighted}"


@pytest.mark.slow
def test_box_filtered_render_fails(filtered):
    name, scene, spp, *_ = filtered
    film = scene.sensors[0].film
    base = film.rfilter
    film.rfilter = pbr.load_dict({"type": "box"})
    try:
        assert isinstance(film.rfilter, BoxFilter)
        mean, var, _, _, pixel_var = render_with_pixel_variance(scene, spp, seed=7)
    finally:
        film.rfilter = base
    # its own variance: the box filter's, 1/spp times the per-sample variance
    assert np.allclose(pixel_var.inv_neff, 1.0 / spp)
    result = compare(mean, spp, REFERENCE_SCENES / name, image_var=var, pixel_var=pixel_var, flip=False)
    print(result)
    assert not result.passed, f"{name}: a box-filtered render must fail"
    assert result.pixel_fraction < 0.99, result.pixel_fraction


WRONG_FILTERS = [("filter_mitchell", {"type": "mitchell", "B": 0.4, "C": 0.2}),     # B and C swapped
                 ("filter_mitchell", {"type": "mitchell"}),                         # the default 1/3, 1/3
                 ("filter_lanczos", {"type": "lanczos", "lobes": 2})]


@pytest.mark.slow
@pytest.mark.parametrize("name, wrong", WRONG_FILTERS)
def test_wrong_filter_parameters_fail(name, wrong):
    """Power beyond the box filter: the scene's filter with other parameters fails too."""
    scene = pbr.load_file(str(REFERENCE_SCENES / name / "scene.xml"))
    scene.sensors[0].film.rfilter = pbr.load_dict(wrong)
    mean, var, _, spp, pixel_var = render_with_pixel_variance(scene, spp_for(name), seed=7)
    result = compare(mean, spp, REFERENCE_SCENES / name, image_var=var, pixel_var=pixel_var, flip=False)
    assert not result.passed, f"{name} rendered with {wrong} must fail:\n{result}"


@pytest.mark.slow
def test_weighted_mean_variance_bounds_the_variance_of_the_pixel():
    """Monte Carlo check of V = Σw²(f - I)² / (Σw)² for a Lanczos pixel near an edge, sampled as
    the renderer samples: 64 uniform samples in each of the 36 pixels of its footprint, f =
    1 or 0.1 on either side of a vertical edge, plus noise of sd 0.3; 2000 trials per edge
    position. V treats the samples as independent over the footprint, so with per-pixel
    strata it may only overestimate: its mean is at least the empirical variance of I (less
    3 standard errors, sqrt(2/1999) each) and below twice it. Mitsuba's moment variance
    (m2 - m1²)/spp falls well below it next to an edge (why Mitsuba's own render fails its
    Z-test there)."""
    rng = np.random.default_rng(11)
    lanczos = pbr.load_dict({"type": "lanczos"})
    trials, spp = 2000, 64
    cells = np.stack(np.meshgrid(np.arange(-3, 3), np.arange(-3, 3)), -1).reshape(-1, 2)
    row_sums = RGB_TO_XYZ.sum(axis=1)                      # XYZ of RGB (1, 1, 1); its Y is 1

    def grey(v):                                           # (trials, 1, 3) RGB (v, v, v)
        return np.repeat(v[:, None, None], 3, axis=2)

    tolerance = 3 * np.sqrt(2 / (trials - 1))
    moment_ratios = []
    for edge in (0.0, 0.7, 1.3):
        xy = (cells[None, :, None, :] + rng.uniform(0, 1, (trials, 36, spp, 2))).reshape(trials, -1, 2)
        wx = lanczos.eval(jt.Float(xy[..., 0].ravel().astype(np.float32))).numpy()
        wy = lanczos.eval(jt.Float(xy[..., 1].ravel().astype(np.float32))).numpy()
        w = (wx.astype(np.float64) * wy).reshape(trials, -1)
        f = np.where(xy[..., 0] < edge, 1.0, 0.1) + 0.3 * rng.standard_normal(w.shape)
        sw, sw2 = w.sum(1), (w * w).sum(1)
        mean = (w * f).sum(1) / sw
        pv = pixel_variance(grey(mean), sw[:, None], grey((w * w * f).sum(1) / sw2),
                            row_sums ** 2 * ((w * w * f * f).sum(1) / sw2)[:, None, None], sw2[:, None])
        ratio = (pv.sample_var[:, 0, 1] * pv.inv_neff[:, 0]).mean() / mean.var(ddof=1)
        assert 1 - tolerance <= ratio < 2.0, (edge, ratio)
        moment_ratios.append((((w * f * f).sum(1) / sw - mean ** 2) / spp).mean() / mean.var(ddof=1))
    assert min(moment_ratios) < 0.85, moment_ratios
