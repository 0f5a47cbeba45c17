"""Ray-primitive tests in Dr.Jit, for rays o + t d with any non-zero d (t is in units of d).

Each test returns the hit distance t and a mask that is true only for hits with t > 0;
the caller compares t with its current maximum. Masked-out math may produce inf or NaN:
every acceptance test is written so that NaN compares false.
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt

#: Slab exit distances are scaled by 1 + 2 gamma(3) so that boxes stay conservative under
#: float32 rounding (Ize, "Robust BVH Ray Traversal", 2013; gamma(n) = n eps / (1 - n eps)).
SLAB_ROBUST = 1.0 + 2.0 * (3 * 2.0 ** -24) / (1 - 3 * 2.0 ** -24)


def _min(a, b):
    """min(a, b); b if either is NaN."""
    return dr.select(a < b, a, b)


def _max(a, b):
    """max(a, b); b if either is NaN."""
    return dr.select(a > b, a, b)


def ray_box(o, inv_d, neg, lo, hi, t_max):
    """Slab test of box [lo, hi] against the ray over [0, t_max].

    ``inv_d`` is 1 / d and ``neg`` is ``inv_d < 0`` (per axis): the near plane of each slab
    is then hi where neg, else lo. Returns (hit, entry distance >= 0). lo and hi are either
    one box (Array3f) or four (x, y, z triples of Array4f, one Array4f lane per box: then
    hit and the distance are Array4b and Array4f).

    Where d_i = 0, (plane - o_i) * inv_d_i is +-inf, or NaN if o lies on the plane. The
    selects below take their last argument when a comparison involves NaN, so a NaN slab
    drops out (the ray runs inside the face's plane: it does not bound t), and the result
    is never NaN since the chains start from 0 and t_max.
    """
    t0, t1 = 0.0, t_max
    for a in range(3):
        near = (dr.select(neg[a], hi[a], lo[a]) - o[a]) * inv_d[a]
        far = (dr.select(neg[a], lo[a], hi[a]) - o[a]) * inv_d[a] * SLAB_ROBUST
        t0, t1 = _max(near, t0), _min(far, t1)
    return t0 <= t1, t0


def ray_triangle(o, d, v0, e1, e2):
    """Moeller-Trumbore test against triangle (v0, v0 + e1, v0 + e2), both sides.

    Returns (hit, t, u, v) with p = (1 - u - v) v0 + u v1 + v v2. Degenerate triangles
    (det = 0) never hit.
    """
    p = dr.cross(d, e2)
    det = dr.dot(e1, p)
    inv_det = 1.0 / det
    s = o - v0
    u = dr.dot(s, p) * inv_det
    q = dr.cross(s, e1)
    v = dr.dot(d, q) * inv_det
    t = dr.dot(e2, q) * inv_det
    hit = (det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    return hit, t, u, v


def ray_sphere(o, d, center, radius):
    """Nearest t > 0 where the ray meets the sphere; rays from inside hit the far side.

    Roots of a t^2 + 2 b t + c = 0 with a = d.d, b = f.d, c = f.f - r^2, f = o - center.
    The discriminant b^2 - a c is evaluated as a (r^2 - |l|^2), with l = f - (b / a) d the
    offset of the line's closest point from the center (no cancellation for distant
    origins), and the roots as q / a and c / q with q = -(b + sign(b) sqrt(b^2 - a c)).
    """
    f = o - center
    a = dr.dot(d, d)
    b = dr.dot(f, d)
    l = f - (b / a) * d
    r2 = radius * radius
    disc = a * (r2 - dr.dot(l, l))
    c = dr.dot(f, f) - r2
    root = dr.sqrt(_max(disc, 0.0))
    q = -(b + dr.select(b < 0, -root, root))
    t0 = q / a
    t1 = c / q
    t_near = _min(t0, t1)
    t_far = _max(t0, t1)
    t = dr.select(t_near > 0, t_near, t_far)
    return (disc >= 0) & (t > 0), t


def ray_disk(o, d, row0, row1, row2):
    """Unit disk (z = 0, x^2 + y^2 <= 1) of a local frame; row0..2 (Array4f) are the top rows
    of its world-to-local affine matrix. The ray parameter is the same in both frames."""
    def local_line(row):            # the ray's coordinate along one local axis: o' + t d'
        return (dr.fma(row.x, o.x, dr.fma(row.y, o.y, dr.fma(row.z, o.z, row.w))),
                dr.fma(row.x, d.x, dr.fma(row.y, d.y, row.z * d.z)))
    ox, dx = local_line(row0)
    oy, dy = local_line(row1)
    oz, dz = local_line(row2)
    t = -oz / dz
    x = dr.fma(dx, t, ox)
    y = dr.fma(dy, t, oy)
    return (dz != 0) & (t > 0) & (dr.fma(x, x, y * y) <= 1), t


def xyz(v4):
    """The first three components of an Array4f."""
    return jt.Array3f(v4.x, v4.y, v4.z)
