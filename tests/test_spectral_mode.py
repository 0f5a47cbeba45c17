"""pbr's spectral and mono modes (pbr.spectral.mode, pbr.textures.modal): the spectra a scene's
colours become, value by value against Mitsuba 3.9.1's scalar_spectral and scalar_mono variants;
the film's develop; plugins refused where the mode does not support them; and the Cornell box
rendered in each mode against Mitsuba's llvm_ad_spectral and llvm_ad_mono references
(tests/data/cbox_spectral, cbox_mono: 32x32, 16384 spp), by pbr.compare's two image tests."""
import contextlib
import json
import types
import warnings
from pathlib import Path

import pbr  # noqa: I001  (first: it picks Dr.Jit's LLVM library)
import drjit as dr
import numpy as np
import pytest

from pbr import jit as jt
from pbr.color import XYZ_TO_RGB
from pbr.compare import compare
from pbr.core.transform import Transform
from pbr.errors import SceneError
from pbr.image import Image, read_exr, write_exr, write_png
from pbr.integrators.moment import MomentIntegrator
from pbr.reference import load_reference, rgb_to_xyz
from pbr.spectral import cie, mode as modes
from spectral_mitsuba import array4, lanes, rows

import mitsuba  # noqa: E402  (after pbr, which picks the LLVM library)

DATA = Path(__file__).parent / "data"
CBOX = Path(__file__).parent.parent / "reference_scenes" / "cbox" / "scene.xml"
#: float32 products in another order than Mitsuba's: a few ulps
RTOL = 4e-7
#: srgb_model_eval: 2 float32 ulps of [0.5, 1) absolute (Mitsuba's scalar rsqrt is not correctly
#: rounded; tests/test_spectral_srgb_model.py), relative to the spectrum's largest value once
#: multiplied by D65
ATOL = 2.5e-7


@contextlib.contextmanager
def variant(name):
    old = mitsuba.variant()
    mitsuba.set_variant(name)
    try:
        yield mitsuba
    finally:
        if old is not None:
            mitsuba.set_variant(old)


def wavelengths(n=64, seed=1):
    w = np.random.default_rng(seed).uniform(350, 840, (n, 4)).astype(np.float32)
    w[0] = [360, 830, 538, 359.5]
    return w


def mitsuba_eval(mi, spec: dict, wl, uv=None) -> np.ndarray:
    """spec's eval (a texture's or an emitter's) at each row of 4 wavelengths (and uv), float32."""
    obj = mi.load_dict(spec)
    si = mi.SurfaceInteraction3f()
    out = []
    for k, w in enumerate(wl):
        if uv is not None:
            si.uv = mi.Point2f(*map(float, uv[k]))
        si.wavelengths = mi.Spectrum(*map(float, w))
        out.append(list(obj.eval(si)))
    return np.array(out, np.float32)


def pbr_eval(texture, wl) -> np.ndarray:
    si = types.SimpleNamespace(wavelengths=array4(wl))
    return np.broadcast_to(lanes(texture.eval(si)), wl.shape)      # a uniform one: a literal


SPECTRA = [
    {"type": "srgb", "color": [0.885809, 0.698859, 0.666422]},
    {"type": "srgb", "color": [0.105421, 0.37798, 0.076425]},
    {"type": "srgb", "color": [0.2, 0.2, 0.2]},
    {"type": "srgb", "color": [1.5, 0.3, 0.0], "unbounded": True},      # clamped by the model
    {"type": "d65"},
    {"type": "d65", "scale": 2.5},
    {"type": "d65", "color": [18.387, 13.9873, 6.75357]},                 # the cbox light
    {"type": "d65", "color": [0.3, 0.6, 0.1], "scale": 3.0},
    {"type": "uniform", "value": 0.7},
    {"type": "blackbody", "temperature": 3000.0},
    {"type": "blackbody", "temperature": 6500.0, "wavelength_min": 400.0, "wavelength_max": 700.0},
]


