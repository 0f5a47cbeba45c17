"""Lights in physical units (pbr.emitters.units): the photometric and blackbody functions
against colour-science, and the emitted power of each light, integrated numerically,
against the watts or lumens its parameters ask for.

Power estimates are Monte Carlo integrals over the sphere of directions (point, spot,
projector, envmap) or over the area and the sphere (area lights): they must lie within
3 standard errors of the specified amount (plus 1e-5 relative for float32 evaluation,
which is all that remains where the integrand is constant). pbr.measure.radiant_power's
closed forms must give the same amounts.
"""
import math

import colour
import drjit as dr
import numpy as np
import pytest

import pbr
from emitter_queries import miss
from pbr import jit as jt
from pbr.emitters import units
from pbr.errors import SceneError
from pbr.frame import Frame
from pbr.image import write_exr
from pbr.interaction import Interaction, SurfaceInteraction
from pbr.measure import radiant_power
from pbr.core.spectrum import XYZ_TO_SRGB
from pbr.textures.base import Texture

SPECTRUM_RANGE = colour.SpectralShape(360, 830, 1)
N_DIRECTIONS = 400_000
FLOAT32_REL = 1e-5


# ------------------------------------------------------------- colour-science

def test_monochromatic_555nm_has_efficacy_683():
    w = np.arange(550.0, 561.0)
    s = (w == 555.0).astype(float)
    ours = units.luminous_efficacy(w, s)
    theirs = colour.luminous_efficacy(colour.SpectralDistribution(dict(zip(w, s))))
    assert ours == pytest.approx(683.0, rel=1e-12) and theirs == pytest.approx(683.0, rel=1e-12)


def test_photopic_efficiency_is_cie_ybar():
    """V(λ) (CIE 1924) is the CIE 1931 ȳ: this is why K_m·Y(RGB) is the photometric value."""
    w = np.arange(360.0, 831.0)
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    assert np.abs(units.photopic_efficiency(w) - cmfs[w][:, 1]).max() < 1e-9
    assert units.photopic_efficiency([555.0])[0] == 1.0
    assert units.photopic_efficiency([300.0, 900.0]).tolist() == [0.0, 0.0]


@pytest.mark.parametrize("t", [1500.0, 2700.0, 4000.0, 6504.0, 12000.0])
def test_blackbody_efficacy_matches_colour_science(t):
    expected = colour.luminous_efficacy(colour.sd_blackbody(t, SPECTRUM_RANGE))
    assert units.blackbody_efficacy(t) == pytest.approx(expected, rel=1e-9)


def test_blackbody_is_planck():
    h, c, k = 6.62607015e-34, 2.99792458e8, 1.380649e-23
    w = np.array([380.0, 555.0, 780.0])
    lam = w * 1e-9
    planck = 2 * h * c ** 2 / lam ** 5 / np.expm1(h * c / (lam * k * 3000.0)) * 1e-9   # W/(m² sr nm)
    # colour-science's c2 = 0.014388 m·K (exact: 0.0143877688): 1.6e-5 relative, in an
    # exponent hc/λkT of 12.6 at 380 nm and 3000 K: 2e-4
    np.testing.assert_allclose(units.blackbody(w, 3000.0), planck, rtol=3e-4)


@pytest.mark.parametrize("t", [2000.0, 3000.0, 6504.0, 10000.0])
def test_blackbody_colour_has_unit_luminance_and_planckian_chromaticity(t):
    rgb, clamped = units.blackbody_colour(t)
    assert units.luminance(rgb) == pytest.approx(1.0, rel=1e-12)
    # on the range of colour-science's CMF table, 360–780 nm (beyond, x̄ȳz̄ < 1e-4)
    xyz = colour.sd_to_XYZ(colour.sd_blackbody(t, colour.SpectralShape(360, 780, 1)), method="Integration")
    xy = xyz[:2] / xyz.sum()
    ours_xyz = np.linalg.solve(XYZ_TO_SRGB, rgb)
    assert not clamped and np.abs(ours_xyz[:2] / ours_xyz.sum() - xy).max() < 2e-3


