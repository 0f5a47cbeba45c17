"""Lights specified in physical units: power, photometric quantities, colour temperature.

pbr renders linear sRGB as Mitsuba's RGB variants. The luminance of an RGB value c,
Y(c) = 0.212671 R + 0.715160 G + 0.072169 B (CIE Y of linear sRGB), is its
V(λ)-weighted radiometric value, so its photometric value is

    Q_v = K_m · Y(c),    K_m = 683 lm/W (V(555 nm) = 1)

(cd/m² from radiance, lx from irradiance, cd from intensity, lm from power: the
convention of pbr/measure.py). A radiant amount of light Q_e (watts, counted over the
CIE range 360–830 nm) has Q_v = K · Q_e, K = K_m ∫V S dλ / ∫S dλ the luminous efficacy of
its spectrum S. The spectrum is a blackbody where a ``temperature`` is given; an RGB
colour is taken to have the spectrum of D65, Mitsuba's white (exact for greys, an
approximation for saturated colours, whose spectra an RGB value does not determine).
V(λ) is the CIE 1924 photopic luminous efficiency function from colour-science.

Every light takes, besides its Mitsuba parameter (``intensity``, ``radiance`` or
``irradiance``), at most one of

    power [W] | lumens [lm] | candela (intensity) / nits (radiance) / lux (irradiance)

and optionally ``temperature`` [K] instead of an RGB value. With an amount, the Mitsuba
parameter (if given) only sets the colour: it is rescaled to the amount. A temperature
alone gives the blackbody's colour with luminance Y = 1 (as bright as RGB (1, 1, 1)).
The amount becomes the Mitsuba value through the light's geometry, Φ = G · Q, with

    point:   G = 4π                 (Φ = 4π I)
    spot:    G = ∫ falloff dω       (spot_solid_angle)
    area:    G = π A                (one-sided Lambertian: Φ = π L A)
    directionalarea: G = A          (Φ = E A)

Lights without a finite total power (directional, constant, envmap) reject power and lumens.
The envmap's ``nits`` is the mean luminance of its map (it replaces ``scale``).

In spectral mode (pbr.spectral.mode) the photometric value is that of the film: Q_v = K_m Y
with Y = ∫ȳ(λ) S(λ) dλ / Ȳ on 360–830 nm, the expectation of the luminance the film develops
from the spectrum S (ȳ interpolated and Ȳ as pbr.spectral.cie); an amount scales the light's
own spectrum (its upsampled colour times D65, a ``<spectrum>``, or for a temperature Planck's
law sampled every nm) to it, and a power uses that spectrum's efficacy K_m ∫ȳ S dλ / ∫S dλ.
In mono mode Y is the carried luminance itself, and efficacies are those of RGB.

Spectral quantities: ``blackbody`` is Planck's spectral radiance B(λ, T) in W/(m²·sr·nm)
(colour-science's ``planck_law``, which already divides the exitance 2πhc²/λ⁵ · 1/(e^{hc/λkT} − 1)
by π). Only ratios of it are used here (efficacy, colour), so its absolute scale does not
reach the lights; it is tested against Planck's law.
"""
from __future__ import annotations

import functools
import math
import types
import warnings
from dataclasses import dataclass

import numpy as np

from ..color import K_M, LUMINANCE, photopic_efficiency, planck_radiance
from ..errors import SceneError
from .. import jit as jt
from ..core import spectrum as spectra
from ..core.spectrum import CIE_MAX, CIE_MIN, CIE_SAMPLES, CIE_Y_NORMALIZATION
from ..spectral import cie
from ..core.properties import REQUIRED
from ..textures import modal
from ..textures.constant import ConstantTexture

LUMINANCE_WEIGHTS = LUMINANCE                        # Y of linear sRGB (Mitsuba's luminance())
WAVELENGTHS = np.arange(360.0, 831.0, 1.0)           # nm: the CIE range, 1 nm steps

#: Photometric parameter and unit of each Mitsuba emission parameter.
PHOTOMETRIC = {"intensity": ("candela", "cd"), "radiance": ("nits", "cd/m²"),
               "irradiance": ("lux", "lx")}


# ------------------------------------------------------------------ photometry

def luminance(rgb) -> float:
    """Y of a linear sRGB value."""
    return float(np.dot(np.asarray(rgb, dtype=np.float64), LUMINANCE_WEIGHTS))


def photometric(rgb) -> float:
    """K_m · Y: cd, cd/m², lx or lm of an intensity, radiance, irradiance or power."""
    return K_M * luminance(rgb)




def luminous_efficacy(wavelengths, spectrum) -> float:
    """K = K_m ∫V S dλ / ∫S dλ in lm/W, by the trapezoidal rule on the samples."""
    w = np.asarray(wavelengths, dtype=np.float64)
    s = np.asarray(spectrum, dtype=np.float64)
    radiant = np.trapezoid(s, w)
    if not radiant > 0:
        raise ValueError("luminous efficacy of a spectrum without power")
    return K_M * np.trapezoid(photopic_efficiency(w) * s, w) / radiant