@pytest.mark.parametrize("spec", SPECTRA, ids=lambda s: f"{s['type']}-{len(s)}")
def test_spectra_match_mitsuba_spectral(spec):
    wl = wavelengths()
    with variant("scalar_spectral") as mi:
        theirs = mitsuba_eval(mi, spec, wl)
    ours = pbr_eval(pbr.load_dict(spec, mode="spectral"), wl)
    np.testing.assert_allclose(ours, theirs, rtol=RTOL, atol=ATOL * np.abs(theirs).max())


def area_radiance(mi, radiance) -> np.ndarray:
    """Mitsuba's area emitter on a rectangle, its eval at the front side per wavelength row."""
    shape = {"type": "rectangle", "emitter": {"type": "area", **({} if radiance is None else {"radiance": radiance})}}
    emitter = mi.load_dict(shape).emitter()
    si = mi.SurfaceInteraction3f()
    si.wi = mi.Vector3f(0, 0, 1)
    out = []
    for w in wavelengths():
        si.wavelengths = mi.Spectrum(*map(float, w))
        out.append(list(emitter.eval(si)))
    return np.array(out, np.float32)


RADIANCES = [{"type": "rgb", "value": [18.387, 13.9873, 6.75357]}, 4.0, None,
             {"type": "spectrum", "value": 2.0}]