def test_blackbody_colours_warm_to_cool():
    ratios = [units.blackbody_colour(t)[0] for t in (2000.0, 3000.0, 6504.0, 10000.0)]
    red_over_blue = [c[0] / max(c[2], 1e-12) for c in ratios]
    assert red_over_blue == sorted(red_over_blue, reverse=True)
    assert units.blackbody_colour(6504.0)[0] == pytest.approx([1.0, 1.0, 1.0], abs=0.06)


def test_rgb_efficacy_is_that_of_d65():
    """RGB colours get D65's efficacy (360–830 nm): colour-science's CIE daylight model at
    D65's correlated colour temperature."""
    xy = colour.temperature.CCT_to_xy_CIE_D(6500.0 * 1.4388 / 1.4380)
    d65 = colour.sd_CIE_illuminant_D_series(xy).copy().align(SPECTRUM_RANGE)
    assert units.rgb_efficacy() == pytest.approx(colour.luminous_efficacy(d65), rel=1e-5)


def test_photometric_is_km_times_luminance():
    assert units.photometric([1.0, 1.0, 1.0]) == pytest.approx(683.0 * (0.212671 + 0.715160 + 0.072169))
    assert units.photometric([0.0, 1.0, 0.0]) == pytest.approx(683.0 * 0.715160)


def test_spot_solid_angle_limits():
    assert units.spot_solid_angle(30.0, 30.0) == pytest.approx(2 * math.pi * (1 - math.cos(math.radians(30))))
    # a vanishing ramp approaches the hard cone
    assert units.spot_solid_angle(30.0, 30.0 - 1e-6) == pytest.approx(units.spot_solid_angle(30.0, 30.0), rel=1e-6)
    assert units.spot_solid_angle(180.0, 180.0) == pytest.approx(4 * math.pi)


# ----------------------------------------------------------- power, measured

def lumens_of(flux_samples):
    """Luminous flux K_m·Y of per-sample RGB flux estimates (n, 3): (mean, standard error)."""
    y = units.K_M * (flux_samples @ np.array(units.LUMINANCE_WEIGHTS))
    return y.mean(), y.std(ddof=1) / math.sqrt(len(y))


def assert_within_3_se(estimate, se, expected):
    assert abs(estimate - expected) <= 3 * se + FLOAT32_REL * expected, \
        f"estimate {estimate} ± {se} (1 se), expected {expected}"


def uniform_sphere(n, seed):
    d = np.random.default_rng(seed).normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def intensity_flux_samples(light, position, n=N_DIRECTIONS, seed=0, radius=10.0):
    """4π I(ω) for ω uniform on the sphere: I(ω) = weight · dist² seen from position + R ω."""
    omega = uniform_sphere(n, seed)
    p = (np.asarray(position) + radius * omega).astype(np.float32)
    it = Interaction(jt.Array3f(*p.T), dr.zeros(jt.Array3f, n))
    ds, w = light.sample_direction(it, dr.zeros(jt.Array2f, n))
    return 4 * math.pi * np.array(w).T * np.array(ds.dist)[:, None] ** 2


def load_light(params):
    light = pbr.load_dict(params)
    light.index = 0
    return light


LOOKAT = pbr.core.Transform.lookat([0.3, 2.0, 0.5], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0])
POWER_CASES = {
    "point_watts_rgb": ({"type": "point", "position": [1, 2, 3], "power": 60.0,
                         "intensity": {"type": "rgb", "value": [1.0, 0.6, 0.3]}}, "W", None),
    "point_watts_2700K": ({"type": "point", "power": 60.0, "temperature": 2700.0}, "W", 2700.0),
    "point_lumens": ({"type": "point", "lumens": 800.0}, "lm", None),
    "spot_watts": ({"type": "spot", "to_world": LOOKAT, "cutoff_angle": 30.0, "beam_width": 20.0,
                    "power": 20.0}, "W", None),
    "spot_lumens_default_beam": ({"type": "spot", "to_world": LOOKAT, "cutoff_angle": 50.0,
                                  "lumens": 500.0, "temperature": 4000.0}, "lm", 4000.0),
    "spot_watts_hard_edge": ({"type": "spot", "to_world": LOOKAT, "cutoff_angle": 25.0,
                              "beam_width": 25.0, "power": 10.0, "temperature": 5000.0}, "W", 5000.0),
    "projector_watts": ({"type": "projector", "to_world": LOOKAT, "fov": 40.0, "scale": 2.0,
                         "power": 5.0}, "W", None),
    "projector_lumens": ({"type": "projector", "to_world": LOOKAT, "focal_length": "35mm",
                          "lumens": 300.0, "irradiance": {"type": "rgb", "value": [0.2, 0.5, 1.0]}},
                         "lm", None),
}


