"""Image type and image files (EXR, PNG, JPEG, Radiance HDR), checked against Mitsuba's
Bitmap, colour-science's sRGB functions and Pillow."""
from __future__ import annotations

import numpy as np
import pytest
from PIL import Image as PILImage

from pbr.image import Image, from_srgb, read_exr, read_hdr, read_image, to_srgb, write_exr, write_png

RNG = np.random.default_rng(11)


@pytest.fixture(scope="module")
def mi():
    import mitsuba
    mitsuba.set_variant("llvm_ad_rgb")
    return mitsuba


@pytest.fixture(scope="module")
def colour():
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # colour warns that matplotlib is missing
        import colour
    return colour


def hdr_values(shape):
    """Floats over many magnitudes and signs, as a render's EXR can hold."""
    return (RNG.normal(size=shape) * 10.0 ** RNG.uniform(-6, 6, shape)).astype(np.float32)


# ---------------------------------------------------------------------------- Image

def test_image_api():
    a = RNG.random((4, 6, 3), dtype=np.float32)
    img = Image(a)
    assert img.channels == ("R", "G", "B") and img.shape == (4, 6, 3)
    assert (img.height, img.width) == (4, 6)
    assert np.asarray(img) is img.numpy() and np.array_equal(np.asarray(img), a)
    assert np.asarray(img, dtype=np.float64).dtype == np.float64
    np.testing.assert_array_equal(img.channel("G").numpy()[:, :, 0], a[:, :, 1])
    assert Image(a[:, :, 0]).channels == ("Y",) and Image(np.zeros((2, 2, 4))).channels == ("R", "G", "B", "A")
    layered = Image(np.concatenate([a, a[:, :, ::-1]], axis=2), ["R", "G", "B", "nested.R", "nested.G", "nested.B"])
    np.testing.assert_array_equal(layered.rgb("nested").numpy(), a[:, :, ::-1])
    np.testing.assert_array_equal(layered.rgb().numpy(), a)
    with pytest.raises(ValueError, match="no channel 'Z'; channels: R, G, B"):
        img.channel("Z")
    with pytest.raises(ValueError, match="2 channel names"):
        Image(a, ["R", "G"])
    with pytest.raises(ValueError, match="5 channels needs channel names"):
        Image(np.zeros((2, 2, 5)))
    with pytest.raises(ValueError, match="duplicate"):
        Image(a, ["R", "R", "B"])


def test_repr_png_is_the_png_file(tmp_path):
    a = RNG.random((5, 3, 3), dtype=np.float32)
    write_png(tmp_path / "a.png", a)
    assert Image(a)._repr_png_() == (tmp_path / "a.png").read_bytes()
    assert Image(np.zeros((2, 2, 2)), ["X", "Z"])._repr_png_() is None   # nothing to show


# ----------------------------------------------------------------------------- EXR

@pytest.mark.parametrize("channels", [("R", "G", "B"), ("R", "G", "B", "A"), ("Y",),
                                      ("R", "G", "B", "nested.R", "nested.G", "nested.B", "m2_nested.R")])
def test_exr_round_trip_is_exact(tmp_path, channels):
    a = hdr_values((7, 5, len(channels)))
    write_exr(tmp_path / "a.exr", a, channels)
    back = read_exr(tmp_path / "a.exr")
    assert back.array.dtype == np.float32
    assert set(back.channels) == set(channels)
    for k, name in enumerate(channels):
        np.testing.assert_array_equal(back.channel(name).numpy()[:, :, 0], a[:, :, k])


def test_exr_written_by_mitsuba(mi, tmp_path):
    a = hdr_values((6, 9, 3))
    mi.Bitmap(a).write(str(tmp_path / "m.exr"))
    back = read_exr(tmp_path / "m.exr")
    assert back.channels == ("R", "G", "B")
    np.testing.assert_array_equal(back.numpy(), a)

    names = ["R", "G", "B", "nested.R", "nested.G", "nested.B", "m2_nested.R", "m2_nested.G", "m2_nested.B"]
    a = hdr_values((4, 3, len(names)))
    mi.Bitmap(a, channel_names=names).write(str(tmp_path / "moments.exr"))
    back = read_exr(tmp_path / "moments.exr")
    reference = mi.Bitmap(str(tmp_path / "moments.exr"))
    assert back.channels == tuple(f.name for f in reference.struct_())   # Mitsuba's channel order
    np.testing.assert_array_equal(back.numpy(), np.array(reference))
    np.testing.assert_array_equal(back.rgb("m2_nested").numpy(), a[:, :, 6:9])


