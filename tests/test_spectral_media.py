"""pbr's spectral and mono modes for participating media and environment maps: homogeneous and
heterogeneous media, constant and grid volumes, phase functions and the envmap, value by value
against Mitsuba 3.9.1's scalar_spectral (and llvm_ad_mono) at random wavelengths; what the
modes refuse; and the power of the image tests on the media scenes. The scenes themselves
(medium_spectral, medium_spectral_mis, medium_dielectric, medium_envmap, emitter_envmap in
tests/data/modes, references of Mitsuba's llvm_ad_spectral / llvm_ad_mono at 16384 spp) are
judged by tests/test_spectral_mode.py's test_reference_scene_matches_mitsuba_in_its_mode."""
import types
import warnings
from pathlib import Path

import pbr  # noqa: I001  (first: it picks Dr.Jit's LLVM library)
import drjit as dr
import numpy as np
import pytest

from pbr import jit as jt
from pbr.errors import SceneError
from pbr.io.vol import write_vol
from pbr.media.interaction import MediumInteraction
from pbr.phase.base import PhaseFunctionContext
from spectral_mitsuba import array4, lanes
from test_spectral_mode import _scaled, check_mono, check_spectral, variant, wavelengths

import mitsuba  # noqa: E402, F401  (after pbr, which picks the LLVM library)

DATA = Path(__file__).parent / "data"
ENVMAP = Path(__file__).parent.parent / "reference_scenes" / "emitter_envmap" / "sky.exr"
#: float32 operations in another order than Mitsuba's, and srgb_model_eval's 2 ulps
RTOL, ATOL = 2e-6, 5e-7


def _mitsuba_coefficients(mi, spec, wl, points):
    """(σs, σt) of Mitsuba's medium ``spec`` at each row of wavelengths and point."""
    medium = mi.load_dict(spec)
    mei = mi.MediumInteraction3f()
    sigma_s, sigma_t = [], []
    for w, p in zip(wl, points):
        mei.wavelengths = mi.Spectrum(*map(float, w))
        mei.p = mi.Point3f(*map(float, p))
        s, _, t = medium.get_scattering_coefficients(mei)
        sigma_s.append(list(s))
        sigma_t.append(list(t))
    return np.array(sigma_s, np.float32), np.array(sigma_t, np.float32)


def _pbr_coefficients(medium, wl, points):
    mei = MediumInteraction.at(jt.vec3(points), jt.Array3f(0, 0, 1))
    mei.wavelengths = array4(wl)
    sigma_s, _, sigma_t = medium.get_scattering_coefficients(mei, True)
    return (np.broadcast_to(lanes(sigma_s), wl.shape), np.broadcast_to(lanes(sigma_t), wl.shape))


MEDIA = [{"type": "homogeneous", "sigma_t": {"type": "rgb", "value": [1.0, 0.5, 0.25]}, "scale": 2.0,
          "albedo": {"type": "rgb", "value": [0.8, 0.3, 0.6]}},
         {"type": "homogeneous", "sigma_t": 1.5, "albedo": {"type": "spectrum", "value": [(400, 0.2), (700, 0.9)]}},
         {"type": "homogeneous"},
         {"type": "heterogeneous", "sigma_t": {"type": "rgb", "value": [0.9, 0.4, 0.1]}, "scale": 3.0,
          "albedo": 0.7}]


