"""The SGGX microflake distribution (Heitz et al. 2015), as Mitsuba's microflake.h.

S is a symmetric positive definite 3x3 matrix given by its six entries
s = (S_xx, S_yy, S_zz, S_xy, S_xz, S_yz). Its normal distribution is
D(m) = 1 / (pi sqrt|S| (mᵀ S⁻¹ m)²) and its projected area sigma(w) = sqrt(wᵀ S w).
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from .. import warp

XX, YY, ZZ, XY, XZ, YZ = range(6)


def sggx_projected_area(w, s):
    """sqrt(wᵀ S w)."""
    sigma2 = (w.x * w.x * s[XX] + w.y * w.y * s[YY] + w.z * w.z * s[ZZ]
              + 2.0 * (w.x * w.y * s[XY] + w.x * w.z * s[XZ] + w.y * w.z * s[YZ]))
    return dr.safe_sqrt(sigma2)


def sggx_pdf(wm, s):
    """D(wm) = |S|^(3/2) / (pi (wmᵀ adj(S) wm)²), i.e. 1 / (pi sqrt|S| (wmᵀ S⁻¹ wm)²)."""
    det_s = dr.abs(s[XX] * s[YY] * s[ZZ] - s[XX] * s[YZ] * s[YZ] - s[YY] * s[XZ] * s[XZ]
                   - s[ZZ] * s[XY] * s[XY] + 2.0 * s[XY] * s[XZ] * s[YZ])
    den = (wm.x * wm.x * (s[YY] * s[ZZ] - s[YZ] * s[YZ])
           + wm.y * wm.y * (s[XX] * s[ZZ] - s[XZ] * s[XZ])
           + wm.z * wm.z * (s[XX] * s[YY] - s[XY] * s[XY])
           + 2.0 * (wm.x * wm.y * (s[XZ] * s[YZ] - s[ZZ] * s[XY])
                    + wm.x * wm.z * (s[XY] * s[YZ] - s[YY] * s[XZ])
                    + wm.y * wm.z * (s[XY] * s[XZ] - s[XX] * s[YZ])))
    return dr.maximum(det_s, 0.0) * dr.safe_sqrt(det_s) / (dr.pi * dr.square(den))


def sggx_sample(frame, u, s):
    """A normal sampled from the distribution of normals visible from frame.n (world
    space): Heitz et al.'s Algorithm, S expressed in the frame (s, t, n) first."""
    e = (frame.s, frame.t, frame.n)

    def S(a, b):               # e_aᵀ S e_b
        v = e[b]
        sv = jt.Array3f(s[XX] * v.x + s[XY] * v.y + s[XZ] * v.z,
                        s[XY] * v.x + s[YY] * v.y + s[YZ] * v.z,
                        s[XZ] * v.x + s[YZ] * v.y + s[ZZ] * v.z)
        return dr.dot(e[a], sv)

    k, j, i = 0, 1, 2
    s_kk, s_jj, s_ii = S(k, k), S(j, j), S(i, i)
    s_kj, s_ki, s_ji = S(k, j), S(k, i), S(j, i)
    det = (s_kk * (s_jj * s_ii - s_ji * s_ji) - s_kj * (s_kj * s_ii - s_ji * s_ki)
           + s_ki * (s_kj * s_ji - s_jj * s_ki))
    inv_sqrt_s_ii = dr.rsqrt(dr.maximum(s_ii, 0.0))      # safe_rsqrt
    tmp = dr.safe_sqrt(s_jj * s_ii - s_ji * s_ji)
    m_k = jt.Array3f(dr.safe_sqrt(dr.abs(det)) / tmp, 0.0, 0.0)
    m_j = jt.Array3f(-inv_sqrt_s_ii * (s_ki * s_ji - s_kj * s_ii) / tmp, inv_sqrt_s_ii * tmp, 0.0)
    m_i = inv_sqrt_s_ii * jt.Array3f(s_ki, s_ji, s_ii)
    uvw = warp.square_to_cosine_hemisphere(u)
    return frame.to_world(dr.normalize(uvw.x * m_k + uvw.y * m_j + uvw.z * m_i))
