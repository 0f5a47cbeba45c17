"""pbr.compare on synthetic images: reference + Gaussian noise of the right variance.

The realistic noise level is the Mitsuba cbox reference (128 x 128, 16384 spp): its own
mean and per-sample variance, with pbr images drawn as if rendered at N spp.
"""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from pbr.compare import (PIXEL_PASS_FRACTION, VAR_FLOOR, compare, main_compare, sidak,
                         two_sided_p, write_diagnostics, xyz_variance_bound)
from pbr.reference import RGB_TO_XYZ, Reference, load_reference, rgb_to_xyz

CBOX = Path(__file__).resolve().parent.parent / "reference_scenes" / "cbox"
XYZ_TO_RGB = np.linalg.inv(RGB_TO_XYZ)


@pytest.fixture(scope="module")
def cbox():
    return load_reference(CBOX)


def draw(ref: Reference, spp: int, seed: int, var_scale: float = 1.0) -> np.ndarray:
    """An RGB image whose XYZ pixels are ref + N(0, var_scale * var / spp), as float32."""
    rng = np.random.default_rng(seed)
    noise = rng.normal(size=ref.var_xyz.shape) * np.sqrt(var_scale * ref.var_xyz / spp)
    return (ref.mean_rgb + noise @ XYZ_TO_RGB.T).astype(np.float32)


def make_reference(mean_rgb, var_xyz, spp) -> Reference:
    mean_rgb = np.asarray(mean_rgb, dtype=np.float64)
    return Reference(mean_rgb=mean_rgb, mean_xyz=rgb_to_xyz(mean_rgb),
                     var_xyz=np.asarray(var_xyz, dtype=np.float64), meta={"spp": spp})


def test_rgb_to_xyz_is_mitsubas_bitmap_conversion():
    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    rgb = np.random.default_rng(0).random((4, 5, 3)).astype(np.float32)
    bmp = mi.Bitmap(rgb, mi.Bitmap.PixelFormat.RGB)
    xyz = np.array(bmp.convert(mi.Bitmap.PixelFormat.XYZ, mi.Struct.Type.Float32, False))
    np.testing.assert_allclose(rgb_to_xyz(rgb), xyz, rtol=1e-6, atol=1e-7)  # float32 round-off


def test_two_sided_p_and_sidak():
    np.testing.assert_allclose(two_sided_p(np.array([0.0, 1.959963985, -3.0])),
                               [1.0, 0.05, 0.002699796063], rtol=1e-8)  # tables
    assert np.isnan(two_sided_p(np.array([np.nan])))[0]
    assert sidak(0.01, 1) == pytest.approx(0.01)
    assert 1 - (1 - sidak(0.01, 16384)) ** 16384 == pytest.approx(0.01)


def test_pixel_z_matches_mitsubas_formula():
    """z = |mean - ref| sqrt(spp / max(var, 1e-4)) per XYZ channel; p two-sided."""
    ref = make_reference(np.full((2, 2, 3), 0.5), np.full((2, 2, 3), 0.04), spp=1 << 14)
    ref.var_xyz[0, 0] = 0.0  # floored to 1e-4
    spp = 64
    offset_xyz = np.array([[[0.05, 0.0, 0.0], [0.0, 0.1, 0.0]], [[0.0, 0.0, 0.0], [0.0, 0.0, 0.02]]])
    image = ref.mean_rgb + offset_xyz @ XYZ_TO_RGB.T
    r = compare(image, spp, ref, flip=False)
    var = np.maximum(ref.var_xyz, VAR_FLOOR)
    expected = [math.erfc(abs(d) * math.sqrt(spp / v) / math.sqrt(2))
                for d, v in zip(offset_xyz.ravel(), var.ravel())]
    np.testing.assert_allclose(r.pixel_p.ravel(), expected, rtol=1e-9, atol=1e-300)
    assert r.pixel_alpha == pytest.approx(1 - 0.99 ** (1 / 4))


