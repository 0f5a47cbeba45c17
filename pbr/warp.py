"""Sampling warps: maps from uniform samples u in [0,1)^2 to the disk, sphere,
hemisphere, cone and triangle, each with its density.

Every mapping uses the same construction as Mitsuba 3's ``mi.warp`` function of
the same name (so samples land where Mitsuba's do and estimators have the same
variance). Densities are per unit area (plane) or per steradian (directions).
Inside the support they equal Mitsuba's; outside it (below the horizon, outside
the cone, disk or triangle) they are 0, as in Mitsuba's ``TestDomain`` variants.

All functions take and return Dr.Jit arrays (``jt.Array2f`` samples) and contain
no data-dependent Python control flow, so they can be traced in symbolic loops.
"""
from __future__ import annotations

import drjit as dr

from . import jit as jt


# ---------------------------------------------------------------------------
# Disk

def square_to_uniform_disk(u: jt.Array2f) -> jt.Array2f:
    """Polar map: r = sqrt(u.y), phi = 2 pi u.x."""
    r = dr.sqrt(u.y)
    s, c = dr.sincos(dr.two_pi * u.x)
    return jt.Array2f(c * r, s * r)


def uniform_disk_to_square(p: jt.Array2f) -> jt.Array2f:
    """Inverse of :func:`square_to_uniform_disk`."""
    phi = dr.atan2(p.y, p.x) * dr.inv_two_pi
    return jt.Array2f(dr.select(phi < 0, phi + 1, phi), dr.squared_norm(p))


def square_to_uniform_disk_pdf(p: jt.Array2f) -> jt.Float:
    """1/pi on the unit disk."""
    return dr.select(dr.squared_norm(p) <= 1, dr.inv_pi, 0.0)


def square_to_uniform_disk_concentric(u: jt.Array2f) -> jt.Array2f:
    """Shirley-Chiu concentric map: squares around the centre go to circles.

    With (a, b) = 2u - 1: where |a| >= |b|, r = a and phi = (pi/4) b/a; elsewhere
    r = b and phi = pi/2 - (pi/4) a/b. The point is r (cos phi, sin phi).
    """
    a = dr.fma(2, u.x, -1)
    b = dr.fma(2, u.y, -1)
    vertical = dr.abs(a) < dr.abs(b)
    r = dr.select(vertical, b, a)
    ratio = dr.select(vertical, a, b) / r
    phi = dr.select(vertical, 0.5 * dr.pi - 0.25 * dr.pi * ratio, 0.25 * dr.pi * ratio)
    phi = dr.select((a == 0) & (b == 0), 0.0, phi)  # the centre: ratio is 0/0
    s, c = dr.sincos(phi)
    return jt.Array2f(r * c, r * s)


def uniform_disk_to_square_concentric(p: jt.Array2f) -> jt.Array2f:
    """Inverse of :func:`square_to_uniform_disk_concentric`."""
    horizontal = dr.abs(p.x) > dr.abs(p.y)  # the wedges where |a| > |b|
    sign = dr.select(horizontal, p.x, p.y)
    r = dr.copysign(dr.norm(p), sign)
    # Angle of p / r, in [-pi/4, pi/4] (horizontal) or [pi/4, 3pi/4] (vertical).
    phi = dr.atan2(dr.mulsign(p.y, sign), dr.mulsign(p.x, sign))
    t = r * phi * (4 / dr.pi)
    a = dr.select(horizontal, r, 2 * r - t)
    b = dr.select(horizontal, t, r)
    return jt.Array2f(0.5 * (a + 1), 0.5 * (b + 1))


def square_to_uniform_disk_concentric_pdf(p: jt.Array2f) -> jt.Float:
    """1/pi on the unit disk."""
    return square_to_uniform_disk_pdf(p)


# ---------------------------------------------------------------------------
# Sphere and hemisphere

def square_to_uniform_sphere(u: jt.Array2f) -> jt.Array3f:
    """z = 1 - 2 u.y uniform in [-1, 1] (Archimedes), phi = 2 pi u.x."""
    z = dr.fma(-2, u.y, 1)
    r = dr.safe_sqrt(dr.fma(-z, z, 1))
    s, c = dr.sincos(dr.two_pi * u.x)
    return jt.Array3f(r * c, r * s, z)


def uniform_sphere_to_square(v: jt.Array3f) -> jt.Array2f:
    """Inverse of :func:`square_to_uniform_sphere`."""
    phi = dr.atan2(v.y, v.x) * dr.inv_two_pi
    return jt.Array2f(dr.select(phi < 0, phi + 1, phi), 0.5 * (1 - v.z))


def square_to_uniform_sphere_pdf(v: jt.Array3f) -> jt.Float:
    """1/(4 pi)."""
    return dr.full(jt.Float, dr.inv_four_pi, dr.width(v))


def square_to_uniform_hemisphere(u: jt.Array2f) -> jt.Array3f:
    """Concentric disk point p, z = 1 - |p|^2 (uniform in [0, 1] since |p|^2 is).

    The horizontal part has length sin(theta) = sqrt((1 - z)(1 + z)) = |p| sqrt(1 + z).
    """
    p = square_to_uniform_disk_concentric(u)
    z = 1 - dr.squared_norm(p)
    p *= dr.sqrt(z + 1)
    return jt.Array3f(p.x, p.y, z)