blackbody = planck_radiance


@functools.lru_cache(maxsize=None)
def blackbody_efficacy(temperature: float) -> float:
    """Luminous efficacy (lm/W, 360–830 nm) of a blackbody at ``temperature`` kelvin."""
    return luminous_efficacy(WAVELENGTHS, blackbody(WAVELENGTHS, temperature))


@functools.lru_cache(maxsize=None)
def blackbody_colour(temperature: float) -> tuple[np.ndarray, bool]:
    """Linear sRGB of a blackbody, converted as Mitsuba converts emission spectra, scaled to
    luminance 1; and whether out-of-gamut (negative) components were clamped."""
    rgb, clamped = spectra.spectrum_list_to_srgb(WAVELENGTHS, blackbody(WAVELENGTHS, temperature),
                                                 bounded=False, d65=False)
    y = luminance(rgb)
    if not (math.isfinite(y) and y > 0):
        raise ValueError(f"a blackbody at {temperature} K emits no visible light")
    return rgb / y, clamped


@functools.lru_cache(maxsize=1)
def rgb_efficacy() -> float:
    """Luminous efficacy (lm/W, 360–830 nm) given to RGB colours: that of CIE D65."""
    return luminous_efficacy(WAVELENGTHS, spectra.cie_d65(WAVELENGTHS))


# -------------------------------------------------------------------- geometry

ISOTROPIC = 4.0 * math.pi        # sr: Φ = 4π I of a point light


def spot_solid_angle(cutoff_deg: float, beam_deg: float) -> float:
    """∫ falloff dω of Mitsuba's spot: 1 inside the beam β, linear in θ down to 0 at the
    cutoff θc. 2π ∫ f(θ) sin θ dθ = 2π [1 − (sin θc − sin β) / (θc − β)] (2π (1 − cos θc)
    when β = θc)."""
    tc, b = math.radians(cutoff_deg), math.radians(beam_deg)
    if tc - b < 1e-9:
        return 2.0 * math.pi * (1.0 - math.cos(tc))
    return 2.0 * math.pi * (1.0 - (math.sin(tc) - math.sin(b)) / (tc - b))


def lambertian_area_factor(area: float) -> float:
    """m²·sr: Φ = π L A of a one-sided Lambertian emitter of area A."""
    return math.pi * area


# ----------------------------------------------------------------- parameters

@dataclass(frozen=True)
class Emission:
    """A light's strength as its parameters give it: a texture in Mitsuba's meaning, or a
    colour of luminance 1 with an amount (``unit``: 'W', 'lm' or a photometric unit)."""
    name: str                          # the Mitsuba parameter: 'intensity', 'radiance', ...
    location: str
    texture: object = None
    colour: np.ndarray | None = None
    efficacy: float = 0.0              # lm/W of the colour's spectrum
    spectrum: object = None            # spectral and mono mode: the light's spectrum, of Y = 1
    amount: float = 0.0
    parameter: str = ""                # 'power', 'lumens' or the photometric parameter
    unit: str = ""

    def resolve(self, flux_factor: float | None = None, *, photometric_factor: float = 1.0,
                no_flux: str = ""):
        """The Mitsuba value as a texture. ``flux_factor`` G: total flux Φ = G · value (None:
        the light has no finite power; ``no_flux`` says why). ``photometric_factor``: the
        quantity the photometric unit measures, per unit of the value (1 but for projectors)."""
        if not self.unit:
            return self.texture
        if self.unit in ("W", "lm"):
            if flux_factor is None:
                raise SceneError(f"'{self.parameter}' cannot be given: {no_flux}", self.location)
            if not flux_factor > 0:
                raise SceneError(f"'{self.parameter}' cannot be met: this light emits no light "
                                 f"(flux per unit {self.name} is {flux_factor})", self.location)
            lumens = self.amount * self.efficacy if self.unit == "W" else self.amount
            q_v = lumens / flux_factor
        else:
            if not photometric_factor > 0:
                raise SceneError(f"'{self.parameter}' cannot be met: this light emits no light",
                                 self.location)
            q_v = self.amount / photometric_factor
        if self.spectrum is not None:
            return modal.ScaledSpectrum(self.spectrum, q_v / K_M)
        return ConstantTexture(self.colour * (q_v / K_M))


