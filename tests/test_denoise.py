"""Denoising (pbr/denoise.py): OIDN with the path integrator's albedo and normal guides brings
the 16-spp Cornell box 5× closer to Mitsuba's reference; the image itself is unchanged."""
import numpy as np
import pytest

import pbr
from pbr.cli import main
from pbr.image import read_exr
from small_scene import REFERENCE_SCENES, write_cbox

pytest.importorskip("pyoidn", reason="Open Image Denoise (pip install 'pbr[denoise]') is not installed")

from pbr import denoise  # noqa: E402

CBOX = REFERENCE_SCENES / "cbox"


def relmse(image, ref):
    return float(np.mean((image - ref) ** 2 / (ref ** 2 + 1e-2)))


@pytest.mark.slow
def test_denoised_cbox_closer_to_reference():
    scene = pbr.load_file(CBOX / "scene.xml")
    raw, clean = denoise.render(scene, spp=16)
    ref = read_exr(CBOX / "reference.exr").rgb().array
    assert clean.spp == raw.spp == 16 and clean.metadata["pbr_spp"] == 16
    assert relmse(raw.array, ref) >= 5 * relmse(clean.array, ref)


def test_guides(tmp_path):
    scene = pbr.load_file(write_cbox(tmp_path, 16, 16, "box"))
    img = pbr.render(scene, spp=4, integrator=denoise.GuidedIntegrator(scene.integrator))
    a = img.array
    assert img.channels[3:] == tuple(denoise.GUIDE_CHANNELS)
    albedo, normal = a[:, :, 3:6], a[:, :, 6:9]
    assert albedo.min() >= 0 and albedo.max() <= 1 and albedo.max() > 0.3
    # every pixel sees a wall: its (box-filtered) normals average to a vector of length <= 1
    length = np.linalg.norm(normal, axis=2)
    assert length.max() <= 1 + 1e-5 and np.median(length) > 0.99


def test_raw_image_unchanged_by_denoise(tmp_path):
    scene = write_cbox(tmp_path, 24, 16, "gaussian")
    plain, noisy = tmp_path / "plain.exr", tmp_path / "noisy.exr"
    assert main(["render", str(scene), "--spp", "8", "-q", "-o", str(plain)]) == 0
    assert main(["render", str(scene), "--spp", "8", "-q", "--denoise", "-o", str(noisy)]) == 0
    assert read_exr(noisy).array.tobytes() == read_exr(plain).array.tobytes()
    clean = read_exr(tmp_path / "noisy.denoised.exr")
    assert clean.channels == ("R", "G", "B") and clean.array.shape == (16, 24, 3)


def test_denoise_with_a_time_budget(tmp_path):
    scene = pbr.load_file(write_cbox(tmp_path, 16, 16, "box"))
    raw, clean = denoise.render(scene, time=0.0, max_spp=8)
    assert raw.array.tobytes() == pbr.render(scene, spp=raw.spp).array.tobytes()


def test_denoise_needs_path_integrator(tmp_path):
    text = write_cbox(tmp_path, 8, 8, "box").read_text().replace('integrator type="path"', 'integrator type="direct"')
    text = text.replace('<integer name="max_depth" value="6"/>', "")
    with pytest.raises(ValueError, match="path integrator"):
        denoise.render(pbr.load_string(text), spp=1)
