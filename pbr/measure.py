"""Measurements: what a sensor reads, with its standard error, in radiometric and photometric units.

``measure`` renders one sensor with the ``moment`` integrator, which gives for every pixel
the sample mean x̄ and the mean of squared samples m₂ over its n samples. The per-sample
variance is s² = n/(n−1)·(m₂ − x̄²) and the standard error of the mean √(s²/n). The
measured value is the mean over the P pixels of the film; with a box filter each sample
falls in one pixel, pixels are independent, and se² = Σ_p s_p² / (n P²).

What a pixel measures depends on the sensor: radiance L in W/(m²·sr) for cameras and the
radiance meter, irradiance E in W/m² for the irradiance meter. The photometric value is
K_m·Y, Y the CIE luminance of the linear sRGB value: luminance in cd/m² (nits) from
radiance, illuminance in lux from irradiance, luminous flux in lm from power in W.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .color import K_M, LUMINANCE
from .emitters.area import AreaEmitter
from .emitters.directionalarea import DirectionalAreaLight
from .emitters.point import PointLight
from .emitters.projector import Projector
from .emitters.spot import SpotLight
from .emitters.units import ISOTROPIC, lambertian_area_factor, spot_solid_angle
from .integrators.base import Integrator
from .integrators.moment import MomentIntegrator
from .renderer import render
from .samplers.independent import mix64
from .sensors.irradiancemeter import IrradianceMeter

Y_WEIGHTS = np.array(LUMINANCE)   # CIE Y of linear sRGB (D65); K_M = 683 lm/W

# Samples per pixel of one render: the film sums in float32, whose rounding grows with the
# count (measured: about 2.5e-10·spp relative, 7e-5 at 2^18); batches are summed in float64.
BATCH_SPP = 1 << 18
# Relative rounding of m₂ − x̄² over a batch of n samples: ≤ VARIANCE_ROUNDING · √n · m₂.
# Measured on noise-free pixels (every sample equal, non-representable values): |m₂ − x̄²|/m₂
# up to 4e-8 at n ≤ 64, 2e-6 at 2^10, 3e-5 at 2^14, 1.7e-4 at 2^18; 16 u √n (u = 2^-24) bounds
# these with a margin of 3 or more. A variance below it cannot be told from rounding; the
# standard error it would give is below the rounding of the mean itself.
VARIANCE_ROUNDING = 16.0 * 2.0 ** -24

UNITS = {"radiance": ("W/(m²·sr)", "luminance", "cd/m²"),
         "irradiance": ("W/m²", "illuminance", "lx"),
         "power": ("W", "luminous flux", "lm")}


def cie_luminance(rgb) -> np.ndarray:
    """Y = 0.212671 R + 0.715160 G + 0.072169 B of linear sRGB values (..., 3)."""
    return np.asarray(rgb, dtype=np.float64) @ Y_WEIGHTS


def photometric(rgb) -> np.ndarray:
    """K_m · Y: cd/m² from radiance, lx from irradiance, lm from W (linear sRGB (..., 3))."""
    return K_M * cie_luminance(rgb)


@dataclass(frozen=True)
class Measurement:
    quantity: str            # 'radiance', 'irradiance' or 'power'
    rgb: np.ndarray          # (3,) mean, linear sRGB, in `unit`
    rgb_stderr: np.ndarray   # (3,) its standard error
    Y: float                 # CIE luminance weighting of rgb, in `unit`
    Y_stderr: float
    spp: int

    @property
    def unit(self) -> str:
        return UNITS[self.quantity][0]

    @property
    def photometric_name(self) -> str:
        return UNITS[self.quantity][1]

    @property
    def photometric_unit(self) -> str:
        return UNITS[self.quantity][2]

    @property
    def photometric(self) -> float:
        """K_m · Y in `photometric_unit`."""
        return K_M * self.Y

    @property
    def photometric_stderr(self) -> float:
        return K_M * self.Y_stderr

    @property
    def luminance(self) -> float:
        """cd/m² (nits); a radiance measurement only."""
        return self._photometric_as("radiance")

    @property
    def illuminance(self) -> float:
        """lux; an irradiance measurement only."""
        return self._photometric_as("irradiance")

    def _photometric_as(self, quantity: str) -> float:
        if self.quantity != quantity:
            raise ValueError(f"this measurement is of {self.quantity}, not {quantity}: "
                             f"its photometric value is the {self.photometric_name}")
        return self.photometric

    def z(self, expected_rgb) -> np.ndarray:
        """(measured − expected) / standard error per channel (±inf where the error is 0)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return (self.rgb - np.asarray(expected_rgb, dtype=np.float64)) / self.rgb_stderr

    def __str__(self) -> str:
        rgb = ", ".join(f"{v:.6g} ± {e:.2g}" for v, e in zip(self.rgb, self.rgb_stderr))
        return (f"{self.quantity} RGB ({rgb}) {self.unit}, Y {self.Y:.6g} ± {self.Y_stderr:.2g}; "
                f"{self.photometric_name} {self.photometric:.6g} ± {self.photometric_stderr:.2g} "
                f"{self.photometric_unit} ({self.spp} spp)")


