"""Time-averaged sun and sky: Mitsuba 3.9's ``timed_sunsky`` emitter, in RGB, the sun placed
per query at the time of the ray that made it.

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

Mitsuba's timed_sunsky is time-averaged by the render, not by the emitter: every query
(eval, sample_direction, pdf_direction) places the sun at its own time, the time of the
ray that made it, and a sensor with shutter_open < shutter_close gives each camera ray a
time uniform in that interval (pbr.renderer, as Mitsuba's render_sample), carried along
the path by its rays and interactions (``time``). The average over the window of dates
and hours is the render's Monte Carlo average over those times; this emitter's
shutter_open and shutter_close, which should be the sensor's, map time to date.

A time t maps to a day and an hour as Mitsuba's get_sun_angles: with s = (t − shutter_open) /
(shutter_close − shutter_open) and N = max(⌊JD(end) − JD(start)⌋, 1) days (float32 Julian
dates at 0:00 local time), x = s · (N − ε), the day start_day + ⌊x⌋ of the start month (the
Julian day arithmetic carries it past the month's end) at hour window_start_time +
(window_end_time − window_start_time)(x − ⌊x⌋). The sun is placed there, per lane
(pbr.emitters.sunsky_position.sun_angles), the sky's coefficients follow its elevation η
on the Bézier curve of ``sunsky``, and the rest comes from 30 tables over the elevations 2°,
5°, …, 89° read as linear textures at u = ((η in degrees − 2)/3)/30 (sky sampling
probability, 1 where the table gives 0, and the sun's irradiance) and at u = (η − 2°)/(88°
− 2°) (the sky mixture's weights): pbr.emitters.sunsky_model.elevation_tables,
texture_linear_lanes. Radiance and sampling are then those of ``sunsky``
(pbr.emitters.sunsky_base) with that lane's sun; times where the sun is below the horizon
give no radiance and no samples.

A query without a time (a scene whose sensors' shutters are instants, pbr's renders then
carry none) sees the sun at the sensors' shutter_open (Mitsuba's default 0: the start day at
window_start_time); ``at_time(t)`` sets that time. With a shutter interval, a query without
a time (the rasterizer's) is refused.

Differences from Mitsuba:

- The rasterizer carries no time, so under a shutter interval it stops with this emitter's
  error.
- Its reference is rendered with Mitsuba's ``llvm_ad_rgb`` in evaluated mode: its
  ``scalar_rgb`` timed_sunsky gives one radiance for every direction, its symbolic render
  fails.
"""
from __future__ import annotations

import math
import warnings

import drjit as dr
import numpy as np

