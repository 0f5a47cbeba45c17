"""Sensor interface: turns a position on the film into a camera ray."""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from ..core import load_dict
from ..film import HDRFilm
from ..interaction import DirectionSample
from ..samplers import IndependentSampler


@dataclass
class SensorDirectionSample(DirectionSample):
    """A direction from a reference point to the sensor (Mitsuba's DirectionSample3f from
    Sensor::sample_direction): p on the sensor, d from the reference point towards p, and
    the film position it projects to."""
    uv: object = None    # jt.Array2f, film position in crop pixels (x right, y down)


class Sensor:
    """A camera with its film and sampler. Defaults, as Mitsuba 3: an hdrfilm (768×576,
    Gaussian filter) and an independent sampler with 4 samples per pixel."""

    film: HDRFilm
    sampler: IndependentSampler
    to_world: object  # Transform
    medium = None     # Medium around the sensor (None: vacuum)

    def __init__(self, props):
        self.id = props.id
        self.to_world = props.get_transform("to_world")
        # Read as Mitsuba does; an interval gives each camera ray a time in it (pbr.renderer.
        # shutter_time), which only timed_sunsky reads: pbr's scenes are otherwise static.
        shutter_open = props.get_float("shutter_open", 0.0)
        shutter_close = props.get_float("shutter_close", 0.0)
        if shutter_open > shutter_close:
            props.error(f"shutter_open ({shutter_open}) must not exceed shutter_close ({shutter_close})")
        self.shutter_open, self.shutter_close = shutter_open, shutter_close   # (timed_sunsky checks them)
        self.film = self._child(props, "film", {"type": "hdrfilm"})
        self.sampler = self._child(props, "sampler", {"type": "independent", "sample_count": 4})
        # The medium the camera sits in (Mitsuba's Endpoint: at most one medium child)
        media = props.get_objects("medium")
        if len(media) > 1:
            props.error(f"only a single medium can be specified per sensor, got {len(media)}")
        self.medium = media[0] if media else None

    def _read_clip_planes(self, props):
        """near_clip and far_clip (0 < near < far), and focus_distance, read as Mitsuba's
        ProjectiveCamera reads them (only thinlens has a focal plane that uses it)."""
        self.near_clip = props.get_float("near_clip", 1e-2, min=0.0, min_exclusive=True)
        self.far_clip = props.get_float("far_clip", 1e4)
        if not self.far_clip > self.near_clip:
            props.error(f"far_clip {self.far_clip} must be greater than near_clip {self.near_clip}")
        self._clip = (self.near_clip, self.far_clip)     # as kernels read them (kernel inputs under pbr.traverse)
        props.get_float("focus_distance", self.far_clip)

    @staticmethod
    def _child(props, category: str, default: dict):
        children = props.get_objects(category)
        if len(children) > 1:
            props.error(f"a sensor takes one {category}, got {len(children)}")
        if children:
            return children[0]
        return load_dict(default, mode=props.mode)

    @property
    def to_world_matrix(self) -> np.ndarray:
        return np.asarray(self.to_world.matrix, dtype=np.float64)

    def sample_time(self, rng):
        """A ray's time: uniform in the shutter interval, one draw of ``rng`` (Mitsuba's
        shutter_open + ξ · shutter_open_time); None, with no draw, where the shutter is an
        instant (pbr's static scenes)."""
        open_time = self.shutter_close - self.shutter_open
        if not open_time > 0:
            return None
        return self.shutter_open + rng.next_float32() * open_time

    def sample_ray(self, film_pos, aperture_sample=None, active=True):
        """(Ray, weight) through ``film_pos`` (jt.Array2f in [0,1]², x right, y down, relative
        to the crop window). The ray has unit direction and ends at the far clip plane;
        the weight is 1 (an RGB pinhole)."""
        raise NotImplementedError

    def sample_direction(self, it, sample=None, active=True):
        """-> (SensorDirectionSample, importance/pdf as jt.Spectrum) connecting the point
        ``it`` to the sensor (for light tracing); unoccluded."""
        raise NotImplementedError(f"sensor {type(self).__name__} cannot be sampled from a point "
                                  "(Mitsuba's Sensor::sample_direction)")


_FLOAT = re.compile(r"[ \t]*[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?[ \t]*")
FILM_DIAGONAL_35MM = math.hypot(36.0, 24.0)  # mm


def parse_focal_length(props, text: str) -> float:
    """'50mm' or '50' → 50.0 (millimetres of 35 mm film)."""
    number = text[:-2] if text.endswith("mm") else text
    if not _FLOAT.fullmatch(number):
        props.error(f"focal_length {text!r} is not of the form '<x>mm' with a number <x>")
    value = float(number)
    if not (0 < value < math.inf):
        props.error(f"focal_length {text!r} must be positive")
    return value


FOV_AXES = ("x", "y", "diagonal", "smaller", "larger")


def horizontal_fov(props, aspect: float) -> float:
    """The x field of view in degrees from ``fov``/``fov_axis`` or ``focal_length``."""
    if props.has("fov") and props.has("focal_length"):
        props.error("give either 'fov' or 'focal_length', not both")
    if props.has("fov"):
        fov = props.get_float("fov")
        if not 0.0 < fov < 180.0:
            props.error(f"fov {fov} must lie strictly between 0 and 180 degrees")
        axis = props.get_string("fov_axis", "x").lower()   # Mitsuba ignores case
        if axis not in FOV_AXES:
            props.error(f"fov_axis {axis!r} must be one of {', '.join(FOV_AXES)}")
        if axis == "smaller":
            axis = "y" if aspect > 1 else "x"
        elif axis == "larger":
            axis = "x" if aspect > 1 else "y"
    else:
        # 35 mm equivalent: the focal length gives the fov of the 36×24 mm film's diagonal.
        f = parse_focal_length(props, props.get_string("focal_length", "50mm"))
        fov = 2.0 * math.degrees(math.atan(FILM_DIAGONAL_35MM / (2.0 * f)))
        axis = "diagonal"

    half_tan = math.tan(math.radians(0.5 * fov))
    if axis == "x":
        x_half_tan = half_tan
    elif axis == "y":
        x_half_tan = half_tan * aspect
    else:  # diagonal: tan_x² + (tan_x/aspect)² = tan_diag²
        x_half_tan = half_tan / math.sqrt(1.0 + 1.0 / aspect ** 2)
    x_fov = 2.0 * math.degrees(math.atan(x_half_tan))
    if not 0.0 < x_fov < 180.0:
        props.error(f"the horizontal field of view {x_fov} must lie strictly between 0 and 180 degrees")
    return x_fov
