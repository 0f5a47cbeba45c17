"""Thin-lens camera: a perspective camera with a circular aperture (Mitsuba's `thinlens`).

=============== ========= =========== ======================================================
Parameter       Type      Default     Meaning
=============== ========= =========== ======================================================
to_world        transform identity    camera-to-world: a rotation and translation
aperture_radius float     (required)  lens radius, >= 0 (0 becomes 2^-24, with a warning)
focus_distance  float     far_clip    distance of the plane in focus, > 0
fov             float     --          field of view in degrees, in (0, 180), along fov_axis
                                      (not with focal_length)
fov_axis        string    x           axis of fov: x, y, diagonal, smaller or larger (any
                                      case)
focal_length    string    50mm        35 mm-equivalent focal length, '<x>mm' or '<x>' (the
                                      fov of the 36 × 24 mm film's diagonal), used when fov
                                      is absent
near_clip       float     0.01        distance of the near clip plane along the axis, > 0
far_clip        float     10000       distance of the far clip plane, > near_clip
film            film      hdrfilm     the film (Mitsuba's default: hdrfilm of 768 × 576
                                      pixels, Gaussian filter)
sampler         sampler   independent the sampler (default: independent, 4 samples per
                                      pixel)
shutter_open    float     0           shutter opening time: camera rays' time is uniform
                                      in [open, close] (only timed_sunsky reads it)
shutter_close   float     0           shutter closing time, >= shutter_open
(medium)        medium    none        the medium the sensor sits in (at most one)
=============== ========= =========== ======================================================

Field of view, film and clip planes are the perspective camera's (pbr.sensors.projective).
A film point s aims at the point on the focal plane z = focus_distance (camera space)

    f = focus_distance · ( tan(fov_x/2)·(1 - 2 s.x),  tan(fov_x/2)/aspect·(1 - 2 s.y),  1 ),

and the ray leaves a point a = aperture_radius · (uniform disk sample) of the lens plane
z = 0 towards it, d = normalize(f - a). Points on the focal plane are sharp; the blur
grows with the distance from it. As for the pinhole, the ray starts where it crosses
z = near_clip and ends at z = far_clip.
"""
from __future__ import annotations

import warnings

import drjit as dr

from .. import jit as jt
from .. import warp
from ..core.spectrum import ALL_MODES
from ..ray import Ray
from ..registry import register
from .base import SensorDirectionSample
from .projective import PerspectiveProjection

SMALLEST_APERTURE = 2.0 ** -24   # Mitsuba's replacement for a zero radius (float epsilon)


