"""Mitsuba's instance: a shapegroup placed in the scene by an affine map, sharing its geometry.

========== ========== ======== ========================================================
Parameter  Type       Default  Meaning
========== ========== ======== ========================================================
(nested)   shapegroup required the shapegroup to place (a ``<ref>`` to it, or inline)
to_world   transform  identity object (shapegroup) to world, any invertible affine map
                               (a projective one is an error; Mitsuba drops its last row)
========== ========== ======== ========================================================

A two-level acceleration structure: the scene's accelerator holds one primitive per
instance, boxed by the 8 transformed corners of its group's box; at a leaf the ray is taken
into the instance's object space, o' = M⁻¹ o and d' = M⁻¹ d (not renormalised, so the ray
parameter t is the same in both spaces), and the group's own accelerator is traversed,
pruned by the nearest hit so far. That accelerator is built once per shapegroup and shared
by all its instances: geometry is not copied. With Embree, the instances of a shapegroup of
meshes only are Embree's instance geometries over one Embree scene of the group's triangles
(``native``; pbr.accel.embree_instances), as Mitsuba's; those of groups with other shapes
stay in pbr's BVH. Either way the hit is the instance, the primitive in the group's
accelerator (``sub``), u, v and the world ray's t.

The surface interaction is the group shape's, computed in object space and brought back as
Mitsuba's instance.cpp does: points by M, geometric and shading normals by the inverse
transpose M⁻ᵀ (then normalised), ∂p/∂u and ∂p/∂v as vectors by M. The BSDF and
flip_normals are the group shape's; an instance takes no BSDF, emitter or sensor of its own.

Mitsuba 3.9.1 fails to load an instance whose shapegroup is written inline instead of
referenced ("Couldn't find key"); pbr accepts both.
"""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import jit as jt
from ..ray import Ray
from ..registry import CATEGORIES, register
from .base import NativeGeometry, PrimitiveHit, Shape, ShapeGroup, SurfaceHit, outward

_HIT_FIELDS = list(SurfaceHit.__dataclass_fields__)

#: Relative padding of an instance's world box: the ray is taken into object space in float32.
_BOX_PAD = 2.0 ** -18


#: Which corners take the box's max per axis: corner k has bit a of k for axis a.
_CORNER_BITS = np.array([[(k >> a) & 1 for a in range(3)] for k in range(8)], bool)


def _corners(lo, hi):
    """The 8 corners (..., 8, 3) of boxes [lo, hi] given as (..., 3)."""
    lo, hi = np.asarray(lo, np.float64)[..., None, :], np.asarray(hi, np.float64)[..., None, :]
    return np.where(_CORNER_BITS, hi, lo)


def _prototype(accel):
    """((first, NativeGeometry), ...) of a shapegroup's accelerator whose groups are all
    triangles (exact built-in geometry), first the group's first primitive there; else None."""
    out = []
    for group, first in zip(accel.groups, accel.offsets):
        if not group.size:
            continue
        geometry = group.native()
        if geometry is None or geometry.kind != "triangles" or not geometry.exact:
            return None
        out.append((int(first), geometry))
    return tuple(out) or None


def _select_hit(mask, a: SurfaceHit, b: SurfaceHit) -> SurfaceHit:
    return SurfaceHit(*(dr.select(mask, getattr(a, f), getattr(b, f)) for f in _HIT_FIELDS))