@pytest.mark.parametrize("name", POWER_CASES)
def test_power_of_delta_lights_integrated_over_the_sphere(name):
    params, unit, temperature = POWER_CASES[name]
    light = load_light(params)
    amount = params["power" if unit == "W" else "lumens"]
    efficacy = units.blackbody_efficacy(temperature) if temperature else units.rgb_efficacy()
    expected_lumens = amount * efficacy if unit == "W" else amount
    estimate, se = lumens_of(intensity_flux_samples(light, light.position))
    assert_within_3_se(estimate, se, expected_lumens)


def test_power_test_can_fail():
    """A spot whose power ignored the ramp (a hard cone of the cutoff angle) is detected."""
    light = load_light(POWER_CASES["spot_watts"][0])
    estimate, se = lumens_of(intensity_flux_samples(light, light.position))
    hard = units.spot_solid_angle(30.0, 30.0) / units.spot_solid_angle(30.0, 20.0)
    assert abs(estimate * hard - 20.0 * units.rgb_efficacy()) > 3 * se


def test_watts_and_lumens_agree():
    a = load_light({"type": "point", "power": 10.0, "temperature": 3000.0})
    b = load_light({"type": "point", "lumens": 10.0 * units.blackbody_efficacy(3000.0), "temperature": 3000.0})
    np.testing.assert_allclose(a.intensity, b.intensity, rtol=1e-12)


def test_area_light_power_integrated_over_area_and_directions():
    """A one-sided Lambertian rectangle of area A given 'power': Φ = ∫_A ∫_S² L |cos θ| dω dA
    (L = 0 behind it), integrated over uniform points and directions of the whole sphere."""
    to_world = pbr.core.Transform.scale([0.5, 1.5, 1.0])
    scene = pbr.load_dict({"type": "scene", "light": {
        "type": "rectangle", "to_world": to_world,
        "emitter": {"type": "area", "power": 40.0, "temperature": 3500.0}}})
    shape, emitter = scene.shapes[0], scene.emitters[0]
    assert shape.surface_area() == pytest.approx(4.0 * 0.5 * 1.5)
    n = N_DIRECTIONS
    rng = np.random.default_rng(4)
    ps = shape.sample_position(jt.Array2f(*rng.random((n, 2)).astype(np.float32).T))
    wi = uniform_sphere(n, 5).astype(np.float32)            # local: z along the normal
    z3 = dr.zeros(jt.Array3f, n)
    si = SurfaceInteraction(dr.zeros(jt.Float, n), ps.p, ps.n, Frame.from_normal(ps.n), ps.uv, z3,
                            jt.Array3f(*wi.T), dr.zeros(jt.UInt32, n), dr.zeros(jt.UInt32, n))
    L = np.array(emitter.eval(si)).T
    assert np.all(L[wi[:, 2] < 0] == 0), "one-sided: nothing leaves the back"
    flux = L * np.abs(wi[:, 2:3]) * (4 * math.pi) / np.array(ps.pdf)[:, None]
    estimate, se = lumens_of(flux)
    assert_within_3_se(estimate, se, 40.0 * units.blackbody_efficacy(3500.0))
    assert radiant_power(emitter).photometric == pytest.approx(40.0 * units.blackbody_efficacy(3500.0))


def area_light(**emitter):
    return pbr.load_dict({"type": "scene", "light": {
        "type": "disk", "emitter": {"type": "area", **emitter}}}).emitters[0]


