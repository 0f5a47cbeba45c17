"""Importance sampling of the Hosek–Wilkie sky, as Mitsuba 3.9's sunsky does it.

Directions are drawn in (u, φ') = (cos θ, φ − φ_sun) ∈ [0, 1] × [−π, π], where du dφ' = dω, from a
mixture fitted per sun elevation and turbidity (5 tabulated parameters w₀…w₄):

* with probability w₀, a normal distribution of mean (w₂, 0) and deviations (w₃, w₄),
  truncated to the rectangle and sampled by inverting its CDF:
  p₂(u, φ') = N((u − w₂)/w₃) N(φ'/w₄) / (w₃ w₄ ΔΦ_u ΔΦ_φ),
  ΔΦ the normal CDF's mass on each side of the rectangle;
* otherwise, a warp towards the horizon, uniform in φ': u = w₁ s / √(1 + s² (w₁² − 1)) for a
  uniform s, of density p₁(u) = 1 / (2π w₁ (1 + u² (1/w₁² − 1))^(3/2)).
"""
from __future__ import annotations

import math

import drjit as dr

from .. import jit as jt

INV_SQRT2 = 1.0 / math.sqrt(2.0)
PHI_RANGE = (-math.pi, math.pi)
ONE_MINUS_EPS = 1.0 - 2.0 ** -24
EPS = 2.0 ** -24


def safe_sqrt(x):
    """√max(x, 0), the clamp as a select (see pbr.emitters.sunsky_base.atan2: LLVM 23 aborts on
    llvm.maximum in this emitter's kernels)."""
    return dr.sqrt(dr.select(x > 0.0, x, 0.0))


def _gaussian_cdf(mu, sigma, x: float):
    """Φ((x − μ)/σ) in float32 with Dr.Jit's erf, as Mitsuba (erfinv of the CDF's far tails
    amplifies its rounding); a float for float μ and σ, else per lane."""
    v = 0.5 * (1.0 + dr.erf(INV_SQRT2 * (x - jt.Float(mu)) / sigma))
    return v if isinstance(mu, dr.ArrayBase) or isinstance(sigma, dr.ArrayBase) else float(v[0])


class SkyMixture:
    """The sky's sampling density for one set of mixture parameters ``weights`` (w₀…w₄):
    floats (one sun) or jt.Floats (a sun per lane)."""

    def __init__(self, weights):
        self.w = [v if isinstance(v, dr.ArrayBase) else float(v) for v in weights]
        w0, w1, w2, w3, w4 = self.w
        self.mu, self.sigma = (w2, 0.0), (w3, w4)
        self.cdf_min = (_gaussian_cdf(w2, w3, 0.0), _gaussian_cdf(0.0, w4, PHI_RANGE[0]))
        self.cdf_max = (_gaussian_cdf(w2, w3, 1.0), _gaussian_cdf(0.0, w4, PHI_RANGE[1]))
        self.normalization = ((self.cdf_max[0] - self.cdf_min[0]) * (self.cdf_max[1] - self.cdf_min[1])
                              * w3 * w4)

    def sample(self, sample, sun_phi):
        """-> local direction (Z up) for a uniform sample in [0, 1)²."""
        w0, w1 = self.w[0], self.w[1]
        gaussian = sample.x < w0
        sx = dr.select(gaussian, sample.x / w0, (sample.x - w0) / (1.0 - w0))

        # horizon warp
        phi_warp = (sample.y - 0.5) * (2.0 * math.pi)
        denom = dr.fma(dr.square(sx), dr.fma(w1, w1, -1.0), 1.0)
        u_warp = w1 * sx * dr.rsqrt(denom)

        # truncated normal: invert the CDF between its values at the rectangle's sides
        # clip to erfinv's domain; selects, not dr.clip (see safe_sqrt)
        s = jt.Array2f(dr.lerp(self.cdf_min[0], self.cdf_max[0], sx),
                       dr.lerp(self.cdf_min[1], self.cdf_max[1], sample.y))
        s = dr.select(s < EPS, EPS, dr.select(s > ONE_MINUS_EPS, ONE_MINUS_EPS, s))
        g = math.sqrt(2.0) * dr.erfinv(2.0 * s - 1.0)
        u_gauss = dr.fma(g.x, self.sigma[0], self.mu[0])
        phi_gauss = dr.fma(g.y, self.sigma[1], self.mu[1])

        u = dr.select(gaussian, u_gauss, u_warp)
        u = dr.select(u < 0.0, 0.0, u)
        phi = dr.select(gaussian, phi_gauss, phi_warp) + sun_phi
        sin_phi, cos_phi = dr.sincos(phi)
        sin_theta = safe_sqrt(1.0 - dr.square(u))
        return jt.Array3f(sin_theta * cos_phi, sin_theta * sin_phi, u)

    def pdf(self, theta, phi, sun_phi, active=True):
        """Solid-angle density at the direction of zenith angle θ and azimuth φ."""
        u = dr.cos(theta)
        active = active & (u >= 0.0) & (u <= 1.0)
        w0, w1 = self.w[0], self.w[1]
        p = phi - sun_phi
        p = dr.select(p < -math.pi, p + 2.0 * math.pi, p)
        p = dr.select(p > math.pi, p - 2.0 * math.pi, p)

        rcp_w1 = 1.0 / w1
        q = dr.fma(dr.square(u), dr.fma(rcp_w1, rcp_w1, -1.0), 1.0)
        pdf_warp = (1.0 / (2.0 * math.pi)) / (w1 * dr.power(q, 1.5))

        x = (u - self.mu[0]) / self.sigma[0]
        y = (p - self.mu[1]) / self.sigma[1]
        pdf_gauss = (1.0 / (2.0 * math.pi)) * dr.exp(-0.5 * (dr.square(x) + dr.square(y))) / self.normalization

        return dr.select(active, dr.lerp(pdf_warp, pdf_gauss, w0), 0.0)