class InstanceGroup(ShapeGroup):
    """Instances as primitives; rows: the top three rows of the world-to-object matrix M⁻¹,
    then (k, 0, 0, 0) with k the instance's shapegroup (an index in ``accels``).

    ``hit`` returns as ``sub`` the primitive hit in the shapegroup's accelerator (its global
    index there), which ``interaction`` hands to that accelerator's group.
    """
    name = "instances"
    n_rows = 4
    nested = True

    def __init__(self, to_world, accels, group_of, to_object=None):
        """to_world (N, 4, 4) affine matrices; accels: one Accel per shapegroup (its shapes in
        object space); group_of (N,) each instance's index in accels; to_object: the inverses
        of to_world, if known more precisely than numpy's inv gives them."""
        m = np.asarray(to_world, np.float64).reshape(-1, 4, 4)
        affine = np.isfinite(m).all(axis=(1, 2)) & (m[:, 3] == [0, 0, 0, 1]).all(axis=1)
        bad = np.flatnonzero(~affine)
        if bad.size:
            raise ValueError(f"instance {bad[0]}: to_world must be a finite affine matrix "
                             f"(last row 0 0 0 1), got {m[bad[0]].tolist()}")
        bad = np.flatnonzero(np.linalg.det(m[:, :3, :3]) == 0)
        if bad.size:
            raise ValueError(f"instance {bad[0]}: to_world is singular: {m[bad[0]].tolist()}")
        self.size = len(m)
        self.to_world = m
        self.to_object = np.linalg.inv(m) if to_object is None else np.asarray(to_object, np.float64)
        self.accels = list(accels)
        self.group_of = np.asarray(group_of, np.int64).reshape(self.size)
        inv = self.to_object
        self._gid = jt.uints(self.group_of)
        self._m = [jt.vec3(m[:, :3, k]) for k in range(4)]          # columns of M, translation
        self._inv = [jt.vec3(inv[:, r, :3]) for r in range(3)]      # rows of M⁻¹
        self._inv_t = jt.vec3(inv[:, :3, 3])

    @staticmethod
    def of(instances):
        groups = list({id(i.shapegroup): i.shapegroup for i in instances}.values())
        index = {id(g): k for k, g in enumerate(groups)}
        return InstanceGroup([i.to_world.matrix for i in instances], [g.accel() for g in groups],
                             [index[id(i.shapegroup)] for i in instances],
                             [i.to_world.inverse for i in instances])

    def _object_boxes(self):
        lo = np.array([a.bbox_min for a in self.accels], np.float64).reshape(-1, 3)
        hi = np.array([a.bbox_max for a in self.accels], np.float64).reshape(-1, 3)
        return lo[self.group_of], hi[self.group_of]

    def hittable(self):
        lo, hi = self._object_boxes()
        return np.flatnonzero((lo <= hi).all(axis=1))         # an empty group has no box

    def bounds(self):
        lo, hi = self._object_boxes()
        ok = (lo <= hi).all(axis=1)
        lo, hi = np.where(ok[:, None], lo, 0.0), np.where(ok[:, None], hi, 0.0)
        corners = _corners(lo, hi)
        world = np.einsum("nij,nkj->nki", self.to_world[:, :3, :3], corners) + self.to_world[:, None, :3, 3]
        w_lo, w_hi = world.min(axis=1), world.max(axis=1)
        pad = _BOX_PAD * (np.abs(world).max(axis=(1, 2))[:, None] + (w_hi - w_lo))
        return outward(w_lo - pad, w_hi + pad)

    def rows(self):
        data = np.zeros((self.size, 4, 4), np.float32)
        data[:, :3, :] = self.to_object[:, :3, :]
        data[:, 3, 0] = self.group_of
        return data

    def native(self) -> NativeGeometry | None:
        """The instances of shapegroups of triangles only, for an accelerator with built-in
        instances (Embree: one scene per shapegroup, ``pbr.accel.embree_instances``); those of
        other groups (spheres, curves, ...) and of empty ones are not ``held``."""
        prototypes = tuple(_prototype(a) for a in self.accels)
        hittable = self.hittable()
        held = hittable[np.array([prototypes[k] is not None for k in self.group_of[hittable]], bool)]
        if not held.size:
            return None
        return NativeGeometry("instances", (self.to_world, self.group_of, prototypes), held=held)

    def hit(self, rows, o, d, t_max, active, shadow=False) -> PrimitiveHit:
        """The ray in object space against the instance's shapegroup (its accelerator)."""
        r = rows
        o_obj = jt.Array3f(*(dr.fma(r[k].x, o.x, dr.fma(r[k].y, o.y, dr.fma(r[k].z, o.z, r[k].w)))
                             for k in range(3)))
        d_obj = jt.Array3f(*(dr.fma(r[k].x, d.x, dr.fma(r[k].y, d.y, r[k].z * d.z)) for k in range(3)))
        ray = Ray(o_obj, d_obj, t_max)
        gid = jt.UInt32(r[3].x)
        n = dr.width(active)
        found, t = dr.zeros(jt.Bool, n), dr.zeros(jt.Float, n) + t_max
        u, v, sub = dr.zeros(jt.Float, n), dr.zeros(jt.Float, n), dr.zeros(jt.UInt32, n)
        for k, accel in enumerate(self.accels):
            mask = active & (gid == k) if len(self.accels) > 1 else active
            if shadow:
                found |= accel.occluded(ray, mask & ~found)
                continue
            h = accel.intersect(ray, mask)
            found |= h.valid
            t = dr.select(h.valid, h.t, t)
            u, v = dr.select(h.valid, h.u, u), dr.select(h.valid, h.v, v)
            sub = dr.select(h.valid, h.prim, sub)
        if shadow:
            t = dr.zeros(jt.Float, n)        # only ``found`` matters to an any-hit query
        return PrimitiveHit(found, t, u, v, sub)

    def interaction(self, ray, p, prim, u, v, active, sub) -> SurfaceHit:
        """The group shape's interaction at M⁻¹ p, brought to world space (see the module)."""
        inv = [dr.gather(jt.Array3f, a, prim, active) for a in self._inv]
        inv_t = dr.gather(jt.Array3f, self._inv_t, prim, active)
        col = [dr.gather(jt.Array3f, a, prim, active) for a in self._m]

        def to_object(x, w):
            return jt.Array3f(dr.dot(inv[0], x), dr.dot(inv[1], x), dr.dot(inv[2], x)) + inv_t * w

        def vector_to_world(x):
            return dr.fma(col[0], x.x, dr.fma(col[1], x.y, col[2] * x.z))

        def normal_to_world(x):                          # M⁻ᵀ x
            return dr.normalize(dr.fma(inv[0], x.x, dr.fma(inv[1], x.y, inv[2] * x.z)))

        ray_obj = Ray(to_object(ray.o, 1.0), to_object(ray.d, 0.0), ray.maxt)
        p_obj = to_object(p, 1.0)
        gid = dr.gather(jt.UInt32, self._gid, prim, active)
        n_lanes = dr.width(p)
        z3 = dr.zeros(jt.Array3f, n_lanes)
        out = SurfaceHit(p_obj, z3, jt.Array3f(z3), dr.zeros(jt.Array2f, n_lanes), jt.Array3f(z3),
                         jt.Array3f(z3), dr.zeros(jt.UInt32, n_lanes), dr.zeros(jt.UInt32, n_lanes),
                         dr.zeros(jt.Array2f, n_lanes))
        for k, accel in enumerate(self.accels):
            for group, first in zip(accel.groups, accel.offsets):
                if not group.size:
                    continue
                m = active & (gid == k) & (sub >= first) & (sub < first + group.size)
                out = _select_hit(m, group.interaction(ray_obj, p_obj, sub - first, u, v, m), out)
        return SurfaceHit(vector_to_world(out.p) + col[3], normal_to_world(out.n), normal_to_world(out.sh_n),
                          out.uv, vector_to_world(out.dp_du), vector_to_world(out.dp_dv), out.shape,
                          out.prim, out.bary)