@pytest.mark.parametrize("params, expected_nits", [
    ({"nits": 250.0}, 250.0),
    ({"nits": 250.0, "radiance": {"type": "rgb", "value": [2.0, 1.0, 0.5]}}, 250.0),
])
def test_nits_set_the_luminance_of_radiance(params, expected_nits):
    rgb = area_light(**params).radiance.value
    assert units.photometric(rgb) == pytest.approx(expected_nits, rel=1e-12)
    if "radiance" in params:           # the colour is kept
        np.testing.assert_allclose(rgb / rgb[0], [1.0, 0.5, 0.25], rtol=1e-12)


def test_area_light_lumens_and_its_default_radiance():
    light = area_light(lumens=1000.0)                 # a unit disk: A = π
    assert units.photometric(light.radiance.value) * math.pi * math.pi == pytest.approx(1000.0)
    np.testing.assert_array_equal(area_light().radiance.value, [1.0, 1.0, 1.0])   # Mitsuba's default


def test_constant_environment_rejects_power_but_takes_nits():
    for amount in ("power", "lumens"):
        with pytest.raises(SceneError, match=f"'{amount}' cannot be given: a uniform environment"):
            pbr.load_dict({"type": "scene", "env": {"type": "constant", amount: 1.0}})
    env = pbr.load_dict({"type": "scene", "env": {"type": "constant", "nits": 40.0,
                                                  "temperature": 6000.0}}).emitters[0]
    assert units.photometric(env.radiance.value) == pytest.approx(40.0, rel=1e-12)
    np.testing.assert_allclose(env.radiance.value / units.luminance(env.radiance.value),
                               units.blackbody_colour(6000.0)[0], rtol=1e-12)


@pytest.mark.parametrize("name", POWER_CASES)
def test_radiant_power_is_the_specified_amount(name):
    """pbr.measure.radiant_power (closed forms) gives back the watts or lumens asked for."""
    params, unit, temperature = POWER_CASES[name]
    efficacy = units.blackbody_efficacy(temperature) if temperature else units.rgb_efficacy()
    amount = params["power" if unit == "W" else "lumens"]
    expected = amount * efficacy if unit == "W" else amount
    assert radiant_power(load_light(params)).photometric == pytest.approx(expected, rel=1e-9)


def test_directionalarea_power_is_irradiance_times_area():
    scene = pbr.load_dict({"type": "scene", "light": {
        "type": "rectangle", "emitter": {"type": "directionalarea", "power": 12.0}}})
    light = scene.emitters[0]
    assert units.photometric(light.radiance.value) * light.area == pytest.approx(12.0 * units.rgb_efficacy())
    assert radiant_power(light).photometric == pytest.approx(12.0 * units.rgb_efficacy())
    lux = pbr.load_dict({"type": "scene", "light": {
        "type": "rectangle", "emitter": {"type": "directionalarea", "lux": 700.0}}}).emitters[0]
    assert units.photometric(lux.radiance.value) == pytest.approx(700.0)


def test_directional_lux_and_no_power():
    light = load_light({"type": "directional", "direction": [0, -1, 0], "lux": 1000.0,
                        "temperature": 5500.0})
    assert units.photometric(light.irradiance) == pytest.approx(1000.0, rel=1e-12)
    # what a surface facing the light receives: the sampled weight
    it = Interaction(jt.Array3f([0.0], [0.0], [0.0]), jt.Array3f([0.0], [1.0], [0.0]))
    _, w = light.sample_direction(it, jt.Array2f([0.5], [0.5]))
    assert units.photometric(np.array(w)[:, 0]) == pytest.approx(1000.0, rel=FLOAT32_REL)
    for amount in ("power", "lumens"):
        with pytest.raises(SceneError, match="no finite power: give 'irradiance'"):
            load_light({"type": "directional", "direction": [0, -1, 0], amount: 1.0})


