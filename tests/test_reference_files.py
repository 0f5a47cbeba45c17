"""Checks of the committed Mitsuba references in reference_scenes/ (fast: nothing is rendered)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from pbr import reference as ref

EXPECTED_SCENES = {
    "cbox", "cbox_depth2", "cbox_depth3", "sphere_small_light", "sphere_large_light",
    "emitter_direct", "emitter_backside", "twosided", "furnace", "constant_env", "direct_mis",
}
SCENES = ref.scene_names()


@pytest.fixture(scope="module")
def mi():
    import mitsuba
    mitsuba.set_variant(ref.VARIANT)
    return mitsuba


def _film_size(mi, name: str) -> tuple[int, int]:
    """The film's size as Mitsuba reads the scene, in the variant its reference was made with
    (settings.json "variant": Mitsuba's llvm_ad_rgb sunsky aborts in LLVM); as pbr reads it
    for a scene whose reference pbr renders (plugins Mitsuba lacks)."""
    if ref.load_settings(ref.scene_dir(name)).renderer == "pbr":
        import pbr
        return pbr.load_file(str(ref.scene_dir(name) / ref.SCENE_FILE)).sensors[0].film.size
    previous = mi.variant()
    mi.set_variant(ref.load_settings(ref.scene_dir(name)).variant)
    try:
        film = mi.load_file(str(ref.scene_dir(name) / ref.SCENE_FILE)).sensors()[0].film()
    finally:
        mi.set_variant(previous)
    width, height = (int(v) for v in film.size())
    return width, height


def test_every_expected_scene_is_there():
    assert EXPECTED_SCENES <= set(SCENES), sorted(EXPECTED_SCENES - set(SCENES))


@pytest.mark.parametrize("name", SCENES)
def test_reference_files_and_meta(name, mi):
    d = ref.scene_dir(name)
    for f in (ref.SCENE_FILE, ref.MEAN_FILE, ref.VAR_FILE, ref.META_FILE):
        assert (d / f).is_file(), f"{d / f} missing: run `pbr reference --scene {name}`"
    meta = json.loads((d / ref.META_FILE).read_text())
    settings = ref.load_settings(d)
    assert meta["spp"] >= ref.MIN_SPP
    assert meta["spp"] == settings.spp, "rendered with other spp than settings.json asks"
    if settings.renderer == "pbr":
        import pbr
        assert meta["renderer"] == "pbr" and meta["pbr_version"] == pbr.__version__
        assert meta["seed_base"] == ref.PBR_SEED_BASE
    else:
        assert "renderer" not in meta
        assert meta["mitsuba_version"] == mi.__version__
        assert meta["variant"] == settings.variant
    assert meta["input_sha256"] == ref.input_digest(d), \
        f"{name}: scene changed since its reference was rendered; re-run `pbr reference --scene {name} --force`"
    for key in ("seed", "seconds", "width", "height", "date", "integrator"):
        assert key in meta, key


@pytest.mark.parametrize("name", SCENES)
def test_reference_images_are_valid(name, mi):
    r = ref.load_reference(ref.scene_dir(name))
    width, height = _film_size(mi, name)
    assert (r.meta["width"], r.meta["height"]) == (width, height)
    assert r.mean_rgb.shape == r.var_xyz.shape == (height, width, 3)
    assert np.isfinite(r.mean_rgb).all() and np.isfinite(r.var_xyz).all()
    assert (r.var_xyz >= 0).all()
    # Radiance is non-negative; the XYZ of a non-negative RGB has Y >= 0 (rounding: 1e-6).
    # Not so through a filter with negative lobes: it rings below 0 next to bright edges.
    if not (r.mean_xyz[..., 1] >= -1e-6).all():
        import pbr
        scene = pbr.load_file(str(ref.scene_dir(name) / ref.SCENE_FILE))
        assert scene.sensors[0].film.rfilter.has_negative_lobes, f"{name}: negative radiance"
    assert r.mean_rgb.max() > 0, "an all-black reference tests nothing"


PBR_RENDERED = [n for n in SCENES if ref.load_settings(ref.scene_dir(n)).renderer == "pbr"]


def test_pbr_rendered_references_are_only_for_plugins_mitsuba_lacks(mi):
    """A "renderer": "pbr" reference tests pbr against itself: only where Mitsuba cannot load
    the scene (a plugin it does not have) is that the best there is."""
    assert {"bsdf_coateddiffuse", "bsdf_coatedconductor"} <= set(PBR_RENDERED)
    for name in PBR_RENDERED:
        with pytest.raises(Exception):
            mi.load_file(str(ref.scene_dir(name) / ref.SCENE_FILE))


def test_renderer_setting_is_checked(tmp_path):
    (tmp_path / ref.SETTINGS_FILE).write_text('{"renderer": "pbrt"}')
    with pytest.raises(ref.ReferenceError, match="'renderer' must be one of"):
        ref.load_settings(tmp_path)
    (tmp_path / ref.SETTINGS_FILE).write_text('{"renderer": "pbr", "variant": "scalar_rgb"}')
    with pytest.raises(ref.ReferenceError, match="'variant' is Mitsuba's"):
        ref.load_settings(tmp_path)


def test_load_reference_matches_mitsubas_reader(mi):
    """Our numpy reader returns what Mitsuba's test_renders reader (RGB file -> XYZ) does."""
    d = ref.scene_dir("cbox")
    r = ref.load_reference(d)

    def mitsuba_xyz(path):
        bmp = mi.Bitmap(str(path)).convert(mi.Bitmap.PixelFormat.XYZ, mi.Struct.Type.Float32, False)
        return np.array(bmp, dtype=np.float64)

    # float32 conversion in Mitsuba against float64 here: relative 1e-6 of the value.
    np.testing.assert_allclose(r.mean_xyz, mitsuba_xyz(d / ref.MEAN_FILE), rtol=1e-6, atol=1e-7)
    np.testing.assert_array_equal(r.var_xyz, mitsuba_xyz(d / ref.VAR_FILE))


ANALYTIC = [n for n in SCENES if ref.load_settings(ref.scene_dir(n)).analytic is not None]


def test_furnace_has_an_analytic_value():
    assert "furnace" in ANALYTIC


@pytest.mark.parametrize("name", ANALYTIC)
def test_reference_equals_analytic_value(name):
    """Every pixel within 4 standard errors (sqrt(var / spp)) of the analytic value.

    4 sigma per pixel: over the furnace's 1024 pixels (X, Y, Z of a pixel are nearly fully
    correlated) a correct reference fails with probability about 1024 * 6.3e-5 = 6%; a bias of
    a few standard errors fails it surely. The image mean is checked to 4 of its own standard
    errors, which catches a bias far below one pixel's noise.
    """
    r = ref.load_reference(ref.scene_dir(name))
    settings = ref.load_settings(ref.scene_dir(name))
    spp = r.meta["spp"]
    expected = ref.rgb_to_xyz(np.array(settings.analytic.rgb))
    stderr = np.sqrt(r.var_xyz / spp)
    assert (stderr > 0).all()
    z = np.abs(r.mean_xyz - expected) / stderr
    assert z.max() < 4.0, f"{name}: worst pixel is {z.max():.2f} standard errors off"

    pixels = r.mean_xyz.shape[0] * r.mean_xyz.shape[1]
    mean_stderr = np.sqrt(r.var_xyz.mean(axis=(0, 1)) / (spp * pixels))
    mean_z = np.abs(r.mean_xyz.mean(axis=(0, 1)) - expected) / mean_stderr
    assert (mean_z < 4.0).all(), f"{name}: image mean is {mean_z} standard errors off"


REGIONS = [n for n in SCENES if ref.load_settings(ref.scene_dir(n)).zero_region is not None]


def test_backside_scenes_have_regions():
    assert {"emitter_backside", "twosided"} <= set(REGIONS)


@pytest.mark.parametrize("name", REGIONS)
def test_zero_region_is_exactly_black(name):
    """The back of a one-sided emitter / one-sided diffuse is exactly 0 in every sample; the
    mirror-image front region (nonzero_region) shows the same kind of surface is not black."""
    r = ref.load_reference(ref.scene_dir(name))
    settings = ref.load_settings(ref.scene_dir(name))
    height, width = r.mean_rgb.shape[:2]
    for region in (settings.zero_region, settings.nonzero_region):
        assert region is not None and region.x1 <= width and region.y1 <= height, region
    zero = settings.zero_region.slices()
    assert (r.mean_rgb[zero] == 0).all() and (r.var_xyz[zero] == 0).all()
    assert (r.mean_rgb[settings.nonzero_region.slices()] > 0).all()


def test_cbox_is_mitsubas_cornell_box(mi):
    """cbox/scene.xml loads to the same objects as mi.cornell_box() (at 128x128, box filter)."""
    d = mi.cornell_box()
    d["sensor"]["film"].update(width=128, height=128, rfilter={"type": "box"})
    ours = mi.traverse(mi.load_file(str(ref.scene_dir("cbox") / ref.SCENE_FILE), optimize=False))
    theirs = mi.traverse(mi.load_dict(d, optimize=False))
    assert set(ours.keys()) == set(theirs.keys())
    for key in theirs.keys():
        a, b = ours[key], theirs[key]
        a, b = (np.array(x.matrix if hasattr(x, "matrix") else x, dtype=np.float64) for x in (a, b))
        # The XML's rotate() and Python's ScalarTransform4f differ in float32 rounding only.
        np.testing.assert_allclose(a, b, atol=1e-6, err_msg=key)


def test_meshes_are_what_make_meshes_writes(mi):
    """The committed blob.ply holds what make_meshes.blob() computes now (float32 storage)."""
    import sys
    sys.path.insert(0, str(ref.REFERENCE_SCENES))
    try:
        import make_meshes
    finally:
        sys.path.remove(str(ref.REFERENCE_SCENES))
    positions, normals, faces = make_meshes.blob()
    mesh = mi.load_dict({"type": "ply", "filename": str(make_meshes.BLOB_PATH)})
    np.testing.assert_allclose(np.array(mesh.vertex_positions_buffer()).reshape(-1, 3), positions,
                               atol=1e-6)
    np.testing.assert_allclose(np.array(mesh.vertex_normals_buffer()).reshape(-1, 3), normals,
                               atol=1e-6)
    np.testing.assert_array_equal(np.array(mesh.faces_buffer()).reshape(-1, 3), faces)
    assert 2000 <= len(faces) <= 10000


# --- settings.json and the command line: bad input gets a clear error -----------------------

@pytest.mark.parametrize("text, message", [
    ('{"spp": 0}', "'spp' must be a positive integer"),
    ('{"spp": 16384, "sppp": 1}', "unknown key"),
    ('{"zero_region": [5, 5, 5, 9]}', "x0 < x1"),
    ('{"analytic": {"rgb": [1, 2]}}', "'analytic' must be"),
    ('[1]', "expected a JSON object"),
    ('{"evaluated": "yes"}', "'evaluated' must be true or false"),
])
def test_bad_settings_name_the_file_and_value(tmp_path, text, message):
    (tmp_path / ref.SETTINGS_FILE).write_text(text)
    with pytest.raises(ref.ReferenceError, match=message) as e:
        ref.load_settings(tmp_path)
    assert str(tmp_path / ref.SETTINGS_FILE) in str(e.value)


def test_evaluated_mode_is_restored():
    """settings.json's "evaluated": Dr.Jit's symbolic loops and calls off for the render only."""
    import drjit as dr
    flags = (dr.JitFlag.SymbolicLoops, dr.JitFlag.SymbolicCalls)
    before = [dr.flag(f) for f in flags]
    with ref._jit_mode(True):
        assert not any(dr.flag(f) for f in flags)
    assert [dr.flag(f) for f in flags] == before
    assert ref.load_settings(ref.REFERENCE_SCENES / "emitter_timed_sunsky").evaluated


def test_unknown_scene_is_an_error(capsys):
    assert ref.main_reference(["--scene", "no_such_scene"]) == 1
    assert "no scene 'no_such_scene'" in capsys.readouterr().out


@pytest.mark.parametrize("spp, pixels, budget, expected", [
    (16384, 128 * 128, 1 << 24, 1024),
    (65536, 32 * 32, 1 << 24, 16384),
    (1000, 96 * 96, 1 << 24, 1000),
    (16384, 96 * 96, 1 << 24, 1024),     # 1820 fits, but passes must divide spp
    (7, 10, 20, 1),
])
def test_pass_spp_divides_spp_within_budget(spp, pixels, budget, expected):
    assert ref.pass_spp(spp, pixels, budget) == expected