@register("shape", "instance")
class Instance(Shape):
    kind = "instance"
    group = InstanceGroup

    def __init__(self, props):
        self.id = props.id
        self.to_world = props.get_transform("to_world")
        m = self.to_world.matrix
        if not np.array_equal(m[3], [0.0, 0.0, 0.0, 1.0]):
            props.error(f"to_world must be affine (last row 0 0 0 1), got {m.tolist()}")
        for category in CATEGORIES:
            if category not in ("shape", "scene") and props.get_objects(category):
                props.error(f"only a shapegroup can be specified in an instance, got a {category}")
        shapes = props.get_objects("shape")
        for s in shapes:
            if s.visible:               # not a shapegroup (seen only through instances)
                what = f"shape '{s.kind}'" + (f" (id '{s.id}')" if s.id else "")
                props.error(f"only a shapegroup can be specified in an instance, got {what}")
        if len(shapes) > 1:
            props.error(f"only a single shapegroup can be specified per instance, got {len(shapes)}")
        if not shapes:
            props.error("an instance needs a reference to a 'shapegroup'")
        self.shapegroup = shapes[0]
        self._bbox = None

    def nested_shapes(self) -> list:
        return self.shapegroup.shapes

    def bbox(self):
        if self._bbox is None:
            lo, hi = self.shapegroup.bbox()
            if (lo <= hi).all():
                world = self.to_world.apply_point(_corners(lo, hi))
                lo, hi = world.min(axis=0), world.max(axis=0)
            self._bbox = lo, hi
        return self._bbox

    def __repr__(self):
        return f"Instance(of {self.shapegroup.id!r})"