def test_black_emitter_is_refused_as_by_mitsuba():
    """Mitsuba's spectral variants build an emitter's rgb (0, 0, 0) as a D65 of scale 0, a
    distribution without mass, and throw; so does pbr."""
    with variant("scalar_spectral") as mi, pytest.raises(RuntimeError, match="no probability mass"):
        mi.load_dict({"type": "d65", "color": [0.0, 0.0, 0.0]})
    with pytest.raises(SceneError, match="no probability mass"):
        pbr.load_dict({"type": "d65", "color": [0.0, 0.0, 0.0]}, mode="spectral")
    with pytest.raises(SceneError, match="no probability mass"):
        pbr.load_dict({"type": "rectangle", "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [0, 0, 0]}}},
                      mode="spectral")


@pytest.mark.parametrize("radiance", RADIANCES, ids=["rgb", "float", "default", "uniform"])
def test_area_emitter_radiance_matches_mitsuba(radiance):
    """An rgb radiance is D65 times the upsampled colour, a float v·D65, none D65, a uniform
    <spectrum> flat: Mitsuba's Properties::get_texture for emitters."""
    with variant("scalar_spectral") as mi:
        theirs = area_radiance(mi, radiance)
    shape = {"type": "rectangle", "emitter": {"type": "area", **({} if radiance is None else {"radiance": radiance})}}
    emitter = pbr.load_dict(shape, mode="spectral").emitter
    wl = wavelengths()
    si = types.SimpleNamespace(wavelengths=array4(wl), wi=jt.Array3f(0, 0, 1))
    ours = np.broadcast_to(lanes(emitter.eval(si)), wl.shape)
    np.testing.assert_allclose(ours, theirs, rtol=RTOL, atol=ATOL * np.abs(theirs).max())


MONO = [{"type": "srgb", "color": [0.570068, 0.0430135, 0.0443706]},
        {"type": "d65", "color": [18.387, 13.9873, 6.75357]},
        {"type": "d65", "scale": 2.0}, {"type": "uniform", "value": 0.25}]


@pytest.mark.parametrize("spec", MONO, ids=lambda s: f"{s['type']}-{len(s)}")
def test_mono_spectra_match_mitsuba(spec):
    """Mono mode: a colour is its luminance (float32 weights, as Mitsuba's luminance())."""
    with variant("llvm_ad_mono") as mi:                   # the wheel has no scalar_mono
        tex = mi.load_dict(spec)
        expanded = tex.expand()
        tex = expanded[0] if expanded else tex
        theirs = float(np.array(tex.eval(dr.zeros(mi.SurfaceInteraction3f, 1))[0])[0])
    ours = pbr.load_dict(spec, mode="mono").eval(None)
    assert type(ours) is jt.Array1f
    np.testing.assert_allclose(float(ours.x[0]), theirs, rtol=RTOL)


def test_film_gets_the_spectrum_as_mitsuba_develops_it():
    """The film's channels: spectrum_to_srgb of the weighted samples (spectral), (L, L, L)
    (mono), the value (rgb)."""
    wl = wavelengths(32)
    values = np.random.default_rng(3).uniform(0, 2, (32, 4)).astype(np.float32)
    got = np.stack([np.array(c) for c in modes.SPECTRAL.film_rgb(array4(values), array4(wl))], axis=1)
    with variant("scalar_spectral") as mi:
        theirs = np.array([list(mi.spectrum_to_srgb(mi.Spectrum(*map(float, v)), mi.Spectrum(*map(float, w))))
                           for v, w in zip(values, wl)], np.float32)
    np.testing.assert_allclose(got, theirs, rtol=2e-6, atol=1e-7)
    mono = modes.MONO.film_rgb(jt.Array1f(jt.floats(values[:, 0])))
    for c in mono:
        np.testing.assert_array_equal(np.array(c), values[:, 0])
    rgb = modes.RGB.film_rgb(jt.vec3(values[:, :3]))
    np.testing.assert_array_equal(rows(rgb), values[:, :3])


def test_mode_names_and_types():
    assert modes.named("spectral") is modes.SPECTRAL and modes.named(modes.MONO) is modes.MONO
    assert (modes.RGB.Spectrum, modes.SPECTRAL.Spectrum, modes.MONO.Spectrum) == (jt.Array3f, jt.Array4f, jt.Array1f)
    with pytest.raises(ValueError, match="unknown mode 'hyper'.*'spectral'"):
        modes.named("hyper")
    with pytest.raises(ValueError, match="rgb mode samples no wavelengths"):
        modes.RGB.sample_wavelengths(jt.Float(0.5))


def test_rgb_mode_keeps_its_plugins():
    scene = pbr.load_file(CBOX)
    assert scene.mode is modes.RGB
    assert type(scene.bsdfs[0].reflectance).__name__ == "ConstantTexture"


REFUSED = [
    ({"type": "scene", "shape": {"type": "sphere", "bsdf": {"type": "coateddiffuse"}}},
     r"bsdf 'coateddiffuse'.*not yet supported in spectral mode"),
    ({"type": "scene", "integrator": {"type": "ptracer"}}, "plugin 'ptracer' is not yet supported in spectral mode"),
    ({"type": "scene", "integrator": {"type": "simplevolpath"}}, "plugin 'simplevolpath' is not yet supported in spectral mode"),
    ({"type": "scene", "shape": {"type": "sphere", "bsdf": {"type": "phong"}}}, "plugin 'phong' is not yet supported"),
    ({"type": "scene", "shape": {"type": "sphere", "bsdf": {"type": "coatedconductor"}}},
     "plugin 'coatedconductor' is not yet supported in spectral mode"),
]


@pytest.mark.parametrize("scene,message", REFUSED, ids=["coateddiffuse", "ptracer", "simplevolpath", "phong", "coatedconductor"])
def test_unsupported_plugins_are_refused(scene, message):
    with pytest.raises(SceneError, match=message):
        pbr.load_dict(scene, mode="spectral")


def test_refusal_names_the_file_and_element(tmp_path):
    xml = tmp_path / "s.xml"
    xml.write_text('<scene version="3.0.0">\n<shape type="sphere">\n<bsdf type="coateddiffuse"/>\n'
                   '</shape>\n</scene>\n')
    with pytest.raises(SceneError, match=r"s\.xml:3:2: <bsdf type=\"coateddiffuse\">: plugin 'coateddiffuse' is not yet supported in mono mode"):
        pbr.load_file(xml, mode="mono")
    pbr.load_file(xml)                                     # rgb: as before


def test_mono_refuses_blackbody_and_film_writes_luminance():
    with pytest.raises(SceneError, match="plugin 'blackbody' is not yet supported in mono mode"):
        pbr.load_dict({"type": "blackbody", "temperature": 3000.0}, mode="mono")
    with pytest.warns(UserWarning, match="mono mode: the film writes luminance"):
        film = pbr.load_dict({"type": "hdrfilm", "width": 2, "height": 1}, mode="mono")
    image = Image(np.array([[[1, 1, 1], [2, 2, 2]]], np.float32), ("R", "G", "B"))
    out = film.output(image)
    assert out.channels == ("Y",)
    np.testing.assert_allclose(out.array[..., 0], [[1, 2]], rtol=1e-6)
    xyz = pbr.load_dict({"type": "hdrfilm", "width": 2, "height": 1, "pixel_format": "xyz"}).output(image)
    assert xyz.channels == ("X", "Y", "Z")
    np.testing.assert_allclose(xyz.array, rgb_to_xyz(image.array), rtol=1e-6)


# -- the Cornell box against Mitsuba's spectral and mono variants -----------------------------

def render_moments(scene, spp, seed):
    """(mean film RGB, per-sample E[XYZ²], the spp taken: a sampler may round it) of pbr's
    moment integrator around the scene's."""
    image = pbr.render(scene, spp=spp, seed=seed, integrator=MomentIntegrator.wrap(scene.integrator))
    img = np.asarray(image, np.float64)
    return img[..., :3], img[..., 3:6], int(image.spp)


def check_spectral(scene, spp=256, seed=3, reference="cbox_spectral"):
    mean, m2, spp = render_moments(scene, spp, seed)
    var = np.maximum(m2 - rgb_to_xyz(mean) ** 2, 0.0)
    return compare(mean, spp, load_reference(DATA / reference), image_var=var, flip=False)


def check_mono(scene, spp=256, seed=3, reference="cbox_mono"):
    """Mitsuba's mono moment takes the luminance L as XYZ = (L, L, L) (its reference.exr is
    that XYZ as RGB); pbr's film gets (L, L, L): the same XYZ once read as such."""
    mean, m2, spp = render_moments(scene, spp, seed)
    var = np.maximum(m2 - mean ** 2, 0.0)
    rgb = mean @ np.array(XYZ_TO_RGB).T
    return compare(rgb, spp, load_reference(DATA / reference), image_var=var, flip=False)


def load_cbox(mode, scene="cbox_spectral"):
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", ".*mono mode: the film writes luminance")
        return pbr.load_file(DATA / scene / "scene.xml", mode=mode)


def test_cbox_spectral_matches_mitsuba_spectral():
    result = check_spectral(load_cbox("spectral"))
    assert result.passed, str(result)


def test_cbox_mono_matches_mitsuba_mono():
    result = check_mono(load_cbox("mono"))
    assert result.passed, str(result)


def test_textured_scene_matches_mitsuba_in_both_modes():
    """Bitmap reflectances (bilinear and nearest), a constant one and a coloured light:
    tests/data/textured_spectral and textured_mono."""
    result = check_spectral(load_cbox("spectral", "textured_spectral"), reference="textured_spectral")
    assert result.passed, str(result)
    result = check_mono(load_cbox("mono", "textured_spectral"), reference="textured_mono")
    assert result.passed, str(result)


def test_cbox_tests_see_a_three_percent_brighter_light():
    """The power of the two tests: the light 3 % brighter fails both modes' checks (the whole
    image's z is then about 5; 1 % gives 1.7-1.9 at 256 spp on 32x32 pixels)."""
    for mode, check in (("spectral", check_spectral), ("mono", check_mono)):
        scene = load_cbox(mode)
        light = scene.emitters[0]
        light.radiance = _scaled(light.radiance, 1.03)
        assert not check(scene).passed, mode


def test_cbox_rgb_render_is_not_the_spectral_one():
    """RGB mode's Cornell box differs from the spectral references (its walls' spectra are not
    the RGB products), which the test sees."""
    assert not check_spectral(load_cbox("rgb")).passed


def _scaled(texture, factor):
    import copy
    t = copy.copy(texture)
    if getattr(t, "d65", None) is not None:
        t.d65 = t.d65 * factor
    else:
        t.level = t.level * factor
    return t


def test_a_kind_gathers_each_instances_spectrum():
    """Instances of one kind (three diffuse colours, two area lights of other colours) share a
    code path; each lane evaluates its own instance's spectrum (coefficients and D65 tables
    gathered, pbr.kinds)."""
    from pbr.kinds import group_by_kind
    colours = [[0.9, 0.2, 0.1], [0.1, 0.8, 0.3], [0.5, 0.5, 0.5]]
    bsdfs = [pbr.load_dict({"type": "diffuse", "reflectance": {"type": "rgb", "value": c}}, mode="spectral")
             for c in colours]
    lights = [pbr.load_dict({"type": "area", "radiance": {"type": "rgb", "value": c}}, mode="spectral")
              for c in ([4.0, 2.0, 1.0], [1.0, 3.0, 8.0])]
    wl = wavelengths(6)
    for objs, texture in ((bsdfs, lambda o: o.reflectance), (lights, lambda o: o.radiance)):
        kinds, kind, local = group_by_kind(objs)
        assert len(kinds) == 1
        alone = [pbr_eval(texture(o), wl) for o in objs]
        for i in range(len(objs)):
            proxy = kinds[0].bind(jt.UInt32(np.full(len(wl), i, np.uint32)))
            np.testing.assert_array_equal(pbr_eval(texture(proxy), wl), alone[i])


def test_cli_renders_in_a_mode(tmp_path):
    """pbr render --mode: mono writes the luminance channel Y, spectral R, G, B."""
    from pbr import cli
    scene = DATA / "cbox_spectral" / "scene.xml"
    for mode, channels in (("mono", ["Y"]), ("spectral", ["B", "G", "R"])):
        out = tmp_path / f"{mode}.exr"
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", ".*mono mode: the film writes luminance")
            assert cli.main(["render", str(scene), "--mode", mode, "--spp", "4", "-o", str(out), "-q"]) == 0
        image = read_exr(out)
        assert sorted(image.channels) == channels
        assert np.all(np.isfinite(image.array)) and image.array.mean() > 0


def test_defaults_are_built_in_the_scene_mode():
    """A scene without sensor, integrator or BSDF gets defaults of its own mode (mono: a film
    that writes luminance)."""
    with pytest.warns(UserWarning, match="mono mode: the film writes luminance"):
        scene = pbr.load_dict({"type": "scene", "shape": {"type": "sphere"}}, mode="mono")
    assert scene.sensors[0].film.pixel_format == "luminance"
    assert type(scene.bsdfs[0].reflectance).__name__ == "UniformSpectrum"
    assert scene.sensors[0].mode is modes.MONO


@pytest.mark.parametrize("filter_type", ["bilinear", "nearest"])
@pytest.mark.parametrize("suffix", [".exr", ".png"])
def test_bitmap_spectra_match_mitsuba(tmp_path, filter_type, suffix):
    """An RGB bitmap in spectral mode: its texels' upsampled spectra, weighted after evaluation
    (bilinear) or the nearest texel's, at random uv and wavelengths, against Mitsuba's bitmap
    in scalar_spectral; a grey one is its value at every wavelength; the mean is the texels'
    spectra's."""
    rng = np.random.default_rng(7)
    path = tmp_path / f"t{suffix}"
    pixels = rng.random((4, 5, 3)).astype(np.float32)
    if suffix == ".png":
        pixels = np.round(pixels * 255) / 255
        write_png(path, Image(pixels, ("R", "G", "B")))
    else:
        write_exr(path, Image(pixels, ("R", "G", "B")))
    spec = {"type": "bitmap", "filename": str(path), "filter_type": filter_type}
    uv = rng.random((48, 2)).astype(np.float32) * 1.4 - 0.2          # some outside [0, 1]: repeat
    wl = wavelengths(48)
    with variant("scalar_spectral") as mi:
        theirs, theirs_mean = mitsuba_eval(mi, spec, wl, uv), mi.load_dict(spec).mean()
    bitmap = pbr.load_dict(spec, mode="spectral")
    ours = lanes(bitmap.eval(types.SimpleNamespace(uv=jt.vec2(uv), wavelengths=array4(wl))))
    # 8-bit files: Mitsuba's sRGB decoding differs from pbr's (float64, then rounded) by up to
    # 2.5e-6 relative (3.6e-7 absolute) per texel, which the coefficient lookup amplifies to
    # < 6e-6 in the spectrum; EXR texels are linear: 2 ulps of srgb_model_eval
    atol = 2.5e-7 if suffix == ".exr" else 1e-5
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=atol)
    np.testing.assert_allclose(bitmap.mean(), theirs_mean, rtol=1e-5)
    with pytest.raises(SceneError, match="holds spectra in spectral mode"):
        bitmap.eval_1(types.SimpleNamespace(uv=jt.vec2(uv)))