def test_exr_written_by_us_reads_in_mitsuba(mi, tmp_path):
    a = hdr_values((3, 4, 3))
    Image(a).write(tmp_path / "ours.exr")
    np.testing.assert_array_equal(np.array(mi.Bitmap(str(tmp_path / "ours.exr"))), a)


def test_read_errors(tmp_path):
    (tmp_path / "junk.exr").write_bytes(b"not an exr")
    with pytest.raises(ValueError, match=r"junk\.exr: cannot read EXR"):
        read_exr(tmp_path / "junk.exr")
    with pytest.raises(ValueError, match=r"gone\.exr: image file not found"):
        read_image(tmp_path / "gone.exr")
    (tmp_path / "junk.png").write_bytes(b"not a png")
    with pytest.raises(ValueError, match=r"junk\.png: cannot read image"):
        read_image(tmp_path / "junk.png")
    with pytest.raises(ValueError, match=r"x\.webm: unknown image format"):
        read_image(tmp_path / "x.webm")


# ----------------------------------------------------------------------- PNG / sRGB

def test_srgb_transfer_functions_match_colour(colour):
    x = np.concatenate([np.linspace(0, 1, 1001), [0.0031308, 0.04045, 1e-6]])
    np.testing.assert_allclose(to_srgb(x), colour.models.eotf_inverse_sRGB(x), rtol=0, atol=1e-12)
    # colour's decoding threshold is eotf_inverse_sRGB(0.0031308) = 0.0404499..., ours the
    # standard's 0.04045; the two pieces differ by 2.33e-9 there (the standard's own seam)
    np.testing.assert_allclose(from_srgb(x), colour.models.eotf_sRGB(x), rtol=0, atol=2.5e-9)
    np.testing.assert_allclose(from_srgb(to_srgb(x)), x, rtol=0, atol=1e-12)


def test_png_values_match_colour(tmp_path, colour):
    a = RNG.uniform(-0.2, 1.3, (8, 9, 3)).astype(np.float32)   # outside [0, 1] is clamped
    write_png(tmp_path / "a.png", a)
    with PILImage.open(tmp_path / "a.png") as im:
        assert im.mode == "RGB"
        stored = np.asarray(im)
    expected = np.round(255 * colour.models.eotf_inverse_sRGB(np.clip(a.astype(np.float64), 0, 1)))
    np.testing.assert_array_equal(stored, expected.astype(np.uint8))


def test_png_alpha_and_grey_are_linear_or_encoded_as_stated(tmp_path):
    a = RNG.random((3, 4, 4), dtype=np.float32)
    write_png(tmp_path / "rgba.png", a)
    stored = np.asarray(PILImage.open(tmp_path / "rgba.png"))
    np.testing.assert_array_equal(stored[:, :, 3], np.round(255 * a[:, :, 3].astype(np.float64)))  # alpha: linear
    np.testing.assert_array_equal(stored[:, :, :3], np.round(255 * to_srgb(a[:, :, :3])))
    write_png(tmp_path / "y.png", a[:, :, 0])
    np.testing.assert_array_equal(np.asarray(PILImage.open(tmp_path / "y.png")),
                                  np.round(255 * to_srgb(a[:, :, 0])))
    with pytest.raises(ValueError, match=r"PNG needs channels Y, YA, RGB or RGBA"):
        write_png(tmp_path / "bad.png", Image(a, ["R", "G", "B", "Z"]))


def test_read_png_and_jpeg_without_decoding(tmp_path):
    pixels = RNG.integers(0, 256, (6, 5, 3), dtype=np.uint8)
    PILImage.fromarray(pixels).save(tmp_path / "p.png")
    img = read_image(tmp_path / "p.png")
    assert img.channels == ("R", "G", "B")
    np.testing.assert_array_equal(img.numpy(), pixels.astype(np.float32) / 255)
    PILImage.fromarray(pixels[:, :, 0]).save(tmp_path / "g.png")
    np.testing.assert_array_equal(read_image(tmp_path / "g.png").numpy()[:, :, 0], pixels[:, :, 0] / np.float32(255))
    PILImage.fromarray(pixels).save(tmp_path / "p.jpg", quality=90)
    decoded = np.asarray(PILImage.open(tmp_path / "p.jpg"))       # lossy: compare with Pillow's decode
    np.testing.assert_array_equal(read_image(tmp_path / "p.jpg").numpy(), decoded.astype(np.float32) / 255)


# ------------------------------------------------------------ refusal and atomicity