def test_projector_lux_is_the_illuminance_on_its_image_plane():
    light = load_light({"type": "projector", "fov": 40.0, "scale": 2.0, "lux": 300.0})
    # points on the plane z = 1 in front of the projector, facing it
    xy = np.random.default_rng(2).uniform(-0.3, 0.3, size=(1000, 2))
    p = np.column_stack([xy, np.ones(1000)]).astype(np.float32)
    it = Interaction(jt.Array3f(*p.T), dr.zeros(jt.Array3f, 1000))
    ds, w = light.sample_direction(it, dr.zeros(jt.Array2f, 1000))
    cos_incidence = np.array(ds.d)[2] * -1.0        # d points back to the projector
    e_v = units.K_M * (np.array(w).T @ np.array(units.LUMINANCE_WEIGHTS)) * cos_incidence
    np.testing.assert_allclose(e_v, 300.0, rtol=1e-5)


def test_envmap_nits_is_the_mean_luminance(tmp_path):
    y, x = np.mgrid[0:16, 0:32]
    img = np.stack([0.2 + x / 32, 0.1 + y / 16, 0.5 + 0 * x], axis=-1).astype(np.float32)
    img[3, 5] = [20.0, 15.0, 10.0]
    write_exr(tmp_path / "sky.exr", img)
    light = load_light({"type": "envmap", "filename": str(tmp_path / "sky.exr"), "nits": 500.0})
    d = uniform_sphere(N_DIRECTIONS, 9).astype(np.float32)
    estimate, se = lumens_of(np.array(light.eval(miss(d))).T)        # mean of K_m·Y(L(ω))
    assert_within_3_se(estimate, se, 500.0)


# ----------------------------------------------------------------- parameters

def test_temperature_alone_gives_its_colour_at_unit_luminance():
    light = load_light({"type": "point", "temperature": 3000.0})
    np.testing.assert_allclose(light.intensity, units.blackbody_colour(3000.0)[0], rtol=1e-12)
    assert units.luminance(light.intensity) == pytest.approx(1.0)


def test_amount_keeps_the_given_colour():
    light = load_light({"type": "point", "candela": 50.0,
                        "intensity": {"type": "rgb", "value": [1.0, 0.5, 0.25]}})
    np.testing.assert_allclose(light.intensity / light.intensity[0], [1.0, 0.5, 0.25], rtol=1e-12)
    assert units.photometric(light.intensity) == pytest.approx(50.0, rel=1e-12)


def test_mitsuba_values_are_unchanged():
    light = load_light({"type": "point", "intensity": {"type": "rgb", "value": [3.0, 2.0, 1.0]}})
    assert light.intensity.tolist() == [3.0, 2.0, 1.0]


class Stripes(Texture):
    plugin_category, plugin_name = "texture", "test_stripes"

    def eval(self, si, active=True):
        return dr.select(si.uv.x > 0.5, jt.Spectrum(1.0), jt.Spectrum(0.2))


@pytest.mark.parametrize("params, message", [
    ({"type": "point", "power": 1.0, "lumens": 2.0}, "at most one of 'power', 'lumens' and 'candela'"),
    ({"type": "point", "candela": 1.0, "power": 2.0}, "at most one of"),
    ({"type": "point", "temperature": 3000.0, "intensity": 2.0}, "either 'intensity' or 'temperature'"),
    ({"type": "point", "power": -1.0}, "'power' must be >= 0.0"),
    ({"type": "point", "temperature": 0.0}, "'temperature' must be > 0.0"),
    ({"type": "point", "temperature": 10.0}, "emits no visible light"),
    ({"type": "point", "power": 1.0, "intensity": {"type": "rgb", "value": [0.0, 0.0, 0.0]}}, "no luminance"),
    ({"type": "spot", "power": 1.0, "texture": Stripes()}, "power of a textured spot depends on its texture"),
    ({"type": "projector", "lux": 1.0, "irradiance": Stripes()}, "'irradiance' is a texture"),
    ({"type": "projector", "lux": 1.0, "scale": 0.0}, "emits no light"),
    ({"type": "envmap", "filename": "sky.exr", "nits": 1.0, "scale": 2.0}, "either 'scale' or 'nits'"),
])
def test_bad_specifications_are_rejected(params, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write_exr(tmp_path / "sky.exr", np.ones((4, 8, 3), np.float32))
    with pytest.raises(SceneError, match=message):
        pbr.load_dict(params)