def test_bitmap_refusals_in_spectral_mode(tmp_path):
    path = tmp_path / "t.exr"
    write_exr(path, Image(np.full((2, 2, 3), 0.5, np.float32), ("R", "G", "B")))
    for extra, message in (({"format": "uint8"}, "uint8.*not supported in spectral mode"),
                           ({"filter_type": "ewa"}, "'ewa' is not yet supported in spectral mode")):
        with pytest.raises(SceneError, match=message):
            pbr.load_dict({"type": "bitmap", "filename": str(path), **extra}, mode="spectral")


def test_bitmap_in_mono_mode_is_its_luminance(tmp_path):
    path = tmp_path / "t.exr"
    pixels = np.random.default_rng(8).random((3, 4, 3)).astype(np.float32)
    write_exr(path, Image(pixels, ("R", "G", "B")))
    uv = np.random.default_rng(9).random((20, 2)).astype(np.float32)
    spec = {"type": "bitmap", "filename": str(path)}
    si = types.SimpleNamespace(uv=jt.vec2(uv))
    mono = pbr.load_dict(spec, mode="mono").eval(si)
    assert type(mono) is jt.Array1f
    np.testing.assert_array_equal(np.array(mono.x), np.array(pbr.load_dict(spec).eval_1(si)))


def test_checkerboard_matches_mitsuba():
    """A checkerboard of an rgb and a float colour: the spectrum of the square at uv."""
    spec = {"type": "checkerboard", "color0": {"type": "rgb", "value": [0.8, 0.3, 0.1]}, "color1": 0.25}
    rng = np.random.default_rng(12)
    uv = rng.random((48, 2)).astype(np.float32) * 3 - 1
    wl = wavelengths(48)
    with variant("scalar_spectral") as mi:
        theirs = mitsuba_eval(mi, spec, wl, uv)
    ours = lanes(pbr.load_dict(spec, mode="spectral").eval(types.SimpleNamespace(uv=jt.vec2(uv),
                                                                                 wavelengths=array4(wl))))
    np.testing.assert_allclose(ours, theirs, rtol=RTOL, atol=ATOL)


