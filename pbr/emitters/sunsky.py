"""Sun and sky: Mitsuba 3.9's ``sunsky`` emitter (Hosek–Wilkie sky 2012 and sun 2013), in RGB.

==============  =========  ==========  ===================================================
Parameter       Type       Default     Meaning
==============  =========  ==========  ===================================================
turbidity       float      3           atmospheric turbidity, in [1, 10]
albedo          spectrum   0.3         ground albedo per channel, in [0, 1] (not textured)
latitude        float      35.6894     degrees (Tokyo)
longitude       float      139.6917    degrees
timezone        float      9           hours
year            int        2010
month           int        7
day             int        10
hour            float      15
minute          float      0
second          float      0
sun_direction   vector     —           world direction to the sun; excludes the nine above
sun_scale       float      1           factor on the sun's radiance (0: no sun), >= 0
sky_scale       float      1           factor on the sky's radiance (0: no sky), >= 0
sun_aperture    float      0.5358      apparent diameter of the sun, degrees, in [0.028, 180[
complex_sun     bool       false       limb-darkened sun disk (the same total power)
to_world        transform  identity    emitter → world; must be a rotation
==============  =========  ==========  ===================================================

The emitter's frame is Z up with X towards north. Radiance is in Mitsuba's units (W/(m²·sr·nm),
projected onto Rec.709): pbr.emitters.sunsky_model. The model's tables are read from the
installed ``mitsuba`` wheel (pbr.emitters.sunsky_data). With the sun below the horizon the
emitter is black (a warning says so), as in Mitsuba.

Sampling (as Mitsuba): with probability w_sky = Y_sky / (Y_sky + Y_sun) (the luminances of
the tabulated sky and sun irradiance at the sun's elevation, times the scales) a sky mixture
(pbr.emitters.sunsky_sampling), otherwise the sun's cone uniformly; the density is
w_sky p_sky + (1 − w_sky) p_sun, evaluated at the sampled direction whichever strategy drew
it (on the sun cone's rim Mitsuba counts a sun sample as inside even where its cone test,
and so its pdf_direction, says outside). Directions below the horizon carry no radiance and
pdf 0.
``sample_ray`` (light tracing) starts those directions on the bounding sphere's disk.

pbr refuses a zero ``sun_direction``, dates that do not exist (month outside 1…12, day
outside the month), non-rotation ``to_world`` and apertures below 0.028° (the cosine of the
half-aperture rounds to 1 in float32): Mitsuba computes NaN, inf or wrong directions.

Near the horizon the reddened sun and sky lie outside Rec.709's gamut: their RGB radiance
has negative channels (its luminance is positive), as in Mitsuba's RGB variants.

In spectral mode, as Mitsuba's spectral variants: the model's 11 channels (320 … 720 nm) are
interpolated at the path's wavelengths (pbr.emitters.sunsky_spectral), the albedo is a
reflectance spectrum evaluated at the channels, and ``complex_sun`` applies the limb darkening
per channel; the values are radiances per nm. Mono mode refuses it, as Mitsuba's mono
variants (its model renders in spectral or RGB modes only); timed_sunsky is RGB only so far.

Differences from Mitsuba:

- pbr refuses a zero ``sun_direction``, dates that do not exist, a non-rotation ``to_world``
  and apertures below 0.028°, which Mitsuba takes (see above).
- Its reference is rendered with Mitsuba's ``scalar_rgb``, whose ``llvm_ad_rgb`` sunsky
  aborts in LLVM here.
"""
from __future__ import annotations

import calendar
import math
import warnings

import numpy as np

from ..core.spectrum import ALL_MODES
from ..registry import register
from . import sunsky_model as model
from .sunsky_base import SunskyBase, SunskyModelData, dir_to_sph_np, sph_to_dir_np
from .sunsky_position import DateTime, Location, sun_coordinates

f32 = np.float32
TIME_PARAMETERS = ("latitude", "longitude", "timezone", "year", "month", "day", "hour", "minute", "second")


@register("emitter", "sunsky")
class SunskyEmitter(SunskyBase):
    modes = ALL_MODES

    def __init__(self, props):
        r = self._read_shared(props)
        theta, phi = self._sun_angles(props, r)
        if theta > 0.5 * math.pi:
            warnings.warn(f"{props.location}: the sun is below the horizon at the specified "
                          f"time and location; the sunsky emitter is black", stacklevel=2)
        eta = float(f32(0.5 * math.pi) - f32(theta))
        tables = self.tables()
        sky_params, sky_radiance = model.sky_coefficients(tables, self.turbidity, self.albedo, eta)
        sky_irr, sun_irr = model.irradiance_spectra(tables, self.turbidity, eta)
        sky_lum = self.sky_scale * model.spectral_luminance(sky_irr)
        sun_lum = self.sun_scale * model.spectral_luminance(sun_irr) * model.area_ratio(self.half_aperture)
        total = sky_lum + sun_lum
        self._set_sun(theta, phi, SunskyModelData(
            sky_params, sky_radiance, model.mixture_weights(tables, self.turbidity, eta),
            sky_lum / total if total > 0 else 0.0,
            sun_irr if self.mode.is_spectral else model.spectrum_to_rgb_unnormalised(sun_irr)))

    def _sun_angles(self, props, r: np.ndarray) -> tuple[float, float]:
        """(θ, φ) of the sun in the emitter's frame, from sun_direction or the place and time."""
        if props.has("sun_direction"):
            given = [name for name in TIME_PARAMETERS if props.has(name)]
            if given:
                props.error(f"give either 'sun_direction' or the time and location "
                            f"({', '.join(given)}), not both")
            d = props.get_vector("sun_direction")
            norm = float(np.linalg.norm(d))
            if not norm > 0:
                props.error(f"'sun_direction' must be a nonzero vector, got {d.tolist()}")
            world = (d / norm).astype(np.float32)
        else:
            location = Location(props.get_float("latitude", 35.6894), props.get_float("longitude", 139.6917),
                                props.get_float("timezone", 9.0))
            t = DateTime(props.get_int("year", 2010), props.get_int("month", 7), props.get_int("day", 10),
                         props.get_float("hour", 15.0), props.get_float("minute", 0.0),
                         props.get_float("second", 0.0))
            if not 1 <= t.month <= 12:
                props.error(f"'month' must be in 1…12, got {t.month}")
            days = calendar.monthrange(t.year, t.month)[1] if 1 <= t.year <= 9999 else 31
            if not 1 <= t.day <= days:
                props.error(f"'day' must be in 1…{days} for month {t.month} of {t.year}, got {t.day}")
            world = r.astype(np.float32) @ sph_to_dir_np(*sun_coordinates(t, location))
        return dir_to_sph_np(r.T.astype(np.float32) @ world)
