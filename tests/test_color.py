"""pbr.color: the shipped CIE tables and Planck's law against colour-science, the matrices
against Mitsuba's, and that loading and rendering never import colour-science."""
import subprocess
import sys
import warnings

import numpy as np
import pytest

from pbr import color

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    import colour


def test_tables_equal_colour_science():
    wl, xyz, d65 = color.cie_5nm()
    np.testing.assert_array_equal(wl, np.arange(360, 831, 5))
    ref = np.asarray(colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"][wl])
    np.testing.assert_allclose(xyz, ref, rtol=1e-9, atol=0)
    d65_ref = colour.SDS_ILLUMINANTS["D65"]
    tabulated = wl <= d65_ref.wavelengths[-1]
    np.testing.assert_allclose(d65[tabulated], d65_ref[wl[tabulated]], rtol=1e-9)
    v = colour.colorimetry.SDS_LEFS_PHOTOPIC["CIE 1924 Photopic Standard Observer"]
    w = np.linspace(350, 840, 1999)
    np.testing.assert_allclose(color.photopic_efficiency(w),
                               np.interp(w, v.wavelengths, v.values, left=0, right=0), rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("t", [800.0, 2700.0, 6500.0, 20000.0])
def test_planck_equals_colour_science(t):
    wl = np.linspace(360, 830, 95)
    np.testing.assert_allclose(color.planck_radiance(wl, t),
                               colour.colorimetry.planck_law(wl * 1e-9, t) * 1e-9, rtol=1e-12)


def test_matrices_are_mitsubas():
    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    c = [0.3, 0.6, 0.1]
    np.testing.assert_allclose(np.array(color.RGB_TO_XYZ) @ c, np.array(mi.srgb_to_xyz(mi.Color3f(c))).ravel(), rtol=1e-6)
    xyz = [0.25, 0.4, 0.7]
    np.testing.assert_allclose(np.array(color.XYZ_TO_RGB) @ xyz, np.array(mi.xyz_to_srgb(mi.Color3f(xyz))).ravel(), rtol=1e-6)
    assert color.luminance(c) == pytest.approx(float(np.array(mi.luminance(mi.Color3f(c))).ravel()[0]), rel=1e-6)


@pytest.mark.slow
def test_loading_and_rendering_never_import_colour_science():
    """Every reference scene (conductors with measured IORs, blackbody and photometric lights
    included) is loaded, and a few rendered, in a fresh process that must not import colour."""
    code = """
import sys, pbr
from pbr.reference import REFERENCE_SCENES, scenes_with_reference
names = scenes_with_reference()
for name in names:
    scene = pbr.load_file(str(REFERENCE_SCENES / name / "scene.xml"))
for name in ("cbox", "bsdf_conductor", "emitter_point"):
    pbr.render(pbr.load_file(str(REFERENCE_SCENES / name / "scene.xml")), spp=1)
pbr.load_dict({"type": "scene", "s": {"type": "sphere", "emitter": {"type": "area", "lumens": 800,
               "temperature": 2700}}})
print(len(names), "colour" in sys.modules)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    n, imported = out.stdout.split()
    assert int(n) > 30 and imported == "False"
