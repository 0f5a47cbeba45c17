"""uv footprints of a pixel at any surface point, from the camera's ray differentials (pbrt-v4).

As pbrt-v4's CameraBase::Approximate_dp_dxy and SurfaceInteraction::ComputeDifferentials, a
point p is given the footprint of the camera ray through it: the rays one pixel over in x and
in y (from the camera's origin with the direction changed by one pixel, or, orthographic,
from the origin moved by one pixel) meet the tangent plane of p at p + ∂p/∂x and p + ∂p/∂y,
scaled by max(1/8, 1/√spp) (a pixel's samples share its footprint). pbrt-v4 applies the
smallest differential over the film to every point; pbr uses the pinhole's exact differential
at p's own film position, so that at a camera ray's first hit ∂p/∂x, ∂p/∂y are the ray
differentials of that hit; after reflections they are the approximation pbrt-v4 uses for
every bounce. The uv derivatives solve ∂p/∂x = ∂p/∂u·∂u/∂x + ∂p/∂v·∂v/∂x in the
least-squares sense:

    [∂u/∂x ∂v/∂x]ᵀ = (JᵀJ)⁻¹ Jᵀ ∂p/∂x,   J = [∂p/∂u ∂p/∂v].

`bitmap` textures with filter_type 'trilinear' or 'ewa' read the result from ``si.duv_dxy``
(see pbr.textures.bitmap); ``attach(si, camera_differentials(sensor), spp)`` sets it.
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt


@dataclass
class CameraDifferentials:
    """Per-pixel steps of a camera's rays in its local frame (that of ``to_world``)."""
    to_world: np.ndarray      # 4×4 sensor to_world
    orthographic: bool
    step_x: np.ndarray        # (3,) change per pixel in x of the local ray direction at z = 1
    step_y: np.ndarray        #      (perspective) or of the local ray origin (orthographic)
    origin_step: float = 0.0  # thin lens: Mitsuba's offset rays start step·near_clip over


def camera_differentials(sensor) -> CameraDifferentials:
    """The pixel steps of a perspective or orthographic sensor (its whole film's pixels)."""
    from ..sensors.orthographic import OrthographicCamera  # lean start-up: the camera plugins load by scene
    from ..sensors.thinlens import ThinLensCamera
    W, H = sensor.film.full_size
    m = np.asarray(sensor.to_world_matrix, np.float64)
    if isinstance(sensor, OrthographicCamera):    # local origin (1 − 2 s.x, (1 − 2 s.y)/aspect, near)
        return CameraDifferentials(m, True, np.array([-2.0 / W, 0, 0]), np.array([0, -2.0 / (sensor.aspect * H), 0]))
    tan_x = np.tan(np.radians(0.5 * sensor.x_fov))   # local direction (tan_x(1 − 2 s.x), tan_y(1 − 2 s.y), 1)
    return CameraDifferentials(m, False, np.array([-2.0 * tan_x / W, 0, 0]),
                               np.array([0, -2.0 * tan_x / sensor.aspect / H, 0]),
                               float(sensor.near_clip) if isinstance(sensor, ThinLensCamera) else 0.0)


def _apply(m, v, w):
    return jt.Array3f(*(dr.fma(float(m[i, 0]), v.x, dr.fma(float(m[i, 1]), v.y,
                                                          dr.fma(float(m[i, 2]), v.z, float(m[i, 3]) * w)))
                        for i in range(3)))


def dp_dxy(cd: CameraDifferentials, p, n, spp: int = 1):
    """(∂p/∂x, ∂p/∂y) at world points p with geometric normals n (module docstring)."""
    inv = np.linalg.inv(cd.to_world)
    pc = _apply(inv, p, 1.0)
    nc = _apply(np.c_[cd.to_world[:3, :3].T, np.zeros(3)], n, 0.0)      # normals by the inverse transpose
    scale = max(0.125, 1.0 / np.sqrt(spp))
    out = []
    for step in (cd.step_x, cd.step_y):
        st = jt.Array3f(*(float(c) for c in step))
        if cd.orthographic:          # origin moved by st, direction +z: q = pc + st + t z on the plane
            t = -dr.dot(nc, st) / nc.z
            dq = st + jt.Array3f(0.0, 0.0, 1.0) * t
        else:                        # direction pc/pc.z + st from the origin: q = t·(pc/pc.z + st)
            d = pc / pc.z + st
            t = dr.dot(nc, pc) / dr.dot(nc, d)
            dq = d * t - pc
        dq = dr.select(dr.isfinite(dq.x) & dr.isfinite(dq.y) & dr.isfinite(dq.z), dq, 0.0)
        out.append(_apply(cd.to_world, dq * scale, 0.0))
    return out[0], out[1]


