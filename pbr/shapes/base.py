"""Shape interface: geometry the scene intersects, samples, and attaches a BSDF and emitter to.

A shape plugin is one module with two classes:

* a ``Shape`` subclass: one shape of the scene file (its parameters, bounds, area and the
  sampling of points on it);
* a ``ShapeGroup`` subclass, named by the shape's ``group`` attribute: all shapes of that
  kind in one scene, packed into Dr.Jit arrays. It owns the kind's primitive ray test
  (``ray_test``), the per-primitive bounds and data an accelerator builds over
  (``bounds``, ``rows``), and the surface interaction at a hit (``interaction``).

The scene groups its shapes by ``group``, and accelerators iterate over the groups; neither
knows any kind by name, so a new shape is one new module.

Instancing is a group whose primitives are themselves traversed (``nested``): its ``hit``
runs a whole accelerator and returns the primitive found there as ``sub``, which its
``interaction`` takes back; a shapegroup is a Shape that is not ``visible`` and whose
``nested_shapes`` get per-shape table entries but no place in the scene's accelerator.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import drjit as dr
import numpy as np

from .. import jit as jt
from ..emitters.light_bounds import LightBounds
from ..interaction import DirectionSample
from ..kinds import Batchable


@dataclass(frozen=True)
class NativeGeometry:
    """A group's primitives as an accelerator with built-in primitive types (Embree) can hold
    them, one item per primitive in the group's order:

    * ``"triangles"``: arrays = (positions (V, 3), faces (size, 3)), world space;
    * ``"spheres"``: arrays = ((size, 4) center and radius,);
    * ``"discs"``: arrays = ((size, 4) center and radius, (size, 3) unit normals);
    * ``"bspline_curves"``: arrays = ((V, 4) control points and radii, (segments,) index of
      each segment's first control point), Embree's round B-spline curves;
    * ``"instances"``: arrays = (to_world (size, 4, 4), group_of (size,), prototypes), one
      prototype per shapegroup: a tuple of (first primitive in the shapegroup's Accel,
      ``"triangles"`` NativeGeometry in the group's space), or None where the group holds
      other shapes (pbr.accel.embree_instances).

    ``exact``: the built-in test gives the group's own t, u, v (triangles, whose barycentrics
    it returns as ``ray_test`` does); otherwise the accelerator re-solves each hit with the
    group's ``refine`` on the primitive found, so that t, u, v are the group's analytic ones.
    ``pieces``: the group's primitives per built-in one (consecutive; ``refine`` is given the
    one the built-in u falls in). ``front_only``: the group's surface is hit from the front
    only while the built-in test may return back faces; a hit that ``refine`` rejects is then
    passed and the ray continues beyond it.

    ``held``: the indices of the group's primitives the built-in geometry holds (None: all);
    the accelerator's own BVH takes the others. Arrays that are ``readable_in_place`` are read
    where they lie (one copy of a mesh, shared with the group's kernels: see MeshGroup); the
    others are copied."""
    kind: str
    arrays: tuple
    exact: bool = True
    pieces: int = 1
    front_only: bool = False
    held: object = None


#: Bytes an accelerator may read past the end of an array it reads in place (Embree loads a
#: float3's last item, and a uint3 index, with a 16-byte load), and the alignment it needs.
NATIVE_SLACK = 16


def native_array(shape, dtype) -> np.ndarray:
    """An uninitialised C-contiguous array that an accelerator can read in place
    (``readable_in_place``): its data jt.ALIGNMENT-byte aligned (so that Dr.Jit maps it as pbr's
    other arrays, ``jt.aligned``, without a copy) and followed by NATIVE_SLACK bytes of its
    own buffer."""
    dtype = np.dtype(dtype)
    nbytes = int(np.prod(shape)) * dtype.itemsize
    raw = np.empty(nbytes + jt.ALIGNMENT + NATIVE_SLACK, np.uint8)
    start = -raw.ctypes.data % jt.ALIGNMENT
    raw[start + nbytes:].fill(0)
    return raw[start:start + nbytes].view(dtype).reshape(shape)


def readable_in_place(a: np.ndarray) -> bool:
    """Whether an accelerator may read ``a``'s memory as it is: C-contiguous, 16-byte aligned
    and followed by NATIVE_SLACK bytes of the numpy buffer it views."""
    if not a.flags.c_contiguous or a.ctypes.data % NATIVE_SLACK:
        return False
    root = a
    while isinstance(root.base, np.ndarray):
        root = root.base
    if root.base is not None or not root.flags.c_contiguous:
        return False
    return root.ctypes.data + root.nbytes >= a.ctypes.data + a.nbytes + NATIVE_SLACK


@dataclass
class Tessellation:
    """A shape as world-space triangles, for a rasterizer: what the shape's own parameterisation
    gives at the vertices."""
    positions: np.ndarray           # (V, 3)
    normals: np.ndarray | None      # (V, 3) shading normals; None: flat (the face normals)
    uvs: np.ndarray | None          # (V, 2); None: the barycentrics (b1, b2), as a mesh without uvs
    faces: np.ndarray               # (F, 3) vertex indices
    prims: np.ndarray               # (F,) primitive index within the shape, as ray queries report it


class NotRasterizable(Exception):
    """A shape that has no triangle form (its plugin says why)."""


@dataclass
class PositionSample:
    p: object    # jt.Array3f
    n: object    # jt.Array3f, unit normal (after flip_normals)
    uv: object   # jt.Array2f
    pdf: object  # jt.Float, area density


@dataclass
class SurfaceHit:
    """What a ShapeGroup computes at a hit, before normals are flipped and the frame is built."""
    p: object       # jt.Array3f, position on the surface
    n: object       # jt.Array3f, unit geometric normal
    sh_n: object    # jt.Array3f, unit shading normal
    uv: object      # jt.Array2f
    dp_du: object   # jt.Array3f
    dp_dv: object   # jt.Array3f
    shape: object   # jt.UInt32, index in scene.shapes
    prim: object    # jt.UInt32, primitive index within the shape
    bary: object    # jt.Array2f, triangle barycentrics (b1, b2); 0 elsewhere


@dataclass
class PrimitiveHit:
    """A ray against one primitive, as ``ShapeGroup.hit`` reports it to an accelerator."""
    found: object   # jt.Bool, a hit with t > 0 (a nested group: before t_max)
    t: object       # jt.Float, its distance (0 for a nested group's shadow query)
    u: object       # jt.Float, what ``interaction`` takes back (barycentrics for triangles)
    v: object       # jt.Float
    sub: object     # jt.UInt32, the index below the primitive (``nested`` groups), else 0


class ShapeGroup:
    """All shapes of one kind in a scene, packed for kernels; primitives are numbered 0 .. size-1.

    An accelerator builds over ``bounds()`` and ``rows()`` and calls ``ray_test`` on a
    primitive's rows; the scene calls ``interaction`` for the lanes that hit this group.
    """
    #: Short name, for messages ("triangles", "spheres", ...).
    name: ClassVar[str] = ""
    #: Array4f rows per primitive that ``ray_test`` reads.
    n_rows: ClassVar[int] = 1
    #: Primitives are themselves intersected through an accelerator (instances): ``hit``
    #: returns an index below the primitive, which ``interaction`` takes back as ``sub``.
    nested: ClassVar[bool] = False
    #: ``ray_test`` is closed-form straight-line code (no loop, a few dozen operations): an
    #: accelerator may test a group of a few such primitives one by one, without a tree
    #: (pbr.accel.unrolled).
    closed_form: ClassVar[bool] = False

    size: int = 0

    @staticmethod
    def of(shapes) -> "ShapeGroup":
        """The group of a scene's shapes of this kind (each with ``index`` in scene.shapes)."""
        raise NotImplementedError

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-primitive float32 boxes (size, 3) min and max, rounded outwards."""
        raise NotImplementedError

    def bbox(self) -> tuple[np.ndarray, np.ndarray]:
        """float32 (3,) min and max over all primitives' ``bounds``."""
        lo, hi = self.bounds()
        return lo.min(axis=0), hi.max(axis=0)

    def rows(self) -> np.ndarray:
        """(size, n_rows, 4) float32: the data ``ray_test`` reads for each primitive."""
        raise NotImplementedError

    def hittable(self) -> np.ndarray:
        """Indices of the primitives that can be hit (an accelerator may skip the others)."""
        return np.arange(self.size)

    @staticmethod
    def ray_test(rows, o, d):
        """(hit, t, u, v) of the ray o + t d against one primitive given by its rows
        (a list of n_rows jt.Array4f); hit only for t > 0. u, v are what ``interaction``
        takes back (barycentrics for triangles)."""
        raise NotImplementedError

    def hit(self, rows, o, d, t_max, active, shadow=False) -> PrimitiveHit:
        """The ray against one primitive, as an accelerator's leaf test calls it. t_max is the
        nearest hit so far (a nested traversal prunes by it); shadow: only whether there is a
        hit before t_max matters. sub is 0 unless the group is ``nested``. By default,
        ``ray_test``."""
        hit, t, u, v = self.ray_test(rows, o, d)
        return PrimitiveHit(hit, t, u, v, 0)

    def refine(self, rows, o, d, t, u, v, t_max, active) -> PrimitiveHit:
        """The group's own hit on one primitive where an accelerator's built-in test
        (``native``, inexact) found (t, u, v) on it; u is rescaled to the piece for
        ``pieces`` > 1. By default ``hit`` from scratch."""
        return self.hit(rows, o, d, t_max, active)

    def interaction(self, ray, p, prim, u, v, active) -> SurfaceHit:
        """Surface data at the hit on primitive ``prim`` (0 .. size-1) for the lanes of active;
        p is ray(t). A ``nested`` group takes ``sub`` (from ``hit``) as a further argument."""
        raise NotImplementedError

    def triangles(self):
        """(positions (V, 3) float32, faces (size, 3) uint32) if every primitive is a world-space
        triangle (an accelerator such as Embree may then take them directly), else None."""
        return None

    def native(self) -> NativeGeometry | None:
        """The group as built-in primitives of an accelerator, or None where it has none for
        them (the accelerator's own BVH then traverses ``bounds``/``rows``/``hit``)."""
        tris = self.triangles()
        return None if tris is None else NativeGeometry("triangles", tris)


def outward(lo, hi):
    """float64 box bounds rounded outwards to float32."""
    lo32, hi32 = lo.astype(np.float32), hi.astype(np.float32)
    lo32 = np.where(lo32 > lo, np.nextafter(lo32, np.float32(-np.inf)), lo32)
    hi32 = np.where(hi32 < hi, np.nextafter(hi32, np.float32(np.inf)), hi32)
    return lo32, hi32


class Shape(Batchable):
    """One shape of the scene. Subclasses set ``kind``, ``group`` (their ShapeGroup class)
    and implement bounds, area and sampling."""
    #: what sampling (an area light's) does not read: its kind is that of its sampling code
    kind_ignore = ("id", "bsdf", "emitter", "sensor", "interior_medium", "exterior_medium", "index",
                   "bsdf_index", "triangle_offset", "vertex_offset", "name", "location", "_location")
    kind: str = ""
    group: ClassVar[type] = ShapeGroup
    bsdf = None
    emitter = None
    sensor = None
    interior_medium = None   # Medium inside the surface (the side its normal points away from)
    exterior_medium = None   # Medium outside (the side its normal points into)
    flip_normals: bool = False
    id: str | None = None
    index: int = -1   # position in the scene's per-shape tables, set by the scene
    #: False for a shape that is not rendered itself (a shapegroup: seen through instances).
    visible: ClassVar[bool] = True

    def tessellation(self) -> Tessellation:
        """The shape as triangles for the rasterizer; raises NotRasterizable where it has none."""
        raise NotRasterizable(f"a {self.kind or type(self).__name__} shape has no triangle form")

    def nested_shapes(self) -> list:
        """Shapes that are intersected only through this one (a shapegroup's, an instance's
        shapegroup's); the scene gives them BSDF and normal-flip entries, not a place in
        its accelerator."""
        return []

    def _read_common(self, props):
        self.id = props.id
        self.flip_normals = props.get_bool("flip_normals", False)
        bsdfs = props.get_objects("bsdf")
        if len(bsdfs) > 1:
            props.error(f"a shape takes at most one BSDF, got {len(bsdfs)}")
        self.bsdf = bsdfs[0] if bsdfs else None
        emitters = props.get_objects("emitter")
        if len(emitters) > 1:
            props.error(f"a shape takes at most one emitter, got {len(emitters)}")
        self.emitter = emitters[0] if emitters else None
        # Media on either side (Mitsuba's Shape: children named interior / exterior)
        self.interior_medium = props.get_object("interior", "medium", None)
        self.exterior_medium = props.get_object("exterior", "medium", None)
        if self.emitter is not None:
            if not getattr(self.emitter, "is_area", False):
                props.error(f"emitter {self.emitter.plugin_name!r} cannot be attached to a shape")
            self.emitter.set_shape(self)
        sensors = props.get_objects("sensor")      # e.g. an irradiancemeter measuring this shape
        if len(sensors) > 1:
            props.error(f"a shape takes at most one sensor, got {len(sensors)}")
        self.sensor = sensors[0] if sensors else None
        if self.sensor is not None:
            if not hasattr(self.sensor, "set_shape"):
                props.error(f"sensor {self.sensor.plugin_name!r} cannot be attached to a shape")
            self.sensor.set_shape(self)

    def surface_area(self) -> float:
        raise NotImplementedError

    def bbox(self):
        """(min, max) numpy (3,) arrays in world space."""
        raise NotImplementedError

    def sample_position(self, sample, active=True) -> PositionSample:
        raise NotImplementedError

    def pdf_position(self, active=True):
        return jt.Float(1.0 / self.surface_area())

    #: emission_bounds gives one bounds per primitive (sample_*_prim sample on one of them)
    per_primitive: ClassVar[bool] = False

    def emission_bounds(self):
        """LightBounds of the surface as a Lambertian emitter of unit power per area (phi = A):
        its box and the cone of its normals, θ_e = π/2. Here the whole sphere of normals;
        per primitive where per_primitive."""
        lo, hi = self.bbox()
        return LightBounds.of(lo, hi, (0, 0, 1), self.surface_area(), -1.0, 0.0)

    def sample_direction_prim(self, it, sample, prim, active=True) -> DirectionSample:
        """sample_direction on primitive ``prim`` only (per_primitive shapes)."""
        return self.sample_direction(it, sample, active)

    def pdf_direction_prim(self, it, ds, prim, active=True):
        return self.pdf_direction(it, ds, active)

    def sample_direction(self, it, sample, active=True) -> DirectionSample:
        """Sample a point by area and convert its density to solid angle at it.p: p_ω = p_A·r²/|cos θ|."""
        return self.direction_to(it, self.sample_position(sample, active))

    @staticmethod
    def direction_to(it, ps) -> DirectionSample:
        """The direction from it.p to the position sample ps, its density turned into solid
        angle: p_ω = p_A·r²/|cos θ|."""
        d = ps.p - it.p
        dist2 = dr.squared_norm(d)
        dist = dr.sqrt(dist2)
        d = d / dist
        cos = dr.abs(dr.dot(d, ps.n))
        pdf = dr.select(cos != 0, ps.pdf * dist2 / cos, 0.0)
        n = dr.width(pdf)
        return DirectionSample(ps.p, ps.n, d, dist, pdf, dr.zeros(jt.Bool, n), dr.zeros(jt.UInt32, n))

    def pdf_direction(self, it, ds, active=True):
        cos = dr.abs(dr.dot(ds.d, ds.n))
        return dr.select(cos != 0, self.pdf_position(active) * dr.square(ds.dist) / cos, 0.0)