@pytest.mark.parametrize("spec", MEDIA, ids=["rgb", "pairs", "default", "heterogeneous-const"])
def test_media_coefficients_match_mitsuba_spectral(spec):
    """σs and σt of a medium at 4 wavelengths: an rgb σt or albedo is an upsampled reflectance
    (Mitsuba's get_volume), a float uniform; the heterogeneous majorant is scale · max(), with
    max() the srgb spectrum's mean, as Mitsuba's."""
    wl = wavelengths(32)
    points = np.random.default_rng(4).uniform(0.1, 0.9, (32, 3)).astype(np.float32)
    with variant("scalar_spectral") as mi:
        theirs_s, theirs_t = _mitsuba_coefficients(mi, spec, wl, points)
        mei = mi.MediumInteraction3f()
        mei.wavelengths = mi.Spectrum(*map(float, wl[0]))
        majorant = list(mi.load_dict(spec).get_majorant(mei))
    medium = pbr.load_dict(spec, mode="spectral")
    ours_s, ours_t = _pbr_coefficients(medium, wl, points)
    np.testing.assert_allclose(ours_s, theirs_s, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(ours_t, theirs_t, rtol=RTOL, atol=ATOL)
    mei = MediumInteraction.at(jt.Array3f(0.5, 0.5, 0.5), jt.Array3f(0, 0, 1))
    mei.wavelengths = array4(wl[:1])
    ours = np.broadcast_to(lanes(medium.get_majorant(mei, True)), (1, 4))[0]
    np.testing.assert_allclose(ours, majorant, rtol=RTOL, atol=ATOL)


def test_media_coefficients_in_mono_mode_are_luminances():
    spec = MEDIA[0]
    with variant("llvm_ad_mono") as mi:
        medium = mi.load_dict(spec)
        s, _, t = medium.get_scattering_coefficients(dr.zeros(mi.MediumInteraction3f, 1))
        theirs = float(np.array(s[0])[0]), float(np.array(t[0])[0])
    medium = pbr.load_dict(spec, mode="mono")
    mei = MediumInteraction.at(jt.Array3f(0, 0, 0), jt.Array3f(0, 0, 1))
    s, _, t = medium.get_scattering_coefficients(mei, True)
    assert type(t) is jt.Array1f
    np.testing.assert_allclose([float(np.array(s.x)[0]), float(np.array(t.x)[0])], theirs, rtol=1e-6)


@pytest.fixture
def grid3(tmp_path):
    """A 5 × 4 × 3 grid of RGB values, some above 1 (upsampled with f = 2 max(c))."""
    data = np.random.default_rng(5).uniform(0.0, 1.6, (3, 4, 5, 3)).astype(np.float32)
    path = tmp_path / "rgb.vol"
    write_vol(path, data)
    return str(path)


@pytest.mark.parametrize("filter_type", ["trilinear", "nearest"])
def test_rgb_grid_volume_matches_mitsuba_spectral(grid3, filter_type):
    """A 3-channel gridvolume in spectral mode: the cells' spectra f · s(λ), weighted after
    evaluation (trilinear) or the nearest cell's; max() the largest f, as Mitsuba's."""
    spec = {"type": "gridvolume", "filename": grid3, "filter_type": filter_type}
    wl = wavelengths(48)
    points = np.random.default_rng(6).uniform(-0.1, 1.1, (48, 3)).astype(np.float32)
    with variant("scalar_spectral") as mi:
        volume = mi.load_dict(spec)
        it = mi.Interaction3f()
        theirs = []
        for w, p in zip(wl, points):
            it.wavelengths, it.p = mi.Spectrum(*map(float, w)), mi.Point3f(*map(float, p))
            theirs.append(list(volume.eval(it)))
        theirs, theirs_max = np.array(theirs, np.float32), volume.max()
    volume = pbr.load_dict(spec, mode="spectral")
    ours = lanes(volume.eval(types.SimpleNamespace(p=jt.vec3(points), wavelengths=array4(wl))))
    np.testing.assert_allclose(ours, theirs, rtol=RTOL, atol=ATOL * np.abs(theirs).max())
    np.testing.assert_allclose(volume.max(), theirs_max, rtol=1e-6)
    with pytest.raises(ValueError, match="converted into spectra"):
        volume.eval_1(types.SimpleNamespace(p=jt.vec3(points)))


def test_rgb_grid_volume_in_mono_mode_is_its_luminance(grid3):
    points = np.random.default_rng(7).uniform(0, 1, (16, 3)).astype(np.float32)
    spec = {"type": "gridvolume", "filename": grid3}
    with variant("llvm_ad_mono") as mi:
        volume = mi.load_dict(spec)
        it = dr.zeros(mi.Interaction3f, 16)
        it.p = mi.Point3f(*[mi.Float(points[:, k]) for k in range(3)])
        theirs = np.array(volume.eval(it)[0])
    ours = pbr.load_dict(spec, mode="mono").eval(types.SimpleNamespace(p=jt.vec3(points)))
    assert type(ours) is jt.Array1f
    np.testing.assert_allclose(np.array(ours.x), theirs, rtol=2e-6)


@pytest.mark.parametrize("spec", [{"type": "isotropic"}, {"type": "hg", "g": 0.3}, {"type": "rayleigh"}],
                         ids=["isotropic", "hg", "rayleigh"])
def test_phase_functions_are_grey_spectra_as_mitsubas(spec):
    """A phase function's value is the same at every wavelength (Mitsuba's eval_pdf in
    scalar_spectral), of the mode's Spectrum type."""
    wo = np.array([0.6, 0.0, 0.8], np.float32)
    with variant("scalar_spectral") as mi:
        mei = mi.MediumInteraction3f()
        mei.wi = mi.Vector3f(0, 0, 1)
        mei.sh_frame = mi.Frame3f(mei.wi)
        value, pdf = mi.load_dict(spec).eval_pdf(mi.PhaseFunctionContext(None), mei, mi.Vector3f(*map(float, wo)))
        theirs = list(value)
    phase = pbr.load_dict(spec, mode="spectral")
    mei = MediumInteraction.at(jt.Array3f(0, 0, 0), jt.Array3f(0, 0, 1))
    value, ours_pdf = phase.eval_pdf(PhaseFunctionContext(), mei, jt.Array3f(*map(float, wo)))
    assert type(value) is jt.Array4f
    np.testing.assert_allclose(np.broadcast_to(lanes(value), (1, 4))[0], theirs, rtol=1e-6)
    np.testing.assert_allclose(float(np.array(ours_pdf)[0]), pdf, rtol=1e-6)
    _, weight, _ = pbr.load_dict(spec, mode="mono").sample(PhaseFunctionContext(), mei, jt.Float(0.3),
                                                           jt.Array2f(0.4, 0.7))
    assert type(weight) is jt.Array1f


def _directions(n, seed):
    d = np.random.default_rng(seed).normal(size=(n, 3))
    return (d / np.linalg.norm(d, axis=1, keepdims=True)).astype(np.float32)


@pytest.mark.parametrize("scale", [1.0, 2.5])
def test_envmap_matches_mitsuba_spectral(scale):
    """The envmap's radiance (the four texels' spectra f · s(λ) weighted, times D65) along
    random directions, and sample_direction's weight L / pdf: texels drawn by f ·
    srgb_model_mean, against Mitsuba's scalar_spectral."""
    spec = {"type": "envmap", "filename": str(ENVMAP), "scale": scale}
    wl = wavelengths(32)
    wi = _directions(32, 8)
    samples = np.random.default_rng(9).random((32, 2)).astype(np.float32)
    with variant("scalar_spectral") as mi:
        emitter = mi.load_dict(spec)
        si, it = mi.SurfaceInteraction3f(), mi.Interaction3f()
        theirs, theirs_w, theirs_pdf = [], [], []
        for w, d, u in zip(wl, wi, samples):
            si.wi = mi.Vector3f(*map(float, d))
            si.wavelengths = it.wavelengths = mi.Spectrum(*map(float, w))
            theirs.append(list(emitter.eval(si)))
            ds, weight = emitter.sample_direction(it, mi.Point2f(*map(float, u)))
            theirs_w.append(list(weight))
            theirs_pdf.append(ds.pdf)
    theirs, theirs_w = np.array(theirs, np.float32), np.array(theirs_w, np.float32)
    emitter = pbr.load_dict(spec, mode="spectral")
    emitter.index = 0
    ours = lanes(emitter.eval(types.SimpleNamespace(wi=jt.vec3(wi), wavelengths=array4(wl))))
    np.testing.assert_allclose(ours, theirs, rtol=RTOL, atol=ATOL * theirs.max())
    it = types.SimpleNamespace(p=jt.Array3f(0, 0, 0), wavelengths=array4(wl))
    ds, weight = emitter.sample_direction(it, jt.vec2(samples))
    np.testing.assert_allclose(np.array(ds.pdf), theirs_pdf, rtol=2e-5)
    np.testing.assert_allclose(lanes(weight), theirs_w, rtol=2e-5, atol=ATOL * theirs_w.max())


def test_envmap_in_mono_mode_is_its_luminance():
    spec = {"type": "envmap", "filename": str(ENVMAP)}
    wi = _directions(24, 10)
    with variant("llvm_ad_mono") as mi:
        emitter = mi.load_dict(spec)
        si = dr.zeros(mi.SurfaceInteraction3f, 24)
        si.wi = mi.Vector3f(*[mi.Float(wi[:, k]) for k in range(3)])
        theirs = np.array(emitter.eval(si)[0])
    ours = pbr.load_dict(spec, mode="mono").eval(types.SimpleNamespace(wi=jt.vec3(wi)))
    assert type(ours) is jt.Array1f
    np.testing.assert_allclose(np.array(ours.x), theirs, rtol=2e-6, atol=1e-7)


REFUSED = [
    ({"type": "homogeneous", "sigma_t": {"type": "rgb", "value": [2.0, 0.5, 0.25]}}, "must lie in|range"),
    ({"type": "homogeneous", "sigma_a": 0.5, "sigma_s": 1.0}, "'sigma_a'/'sigma_s' are not supported in spectral mode"),
    ({"type": "envmap", "filename": str(ENVMAP), "nits": 100.0}, "'nits' is not yet supported in spectral mode"),
]


@pytest.mark.parametrize("spec,message", REFUSED, ids=["rgb-sigma_t-above-1", "sigma_a", "nits"])
def test_refusals(spec, message):
    """An rgb σt above 1 (Mitsuba's srgb refuses it: get_volume takes a bounded reflectance),
    pbr's sigma_a/sigma_s and nits, which Mitsuba has not."""
    with pytest.raises(SceneError, match=message):
        pbr.load_dict(spec, mode="spectral")
    if spec.get("sigma_t"):
        with variant("scalar_spectral") as mi, pytest.raises(RuntimeError, match="Invalid RGB reflectance"):
            mi.load_dict(spec)


def test_raw_rgb_grid_refuses_a_spectrum(grid3):
    volume = pbr.load_dict({"type": "gridvolume", "filename": grid3, "raw": True}, mode="spectral")
    with pytest.raises(ValueError, match="raw=true"):
        volume.eval(types.SimpleNamespace(p=jt.Array3f(0.5, 0.5, 0.5), wavelengths=array4(wavelengths(1))))


def _load(folder, mode):
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", ".*mono mode: the film writes luminance")
        return pbr.load_file(DATA / "modes" / folder / "scene.xml", mode=mode)


def test_media_tests_see_a_three_percent_brighter_medium():
    """The power of the image tests on a medium: its albedo 3 % higher (0.8 -> 0.824) fails
    both modes' checks of medium_spectral."""
    for mode, check in (("spectral", check_spectral), ("mono", check_mono)):
        scene = _load(f"medium_spectral-{mode}", mode)
        brighter = pbr.load_dict({"type": "homogeneous", "albedo": {"type": "rgb", "value": [0.824] * 3}}, mode=mode)
        scene.media.media[0].albedo = brighter.albedo
        assert not check(scene, spp=64, reference=f"modes/medium_spectral-{mode}").passed, mode


# -- specfilm -------------------------------------------------------------------------------

BANDS = {"b_red": {"type": "spectrum", "value": [(500, 0.2), (600, 1.0), (700, 0.1)]},
         "a_blue": {"type": "spectrum", "value": [(400, 1.0), (480, 0.5), (520, 0.0)]}}
SPECFILM = {"type": "specfilm", "width": 8, "height": 8, "rfilter": {"type": "box"}, **BANDS}


class _Radiance:
    """An integrator stand-in returning fixed radiance values (specfilm's sample_values)."""
    def __init__(self, values):
        self.values = values

    def sample(self, scene, rng, ray, active):
        return array4(self.values), None


def test_specfilm_wavelengths_and_bands_match_mitsuba():
    """The camera's wavelengths drawn from the bands' sum W (Sensor::sample_wavelengths with
    the film's response), their weight ∫W, and a sample's band values (1/4) Σ w_j L / W
    (SpecFilm::prepare_sample), against Mitsuba's scalar_spectral."""
    u = np.random.default_rng(11).random(24).astype(np.float32)
    values = np.random.default_rng(12).uniform(0, 2, (24, 4)).astype(np.float32)
    with variant("scalar_spectral") as mi:
        film = mi.load_dict(SPECFILM)
        film.prepare([])
        sensor = mi.load_dict({"type": "perspective", "film": film})
        drawn = [sensor.sample_wavelengths(mi.SurfaceInteraction3f(), float(x)) for x in u]
        theirs_wl = np.array([list(w) for w, _ in drawn], np.float32)
        theirs_weight = np.array([list(w) for _, w in drawn], np.float32)
        theirs = np.array([film.prepare_sample(mi.Spectrum(*map(float, v)), mi.Spectrum(*map(float, w)), 3)[:2]
                           for v, w in zip(values, theirs_wl)], np.float32)
    film = pbr.load_dict(SPECFILM, mode="spectral")
    wl, weight = film.sample_wavelengths(None, jt.Float(u))
    np.testing.assert_allclose(lanes(wl), theirs_wl, rtol=2e-7)          # float32 ulps of the CDF's inverse
    np.testing.assert_allclose(np.broadcast_to(lanes(weight), theirs_weight.shape), theirs_weight, rtol=1e-6)
    bands = film.sample_values(_Radiance(values), None, None, types.SimpleNamespace(wavelengths=array4(theirs_wl)), 1.0)
    np.testing.assert_allclose(np.stack([np.array(b) for b in bands], axis=1), theirs, rtol=1e-6, atol=1e-7)
    assert film.band_names == ("b_red", "a_blue")


def test_specfilm_of_a_constant_environment_is_the_band_integral():
    """An 8x8 view of a constant environment: each band's pixel mean is ∫ w_j(λ) L(λ) dλ of
    its radiance spectrum (a fine trapezoid rule), within 3 standard errors."""
    scene = {"type": "scene", "integrator": {"type": "path"},
             "sensor": {"type": "perspective", "film": SPECFILM},
             "emitter": {"type": "constant", "radiance": {"type": "rgb", "value": [0.5, 0.8, 0.3]}}}
    image = pbr.render(pbr.load_dict(scene, mode="spectral"), spp=64, seed=1)
    assert image.channels == ("b_red", "a_blue")
    pixels = np.asarray(image, np.float64).reshape(-1, 2)
    emitter = pbr.load_dict(scene["emitter"], mode="spectral")
    grid = np.linspace(360, 830, 47001).astype(np.float32)
    radiance = lanes(emitter.eval(types.SimpleNamespace(wavelengths=array4(np.repeat(grid[:, None], 4, 1)))))[:, 0]
    for k, (name, band) in enumerate(BANDS.items()):
        x, y = zip(*band["value"])
        expected = np.trapezoid(np.interp(grid, x, y, left=0, right=0) * radiance, grid)
        se = pixels[:, k].std(ddof=1) / np.sqrt(len(pixels))
        assert abs(pixels[:, k].mean() - expected) < 3 * se, (name, pixels[:, k].mean(), expected, se)


def _specfilm_z(scene, seeds=32, spp=32, block=4):
    """Per-band z-scores of pbr's specfilm render against tests/data/specfilm_cbox: each
    block × block block of pixels and the whole image, the variances of pbr's mean from
    ``seeds`` independent renders, the reference's from its passes."""
    from pbr.image import read_exr

    def bands(name):                  # an EXR's channels come back sorted: the film's order
        image = read_exr(DATA / "specfilm_cbox" / name)
        order = [image.channels.index(c) for c in scene.sensors[0].film.band_names]
        return np.asarray(image.array, np.float64)[..., order]
    ref, ref_var = bands("reference.exr"), bands("reference_var.exr")
    renders = np.stack([np.asarray(pbr.render(scene, spp=spp, seed=s), np.float64) for s in range(seeds)])
    mean, var = renders.mean(axis=0), renders.var(axis=0, ddof=1) / seeds
    h, w, c = mean.shape

    def blocks(a):
        return a.reshape(h // block, block, w // block, block, c).sum(axis=(1, 3))
    z_blocks = (blocks(mean) - blocks(ref)) / np.sqrt(blocks(var) + blocks(ref_var))
    z_image = (mean.sum(axis=(0, 1)) - ref.sum(axis=(0, 1))) / np.sqrt(var.sum(axis=(0, 1)) + ref_var.sum(axis=(0, 1)))
    return z_blocks, z_image


def test_specfilm_cbox_matches_mitsuba():
    """The Cornell box through three bands (tests/data/specfilm_cbox, Mitsuba's
    llvm_ad_spectral at 16384 spp): 36 blocks of 4x4 pixels per band within 4 standard
    errors, each band's image sum within 3.5; the light 3 % brighter fails."""
    scene = pbr.load_file(DATA / "specfilm_cbox" / "scene.xml", mode="spectral")
    z_blocks, z_image = _specfilm_z(scene)
    assert np.abs(z_blocks).max() < 4, z_blocks
    assert np.abs(z_image).max() < 3.5, z_image
    light = scene.emitters[0]
    light.radiance = _scaled(light.radiance, 1.03)
    _, z_image = _specfilm_z(scene)
    assert np.abs(z_image).min() > 3.5, z_image


def test_specfilm_refusals():
    with pytest.raises(SceneError, match="specfilm can only be used in spectral mode"):
        pbr.load_dict(SPECFILM)
    with pytest.raises(SceneError, match="specfilm can only be used in spectral mode"):
        pbr.load_dict(SPECFILM, mode="mono")
    with pytest.raises(SceneError, match="at least one sensor response function"):
        pbr.load_dict({"type": "specfilm"}, mode="spectral")


# -- directionalarea and projector ------------------------------------------------------------

@pytest.mark.parametrize("irradiance", [{"type": "rgb", "value": [1.0, 0.8, 0.6]}, 2.0, "bitmap"],
                         ids=["rgb", "float", "bitmap"])
def test_projector_matches_mitsuba_spectral(tmp_path, irradiance):
    """The projector's sampled weight π s E(uv) / (z² cos θ) at 4 wavelengths: an rgb or float
    irradiance is an emitter's colour (D65 times the upsampled colour), a bitmap's texels are
    upsampled, against Mitsuba's scalar_spectral."""
    if irradiance == "bitmap":
        from pbr.image import Image, write_exr
        path = tmp_path / "slide.exr"
        write_exr(path, Image(np.random.default_rng(13).random((3, 4, 3)).astype(np.float32), ("R", "G", "B")))
        irradiance = {"type": "bitmap", "filename": str(path)}
    spec = {"type": "projector", "fov": 30.0, "scale": 1.5, "irradiance": irradiance}
    rng = np.random.default_rng(14)
    points = np.column_stack([rng.uniform(-0.4, 0.4, 24), rng.uniform(-0.4, 0.4, 24), rng.uniform(1, 3, 24)])
    wl = wavelengths(24)
    with variant("scalar_spectral") as mi:
        emitter = mi.load_dict(spec)
        it = mi.Interaction3f()
        theirs = []
        for p, w in zip(points.astype(np.float32), wl):
            it.p, it.wavelengths = mi.Point3f(*map(float, p)), mi.Spectrum(*map(float, w))
            theirs.append(list(emitter.sample_direction(it, mi.Point2f(0.5, 0.5))[1]))
    theirs = np.array(theirs, np.float32)
    emitter = pbr.load_dict(spec, mode="spectral")
    emitter.index = 0
    _, weight = emitter.sample_direction(types.SimpleNamespace(p=jt.vec3(points.astype(np.float32)),
                                                               wavelengths=array4(wl)), jt.Array2f(0.5, 0.5))
    assert theirs.max() > 0
    np.testing.assert_allclose(np.broadcast_to(lanes(weight), wl.shape), theirs, rtol=2e-6, atol=ATOL * theirs.max())


def test_directionalarea_and_projector_in_mono_and_spectral_mode():
    """The directionalarea light is never seen by rays (eval 0) in any mode; both lights
    refuse amounts outside RGB."""
    shape = {"type": "rectangle", "emitter": {"type": "directionalarea", "radiance": {"type": "rgb", "value": [1, 2, 3]}}}
    for mode, spectrum in (("spectral", jt.Array4f), ("mono", jt.Array1f)):
        emitter = pbr.load_dict(shape, mode=mode).emitter
        si = types.SimpleNamespace(t=jt.Float(1.0, 2.0), wavelengths=array4(wavelengths(2)))
        value = emitter.eval(si)
        assert type(value) is spectrum and np.all(np.array(value[0]) == 0)
    with pytest.raises(SceneError, match="'lumens' is not yet supported in spectral mode"):
        pbr.load_dict({"type": "projector", "lumens": 10.0}, mode="spectral")
    with pytest.raises(SceneError, match="'power' is not yet supported in mono mode"):
        pbr.load_dict({"type": "rectangle", "emitter": {"type": "directionalarea", "power": 3.0}}, mode="mono")


# -- χ² tests of the modes' own sampling densities --------------------------------------------

def test_spectral_envmap_sampling_chi2():
    """The spectral envmap draws directions by f · srgb_model_mean of each texel (not its
    luminance): sample_direction against pdf_direction, Pearson's χ² (pbr.chi2)."""
    from pbr.chi2 import ChiSquareTest, SphericalDomain
    from pbr.interaction import DirectionSample
    emitter = pbr.load_dict({"type": "envmap", "filename": str(ENVMAP)}, mode="spectral")
    emitter.index = 0

    def sample(u):
        n = dr.width(u)
        it = types.SimpleNamespace(p=dr.zeros(jt.Array3f, n), wavelengths=dr.full(jt.Array4f, 550.0, n))
        return emitter.sample_direction(it, u)[0].d

    def pdf(v):
        n = dr.width(v)
        ds = DirectionSample(dr.zeros(jt.Array3f, n), dr.zeros(jt.Array3f, n), v, dr.ones(jt.Float, n),
                             dr.zeros(jt.Float, n), dr.zeros(jt.Bool, n), dr.zeros(jt.UInt32, n))
        return emitter.pdf_direction(None, ds)

    test = ChiSquareTest(SphericalDomain(), sample, pdf, sample_count=300_000, res=48)
    assert test.run(), "\n".join(test.messages)


def test_specfilm_wavelength_sampling_chi2():
    """specfilm's first wavelength λ₀(u) against the normalised sum of its responses W(λ)/∫W,
    on [λmin, λmax] × [0, 1] (the second coordinate uniform), Pearson's χ²."""
    from pbr.chi2 import ChiSquareTest, PlanarDomain
    film = pbr.load_dict(SPECFILM, mode="spectral")
    lo, hi = film.srf.range

    def sample(u):
        return jt.Array2f(film.sample_wavelengths(None, u.x)[0][0], u.y)

    def pdf(p):
        return film.srf.eval_pdf_normalized(p.x)

    test = ChiSquareTest(PlanarDomain(((lo, 0.0), (hi, 1.0))), sample, pdf, sample_count=200_000, res=1)
    assert test.run(), "\n".join(test.messages)         # one row of 1 nm columns


def test_spectral_envmap_data_is_its_cells():
    """pbr.traverse's envmap 'data' in spectral mode is the (H, W + 2, 4) tensor of cells
    (coefficients, f), as Mitsuba's: doubling every f doubles the radiance."""
    scene = pbr.load_dict({"type": "scene", "emitter": {"type": "envmap", "filename": str(ENVMAP), "id": "sky"}},
                          mode="spectral")
    emitter = scene.emitters[0]
    wl, wi = wavelengths(8), _directions(8, 15)
    si = types.SimpleNamespace(wi=jt.vec3(wi), wavelengths=array4(wl))
    before = lanes(emitter.eval(si))
    params = pbr.traverse(scene)
    key = next(k for k in params.keys() if k.endswith("data"))
    cells = np.array(params[key])
    assert cells.shape[2] == 4 and cells.shape[1] == emitter.width + 2
    cells[..., 3] *= 2
    params[key] = cells
    params.update()
    np.testing.assert_allclose(lanes(emitter.eval(si)), 2 * before, rtol=1e-6)


def test_projector_in_mono_mode_is_the_luminance():
    """Mono mode: the projector's sampled weight is the luminance of its rgb irradiance's
    (Mitsuba's llvm_ad_mono)."""
    spec = {"type": "projector", "fov": 30.0, "scale": 1.5, "irradiance": {"type": "rgb", "value": [1.0, 0.8, 0.6]}}
    points = np.array([[0.1, -0.2, 2.0], [-0.3, 0.1, 1.5], [0.0, 0.0, 3.0]], np.float32)
    with variant("llvm_ad_mono") as mi:
        it = dr.zeros(mi.Interaction3f, 3)
        it.p = mi.Point3f(*[mi.Float(points[:, k]) for k in range(3)])
        theirs = np.array(mi.load_dict(spec).sample_direction(it, mi.Point2f(0.5, 0.5))[1][0])
    emitter = pbr.load_dict(spec, mode="mono")
    emitter.index = 0
    _, weight = emitter.sample_direction(types.SimpleNamespace(p=jt.vec3(points)), jt.Array2f(0.5, 0.5))
    assert type(weight) is jt.Array1f
    np.testing.assert_allclose(np.array(weight.x), theirs, rtol=2e-6)