@pytest.mark.parametrize("radiance", [{"type": "rgb", "value": [0.5, 0.8, 1.2]}, 2.0, None],
                         ids=["rgb", "float", "default"])
def test_constant_emitter_matches_mitsuba(radiance):
    """The constant environment's radiance (D65 times the upsampled colour) in eval, and
    4π times it as sample_direction's weight."""
    spec = {"type": "constant", **({} if radiance is None else {"radiance": radiance})}
    wl = wavelengths()
    with variant("scalar_spectral") as mi:
        theirs = mitsuba_eval(mi, spec, wl)
    emitter = pbr.load_dict(spec, mode="spectral")
    si = types.SimpleNamespace(wavelengths=array4(wl))
    np.testing.assert_allclose(lanes(emitter.eval(si)), theirs, rtol=RTOL, atol=ATOL * theirs.max())
    emitter.index = 0                                   # (its place in a scene)
    it = types.SimpleNamespace(p=jt.Array3f(0, 0, 0), wavelengths=array4(wl))
    _, weight = emitter.sample_direction(it, jt.Array2f(0.3, 0.6))
    np.testing.assert_allclose(lanes(weight), theirs * np.float32(4 * np.pi), rtol=1e-6, atol=ATOL * theirs.max() * 13)


MODE_SCENES = sorted(p.name for p in (DATA / "modes").iterdir() if (p / "meta.json").exists())