@pytest.mark.parametrize("suffix", [".exr", ".png"])
def test_refuses_non_finite_pixels_and_leaves_no_file(tmp_path, suffix):
    a = RNG.random((4, 4, 3), dtype=np.float32)
    a[1, 2, 0] = np.nan
    a[3, 3, :] = np.inf
    a[0, 0, 2] = -np.inf
    path = tmp_path / f"out{suffix}"
    with pytest.raises(ValueError, match=rf"out\{suffix}: refusing to write an image with 3 pixels"):
        Image(a).write(path)
    assert list(tmp_path.iterdir()) == []


def test_failed_write_keeps_the_previous_file(tmp_path):
    path = tmp_path / "keep.exr"
    good = RNG.random((2, 2, 3), dtype=np.float32)
    write_exr(path, good)
    with pytest.raises(ValueError):
        write_exr(path, np.full((2, 2, 3), np.nan, dtype=np.float32))
    np.testing.assert_array_equal(read_exr(path).numpy(), good)
    assert [p.name for p in tmp_path.iterdir()] == ["keep.exr"]
    with pytest.raises(ValueError, match=r"cannot write images as '\.tiff'"):
        Image(good).write(tmp_path / "x.tiff")


# ---------------------------------------------------------------------- Radiance HDR

@pytest.mark.parametrize("width", [5, 48])   # < 8: flat pixels; >= 8: run-length scanlines
def test_hdr_written_by_mitsuba(mi, tmp_path, width):
    a = (RNG.random((4, width, 3)) * 10.0 ** RNG.uniform(-3, 3, (4, width, 1))).astype(np.float32)
    a[1, : width // 2 + 3] = (0.25, 2.0, 7.0)    # constant stretches become runs
    a[2, 1] = 0.0
    mi.Bitmap(a).write(str(tmp_path / "m.hdr"))
    ours = read_image(tmp_path / "m.hdr")
    assert ours.channels == ("R", "G", "B")
    np.testing.assert_array_equal(ours.numpy(), np.array(mi.Bitmap(str(tmp_path / "m.hdr"))))
    # RGBE keeps 8 mantissa bits relative to the largest component, truncating
    tolerance = a.max(axis=2, keepdims=True) * 2.0 ** -7
    assert (np.abs(ours.numpy() - a) <= tolerance).all()


def test_hdr_run_length_decoding_by_hand(tmp_path):
    # width 8, one scanline: R as a run of 8 x 128, G literal 8 bytes, B run 5 + literal 3, E run
    g = bytes(range(10, 18))
    scanline = bytes([2, 2, 0, 8]) + bytes([128 + 8, 128]) + bytes([8]) + g + \
        bytes([128 + 5, 64, 3, 1, 2, 3]) + bytes([128 + 8, 129])
    (tmp_path / "h.hdr").write_bytes(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\nEXPOSURE=2\n\n-Y 1 +X 8\n" + scanline)
    img = read_hdr(tmp_path / "h.hdr")
    scale = 2.0 ** (129 - 136) / 2                  # exponent 129, divided by EXPOSURE
    expected = np.stack([np.full(8, 128), np.frombuffer(g, np.uint8), [64] * 5 + [1, 2, 3]], axis=1) * scale
    np.testing.assert_array_equal(img.numpy()[0], expected.astype(np.float32))
    (tmp_path / "cut.hdr").write_bytes(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2 +X 8\n" + scanline)
    with pytest.raises(ValueError, match=r"cut\.hdr: file ends in scanline 1 of 2"):
        read_hdr(tmp_path / "cut.hdr")
    (tmp_path / "rot.hdr").write_bytes(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n+X 8 -Y 1\n" + scanline)
    with pytest.raises(ValueError, match=r"rot\.hdr: unsupported Radiance resolution line"):
        read_hdr(tmp_path / "rot.hdr")


def test_exr_header_metadata(tmp_path):
    import OpenEXR
    from pbr.compare import SPP_ATTRIBUTE, _header_spp as read_image_spp
    img = Image(np.ones((2, 3, 3)), metadata={SPP_ATTRIBUTE: 64, "note": "x"})
    img.rgb().write(tmp_path / "a.exr")                  # rgb() keeps the metadata
    with OpenEXR.File(str(tmp_path / "a.exr")) as f:
        assert f.header()[SPP_ATTRIBUTE] == 64 and f.header()["note"] == "x"
    assert read_image_spp(tmp_path / "a.exr") == 64
    with pytest.raises(ValueError, match="header attribute 'bad'"):
        Image(np.ones((2, 3, 3)), metadata={"bad": [1, 2]}).write(tmp_path / "b.exr")
