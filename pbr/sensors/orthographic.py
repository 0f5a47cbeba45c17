"""Orthographic camera, with Mitsuba 3's parameters and conventions.

============== ========= =========== =======================================================
Parameter      Type      Default     Meaning
============== ========= =========== =======================================================
to_world       transform identity    camera-to-world; its scale sets the extent of the view
near_clip      float     0.01        distance of the near clip plane along the axis, > 0
far_clip       float     10000       distance of the far clip plane, > near_clip
focus_distance float     far_clip    read as Mitsuba's projective cameras do; no effect
film           film      hdrfilm     the film (Mitsuba's default: hdrfilm of 768 × 576
                                     pixels, Gaussian filter)
sampler        sampler   independent the sampler (default: independent, 4 samples per pixel)
shutter_open   float     0           shutter opening time: camera rays' time is uniform
                                     in [open, close] (only timed_sunsky reads it)
shutter_close  float     0           shutter closing time, >= shutter_open
(medium)       medium    none        the medium the sensor sits in (at most one)
============== ========= =========== =======================================================

Parallel rays along camera +z. A point s on the whole film ([0,1]², x right, y down)
maps to the camera-space point on the near plane

    p = ( 1 - 2 s.x,  (1 - 2 s.y) / aspect,  near_clip ),   aspect = W/H,

so the view spans [-1,1] × [-1/aspect, 1/aspect] before ``to_world``, which may scale it
(that is how the extent of the view is chosen). The ray starts at to_world·p, runs along
normalize(to_world·(0,0,1)) and ends after far_clip - near_clip.
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..ray import Ray
from ..registry import register
from .base import Sensor


@register("sensor", "orthographic")
class OrthographicCamera(Sensor):
    modes = ALL_MODES

    def __init__(self, props):
        super().__init__(props)
        self.mode = props.mode
        self._read_clip_planes(props)
        self._update_film()
        problem = self._update_pose()
        if problem:
            props.error(problem)

    def _update_pose(self) -> str | None:
        """The terms sample_ray reads of to_world (also pbr.traverse's); what is wrong with it."""
        m = self.to_world_matrix
        axis = m[:3, 2]
        length = float((axis ** 2).sum() ** 0.5)
        if length == 0:
            return "to_world collapses the viewing direction (its z axis is zero)"
        self._matrix = m[:3, :4].tolist()
        self._direction = (axis / length).tolist()
        return None

    def _update_film(self):
        """The terms that depend on the film's size and crop, recomputed when it is resized
        (Mitsuba's update_camera_transforms)."""
        (w, h), (cw, ch), (ox, oy) = self.film.full_size, self.film.size, self.film.crop_offset
        self.aspect = w / h
        # film_pos (relative to the crop) → s on the whole film
        self._film_scale = (cw / w, ch / h)
        self._film_offset = (ox / w, oy / h)

    def sample_ray(self, film_pos, aperture_sample=None, active=True):
        sx = dr.fma(film_pos.x, self._film_scale[0], self._film_offset[0])
        sy = dr.fma(film_pos.y, self._film_scale[1], self._film_offset[1])
        x = 1.0 - 2.0 * sx
        y = (1.0 - 2.0 * sy) * (1.0 / self.aspect)
        m = self._matrix
        near, far = self._clip
        o = jt.Array3f(*(m[i][0] * x + m[i][1] * y + (m[i][2] * near + m[i][3])
                         for i in range(3)))
        n = dr.width(o)
        d = jt.Array3f(*(_full(c, n) for c in self._direction))
        return Ray(o, d, _full(far - near, n)), self.mode.Spectrum(1.0)

    def __repr__(self):
        return (f"OrthographicCamera(near_clip={self.near_clip}, far_clip={self.far_clip}, "
                f"film={self.film!r}, sampler={self.sampler!r})")


def _full(c, n: int):
    """c in n lanes: a Python float, or a width-1 kernel input (pbr.traverse), sign of zero kept."""
    return dr.gather(jt.Float, c, dr.zeros(jt.UInt32, n)) if dr.is_array_v(c) else dr.full(jt.Float, c, n)
