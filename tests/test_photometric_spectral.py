"""Emitter amounts in photometric units (lm, lx, cd, nit) and watts in spectral and mono mode
(pbr.emitters.units.modal_emission): the luminance the film develops from spectral renders,
times K_m, against the closed forms of the geometry to 0.5 % (and within 3 standard errors
of the wavelength sampling); the resolved spectra against the amounts exactly; a power's
efficacy against colour-science's V(λ)."""
import math

import pbr  # noqa: I001  (first: it picks Dr.Jit's LLVM library)
import numpy as np
import pytest

from pbr.color import K_M, LUMINANCE, photopic_efficiency
from pbr.core import spectrum as spectra
from pbr.core.transform import Transform
from pbr.emitters.units import film_luminance, spot_solid_angle

H = 1.0        # light height above the screen
SPP = 1024


def luminance_render(light: dict, mode: str, *, screen=True, spp=SPP):
    """(mean K_m Y over an 8x8 film, its standard error): an orthographic camera looking down
    at a 0.002-wide patch (light falloff across it < 10⁻⁶) of a white diffuse screen at z = 0 (or, ``screen`` False, at what is
    there: an emitter)."""
    scene = {
        "type": "scene", "integrator": {"type": "direct"},
        "sensor": {"type": "orthographic",
                   "to_world": Transform.lookat([0, 0, 0.5], [0, 0, 0], [0, 1, 0]) @ Transform.scale([0.001, 0.001, 1]),
                   "film": {"type": "hdrfilm", "width": 8, "height": 8,
                            "pixel_format": "luminance" if mode == "mono" else "rgb"}},
        "light": light,
    }
    if screen:
        scene["screen"] = {"type": "rectangle", "to_world": Transform.scale([3, 3, 1]),
                           "bsdf": {"type": "diffuse", "reflectance": 1.0}}
    img = np.asarray(pbr.render(pbr.load_dict(scene, mode=mode), spp=spp), np.float64)
    y = K_M * (img[..., 0] if mode == "mono" else img[..., :3] @ np.asarray(LUMINANCE, np.float64)).ravel()
    return y.mean(), y.std(ddof=1) / math.sqrt(y.size)


def check(got, se, want):
    assert abs(got / want - 1) < 0.005, (got, want)
    assert abs(got - want) < 3 * se + 1e-6 * want, (got, want, se)


# closed forms: luminance of the white Lambertian screen, or of the emitter seen directly
CASES = {
    "point cd": ({"type": "point", "position": [0, 0, H], "candela": 150.0}, 150.0 / (math.pi * H * H)),
    "point lm": ({"type": "point", "position": [0, 0, H], "lumens": 800.0}, 800.0 / (4 * math.pi) / (math.pi * H * H)),
    "point cd, 3200 K": ({"type": "point", "position": [0, 0, H], "candela": 90.0, "temperature": 3200.0},
                         90.0 / (math.pi * H * H)),
    "point lm, colour": ({"type": "point", "position": [0, 0, H], "lumens": 500.0,
                          "intensity": {"type": "rgb", "value": [1.0, 0.4, 0.1]}},
                         500.0 / (4 * math.pi) / (math.pi * H * H)),
    "spot lm": ({"type": "spot", "to_world": Transform.lookat([0, 0, H], [0, 0, 0], [0, 1, 0]),
                 "cutoff_angle": 30.0, "beam_width": 20.0, "lumens": 600.0},
                600.0 / spot_solid_angle(30.0, 20.0) / (math.pi * H * H)),
    "directional lx": ({"type": "directional", "direction": [0, 0, -1], "lux": 2000.0}, 2000.0 / math.pi),
    "directional lx, <spectrum>": ({"type": "directional", "direction": [0, 0, -1], "lux": 300.0,
                                    "irradiance": {"type": "spectrum", "value": [(400, 0.2), (550, 1.0), (700, 0.5)]}},
                                   300.0 / math.pi),
}


@pytest.mark.parametrize("case, mode", [(c, m) for c in CASES for m in ("spectral", "mono")])
def test_lit_screen_luminance(case, mode):
    light, want = CASES[case]
    got, se = luminance_render(light, mode)
    check(got, se, want)


@pytest.mark.parametrize("mode", ["spectral", "mono"])
def test_area_light_in_nits_and_lumens_seen_directly(mode):
    area = {"type": "rectangle", "to_world": Transform.scale([2, 2, 1])}       # A = 16, facing +z
    got, se = luminance_render({**area, "emitter": {"type": "area", "nits": 250.0}}, mode, screen=False)
    check(got, se, 250.0)
    got, se = luminance_render({**area, "emitter": {"type": "area", "lumens": 4000.0,
                                                    "radiance": {"type": "rgb", "value": [0.2, 0.5, 1.0]}}},
                               mode, screen=False)
    check(got, se, 4000.0 / (math.pi * 16.0))


@pytest.mark.parametrize("mode", ["spectral", "mono"])
def test_constant_environment_in_nits(mode):
    got, se = luminance_render({"type": "constant", "nits": 40.0, "temperature": 5000.0}, mode, screen=False)
    check(got, se, 40.0)


def test_power_uses_the_spectrum_efficacy():
    """1 W from a white point light (D65 in spectral mode) is K_D65 lm, K = K_m ∫V S/∫S with
    V(λ) of colour-science (1 nm) and S the D65 table: I_v = K / 4π, to 0.1 %."""
    light = pbr.load_dict({"type": "point", "power": 1.0}, mode="spectral")
    wl = np.arange(360.0, 831.0, 1.0)
    d65 = spectra.cie_d65(wl)
    k = K_M * np.trapezoid(photopic_efficiency(wl) * d65, wl) / np.trapezoid(d65, wl)
    assert K_M * film_luminance(light.spectrum)[0] == pytest.approx(k / (4 * math.pi), rel=1e-3)


@pytest.mark.parametrize("spec, want", [
    ({"type": "point", "candela": 12.5}, 12.5),
    ({"type": "point", "lumens": 100.0, "intensity": {"type": "rgb", "value": [0.1, 0.9, 0.3]}}, 100.0 / (4 * math.pi)),
    ({"type": "point", "candela": 7.0, "temperature": 1900.0}, 7.0),
    ({"type": "directional", "lux": 80.0, "direction": [0, 0, -1]}, 80.0),
])
@pytest.mark.parametrize("mode", ["spectral", "mono"])
def test_resolved_spectrum_meets_the_amount(spec, want, mode):
    light = pbr.load_dict(spec, mode=mode)
    assert K_M * film_luminance(light.spectrum)[0] == pytest.approx(want, rel=2e-6)


def test_without_amount_spectral_emitters_are_unchanged():
    """Only an amount or a temperature takes the new path: a radiance stays Mitsuba's D65 colour."""
    light = pbr.load_dict({"type": "point", "intensity": {"type": "rgb", "value": [1.0, 0.4, 0.1]}}, mode="spectral")
    assert type(light.spectrum).__name__ == "UpsampledSpectrum"
