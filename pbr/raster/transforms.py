"""Model, view and projection: world points to clip space, the near-plane clip, the divide and the viewport.

Camera space is Mitsuba's: the frame (left, up, dir) = (+x, +y, +z) of the sensor's
``to_world``; the view matrix V is its inverse. The model matrix is the identity: pbr's
shapes hold world-space vertices (spheres and disks are tessellated in world space).

Projections map camera space to clip space (x_c, y_c, z_c, w) with the image's +x right
and +y down after the divide, and a depth z_ndc = z_c/w that keeps float32's relative
precision where it matters:

    perspective:   (x_c, y_c, z_c, w) = (−x/tan_x, −y/tan_y, near, z),        z_ndc = near/z
    orthographic:  (x_c, y_c, z_c, w) = (−x·s_x, −y·s_y, (z − near)/(far − near), 1)

The perspective depth is *reversed* (1 on the near plane, falling as near/z: equal relative
precision at every distance); the orthographic one is forward and linear (0 on the near
plane). The near plane is, in clip space where clipping is linear, w − z_c ≥ 0
(perspective) or z_c ≥ 0 (orthographic); the far plane, z_ndc ≥ near/far or ≤ 1, is
applied per sample. The viewport maps ndc to pixels of the crop window, as the sensors do:

    pixel_x = ((1 + x_ndc)/2 − ppx)·W − ox,    pixel_y = ((1 + y_ndc)/2 − ppy)·H − oy.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt
from ..sensors.orthographic import OrthographicCamera
from ..sensors.projective import PerspectiveProjection


def perspective_projection(tan_x: float, tan_y: float, near: float) -> np.ndarray:
    """4×4 camera → clip, reversed infinite depth (module docstring)."""
    return np.array([[-1.0 / tan_x, 0, 0, 0],
                     [0, -1.0 / tan_y, 0, 0],
                     [0, 0, 0, near],
                     [0, 0, 1, 0]], np.float64)


def orthographic_projection(scale_x: float, scale_y: float, near: float, far: float) -> np.ndarray:
    return np.array([[-scale_x, 0, 0, 0],
                     [0, -scale_y, 0, 0],
                     [0, 0, 1.0 / (far - near), -near / (far - near)],
                     [0, 0, 0, 1]], np.float64)


@dataclass
class View:
    """World → clip → pixels for one camera (or one face of a light's shadow map)."""
    view: np.ndarray          # 4×4 world → camera
    projection: np.ndarray    # 4×4 camera → clip
    width: int                # pixels of the target (the crop window for sensors)
    height: int
    viewport: tuple           # (a_x, b_x, a_y, b_y): pixel = a·ndc + b
    orthographic: bool
    near: float
    far: float
    depth_scale: float = 1.0  # world length of one camera-space unit along z

    @property
    def world_to_clip(self) -> np.ndarray:
        return self.projection @ self.view

    @property
    def reversed_depth(self) -> bool:
        """Nearer is a larger z_ndc (perspective) rather than a smaller one (orthographic)."""
        return not self.orthographic

    @property
    def z_range(self) -> tuple[float, float]:
        """The z_ndc of samples between the near and far planes."""
        return (0.0, 1.0) if self.orthographic else (self.near / self.far, 1.0)

    def near_distance(self, clip):
        """Signed distance-like value to the near plane in clip space (≥ 0: in front)."""
        return clip.z if self.orthographic else clip.w - clip.z

    def depth(self, z_ndc):
        """Camera-space z (distance along the view axis, world units) of a depth value."""
        if self.orthographic:
            z = self.near + z_ndc * (self.far - self.near)
        else:
            z = self.near / z_ndc
        return z * self.depth_scale

    def to_pixels(self, clip):
        """Perspective divide and viewport: clip (jt.Array4f) → (x, y, z_ndc, 1/w)."""
        inv_w = 1.0 / clip.w
        ax, bx, ay, by = self.viewport
        return (dr.fma(clip.x * inv_w, ax, bx), dr.fma(clip.y * inv_w, ay, by), clip.z * inv_w, inv_w)


def viewport(full_w: int, full_h: int, crop=(0, 0), principal_point=(0.0, 0.0)) -> tuple:
    (ox, oy), (px, py) = crop, principal_point
    return (0.5 * full_w, (0.5 - px) * full_w - ox, 0.5 * full_h, (0.5 - py) * full_h - oy)


def camera_view(sensor) -> View:
    """The View of a pbr ``perspective`` or ``orthographic`` sensor, for its crop window."""
    film = sensor.film
    (W, H), (w, h), crop = film.full_size, film.size, film.crop_offset
    to_world = sensor.to_world_matrix
    view = np.linalg.inv(to_world)
    if isinstance(sensor, PerspectiveProjection):      # perspective, thinlens (as a pinhole)
        tan_x = math.tan(math.radians(0.5 * sensor.x_fov))
        proj = perspective_projection(tan_x, tan_x / sensor.aspect, sensor.near_clip)
        vp = viewport(W, H, crop, sensor.principal_point_offset)
        return View(view, proj, w, h, vp, False, sensor.near_clip, sensor.far_clip)
    if isinstance(sensor, OrthographicCamera):
        proj = orthographic_projection(1.0, sensor.aspect, sensor.near_clip, sensor.far_clip)
        return View(view, proj, w, h, viewport(W, H, crop), True, sensor.near_clip, sensor.far_clip,
                    float(np.linalg.norm(to_world[:3, 2])))
    raise ValueError(f"pbr.raster renders perspective and orthographic sensors, not {type(sensor).__name__}")


def transform_points(m: np.ndarray, p) -> "jt.Array4f":
    """m · (p, 1) for a Python-constant 4×4 matrix and jt.Array3f points."""
    rows = [dr.fma(float(m[i, 0]), p.x, dr.fma(float(m[i, 1]), p.y, dr.fma(float(m[i, 2]), p.z, float(m[i, 3]))))
            for i in range(4)]
    return jt.Array4f(*rows)


def clip_near(view: View, c0, c1, c2):
    """Sutherland–Hodgman clip of triangles (clip-space vertices c0, c1, c2) against the near plane.

    Returns (count, q) with count ∈ {0, 3, 4} polygon vertices per lane and q the four
    polygon vertices as barycentric weights (jt.Array3f) of the input vertices; the polygon
    is the fan (q0, q1, q2), (q0, q2, q3)."""
    n = dr.width(c0.x)
    d = [view.near_distance(c) for c in (c0, c1, c2)]
    e = [jt.Array3f(1, 0, 0), jt.Array3f(0, 1, 0), jt.Array3f(0, 0, 1)]
    q = [dr.zeros(jt.Array3f, n) for _ in range(4)]
    count = dr.zeros(jt.UInt32, n)

    def emit(mask, v, q, count):
        for k in range(4):
            q[k] = dr.select(mask & (count == k), v, q[k])
        return q, dr.select(mask, count + 1, count)

    for i in range(3):
        j = (i + 1) % 3
        in_i, in_j = d[i] >= 0, d[j] >= 0
        q, count = emit(in_i, e[i], q, count)
        t = d[i] / (d[i] - d[j])              # where the edge crosses the plane
        q, count = emit(in_i ^ in_j, dr.fma(e[j] - e[i], t, e[i]), q, count)
    return count, q