def test_unbiased_images_pass_at_the_expected_rate(cbox):
    """30 noise draws at 256 spp: per-pixel p-values are uniform (1 % below 0.01 where the
    variance floor is inactive) and the whole-image z is N(0, 1); at most 2 of 30 images
    fail (each fails with probability ~1 %: P(>= 3 of 30) = 0.3 %)."""
    live = cbox.var_xyz >= VAR_FLOOR
    below, whole_z, failures = [], [], 0
    for seed in range(30):
        r = compare(draw(cbox, 256, seed), 256, cbox, flip=False)
        below.append(np.mean(r.pixel_p[live] < 0.01))
        whole_z.append(r.whole_z)
        failures += not r.passed
    # 30 x ~41000 pixel-channels: the mean fraction has sd 1e-4 (binomial); 5 sd.
    assert np.mean(below) == pytest.approx(0.01, abs=5e-4)
    # 90 z values: their sd has sd ~0.075; allow 4 of those.
    assert np.std(whole_z) == pytest.approx(1.0, abs=0.3)
    assert abs(np.mean(whole_z)) < 4 / math.sqrt(90)
    assert failures <= 2


def test_one_percent_brighter_image_fails(cbox):
    image = draw(cbox, 256, seed=100)
    assert compare(image, 256, cbox, flip=False).passed  # the same noise, unscaled
    r = compare(image * 1.01, 256, cbox, flip=False)
    assert not r.passed
    assert np.all(r.whole_z > 5)  # the whole-image mean sees +1 % at ~10 sigma
    assert any("whole image" in m for m in r.messages)


def test_local_bias_fails_blocks_but_passes_pixels(cbox):
    """+1 % on one 16 x 16 block at 1024 spp: invisible per pixel (z ~ 0.3), clear in the
    block mean (z = 0.01 mean sqrt(256 * 1024) / sigma)."""
    rows, cols = slice(48, 64), slice(64, 80)  # one block of the 8 x 8 grid on 128 x 128
    mean, var = cbox.mean_xyz[rows, cols], np.maximum(cbox.var_xyz[rows, cols], VAR_FLOOR)
    expected_z = 0.01 * mean.sum((0, 1)) / np.sqrt(var.sum((0, 1)) / 1024 * (1 + 1024 / 16384))
    assert expected_z.min() > 6  # precondition: the bias is detectable in this block

    image = draw(cbox, 1024, seed=7)
    image[rows, cols] *= 1.01
    r = compare(image, 1024, cbox, flip=False)
    assert r.pixel_fraction >= PIXEL_PASS_FRACTION  # the per-pixel test passes...
    assert not r.passed                              # ...the block test does not
    assert r.block_p_min < r.block_alpha
    failing = np.argwhere(~(two_sided_p(r.block_z) > r.block_alpha))
    assert {(i, j) for i, j, _ in failing} == {(3, 4)}
    assert any("block rows 48-63, cols 64-79" in m for m in r.messages)


def test_image_variance_is_used_by_block_test(cbox):
    """An image 16x noisier than the reference's variance: with its own variance given the
    block means are consistent; judged by the reference's they are not."""
    image = draw(cbox, 256, seed=3, var_scale=16)
    own = compare(image, 256, cbox, image_var=16 * cbox.var_xyz, flip=False)
    assumed = compare(image, 256, cbox, flip=False)
    assert own.block_p_min > own.block_alpha
    assert assumed.block_p_min < assumed.block_alpha


def test_nan_fails_with_location(cbox):
    image = draw(cbox, 256, seed=1)
    image[5, 7, 1] = np.nan
    r = compare(image, 256, cbox)
    assert not r.passed
    assert r.flip is None
    assert any("non-finite" in m and "x=7, y=5, channel G" in m for m in r.messages), r.messages


def test_bad_input_raises(cbox):
    image = draw(cbox, 256, seed=1)
    with pytest.raises(ValueError, match="128x128"):
        compare(image[:64], 256, cbox)
    with pytest.raises(ValueError, match="spp"):
        compare(image, 0, cbox)
    with pytest.raises(ValueError, match="spp"):
        compare(image, 256, make_reference(cbox.mean_rgb, cbox.var_xyz, spp=None))


@pytest.mark.slow
def test_report_and_metrics(cbox):
    r = compare(draw(cbox, 256, seed=2), 256, cbox)
    text = str(r)
    assert text.startswith("PASS") and "relMSE" in text and "FLIP" in text
    assert 0 < r.flip < 0.2            # noise at 256 spp is visible but small
    assert 0 < r.relmse < 0.05
    assert compare(cbox.mean_rgb, 256, cbox).flip == 0.0  # identical images


