"""Shadow maps: the depth of the nearest surface seen from a light, rasterized once per light.

=============== ======= ======= ================================================================
Parameter       Type    Default Meaning
=============== ======= ======= ================================================================
resolution      int     1024    texels per side of each map (a point light has six: a cube map)
bias            float   1.0     constant depth bias, in texels (world size of a texel at the depth)
slope_bias      float   1.5     slope-scaled bias, in texels per unit of tan θ (θ: surface normal
                                to light direction; tan θ capped at 10)
pcf             int     1       percentage-closer filtering over (2·pcf + 1)² texels; 0: one tap
=============== ======= ======= ================================================================

A point x with depth z (along the map's view axis) is lit by a texel of stored depth z_s when

    z − b ≤ z_s,   b = t(z)·(bias + slope_bias·tan θ·(1 + |o|)),   t(z) = 2 z tan(fov/2)/R (perspective)
                                                                    or  extent/R (orthographic),

with |o| the distance in texels of a PCF tap from the texel of x (a plane tilted by θ moves
by t·tan θ per texel, so farther taps need proportionally more bias), and its visibility is
the fraction of the PCF taps that pass. Too small a bias lets a surface
shadow itself between texel centres (acne); too large a bias detaches shadows from their
casters (peter-panning). Point lights use a cube map of six 90° views, spot lights one
perspective view of the cone (a cube map beyond 80°), directional lights an orthographic
view that covers the scene's bounding sphere.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt
from ..core.transform import Transform
from ..emitters.directional import DirectionalLight
from ..emitters.point import PointLight
from ..emitters.spot import SpotLight
from .transforms import View, orthographic_projection, perspective_projection, transform_points, viewport

CUBE_AXES = [((1, 0, 0), (0, 1, 0)), ((-1, 0, 0), (0, 1, 0)), ((0, 1, 0), (0, 0, 1)),
             ((0, -1, 0), (0, 0, 1)), ((0, 0, 1), (0, 1, 0)), ((0, 0, -1), (0, 1, 0))]


@dataclass(frozen=True)
class ShadowSettings:
    resolution: int = 1024
    bias: float = 1.0
    slope_bias: float = 1.5
    pcf: int = 1


def _look(origin, direction, up) -> np.ndarray:
    o = np.asarray(origin, np.float64)
    return np.asarray(Transform.lookat(o, o + np.asarray(direction, np.float64), up).matrix, np.float64)


def light_views(light, scene, resolution: int) -> tuple[list[View], list[float]]:
    """The views of a light's map(s) and each view's texel footprint factor (module docstring)."""
    center, radius = scene.bounding_sphere()
    radius = max(radius, 1e-3)
    R = resolution
    vp = viewport(R, R)
    if isinstance(light, DirectionalLight):
        d = np.asarray(light.direction, np.float64)
        up = (0, 1, 0) if abs(d[1]) < 0.9 else (1, 0, 0)
        m = _look(np.asarray(center) - d * 2.0 * radius, d, up)
        proj = orthographic_projection(1.0 / radius, 1.0 / radius, radius * 1e-3, 4.0 * radius)
        return [View(np.linalg.inv(m), proj, R, R, vp, True, radius * 1e-3, 4.0 * radius)], [2.0 * radius / R]
    if isinstance(light, SpotLight) and light.cutoff_angle < 80.0:
        pos = np.asarray(light.position, np.float64)
        to_world = np.eye(4)
        to_world[:3, :3] = np.linalg.inv(np.asarray(light.to_local))
        to_world[:3, 3] = pos
        near, far = _near_far(pos, center, radius)
        t = math.tan(math.radians(light.cutoff_angle))
        return [View(np.linalg.inv(to_world), perspective_projection(t, t, near), R, R, vp, False, near, far)], \
            [2.0 * t / R]
    if isinstance(light, (PointLight, SpotLight)):
        pos = np.asarray(light.position, np.float64)
        near, far = _near_far(pos, center, radius)
        views = [View(np.linalg.inv(_look(pos, a, up)), perspective_projection(1.0, 1.0, near), R, R, vp,
                      False, near, far) for a, up in CUBE_AXES]
        return views, [2.0 / R] * 6
    raise ValueError(f"shadow maps are made for point, spot and directional lights, not {type(light).__name__}")


def _near_far(pos, center, radius):
    far = float(np.linalg.norm(pos - np.asarray(center))) + radius
    return max(far * 1e-5, 1e-4), far * 1.01


class ShadowMap:
    """The depth maps of one light and the shadow test against them."""

    def __init__(self, light, scene, settings: ShadowSettings = ShadowSettings()):
        from .pipeline import rasterize  # cycle: raster.pipeline imports this module
        self.light, self.settings = light, settings
        self.views, self.texel = light_views(light, scene, settings.resolution)
        depths = []
        for v in self.views:
            frame = rasterize(scene, view=v, msaa=1)
            depths.append(frame.depth())
        self.depth = dr.concat(depths) if len(depths) > 1 else depths[0]
        dr.eval(self.depth)

    def face(self, p):
        """Index of the cube face that sees p (0 for single-view maps)."""
        if len(self.views) == 1:
            return dr.zeros(jt.UInt32, dr.width(p.x))
        d = p - jt.Array3f(*(float(c) for c in self.light.position))
        ax, ay, az = dr.abs(d.x), dr.abs(d.y), dr.abs(d.z)
        fx = dr.select(d.x > 0, 0, 1)
        fy = dr.select(d.y > 0, 2, 3)
        fz = dr.select(d.z > 0, 4, 5)
        return jt.UInt32(dr.select((ax >= ay) & (ax >= az), fx, dr.select(ay >= az, fy, fz)))

    def visibility(self, p, n_geo, to_light):
        """Fraction (jt.Float) of PCF taps in which p is lit; n_geo and to_light are unit vectors."""
        R, s = self.settings.resolution, self.settings
        f = self.face(p)
        clip = None
        texel = dr.zeros(jt.Float, dr.width(p.x))
        for k, v in enumerate(self.views):
            c = transform_points(v.world_to_clip, p)
            clip = c if clip is None else dr.select(f == k, c, clip)
            texel = dr.select(f == k, self.texel[k], texel)
        v0 = self.views[0]
        x, y, z_ndc, _ = v0.to_pixels(clip)           # all faces share the viewport
        z = v0.depth(z_ndc)
        footprint = texel * z if not v0.orthographic else texel
        cos = dr.clip(dr.abs(dr.dot(n_geo, to_light)), 1e-4, 1.0)
        tan = dr.minimum(dr.safe_sqrt(1.0 - cos * cos) / cos, 10.0)
        inside_map = (x >= 0) & (x < R) & (y >= 0) & (y < R) & (z_ndc > 0)
        ix, iy = jt.Int32(dr.floor(x)), jt.Int32(dr.floor(y))
        lit = dr.zeros(jt.Float, dr.width(p.x))
        taps = 0
        for dy in range(-s.pcf, s.pcf + 1):
            for dx in range(-s.pcf, s.pcf + 1):
                tx = dr.clip(ix + dx, 0, R - 1)
                ty = dr.clip(iy + dy, 0, R - 1)
                idx = jt.UInt32(f * (R * R)) + jt.UInt32(ty * R + tx)
                stored = dr.gather(jt.Float, self.depth, idx, inside_map)
                b = footprint * (s.bias + s.slope_bias * tan * (1.0 + math.hypot(dx, dy)))
                lit += dr.select(z - b <= stored, 1.0, 0.0)
                taps += 1
        return dr.select(inside_map, lit * (1.0 / taps), 1.0)