@pytest.mark.parametrize("folder", MODE_SCENES)
def test_reference_scene_matches_mitsuba_in_its_mode(folder):
    """Reference scenes whose plugins the mode supports, against Mitsuba's render of the same
    file in llvm_ad_spectral / llvm_ad_mono (tests/data/modes/<scene>-<mode>)."""
    mode = folder.rsplit("-", 1)[1]
    check = check_spectral if mode == "spectral" else check_mono
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", ".*mono mode: the film writes luminance")
        scene = pbr.load_file(DATA / "modes" / folder / "scene.xml", mode=mode)
    settings = json.loads((DATA / "modes" / folder / "settings.json").read_text())
    result = check(scene, spp=settings.get("test_spp", 64), reference=f"modes/{folder}")
    assert result.passed, str(result)


@pytest.mark.parametrize("pairs", [[(380, 0.1), (455.5, 0.8), (610, 0.3), (700, 0.65), (790, 0.2)],
                                   [(300, 0.2), (900, 0.9)]], ids=["irregular", "wide"])
def test_spectrum_pairs_match_mitsuba(pairs):
    """A <spectrum> of wavelength:value pairs, unevenly spaced: Mitsuba's irregular spectrum
    (linear between pairs, 0 outside them), and in mono mode the luminance of its colour."""
    spec = {"type": "diffuse", "reflectance": {"type": "spectrum", "value": pairs}}
    wl = wavelengths()
    with variant("scalar_spectral") as mi:
        theirs = mitsuba_eval(mi, {"type": "irregular", "wavelengths": ", ".join(str(p[0]) for p in pairs),
                                   "values": ", ".join(str(p[1]) for p in pairs)}, wl)
    ours = pbr_eval(pbr.load_dict(spec, mode="spectral").reflectance, wl)
    np.testing.assert_allclose(ours, theirs, rtol=RTOL, atol=1e-7)
    with variant("llvm_ad_mono") as mi:
        si = dr.zeros(mi.SurfaceInteraction3f, 1)
        mono = float(np.array(mi.load_dict(spec).eval_diffuse_reflectance(si)[0])[0])
    ours_mono = pbr.load_dict(spec, mode="mono").reflectance.eval(None)
    np.testing.assert_allclose(float(ours_mono.x[0]), mono, rtol=1e-6)


