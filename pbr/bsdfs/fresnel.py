"""Fresnel equations and the mirror/refraction directions, in the local frame (n = +z).

Conventions as Mitsuba's include/mitsuba/render/fresnel.h: ``eta`` is the relative IOR
η = η_inside / η_outside of an interface whose normal points outside; a negative
cos θi means the ray arrives from inside, and the roles of the media swap.
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt


def fresnel(cos_theta_i, eta):
    """Unpolarised reflectance of a dielectric interface.

    Returns ``(F, cos_theta_t, eta_it, eta_ti)``: the reflectance; the signed cosine of
    the refracted direction (opposite side to wi; 0 under total internal reflection);
    the relative IOR η_t/η_i along the direction of travel, and its reciprocal (the
    factor that scales the tangential components of the refracted direction).

        cos²θt = 1 − (1 − cos²θi)·η_ti²                       (Snell)
        r_s = (cos θi − η_it cos θt) / (cos θi + η_it cos θt)
        r_p = (cos θt − η_it cos θi) / (cos θt + η_it cos θi)
        F   = (r_s² + r_p²) / 2          (1 under total internal reflection)
    """
    cos_theta_i = jt.Float(cos_theta_i)
    eta = jt.Float(eta)
    outside = cos_theta_i >= 0
    rcp_eta = dr.rcp(eta)
    eta_it = dr.select(outside, eta, rcp_eta)
    eta_ti = dr.select(outside, rcp_eta, eta)

    # Fused multiply-adds as Mitsuba: near the critical angle 1 − F is ill-conditioned,
    # and the same roundings keep the two renderers' values together.
    cos_t_sqr = dr.fma(-dr.fma(-cos_theta_i, cos_theta_i, 1.0), eta_ti * eta_ti, 1.0)
    cos_i = dr.abs(cos_theta_i)
    cos_t = dr.safe_sqrt(cos_t_sqr)          # 0 under total internal reflection: F = 1 below

    a_s = dr.fma(-eta_it, cos_t, cos_i) / dr.fma(eta_it, cos_t, cos_i)
    a_p = dr.fma(-eta_it, cos_i, cos_t) / dr.fma(eta_it, cos_i, cos_t)
    F = 0.5 * (dr.square(a_s) + dr.square(a_p))

    # Matched indices reflect nothing; at grazing incidence (cos θi = 0) everything reflects.
    index_matched = eta == 1.0
    F = dr.select(index_matched, 0.0, dr.select(cos_i == 0, 1.0, F))
    cos_theta_t = dr.select(outside, -cos_t, cos_t)
    return F, cos_theta_t, eta_it, eta_ti


def fresnel_conductor(cos_theta_i, eta, k):
    """Unpolarised reflectance of a conductor with complex relative IOR η + ik, for light
    arriving from outside (cos θi ≥ 0). ``eta``, ``k``: jt.Float or jt.Spectrum.

    With a² + b² = √((η² − k² − sin²θi)² + 4η²k²) and a = √((a² + b² + η² − k² − sin²θi)/2)
    (Moeller, "Optics", 1988):

        R_s = (a² + b² + cos²θi − 2a cos θi) / (a² + b² + cos²θi + 2a cos θi)
        R_p = R_s · ((a² + b²) cos²θi + sin⁴θi − 2a cos θi sin²θi)
                  / ((a² + b²) cos²θi + sin⁴θi + 2a cos θi sin²θi)
        F   = (R_s + R_p) / 2
    """
    cos2 = cos_theta_i * cos_theta_i
    sin2 = 1.0 - cos2
    sin4 = sin2 * sin2
    t1 = eta * eta - k * k - sin2
    a2b2 = dr.safe_sqrt(t1 * t1 + 4.0 * (k * k) * (eta * eta))
    a = dr.safe_sqrt(0.5 * (a2b2 + t1))

    term1 = a2b2 + cos2
    term2 = 2.0 * cos_theta_i * a
    # 0/0 limits: R_s -> 1 at grazing incidence on η + ik = 1, R_p/R_s -> 1 at normal
    # incidence on η + ik = 0; rounding can make R_s, R_p slightly negative where they
    # vanish (η = 1, k = 0)
    den_s = term1 + term2
    r_s = dr.select(den_s > 0, (term1 - term2) / dr.select(den_s > 0, den_s, 1.0), 1.0)
    term3 = a2b2 * cos2 + sin4
    term4 = term2 * sin2
    den = term3 + term4
    r_p = r_s * dr.select(den > 0, (term3 - term4) / dr.select(den > 0, den, 1.0), 1.0)
    return dr.maximum(0.5 * (r_s + r_p), 0.0)


def fresnel_diffuse_reflectance(eta: float) -> float:
    """Fraction of uniformly diffuse light reflected at a dielectric interface of relative
    IOR ``eta`` ("F_dr"), with Mitsuba's fits: Egan & Hilgeman (1973) for η < 1,
    d'Eon & Irving (2011) for η ≥ 1 (a quintic in 1/η)."""
    inv = 1.0 / eta
    if eta < 1.0:
        return 0.0636 * inv + eta * (eta * -1.4399 + 0.7099) + 0.6681
    c = (0.919317, -3.4793, 6.75335, -7.80989, 4.98554, -1.36881)
    return sum(ci * inv ** i for i, ci in enumerate(c))


def reflect(wi):
    """Mirror direction of ``wi`` about the local normal +z."""
    return jt.Array3f(-wi.x, -wi.y, wi.z)


def reflect_about(wi, m):
    """Mirror direction of ``wi`` about the unit vector ``m``: 2(wi·m)m − wi."""
    return m * (2.0 * dr.dot(wi, m)) - wi


def refract(wi, cos_theta_t, eta_ti):
    """Refracted direction of ``wi`` through the local interface (normal +z);
    ``cos_theta_t`` and ``eta_ti`` as returned by :func:`fresnel`."""
    return jt.Array3f(-eta_ti * wi.x, -eta_ti * wi.y, cos_theta_t)


def refract_about(wi, m, cos_theta_t, eta_ti):
    """Refracted direction of ``wi`` through a microfacet of normal ``m``, where
    ``cos_theta_t``, ``eta_ti`` come from :func:`fresnel` of wi·m:
    m (wi·m η_ti + cos θt) − wi η_ti."""
    return m * dr.fma(dr.dot(wi, m), eta_ti, cos_theta_t) - wi * eta_ti