from .. import jit as jt
from ..errors import SceneError
from ..registry import register
from . import sunsky_model as model
from .sunsky_base import SunskyBase, SunState
from .sunsky_data import rgb_tables
from .sunsky_position import DateTime, Location, julian_day_number, sun_angles
from .sunsky_sampling import SkyMixture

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
        self.shutter_close = shutter_close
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
        self.start_day_number = julian_day_number(DateTime(*start, 0.0))
        tables = rgb_tables()
        self.sky_points = model.sky_control_points(tables, self.turbidity, self.albedo)
        sky_w, sun_rgb, mpdf = model.elevation_tables(tables, self.turbidity, self.sky_scale,
                                                      self.sun_scale)
        self.sky_w_table = model.LaneTable.of(sky_w[:, None])
        self.sun_rgb_table, self.mpdf_table = model.LaneTable.of(sun_rgb), model.LaneTable.of(mpdf)
        self.needs_time = False
        self.at_time(0.0)

    def date_time(self, t: float) -> DateTime:
        """The day and hour of time t (the day of the start month, past its end as the Julian
        day arithmetic carries it)."""
        day_number, hour = self._day_and_hour(dr.opaque(jt.Float, t))
        day = self.start[2] + int(day_number[0]) - self.start_day_number
        return DateTime(self.start[0], self.start[1], day, float(hour[0]))

    def _day_and_hour(self, time):
        """(Julian day number, local hour) per lane for the jt.Float ``time`` (module
        docstring; the day number exact in float32, as Mitsuba's Float(Int32))."""
        s = (time - float(f32(self.shutter_open))) * self.inv_shutter
        x = s * float(max(f32(self.n_days) - f32(2.0 ** -24), f32(0)))
        day = jt.Int32(dr.floor(x))
        start_h = float(f32(self.window[0]))
        hour = start_h + float(f32(self.window[1]) - f32(self.window[0])) * (x - jt.Float(day))
        return jt.Float(day + self.start_day_number), hour

    def _lane_state(self, time) -> SunState:
        """The sun and the model collapsed for it, per lane of the jt.Float ``time``."""
        day_number, hour = self._day_and_hour(time)
        theta, phi = sun_angles(day_number, hour - float(f32(self.place.timezone)), self.place)
        eta = 0.5 * math.pi - theta
        up = theta <= 0.5 * math.pi
        sky_params = model.bezier_lanes(self.sky_points[0], eta)
        sky_radiance = model.bezier_lanes(self.sky_points[1], eta)
        u = ((eta * (180 / math.pi) - 2.0) / 3.0) / model.MPDF_ELEVATIONS
        sky_weight, = model.texture_linear_lanes(self.sky_w_table, u, up)
        sun_rgb = model.texture_linear_lanes(self.sun_rgb_table, u)
        u_mpdf = (eta - float(model.MIN_SAMPLING_ETA)) / float(model.MAX_SAMPLING_ETA - model.MIN_SAMPLING_ETA)
        mixture = SkyMixture(model.texture_linear_lanes(self.mpdf_table, u_mpdf))
        sin_theta, cos_theta = dr.sincos(theta)
        sin_phi, cos_phi = dr.sincos(phi)
        return SunState(theta, phi, jt.Array3f(cos_phi * sin_theta, sin_phi * sin_theta, cos_theta),
                        [list(row) for row in sky_params], list(sky_radiance), mixture,
                        dr.select(sky_weight == 0.0, 1.0, sky_weight),
                        jt.Spectrum(*sun_rgb) * (1.0 / self.sun_solid_angle))

    def _sun(self, time) -> SunState:
        if time is not None:
            return self._lane_state(time)
        if self.needs_time:
            raise SceneError("a query without a time reached timed_sunsky in a scene whose sensor's "
                             "shutter is open over an interval: this integrator or method does not "
                             "carry the rays' time", self.location_text)
        return self.sun_state

    def at_time(self, t: float) -> None:
        """Place the sun for queries without a time at time t (evaluated once)."""
        self.time = float(t)
        state = self._lane_state(dr.opaque(jt.Float, t))
        m = state.mixture
        dr.eval(state.theta, state.phi, state.dir, state.sky_params, state.sky_radiance, state.sky_weight,
                state.sun_radiance, m.w, m.cdf_min, m.cdf_max, m.normalization)
        self.sun_state = state
        self.sun_theta, self.sun_phi = float(state.theta[0]), float(state.phi[0])
        self.sky_weight = float(state.sky_weight[0])

    def set_scene(self, scene) -> None:
        super().set_scene(scene)
        shutters = {(getattr(s, "shutter_open", 0.0), getattr(s, "shutter_close", 0.0)) for s in scene.sensors}
        self.needs_time = any(t_close > t_open for t_open, t_close in shutters)
        for t_open, t_close in shutters:
            if t_close > t_open and (t_open, t_close) != (self.shutter_open, self.shutter_close):
                warnings.warn(f"{self.location_text}: a sensor's shutter is open from {t_open} to {t_close}, "
                              f"timed_sunsky's from {self.shutter_open} to {self.shutter_close}: the render "
                              f"averages over the part of the window of dates those times map to", stacklevel=2)
        if self.needs_time:
            return
        if len({t for t, _ in shutters}) > 1:
            raise SceneError(f"the sensors' shutters open at different times {sorted(t for t, _ in shutters)}: "
                             f"pbr places timed_sunsky's sun once per scene", self.location_text)
        if shutters:
            self.at_time(next(iter(shutters))[0])
        if self.sun_theta > 0.5 * math.pi:
            warnings.warn(f"{self.location_text}: the sun is below the horizon at time {self.time} "
                          f"({self.date_time(self.time)}); the timed_sunsky emitter is black", stacklevel=2)