def read_emission(props, name: str, quantity: str | None = None, default=1.0) -> Emission:
    """Read the Mitsuba parameter ``name`` or its physical alternatives (module docstring).
    ``quantity`` (a PHOTOMETRIC key, default ``name``) is what it measures. ``default``: the
    value of an absent ``name``; REQUIRED makes ``name`` required unless an amount or a
    temperature is given (then it only sets the colour, white if absent)."""
    photometric_name, photometric_unit = PHOTOMETRIC[quantity or name]
    amounts = [k for k in ("power", "lumens", photometric_name) if props.has(k)]
    if len(amounts) > 1:
        props.error(f"give at most one of 'power', 'lumens' and '{photometric_name}', "
                    f"got {', '.join(repr(k) for k in amounts)}")
    if not props.mode.is_rgb and (amounts or props.has("temperature")):
        return modal_emission(props, name, amounts, photometric_unit, default)
    colour = efficacy = None
    if props.has("temperature"):
        if props.has(name):
            props.error(f"give either '{name}' or 'temperature' (its colour), not both")
        t = props.get_float("temperature", min=0.0, min_exclusive=True)
        try:
            colour, clamped = blackbody_colour(t)
        except ValueError as e:
            props.error(str(e))
        if clamped:
            warnings.warn(f"{props.location}: the colour of a {t} K blackbody is outside sRGB; "
                          f"clamped to {colour.tolist()}", stacklevel=2)
        efficacy = blackbody_efficacy(t)
        if not amounts:
            return Emission(name, props.location, texture=ConstantTexture(colour))
    if not amounts:
        return Emission(name, props.location, texture=props.get_texture(name, default))

    parameter = amounts[0]
    amount = props.get_float(parameter, min=0.0)
    if colour is None:
        tex = props.get_texture(name, 1.0 if default is REQUIRED else default)
        if not tex.is_constant:
            props.error(f"'{parameter}' rescales a constant '{name}', but '{name}' is a texture")
        y = luminance(tex.value)
        if not y > 0:
            props.error(f"'{name}' = {tex.value.tolist()} has no luminance for '{parameter}' to scale")
        colour, efficacy = tex.value / y, rgb_efficacy()
    unit = {"power": "W", "lumens": "lm"}.get(parameter, photometric_unit)
    return Emission(name, props.location, colour=colour, efficacy=efficacy, amount=amount,
                    parameter=parameter, unit=unit)


# ------------------------------------------------------- spectral and mono mode

def modal_emission(props, name: str, amounts: list, photometric_unit: str, default) -> Emission:
    """read_emission in spectral and mono mode: the light's spectrum scaled to Y = 1 (module
    docstring), with its efficacy, and the amount if one is given."""
    mode = props.mode
    if props.has("temperature"):
        if props.has(name):
            props.error(f"give either '{name}' or 'temperature' (its colour), not both")
        t = props.get_float("temperature", min=0.0, min_exclusive=True)
        tex = (modal.UniformSpectrum(mode, 1.0) if mode.is_mono else
               modal.sampled(mode, WAVELENGTHS, blackbody(WAVELENGTHS, t), bounded=False, d65=False))
        efficacy = blackbody_efficacy(t)
    else:
        tex = props.get_texture(name, 1.0 if default is REQUIRED else default)
        if not tex.is_constant:
            props.error(f"'{amounts[0]}' rescales a constant '{name}', but '{name}' is a texture")
        efficacy = rgb_efficacy()
    y, radiant = film_luminance(tex)
    if not y > 0:
        props.error(f"'{name}' = {tex.value.tolist()} has no luminance for "
                    f"'{amounts[0] if amounts else 'temperature'}' to scale")
    if mode.is_spectral:
        efficacy = K_M * y / radiant
    unit_spectrum = modal.ScaledSpectrum(tex, 1.0 / y)
    if not amounts:
        return Emission(name, props.location, texture=unit_spectrum)
    parameter = amounts[0]
    amount = props.get_float(parameter, min=0.0)
    unit = {"power": "W", "lumens": "lm"}.get(parameter, photometric_unit)
    return Emission(name, props.location, efficacy=efficacy, amount=amount, parameter=parameter,
                    unit=unit, spectrum=unit_spectrum)


def film_luminance(texture) -> tuple[float, float]:
    """(Y, ∫S dλ / Ȳ) of a constant modal spectrum S: Y = ∫ȳ S dλ / Ȳ on 360–830 nm, the
    expected luminance of the film (spectral; trapezoids every 0.05 nm, ȳ linear between
    its 5 nm samples as pbr.spectral.cie), the carried value itself (mono; both)."""
    if texture.mode.is_mono:
        level = float(np.asarray(texture.eval(None))[0][0])
        return level, level
    grid = np.linspace(CIE_MIN, CIE_MAX, 9401)
    w = jt.Float(grid.astype(np.float32))
    si = types.SimpleNamespace(wavelengths=jt.Array4f(w, w, w, w))
    s = np.broadcast_to(np.asarray(texture.eval(si)[0], np.float64), grid.shape)
    ybar = np.interp(grid, np.linspace(CIE_MIN, CIE_MAX, CIE_SAMPLES), cie.cie_table()[:, 1].astype(np.float64))
    return (float(np.trapezoid(ybar * s, grid)) * CIE_Y_NORMALIZATION,      # (= 1/Ȳ)
            float(np.trapezoid(s, grid)) * CIE_Y_NORMALIZATION)