CONDUCTORS = [{"type": "conductor", "material": "Au"}, {"type": "conductor"},
              {"type": "roughconductor", "material": "Cu", "alpha": 0.2},
              {"type": "roughconductor", "eta": {"type": "spectrum", "value": [(400, 0.3), (700, 1.2)]}, "k": 2.5,
               "alpha": 0.3}]


@pytest.mark.parametrize("spec", CONDUCTORS, ids=["Au", "mirror", "rough-Cu", "rough-pairs"])
def test_conductors_match_mitsuba(spec):
    """A conductor's sampled weight at 4 wavelengths: measured IORs (the wheel's .spd files, as
    irregular spectra) or given ones, against Mitsuba's BSDF::sample."""
    check_sampled_weight(spec, 0.3)


def check_sampled_weight(spec, sample1, rtol=2e-6):
    """spec's BSDF::sample weight at 32 × 4 wavelengths, pbr's against Mitsuba's scalar_spectral."""
    wl = wavelengths(32)
    wi = (0.3, 0.2, float(np.sqrt(1 - 0.13)))
    with variant("scalar_spectral") as mi:
        bsdf = mi.load_dict(spec)
        si = mi.SurfaceInteraction3f()
        si.wi = mi.Vector3f(*wi)
        si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
        theirs = []
        for w in wl:
            si.wavelengths = mi.Spectrum(*map(float, w))
            theirs.append(list(bsdf.sample(mi.BSDFContext(), si, sample1, mi.Point2f(0.4, 0.6))[1]))
    theirs = np.array(theirs, np.float32)
    from pbr.bsdfs.base import BSDFContext
    si = types.SimpleNamespace(wi=jt.Array3f(*wi), wavelengths=array4(wl), uv=jt.Array2f(0, 0))
    _, weight = pbr.load_dict(spec, mode="spectral").sample(BSDFContext(), si, jt.Float(sample1),
                                                            jt.Array2f(0.4, 0.6))
    np.testing.assert_allclose(np.broadcast_to(lanes(weight), wl.shape), theirs, rtol=rtol, atol=5e-7)


