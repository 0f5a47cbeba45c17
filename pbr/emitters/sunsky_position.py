"""The sun's position in the sky for a place and a time (Mitsuba's ``sun_coordinates``).

Blanco-Muriel et al. 2001, "Computing the solar vector", Solar Energy 70(5), as Mitsuba 3.9
evaluates it: in float32 throughout (so the Julian date, near 2.45e6, is held to a quarter of
a day; the hour enters the sidereal time directly) and with C++'s truncating integer division.
Returns the sun's zenith angle θ and its azimuth φ in the emitter's frame (Z up, X north):
φ = (solar azimuth measured from north through east) − π.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import drjit as dr

from .. import jit as jt
from .sunsky_base import atan2

EARTH_MEAN_RADIUS = 6371.01      # km
ASTRONOMICAL_UNIT = 149597890.0  # km


@dataclass
class Location:
    latitude: float = 35.6894     # degrees (Tokyo)
    longitude: float = 139.6917   # degrees
    timezone: float = 9.0         # hours


@dataclass
class DateTime:
    year: int = 2010
    month: int = 7
    day: int = 10
    hour: float = 15.0
    minute: float = 0.0
    second: float = 0.0


def _div(a: int, b: int) -> int:
    """C++ integer division (towards zero)."""
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b > 0) else -q


def julian_day_number(t: DateTime) -> int:
    """The Julian day number of the date (Fliegel & van Flandern), as Mitsuba's Int32 arithmetic."""
    aux = _div(t.month - 14, 12)
    return (_div(1461 * (t.year + 4800 + aux), 4) + _div(367 * (t.month - 2 - 12 * aux), 12)
            - _div(3 * _div(t.year + 4900 + aux, 100), 4) + t.day - 32075)


def sun_coordinates(t: DateTime, loc: Location) -> tuple[float, float]:
    """(zenith angle θ, azimuth φ) of the sun, in radians, in float32 as Mitsuba computes them
    (Dr.Jit's sin/cos: their range reduction of the ~70 rad arguments differs from libm's;
    atan2 that of pbr.emitters.sunsky_base)."""
    F = jt.Float
    dec_hours = F(t.hour) - F(loc.timezone) + (F(t.minute) + F(t.second) / 60.0) / 60.0
    zenith, phi = sun_angles(F(julian_day_number(t)), dec_hours, loc)
    dr.eval(zenith, phi)
    return float(zenith[0]), float(phi[0])


def sun_angles(day_number, dec_hours, loc: Location):
    """(zenith angle θ, azimuth φ) per lane, jt.Float, for the Julian day number (a jt.Float:
    exact below 2²⁴) and the time of day in UT decimal hours (jt.Float)."""
    F = jt.Float
    # Days elapsed since JD 2451545.0 (noon, 1 Jan 2000 UT)
    julian_date = day_number - 0.5 + dec_hours / 24.0
    n = julian_date - 2451545.0

    # Ecliptic longitude and obliquity
    omega = 2.1429 - 0.0010394594 * n
    mean_longitude = 4.8950630 + 0.017202791698 * n
    anomaly = 6.2400600 + 0.0172019699 * n
    ecl_longitude = (mean_longitude + 0.03341607 * dr.sin(anomaly) + 0.00034894 * dr.sin(2.0 * anomaly)
                     - 0.0001134 - 0.0000203 * dr.sin(omega))
    ecl_obliquity = 0.4090928 - 6.2140e-9 * n + 0.0000396 * dr.cos(omega)

    # Celestial coordinates: right ascension and declination
    sin_ecl_longitude = dr.sin(ecl_longitude)
    right_ascension = atan2(dr.cos(ecl_obliquity) * sin_ecl_longitude, dr.cos(ecl_longitude))
    right_ascension += dr.select(right_ascension < 0.0, 2.0 * math.pi, 0.0)
    declination = dr.asin(dr.sin(ecl_obliquity) * sin_ecl_longitude)

    # Local coordinates: zenith angle and azimuth
    gmst = 6.6974243242 + 0.0657098283 * n + dec_hours
    lmst = (gmst * 15.0 + F(loc.longitude)) * (math.pi / 180)
    latitude = F(loc.latitude) * (math.pi / 180)
    cos_latitude, sin_latitude = dr.cos(latitude), dr.sin(latitude)
    hour_angle = lmst - right_ascension
    cos_hour_angle = dr.cos(hour_angle)
    zenith = dr.acos(cos_latitude * cos_hour_angle * dr.cos(declination)
                     + dr.sin(declination) * sin_latitude)
    azimuth = atan2(-dr.sin(hour_angle),
                       dr.tan(declination) * cos_latitude - sin_latitude * cos_hour_angle)
    azimuth += dr.select(azimuth < 0.0, 2.0 * math.pi, 0.0)
    zenith += (EARTH_MEAN_RADIUS / ASTRONOMICAL_UNIT) * dr.sin(zenith)   # parallax
    return zenith, azimuth - math.pi