def uniform_hemisphere_to_square(v: jt.Array3f) -> jt.Array2f:
    """Inverse of :func:`square_to_uniform_hemisphere`."""
    p = jt.Array2f(v.x, v.y) * dr.rsqrt(v.z + 1)
    return uniform_disk_to_square_concentric(p)


def square_to_uniform_hemisphere_pdf(v: jt.Array3f) -> jt.Float:
    """1/(2 pi) for z >= 0."""
    return dr.select(v.z >= 0, dr.inv_two_pi, 0.0)


def square_to_cosine_hemisphere(u: jt.Array2f) -> jt.Array3f:
    """Malley's method: project a concentric disk point up, z = sqrt(1 - |p|^2)."""
    p = square_to_uniform_disk_concentric(u)
    z = dr.safe_sqrt(1 - dr.squared_norm(p))  # |p| may round to just above 1
    return jt.Array3f(p.x, p.y, z)


def cosine_hemisphere_to_square(v: jt.Array3f) -> jt.Array2f:
    """Inverse of :func:`square_to_cosine_hemisphere`."""
    return uniform_disk_to_square_concentric(jt.Array2f(v.x, v.y))


def square_to_cosine_hemisphere_pdf(v: jt.Array3f) -> jt.Float:
    """cos(theta)/pi for z >= 0."""
    return dr.select(v.z >= 0, v.z * dr.inv_pi, 0.0)


# ---------------------------------------------------------------------------
# Cone

def square_to_uniform_cone(u: jt.Array2f, cos_cutoff: float | jt.Float) -> jt.Array3f:
    """Uniform directions with cos(theta) >= cos_cutoff, around +z.

    With k = 1 - cos_cutoff and a concentric disk point p: 1 - z = k |p|^2 (uniform
    in [0, k]), and sin^2(theta) = (1 - z)(1 + z) = k |p|^2 (2 - k |p|^2).
    """
    k = 1 - cos_cutoff
    p = square_to_uniform_disk_concentric(u)
    pn = dr.squared_norm(p)
    z = cos_cutoff + k * (1 - pn)
    p *= dr.safe_sqrt(k * (2 - k * pn))
    return jt.Array3f(p.x, p.y, z)


def square_to_uniform_cone_pdf(v: jt.Array3f, cos_cutoff: float | jt.Float) -> jt.Float:
    """1 / (2 pi (1 - cos_cutoff)) inside the cone."""
    return dr.select(v.z >= cos_cutoff, dr.inv_two_pi / (1 - cos_cutoff), 0.0)


# ---------------------------------------------------------------------------
# Triangle

def square_to_uniform_triangle(u: jt.Array2f) -> jt.Array2f:
    """Barycentrics (b1, b2) uniform on the triangle b1, b2 >= 0, b1 + b2 <= 1.

    t = sqrt(1 - u.x): b1 = 1 - t, b2 = t u.y (b1 has density 2 (1 - b1)).
    """
    t = dr.safe_sqrt(1 - u.x)
    return jt.Array2f(1 - t, t * u.y)


def square_to_uniform_triangle_pdf(p: jt.Array2f) -> jt.Float:
    """2 (one over the area 1/2) on the triangle."""
    inside = (p.x >= 0) & (p.y >= 0) & (p.x + p.y <= 1)
    return dr.select(inside, 2.0, 0.0)


# ---------------------------------------------------------------------------
# Rough fiber (d'Eon et al. 2011, "An Energy-Conserving Hair Reflectance Model")

def bessel_i0(x):
    """I0(x) = Σ_k (x²/4)^k / (k!)², the first 11 terms (Mitsuba's warp::detail::i0)."""
    result, x2 = 1.0, x * x
    xi, denom = x2, 4.0
    for i in range(1, 11):
        result = result + xi / denom
        xi = xi * x2
        denom = denom * (4.0 * (i + 1.0) ** 2)
    return result


def log_bessel_i0(x):
    """log I0(x); for x > 12 the asymptote x + (log(1/(2πx)) + 1/(8x))/2."""
    asymptote = x + 0.5 * (dr.log(dr.rcp(dr.two_pi * x)) + dr.rcp(8.0 * x))
    return dr.select(x > 12.0, asymptote, dr.log(bessel_i0(x)))


def square_to_rough_fiber_pdf(v, wi, tangent, kappa):
    """Density of directions v scattered by a rough fiber along ``tangent`` from wi
    (d'Eon et al.'s longitudinal lobe with uniform azimuth), concentration κ:

        M(θi, θo) = κ / (2 sinh κ) · exp(−κ sin θi sin θo) · I0(κ cos θi cos θo) / (2π)

    with sin θ = w·tangent; for κ > 10 in log space (Mitsuba's ln 2 ≈ 0.6931, as it has it).
    """
    kappa = jt.Float(kappa)
    sin_theta_i, sin_theta_o = dr.dot(wi, tangent), dr.dot(v, tangent)
    cos_theta_i = dr.safe_sqrt(dr.fma(-sin_theta_i, sin_theta_i, 1.0))
    cos_theta_o = dr.safe_sqrt(dr.fma(-sin_theta_o, sin_theta_o, 1.0))
    c = cos_theta_i * cos_theta_o * kappa
    s = sin_theta_i * sin_theta_o * kappa
    high = dr.exp(-s + log_bessel_i0(c) - kappa + 0.6931 + dr.log(0.5 * kappa)) * dr.inv_two_pi
    low = dr.exp(-s) * bessel_i0(c) * kappa / (2.0 * dr.sinh(kappa)) * dr.inv_two_pi
    return dr.select(kappa > 10.0, high, low)