def test_xyz_variance_bound_is_exact_for_correlated_channels():
    rng = np.random.default_rng(0)
    s = rng.normal(size=200_000)
    color = np.array([0.7, 0.3, 0.1])
    samples = s[:, None] * color                      # perfectly correlated R, G, B
    bound = xyz_variance_bound(samples.var(axis=0))
    np.testing.assert_allclose(bound, (samples @ RGB_TO_XYZ.T).var(axis=0), rtol=1e-10)
    independent = rng.normal(size=(200_000, 3))       # uncorrelated: the bound is above
    assert np.all(xyz_variance_bound(independent.var(axis=0))
                  > (independent @ RGB_TO_XYZ.T).var(axis=0))


def test_diagnostics_written(cbox, tmp_path):
    image = draw(cbox, 256, seed=4) * 1.02
    paths = write_diagnostics(compare(image, 256, cbox, flip=False), tmp_path / "diag")
    names = {p.name for p in paths}
    assert names == {"error.exr", "error.png", "pvalue.exr", "pvalue.png", "blocks.exr",
                     "blocks.png", "flip.png"}
    assert all(p.stat().st_size > 0 for p in paths)


# --- the command line ------------------------------------------------------------------

def write_image(path, rgb, spp=None):
    import OpenEXR
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    if spp is not None:
        header["pbr_spp"] = spp
    channels = {c: np.ascontiguousarray(rgb[..., i], dtype=np.float32) for i, c in enumerate("RGB")}
    with OpenEXR.File(header, channels) as f:
        f.write(str(path))


def test_cli(cbox, tmp_path, capsys):
    good, bad = tmp_path / "good.exr", tmp_path / "bad.exr"
    write_image(good, draw(cbox, 256, seed=5), spp=256)
    write_image(bad, draw(cbox, 256, seed=5) * 1.01, spp=256)
    assert main_compare([str(good), str(CBOX), "--no-flip"]) == 0
    assert "PASS" in capsys.readouterr().out
    assert main_compare([str(bad), str(CBOX), "--out", str(tmp_path / "d"), "--no-flip"]) == 1
    assert "FAIL" in capsys.readouterr().out and (tmp_path / "d" / "error.png").is_file()

    nospp = tmp_path / "nospp.exr"
    write_image(nospp, draw(cbox, 256, seed=5))
    assert main_compare([str(nospp), str(CBOX)]) == 2
    assert "pbr_spp" in capsys.readouterr().err
    assert main_compare([str(nospp), str(CBOX), "--spp", "256", "--no-flip"]) == 0


def test_cli_reads_moment_channels(cbox, tmp_path):
    """m2.R/G/B (pbr's moment integrator) become the image's variance for the block test."""
    import OpenEXR

    from pbr.compare import read_image_for_compare
    rgb = np.random.default_rng(6).random(cbox.mean_rgb.shape).astype(np.float32)
    m2 = rgb.astype(np.float64) ** 2 + 0.25  # per-sample variance 0.25 in each channel
    channels = {c: np.ascontiguousarray(rgb[..., i]) for i, c in enumerate("RGB")}
    channels.update({f"m2.{c}": np.ascontiguousarray(m2[..., i], dtype=np.float32)
                     for i, c in enumerate("RGB")})
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage, "pbr_spp": 256}
    path = tmp_path / "moment.exr"
    with OpenEXR.File(header, channels) as f:
        f.write(str(path))
    image, var, spp = read_image_for_compare(path)
    assert spp == 256
    # m2 <= 1.25 stored as float32 (error <= 1e-7) leaves var = m2 - mean^2 good to ~1e-6.
    np.testing.assert_allclose(var, xyz_variance_bound(np.full(rgb.shape, 0.25)), rtol=1e-5)


def test_reference_dir_without_meta_spp(tmp_path, cbox):
    ref_dir = tmp_path / "ref"
    ref_dir.mkdir()
    for name in ("reference.exr", "reference_var.exr"):
        (ref_dir / name).write_bytes((CBOX / name).read_bytes())
    (ref_dir / "meta.json").write_text(json.dumps({"spp": "many"}))
    with pytest.raises(ValueError, match="'spp' must be a positive integer"):
        compare(cbox.mean_rgb, 256, ref_dir)