@register("sensor", "thinlens")
class ThinLensCamera(PerspectiveProjection):
    modes = ALL_MODES

    def __init__(self, props):
        self.mode = props.mode
        for name in ("principal_point_offset_x", "principal_point_offset_y"):
            if props.has(name):
                props.error(f"thinlens takes no '{name}' (only the perspective camera has one)")
        super().__init__(props)
        self.aperture_radius = props.get_float("aperture_radius", min=0.0)
        if self.aperture_radius == 0.0:
            warnings.warn(f"{props.location}: thinlens aperture_radius 0 is replaced by "
                          f"{SMALLEST_APERTURE:g} (as Mitsuba); use 'perspective' for a pinhole",
                          stacklevel=2)
            self.aperture_radius = SMALLEST_APERTURE
        self.focus_distance = props.get_float("focus_distance", self.far_clip,
                                              min=0.0, min_exclusive=True)

    def sample_ray(self, film_pos, aperture_sample=None, active=True):
        if aperture_sample is None:
            raise ValueError("thinlens samples its aperture: it needs an aperture sample")
        sx, sy = self.film_point(film_pos)
        fd = self.focus_distance
        a = warp.square_to_uniform_disk_concentric(aperture_sample) * self.aperture_radius
        local = dr.normalize(jt.Array3f(dr.fma(self._tan_x * fd, 1.0 - 2.0 * sx, -a.x),
                                        dr.fma(self._tan_y * fd, 1.0 - 2.0 * sy, -a.y), fd))
        r, c = self._rotation, self._origin
        d = jt.Array3f(*(r[i][0] * local.x + r[i][1] * local.y + r[i][2] * local.z
                         for i in range(3)))
        lens = jt.Array3f(*(dr.fma(r[i][0], a.x, dr.fma(r[i][1], a.y, c[i])) for i in range(3)))
        # Distances along d from the lens plane z = 0 to the clip planes z = near and z = far.
        inv_z = 1.0 / local.z
        near_t, far_t = self._clip[0] * inv_z, self._clip[1] * inv_z
        return Ray(dr.fma(d, near_t, lens), d, far_t - near_t), self.mode.Spectrum(1.0)

    def sample_direction(self, it, sample=None, active=True):
        """Mitsuba's ThinLensCamera::sample_direction: a lens point a (uniform disk, from
        ``sample``), the unit direction ω from a to it.p in camera space, and the film
        position of the focal-plane point a + ω·focus_distance/cos θ. Weight W(ω)/|it.p − a|²
        (the pinhole's importance, not divided by the lens density), pdf
        |it.p − a|²/(π R² cos θ); 0 outside the clip range or the film."""
        if sample is None:
            raise ValueError("thinlens samples its aperture: it needs a sample")
        ref = self.to_camera(it.p)
        active = jt.Bool(active) & (ref.z >= self._clip[0]) & (ref.z <= self._clip[1])
        a = warp.square_to_uniform_disk_concentric(sample) * self.aperture_radius
        local = jt.Array3f(ref.x - a.x, ref.y - a.y, ref.z)
        dist = dr.norm(local)
        inv_dist = dr.rcp(dist)
        local = local * inv_dist
        ct = local.z
        inv_ct = dr.rcp(ct)
        # the focal-plane point's film position, s ∝ (tan_x (1 - 2 s.x), tan_y (1 - 2 s.y), 1)
        fd = self.focus_distance
        fx, fy = dr.fma(local.x, fd * inv_ct, a.x), dr.fma(local.y, fd * inv_ct, a.y)
        sx = 0.5 * (1.0 - fx / (fd * self._tan_x))
        sy = 0.5 * (1.0 - fy / (fd * self._tan_y))
        px = (sx - self._film_offset[0]) / self._film_scale[0]
        py = (sy - self._film_offset[1]) / self._film_scale[1]
        valid = active & (ct > 0) & (px >= 0) & (px <= 1) & (py >= 0) & (py <= 1)
        valid &= (fd >= self._clip[0]) & (fd <= self._clip[1])   # the projection's depth in [0, 1]
        n = dr.width(dist)
        r, c = self._rotation, self._origin
        lens = jt.Array3f(*(dr.fma(r[i][0], a.x, dr.fma(r[i][1], a.y, c[i])) for i in range(3)))
        pdf = dr.select(valid, dist * dist * inv_ct / (dr.pi * self.aperture_radius ** 2), 0.0)
        zero = dr.zeros(jt.Float, n)     # + a number or a width-1 array (pbr.traverse): n lanes
        ds = SensorDirectionSample(lens, jt.Array3f(*(r[i][2] + zero for i in range(3))),
                                   (lens - it.p) * inv_dist, dist, pdf, dr.zeros(jt.Bool, n),
                                   dr.zeros(jt.UInt32, n),
                                   uv=jt.Array2f(px * self._crop_size[0], py * self._crop_size[1]))
        weight = self._normalization * inv_ct * inv_ct * inv_ct * dr.square(inv_dist)
        return ds, jt.Spectrum(dr.select(valid, weight, 0.0))

    def __repr__(self):
        return (f"ThinLensCamera(x_fov={self.x_fov:.6g}, aperture_radius={self.aperture_radius}, "
                f"focus_distance={self.focus_distance}, near_clip={self.near_clip}, "
                f"far_clip={self.far_clip}, film={self.film!r}, sampler={self.sampler!r})")