def uv_derivatives(dp_du, dp_dv, dpdx, dpdy):
    """(∂uv/∂x, ∂uv/∂y) by least squares (module docstring), clamped to ±1e8, 0 where singular."""
    a00, a01, a11 = dr.dot(dp_du, dp_du), dr.dot(dp_du, dp_dv), dr.dot(dp_dv, dp_dv)
    det = a00 * a11 - a01 * a01
    inv = dr.select(dr.isfinite(1.0 / det) & (det != 0), 1.0 / det, 0.0)
    out = []
    for dp in (dpdx, dpdy):
        b0, b1 = dr.dot(dp_du, dp), dr.dot(dp_dv, dp)
        du = dr.clip((a11 * b0 - a01 * b1) * inv, -1e8, 1e8)
        dv = dr.clip((a00 * b1 - a01 * b0) * inv, -1e8, 1e8)
        out.append(jt.Array2f(dr.select(dr.isfinite(du), du, 0.0), dr.select(dr.isfinite(dv), dv, 0.0)))
    return out[0], out[1]


def attach(si, cd: CameraDifferentials, spp: int = 1):
    """Set si.duv_dxy = (∂uv/∂x, ∂uv/∂y) at a surface interaction (the hook `bitmap` reads)."""
    dpdx, dpdy = dp_dxy(cd, si.p, si.n, spp)
    si.duv_dxy = uv_derivatives(si.dp_du, si.dp_dv, dpdx, dpdy)
    return si


def camera_footprint(scene):
    """(CameraDifferentials, spp) of the scene's first sensor, or None if it is neither a
    perspective nor an orthographic camera (then bitmaps filter bilinearly)."""
    from ..sensors.orthographic import OrthographicCamera  # lean start-up: the camera plugins load by scene
    from ..sensors.projective import PerspectiveProjection
    cam = scene.sensors[0]
    if not isinstance(cam, (PerspectiveProjection, OrthographicCamera)):   # perspective, thinlens
        return None
    return camera_differentials(cam), int(cam.sampler.sample_count)


def offset_rays(cd: CameraDifferentials, ray, spp: int = 1):
    """Mitsuba's ray differentials of a camera ray, scaled as its SamplingIntegrator scales
    them (RayDifferential::scale_differential by 1/√spp): ((o_x, d_x), (o_y, d_y)) with

        perspective   o_x = o,  d_x = d + (R normalize(d_loc/d_loc.z + step_x) − d)/√spp
        thin lens     the same d_x, o_x = o + R step_x near_clip/√spp
        orthographic  o_x = o + R step_x/√spp,  d_x = d

    (R the sensor's to_world on vectors, d_loc the ray's direction in the sensor frame). The
    thin lens's d_x is normalize(focus point one pixel over − lens point), which is the
    pinhole's formula for the ray's direction; its origins are those of Mitsuba 3.9.1's
    wheel, one near-plane pixel step from o (its source sets o_x = o)."""
    inv = np.linalg.inv(cd.to_world)
    s = 1.0 / np.sqrt(spp)
    out = []
    for step in (cd.step_x, cd.step_y):
        st = jt.Array3f(*(float(c) for c in step))
        if cd.orthographic:
            out.append((ray.o + _apply(cd.to_world, st, 0.0) * s, jt.Array3f(ray.d)))
        else:
            d_loc = _apply(inv, ray.d, 0.0)
            d_off = _apply(cd.to_world, dr.normalize(d_loc / d_loc.z + st), 0.0)
            o = ray.o + _apply(cd.to_world, st, 0.0) * (cd.origin_step * s) if cd.origin_step else jt.Array3f(ray.o)
            out.append((o, dr.fma(d_off - ray.d, s, ray.d)))
    return out[0], out[1]


def ray_uv_partials(si, cd: CameraDifferentials, ray, spp: int = 1):
    """(∂uv/∂x, ∂uv/∂y) at the hit si of a camera ray, as Mitsuba's
    SurfaceInteraction::compute_uv_partials: the offset rays (offset_rays) meet the
    tangent plane n·q = n·p at q_x, q_y; ∂p/∂x = q_x − p, ∂p/∂y = q_y − p, then the least
    squares of uv_derivatives."""
    dps = []
    for o, d in offset_rays(cd, ray, spp):
        t = (dr.dot(si.n, si.p) - dr.dot(si.n, o)) / dr.dot(si.n, d)
        dps.append(dr.fma(d, t, o) - si.p)
    return uv_derivatives(si.dp_du, si.dp_dv, dps[0], dps[1])
