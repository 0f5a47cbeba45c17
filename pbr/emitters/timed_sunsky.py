"""Time-averaged sun and sky: Mitsuba 3.9's ``timed_sunsky`` emitter, in RGB, at the one
instant a pbr render sees.

=================  =========  ==============  ============================================
Parameter          Type       Default         Meaning
=================  =========  ==============  ============================================
turbidity          float      3               atmospheric turbidity, in [1, 10]
albedo             spectrum   0.3             ground albedo per channel, in [0, 1]
latitude           float      35.6894         degrees (Tokyo)
longitude          float      139.6917        degrees
timezone           float      9               hours
window_start_time  float      7               first hour of each day's window, in [0, 24]
window_end_time    float      19              last hour, in [window_start_time, 24]
start_year         int        2025            first day of the average
start_month        int        1
start_day          int        1
end_year           int        start_year + 1  day the average ends
end_month          int        start_month
end_day            int        start_day
shutter_open       float      0               time at which the average starts
shutter_close      float      1               time at which it ends, > shutter_open
sun_scale          float      1               factor on the sun's radiance, >= 0
sky_scale          float      1               factor on the sky's radiance, >= 0
sun_aperture       float      0.5358          apparent diameter of the sun, degrees
complex_sun        bool       false           limb-darkened sun disk
to_world           transform  identity        emitter → world; must be a rotation
=================  =========  ==============  ============================================

A time t maps to a day and an hour as Mitsuba's get_sun_angles: with s = (t − shutter_open) /
(shutter_close − shutter_open) and N = max(⌊JD(end) − JD(start)⌋, 1) days (float32 Julian
dates at 0:00 local time), x = s · (N − ε), the day start_day + ⌊x⌋ of the start month (the
Julian day arithmetic carries it past the month's end) at hour window_start_time +
(window_end_time − window_start_time)(x − ⌊x⌋). The sun is placed there
(pbr.emitters.sunsky_position), the sky's coefficients follow its elevation η as for
``sunsky``, and the rest comes from 30 tables over the elevations 2°, 5°, …, 89° read as
linear textures at u = ((η in degrees − 2)/3)/30 (sky sampling probability, 1 where the
table gives 0, and the sun's irradiance) and at u = (η − 2°)/(88° − 2°) (the sky mixture's
weights): pbr.emitters.sunsky_model.elevation_tables, texture_linear. Radiance and sampling
are then those of ``sunsky`` (pbr.emitters.sunsky_base).

Mitsuba evaluates the emitter at each ray's time, sampled in the sensor's shutter interval.
pbr renders static scenes, with rays of no time: every ray is at the sensors' shutter_open,
which must equal their shutter_close (Mitsuba's default, 0 and 0: then t = 0, the start day
at window_start_time); a sensor with a shutter interval is refused, as pbr cannot average
over it. ``at_time(t)`` places the sun for time t.

Differences from Mitsuba:

- pbr renders one instant, the sensors' ``shutter_open``, and refuses a sensor whose shutter
  is open over an interval, which Mitsuba averages over.
- Its reference is rendered with Mitsuba's ``llvm_ad_rgb`` in evaluated mode: its
  ``scalar_rgb`` timed_sunsky gives one radiance for every direction, its symbolic render
  fails.
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from ..errors import SceneError
from ..registry import register
from . import sunsky_model as model
from .sunsky_base import SunskyBase, SunskyModelData
from .sunsky_data import rgb_tables
from .sunsky_position import DateTime, Location, julian_day_number, sun_coordinates

f32 = np.float32


def elapsed_julian_date(year: int, month: int, day: int, timezone: float) -> np.float32:
    """Days from JD 2451545.0 to 0:00 local time of the date, in float32 as Mitsuba's
    DateTimeRecord::to_elapsed_julian_date."""
    jdn = julian_day_number(DateTime(year, month, day, 0.0))
    dec_hours = f32(0) - f32(timezone)
    return f32(f32(f32(jdn) - f32(0.5)) + dec_hours / f32(24)) - f32(2451545)


@register("emitter", "timed_sunsky")
class TimedSunskyEmitter(SunskyBase):
    def __init__(self, props):
        self._read_shared(props)
        self.location_text = props.location
        self.shutter_open = props.get_float("shutter_open", 0.0)
        shutter_close = props.get_float("shutter_close", 1.0)
        if not shutter_close > self.shutter_open:
            props.error(f"shutter_open ({self.shutter_open}) must be less than shutter_close ({shutter_close})")
        self.inv_shutter = float(f32(1) / (f32(shutter_close) - f32(self.shutter_open)))
        self.window = (props.get_float("window_start_time", 7.0, min=0.0, max=24.0),
                       props.get_float("window_end_time", 19.0, min=0.0, max=24.0))
        if self.window[0] > self.window[1]:
            props.error(f"window_start_time {self.window[0]} is after window_end_time {self.window[1]}")
        self.place = Location(props.get_float("latitude", 35.6894), props.get_float("longitude", 139.6917),
                              props.get_float("timezone", 9.0))
        start = (props.get_int("start_year", 2025), props.get_int("start_month", 1), props.get_int("start_day", 1))
        end = (props.get_int("end_year", start[0] + 1), props.get_int("end_month", start[1]),
               props.get_int("end_day", start[2]))
        self.start = start
        span = elapsed_julian_date(*end, self.place.timezone) - elapsed_julian_date(*start, self.place.timezone)
        if span < 0:
            props.error(f"the start date {start} is after the end date {end}")
        self.n_days = max(int(np.floor(span)), 1)
        tables = rgb_tables()
        self.tables = tables
        self.sky_w_table, self.sun_rgb_table, self.mpdf_table = model.elevation_tables(
            tables, self.turbidity, self.sky_scale, self.sun_scale)
        self.time = None
        self.at_time(0.0)

    def date_time(self, t: float) -> DateTime:
        """The day and hour of time t (module docstring)."""
        s = (f32(t) - f32(self.shutter_open)) * f32(self.inv_shutter)
        x = s * max(f32(self.n_days) - f32(2.0 ** -24), f32(0))
        day = int(np.floor(x))
        start_h, end_h = f32(self.window[0]), f32(self.window[1])
        hour = start_h + (end_h - start_h) * (x - f32(day))
        return DateTime(self.start[0], self.start[1], self.start[2] + day, float(hour))

    def at_time(self, t: float) -> None:
        """Place the sun and collapse the model for time t."""
        self.time = float(t)
        theta, phi = sun_coordinates(self.date_time(t), self.place)
        eta = f32(0.5 * math.pi) - f32(theta)
        above = theta <= 0.5 * math.pi
        if eta >= 0:
            sky_params, sky_radiance = model.sky_coefficients(self.tables, self.turbidity, self.albedo, float(eta))
        else:
            sky_params, sky_radiance = np.zeros((3, 9), np.float32), np.zeros(3, np.float32)
        u = ((eta * f32(180 / math.pi) - f32(2)) / f32(3)) / f32(model.MPDF_ELEVATIONS)
        sky_weight = float(model.texture_linear(self.sky_w_table, u)) if above else 0.0
        sun_rgb = model.texture_linear(self.sun_rgb_table, u) if above else np.zeros(3, np.float32)
        u_mpdf = (eta - model.MIN_SAMPLING_ETA) / (model.MAX_SAMPLING_ETA - model.MIN_SAMPLING_ETA)
        # (below the horizon every query is inactive: the mixture only has to stay finite)
        mpdf = model.texture_linear(self.mpdf_table, u_mpdf)
        self._set_sun(float(theta), float(phi), SunskyModelData(
            sky_params, sky_radiance, mpdf, 1.0 if sky_weight == 0 else sky_weight, sun_rgb))

    def set_scene(self, scene) -> None:
        super().set_scene(scene)
        shutters = {(getattr(s, "shutter_open", 0.0), getattr(s, "shutter_close", 0.0)) for s in scene.sensors}
        for t_open, t_close in shutters:
            if t_close != t_open:
                raise SceneError(f"a sensor's shutter is open from {t_open} to {t_close}: Mitsuba averages "
                                 f"timed_sunsky over that interval (a time per ray), pbr renders one "
                                 f"instant; give the sensor shutter_open = shutter_close", self.location_text)
        if len({t for t, _ in shutters}) > 1:
            raise SceneError(f"the sensors' shutters open at different times {sorted(t for t, _ in shutters)}: "
                             f"pbr places timed_sunsky's sun once per scene", self.location_text)
        if shutters:
            self.at_time(next(iter(shutters))[0])
        if self.sun_theta > 0.5 * math.pi:
            warnings.warn(f"{self.location_text}: the sun is below the horizon at time {self.time} "
                          f"({self.date_time(self.time)}); the timed_sunsky emitter is black", stacklevel=2)
