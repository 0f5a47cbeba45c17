"""The perspective projection that the ``perspective`` and ``thinlens`` cameras share.

Camera space is the frame (left, up, dir) = (+x, +y, +z) of ``to_world`` (a rotation and
translation). A point s on the whole film ([0,1]², x right, y down), shifted by the principal
point, lies on the plane z = 1 at

    ( tan(fov_x/2)·(1 - 2 s.x),  tan(fov_x/2)/aspect·(1 - 2 s.y),  1 ),  aspect = W/H.

The film's crop window covers the rectangle of area A' there; a pixel-uniform film sample has
density 1/A' on it, hence the importance 1/(A' cos³θ) of a pinhole (``importance``).
"""
from __future__ import annotations

import math

import drjit as dr
import numpy as np

from .. import jit as jt
from .base import Sensor, horizontal_fov


def rigid_motion_problem(m: np.ndarray) -> str | None:
    """Why the 4×4 matrix m is not a camera's to_world (a rotation and translation), or None."""
    rot = m[:3, :3]
    if np.abs(rot @ rot.T - np.eye(3)).max() > 1e-3:
        return ("to_world must be a rotation and translation: scale factors are not "
                f"allowed (linear part {rot.tolist()})")
    return None


class PerspectiveProjection(Sensor):
    """Field of view, principal point, clip planes and the film's window on the plane z = 1
    (Mitsuba's ProjectiveCamera with its perspective transform)."""

    def __init__(self, props):
        super().__init__(props)
        self._read_clip_planes(props)

        w, h = self.film.full_size
        self.x_fov = horizontal_fov(props, w / h)   # kept if the film is resized (as Mitsuba)
        self.principal_point_offset = (props.get_float("principal_point_offset_x", 0.0),
                                       props.get_float("principal_point_offset_y", 0.0))

        problem = rigid_motion_problem(self.to_world_matrix)
        if problem:
            props.error(problem)
        self._update_pose()
        self._update_film()

    def _update_pose(self):
        """The rotation and origin of to_world, as sample_ray reads them."""
        m = self.to_world_matrix
        self._rotation = m[:3, :3].tolist()
        self._origin = m[:3, 3].tolist()

    def _update_film(self):
        """The terms that depend on the film's size and crop, recomputed when it is resized
        (Mitsuba's update_camera_transforms: the x field of view stays, the aspect follows)."""
        (w, h), (cw, ch) = self.film.full_size, self.film.size
        self.aspect = w / h
        # film_pos (relative to the crop) → s on the whole film, shifted by the principal point.
        (ox, oy), (px, py) = self.film.crop_offset, self.principal_point_offset
        self._film_scale = (cw / w, ch / h)
        self._film_offset = (ox / w + px, oy / h + py)
        self._tan_x = math.tan(math.radians(0.5 * self.x_fov))
        self._tan_y = self._tan_x / self.aspect
        # The crop window on the plane z = 1 (before the principal point shift, as Mitsuba's
        # m_image_rect): x in tan_x·[1 - 2 s1.x, 1 - 2 s0.x], y likewise; area A'.
        s0 = (ox / w, oy / h)
        s1 = ((ox + cw) / w, (oy + ch) / h)
        self._image_rect = ((self._tan_x * (1.0 - 2.0 * s1[0]), self._tan_y * (1.0 - 2.0 * s1[1])),
                            (self._tan_x * (1.0 - 2.0 * s0[0]), self._tan_y * (1.0 - 2.0 * s0[1])))
        (x0, y0), (x1, y1) = self._image_rect
        self._normalization = 1.0 / ((x1 - x0) * (y1 - y0))
        self._crop_size = (cw, ch)

    def film_point(self, film_pos):
        """s on the whole film (shifted by the principal point) of a crop-relative film_pos."""
        sx = dr.fma(film_pos.x, self._film_scale[0], self._film_offset[0])
        sy = dr.fma(film_pos.y, self._film_scale[1], self._film_offset[1])
        return sx, sy

    def importance(self, local_d):
        """W(ω) of a unit camera-space direction: 1/(A' cos³θ) inside the crop's cone, else 0.

        A pixel-uniform film sample has density 1/A' on the plane z = 1; a point P there is at
        distance 1/cos θ and seen at angle θ, so dω = cos³θ dA and the solid-angle density is
        1/(A' cos³θ) (Mitsuba's PerspectiveCamera::importance).
        """
        ct = local_d.z
        inv_ct = dr.rcp(ct)
        px, py = local_d.x * inv_ct, local_d.y * inv_ct
        (x0, y0), (x1, y1) = self._image_rect
        valid = (ct > 0) & (px >= x0) & (px <= x1) & (py >= y0) & (py <= y1)
        return dr.select(valid, self._normalization * inv_ct * inv_ct * inv_ct, 0.0)

    def to_camera(self, p):
        """World point p in camera space (to_world is a rotation and translation)."""
        r, o = self._rotation, self._origin
        q = [p.x - o[0], p.y - o[1], p.z - o[2]]
        return jt.Array3f(*(r[0][i] * q[0] + r[1][i] * q[1] + r[2][i] * q[2] for i in range(3)))
