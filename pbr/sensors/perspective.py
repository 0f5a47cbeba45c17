"""Perspective pinhole camera, with Mitsuba 3's parameters and conventions.

======================== ========= =========== =============================================
Parameter                Type      Default     Meaning
======================== ========= =========== =============================================
to_world                 transform identity    camera-to-world: a rotation and translation
                                               (scale factors are an error)
fov                      float     --          field of view in degrees, in (0, 180), along
                                               fov_axis (not with focal_length)
fov_axis                 string    x           axis of fov: x, y, diagonal, smaller or
                                               larger (any case)
focal_length             string    50mm        35 mm-equivalent focal length, '<x>mm' or
                                               '<x>' (the fov of the 36 × 24 mm film's
                                               diagonal), used when fov is absent
principal_point_offset_x float     0           shift of the image centre, in fractions of
                                               the film width
principal_point_offset_y float     0           shift of the image centre, in fractions of
                                               the film height
near_clip                float     0.01        distance of the near clip plane along the
                                               axis, > 0
far_clip                 float     10000       distance of the far clip plane, > near_clip
focus_distance           float     far_clip    read as Mitsuba's projective cameras do; no
                                               effect on a pinhole
film                     film      hdrfilm     the film (Mitsuba's default: hdrfilm of 768 ×
                                               576 pixels, Gaussian filter)
sampler                  sampler   independent the sampler (default: independent, 4 samples
                                               per pixel)
shutter_open             float     0           shutter opening time: camera rays' time is
                                               uniform in [open, close] (timed_sunsky)
shutter_close            float     0           shutter closing time, >= shutter_open
(medium)                 medium    none        the medium the sensor sits in (at most one)
======================== ========= =========== =============================================

Camera space is the frame (left, up, dir) = (+x, +y, +z) of ``to_world``. A point s on the
whole film ([0,1]², x right, y down) maps to the direction

    d ∝ ( tan(fov_x/2)·(1 - 2 s.x),  tan(fov_x/2)/aspect·(1 - 2 s.y),  1 ),  aspect = W/H,

and the ray starts where d crosses the near plane z = near_clip and ends at z = far_clip.
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..ray import Ray
from ..registry import register
from .base import SensorDirectionSample
from .projective import PerspectiveProjection


@register("sensor", "perspective")
class PerspectiveCamera(PerspectiveProjection):
    modes = ALL_MODES

    def __init__(self, props):
        super().__init__(props)
        self.mode = props.mode

    def sample_ray(self, film_pos, aperture_sample=None, active=True):
        sx, sy = self.film_point(film_pos)
        local = dr.normalize(jt.Array3f(self._tan_x * (1.0 - 2.0 * sx),
                                        self._tan_y * (1.0 - 2.0 * sy), 1.0))
        # Rotated as Mitsuba does (not renormalised): unit up to to_world's 1e-3 tolerance.
        r = self._rotation
        d = jt.Array3f(*(r[i][0] * local.x + r[i][1] * local.y + r[i][2] * local.z
                         for i in range(3)))
        # Distances along d to the clip planes z = near and z = far.
        inv_z = 1.0 / local.z
        near_t, far_t = self._clip[0] * inv_z, self._clip[1] * inv_z
        o = dr.fma(d, near_t, jt.Array3f(*self._origin))
        return Ray(o, d, far_t - near_t), self.mode.Spectrum(1.0)

    def sample_direction(self, it, sample=None, active=True):
        """-> (DirectionSample towards the pinhole, importance/pdf), as Mitsuba's
        PerspectiveCamera::sample_direction: ds.p is the pinhole, ds.d the unit direction from
        it.p to it, ds.uv the film position in crop pixels, pdf 1 (a delta position) and the
        weight W(ω)/dist², ω the camera-space direction to it.p. Points outside the clip range
        or outside the film get pdf 0 and weight 0."""
        ref = self.to_camera(it.p)
        active = jt.Bool(active) & (ref.z >= self._clip[0]) & (ref.z <= self._clip[1])
        # Invert sample_ray's map: ref ∝ (tan_x (1 - 2 s.x), tan_y (1 - 2 s.y), 1)
        sx = 0.5 * (1.0 - ref.x / (ref.z * self._tan_x))
        sy = 0.5 * (1.0 - ref.y / (ref.z * self._tan_y))
        fx = (sx - self._film_offset[0]) / self._film_scale[0]
        fy = (sy - self._film_offset[1]) / self._film_scale[1]
        active &= (fx >= 0) & (fx <= 1) & (fy >= 0) & (fy <= 1)
        dist = dr.norm(ref)
        inv_dist = dr.rcp(dist)
        n = dr.width(dist)
        zero = dr.zeros(jt.Float, n)     # + a number or a width-1 array (pbr.traverse): n lanes
        pos = jt.Array3f(*(c + zero for c in self._origin))
        r = self._rotation
        ds = SensorDirectionSample(pos, jt.Array3f(*(r[i][2] + zero for i in range(3))),
                                   (pos - it.p) * inv_dist, dist, dr.select(active, 1.0, 0.0),
                                   dr.full(jt.Bool, True, n), dr.zeros(jt.UInt32, n),
                                   uv=jt.Array2f(fx * self._crop_size[0], fy * self._crop_size[1]))
        weight = self.importance(ref * inv_dist) * dr.square(inv_dist)
        return ds, jt.Spectrum(dr.select(active, weight, 0.0))

    def __repr__(self):
        return (f"PerspectiveCamera(x_fov={self.x_fov:.6g}, near_clip={self.near_clip}, "
                f"far_clip={self.far_clip}, film={self.film!r}, sampler={self.sampler!r})")