class _RGBAlsoPlain(Integrator):
    """The nested integrator, with R, G, B repeated as plain channels 'plain.R', ...: the moment
    integrator squares colour in XYZ, and these copies as they are (RGB second moments)."""

    def __init__(self, nested):
        if nested.channels()[:3] != ["R", "G", "B"]:
            raise ValueError(f"measure needs an integrator whose first channels are R, G, B; "
                             f"{type(nested).__name__} gives {nested.channels()}")
        self.id, self.nested = None, nested

    def channels(self):
        return self.nested.channels() + ["plain.R", "plain.G", "plain.B"]

    def sample_channels(self, scene, rng, ray, weight, active=True):
        v = self.nested.sample_channels(scene, rng, ray, weight, active)
        return v + v[:3]


def _batch_seed(seed: int, batch: int) -> int:
    """A 32-bit render seed per (seed, batch): the top half of a 64-bit bijection's output."""
    if not 0 <= seed < 2 ** 32:
        raise ValueError(f"seed must be in [0, 2^32), got {seed}")
    return mix64((seed << 32) | batch) >> 32


def measure(scene, sensor: int = 0, spp: int | None = None, seed: int = 0) -> Measurement:
    """The mean reading of ``scene.sensors[sensor]`` over its film, and its standard error.

    ``spp`` defaults to the sensor's sample count and must be ≥ 2 (a variance needs two
    samples); the film needs a box filter (one pixel per sample). ``seed`` selects the
    random sequence; renders of at most BATCH_SPP samples per pixel each are combined.
    """
    if not 0 <= sensor < len(scene.sensors):
        raise IndexError(f"sensor index {sensor} out of range: the scene has {len(scene.sensors)} sensors")
    cam = scene.sensors[sensor]
    if not cam.film.rfilter.is_box:
        raise ValueError(f"measure needs a box reconstruction filter (samples in one pixel each); "
                         f"sensor {sensor} has {type(cam.film.rfilter).__name__} of radius "
                         f"{cam.film.rfilter.radius}")
    n = int(spp if spp is not None else cam.sampler.sample_count)
    if n < 2:
        raise ValueError(f"measure needs spp >= 2 to estimate a variance, got {n}")

    integrator = MomentIntegrator.wrap(_RGBAlsoPlain(scene.integrator))
    names = ("R", "G", "B", "m2.plain.R", "m2.plain.G", "m2.plain.B", "m2.Y")
    sums = 0.0   # per pixel: Σ over samples of each channel, in float64
    for b, start in enumerate(range(0, n, BATCH_SPP)):
        count = min(BATCH_SPP, n - start)
        img = render(scene, spp=count, seed=_batch_seed(seed, b), sensor=sensor, progress=False,
                     integrator=integrator)
        a = np.asarray(img, dtype=np.float64)
        sums = sums + count * np.stack([a[..., img.channels.index(c)] for c in names], axis=-1)
    moments = sums / n
    mean, m2 = moments[..., :3], moments[..., 3:6]                   # (H, W, 3)
    var = m2 - mean ** 2
    mean_y = cie_luminance(mean)                                     # (H, W)
    var_y = moments[..., 6] - mean_y ** 2
    # The film sums in float32: a smaller m₂ − x̄² (even < 0) is rounding (VARIANCE_ROUNDING)
    floor = VARIANCE_ROUNDING * math.sqrt(min(n, BATCH_SPP))
    var = np.where(var > floor * m2, var, 0.0)
    var_y = np.where(var_y > floor * moments[..., 6], var_y, 0.0)
    bessel = n / (n - 1)
    pixels = mean_y.size
    se_rgb = np.sqrt(var.sum(axis=(0, 1)) * bessel / n) / pixels
    se_y = math.sqrt(float(var_y.sum()) * bessel / n) / pixels
    quantity = "irradiance" if isinstance(cam, IrradianceMeter) else "radiance"
    return Measurement(quantity, mean.mean(axis=(0, 1)), se_rgb, float(mean_y.mean()), se_y, n)


def radiant_power(emitter) -> Measurement:
    """Total power Φ (W) a light emits, exact (standard error 0), from its geometry
    (pbr.emitters.units): an area light of constant radiance L on a shape of area A,
    emitting from its front side into the hemisphere, Φ = ∫_A ∫_H² L cos θ dω dA = π L A;
    a directionalarea light of irradiance E, Φ = E A; a point light of intensity I,
    Φ = ∫_S² I dω = 4π I; an untextured spot, Φ = I ∫ falloff dω; a projector of constant
    irradiance E and scale s, Φ = π s E A_image. Lights without finite power (directional,
    environments) and textured ones raise ValueError."""

    def constant(texture):
        if not texture.is_constant:
            raise ValueError(f"radiant_power of a textured light: {emitter!r}")
        return np.asarray(texture.value, dtype=np.float64)

    if isinstance(emitter, AreaEmitter):
        phi = lambertian_area_factor(emitter.shape.surface_area()) * constant(emitter.radiance)
    elif isinstance(emitter, DirectionalAreaLight):
        phi = emitter.shape.surface_area() * constant(emitter.radiance)
    elif isinstance(emitter, PointLight):
        phi = ISOTROPIC * np.asarray(emitter.intensity, dtype=np.float64)
    elif isinstance(emitter, SpotLight) and emitter.texture is None:
        phi = spot_solid_angle(emitter.cutoff_angle, emitter.beam_width) * np.asarray(emitter.intensity, dtype=np.float64)
    elif isinstance(emitter, Projector):
        phi = math.pi * emitter.scale * emitter.image_area * constant(emitter.irradiance)
    else:
        raise ValueError(f"radiant_power knows area, directionalarea, point, untextured spot and "
                         f"constant projector lights, not {emitter!r}")
    return Measurement("power", phi, np.zeros(3), float(cie_luminance(phi)), 0.0, 0)
