"""The ray-box slab test of BVH traversal, for rays o + t d with any non-zero d.

The ray tests of the primitives themselves belong to their shapes (``ShapeGroup.ray_test``
in pbr/shapes/): each returns the hit distance t (in units of d) and a mask that is true
only for hits with t > 0, written so that NaN compares false.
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


def xyz(v4):
    """The first three components of an Array4f."""
    return jt.Array3f(v4.x, v4.y, v4.z)