DIELECTRICS = [{"type": "dielectric", "specular_reflectance": {"type": "rgb", "value": [0.9, 0.5, 0.2]}},
               {"type": "thindielectric", "int_ior": 1.7,
                "specular_transmittance": {"type": "rgb", "value": [0.3, 0.8, 0.6]}},
               {"type": "roughdielectric", "alpha": 0.25, "specular_reflectance": 0.7,
                "specular_transmittance": {"type": "rgb", "value": [0.2, 0.4, 0.9]}},
               {"type": "plastic", "diffuse_reflectance": {"type": "rgb", "value": [0.7, 0.3, 0.1]}},
               {"type": "plastic", "nonlinear": True, "diffuse_reflectance": {"type": "rgb", "value": [0.2, 0.6, 0.4]},
                "specular_reflectance": {"type": "rgb", "value": [0.9, 0.8, 0.5]}},
               {"type": "roughplastic", "alpha": 0.2, "diffuse_reflectance": {"type": "rgb", "value": [0.1, 0.3, 0.8]}}]


@pytest.mark.parametrize("spec", DIELECTRICS, ids=["dielectric", "thindielectric", "roughdielectric", "plastic",
                                                   "plastic-nonlinear", "roughplastic"])
@pytest.mark.parametrize("sample1", [0.02, 0.9], ids=["reflect", "transmit"])
def test_dielectrics_and_plastics_match_mitsuba(spec, sample1):
    """A dielectric's or plastic's sampled weight at 4 wavelengths (its IOR is one number, its
    colours upsampled; the plastics' lobe choice weighs the colours' srgb_model_mean) against
    Mitsuba's BSDF::sample."""
    check_sampled_weight(spec, sample1)


DELTA_LIGHTS = [{"type": "point", "position": [0.5, 1.0, -0.5], "intensity": {"type": "rgb", "value": [5.0, 3.0, 1.0]}},
                {"type": "point", "position": [0.5, 1.0, -0.5], "intensity": 7.0},
                {"type": "spot", "cutoff_angle": 40.0, "intensity": {"type": "rgb", "value": [2.0, 6.0, 3.0]},
                 "to_world": "lookat"},
                {"type": "directional", "direction": [0.2, -1.0, 0.3], "irradiance": {"type": "rgb", "value": [3.0, 2.0, 0.5]}}]


def _delta_light(mi_or_pbr, spec):
    if spec.get("to_world") == "lookat":            # a spot at (0.5, 1, -0.5) aimed past the point
        transform = (mi_or_pbr.ScalarTransform4f().look_at([0.5, 1.0, -0.5], [0.0, -0.3, 0.2], [0, 1, 0])
                     if mi_or_pbr is not pbr else
                     Transform.lookat([0.5, 1.0, -0.5], [0.0, -0.3, 0.2], [0, 1, 0]))
        spec = {**spec, "to_world": transform}
    return spec


@pytest.mark.parametrize("spec", DELTA_LIGHTS, ids=["point-rgb", "point-float", "spot", "directional"])
def test_delta_lights_match_mitsuba(spec):
    """A point's, spot's or directional light's sampled weight at 4 wavelengths: its intensity or
    irradiance is D65 times the upsampled colour (an emitter's colour), as Mitsuba's."""
    wl = wavelengths(32)
    with variant("scalar_spectral") as mi:
        emitter = mi.load_dict(_delta_light(mi, spec))
        it = mi.Interaction3f()
        it.p = mi.Point3f(0.1, -0.2, 0.3)
        theirs = []
        for w in wl:
            it.wavelengths = mi.Spectrum(*map(float, w))
            theirs.append(list(emitter.sample_direction(it, mi.Point2f(0.5, 0.5))[1]))
    theirs = np.array(theirs, np.float32)
    emitter = pbr.load_dict(_delta_light(pbr, spec), mode="spectral")
    emitter.index = 0
    it = types.SimpleNamespace(p=jt.Array3f(0.1, -0.2, 0.3), wavelengths=array4(wl))
    _, weight = emitter.sample_direction(it, jt.Array2f(0.5, 0.5))
    assert theirs.max() > 0
    np.testing.assert_allclose(np.broadcast_to(lanes(weight), wl.shape), theirs, rtol=2e-6, atol=ATOL * theirs.max())
