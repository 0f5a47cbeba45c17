"""Triangles, spheres, discs, round B-spline curves and instanced shapegroups of triangles traced by
Embree from inside Dr.Jit kernels (LLVM backend), as Mitsuba does.

Dr.Jit's ray-tracing node (``jit_llvm_ray_trace``) places a call into the kernel being
traced; the kernel then calls a function with a W-wide SoA packet, W =
``jit_llvm_vector_width()``. That function is an adapter generated at run time
(``embree_abi.Adapter``) which calls Embree 4's public ``rtcIntersectW`` / ``rtcOccludedW``
of ``libembree4`` (the ``embreex`` wheel). So a closest-hit or shadow query is one more
operation in the caller's kernel, also inside ``dr.while_loop`` and ``@dr.syntax`` loops.
The binary interfaces, and how each is checked, are described in ``embree_abi.py``.

Node interface (Dr.Jit 1.5): 14 input variables -- coherent, active, o.x, o.y, o.z, tnear,
d.x, d.y, d.z, time, tfar, mask, id, flags -- and, for a closest-hit query, 8 output
variables (new references): valid, t, u, v, primID, geomID, instID, hit_inst; for a shadow
query one: occluded. On a miss only valid and t (= inf) are defined.

Hits: Embree accepts 0 = tnear < t <= tfar (pbr's BVH: 0 < t < maxt; they differ only
where a hit lies exactly at maxt), both faces of every triangle, and returns
barycentrics with p = (1 - u - v) v0 + u v1 + v v2, as pbr's ``ray_triangle``. A hit in an
instance is reported as the instance (its index among the instances) and the primitive of its
shapegroup (``sub``), world-space t (``embree_instances.py``).

Lifetime: kernels run asynchronously, after the Python call that queued them returned.
Each query's node depends on two pointer variables, each on the array at its address (as
Mitsuba's ``cpu_llvm_ray_trace``, so that ``dr.freeze`` can record the kernel): the scene
pointer on a handle variable (the scene mapped as one UInt64), the entry point on the
adapter function mapped as one UInt64 (``_Libraries.entries``, kept for the process). So
the handle outlives every query traced with the scene, even one evaluated after this
object is gone. Embree reads every buffer in place (a group's own arrays where they are
``readable_in_place``, as a MeshGroup's vertices and faces, which its kernels map as well;
else aligned copies), all held by one Dr.Jit array that maps a holder of them. When the
handle is freed, Dr.Jit calls the adapter's native ``scene_freed``, which queues
``rtcReleaseScene`` behind the work already queued (``jit_enqueue_host_func``, as Mitsuba's
``EmbreeAccel::release``) and then drops the handle's reference of that holder array: Dr.Jit
defers freeing its memory until the queued work, the release included, has run.

Crash of the former binding (issue 18, docs/issue18-crash.md): pbr's BVH traversal, not Embree,
stored a stack push 2-4 rows past its dr.alloc_local stack, over the kernel's saved registers
(why a lane's index passed the tree's bound is not known); traverse.py's ``_slot`` now bounds
every index, and the adapters copy every packet.
"""
from __future__ import annotations

import ctypes
import functools
import time
from ctypes import c_uint32, c_void_p
from typing import NamedTuple

import drjit as dr
import numpy as np

from .. import jit as jt
from ..shapes.base import NativeGeometry, native_array, readable_in_place
from . import embree_abi as abi
from .embree_instances import EmbreeInstances

__all__ = ["EmbreeHit", "EmbreeScene", "EmbreeTriangles", "available", "vector_width", "live_scenes"]


class _Libraries:
    """Embree 4, Dr.Jit's node, the probed packet layouts and the adapter; one device."""

    def __init__(self):
        self.embree = abi.EmbreeLibrary()
        self.node = abi.DrJitNode()
        self.rtc, self.jit, self.llvm = self.embree.rtc, self.node.jit, self.node.llvm
        jt.Float(0).index                       # starts the LLVM backend: it sets the width
        self.width()
        # One device for the process, as Mitsuba: its threads build the BVHs.
        self.device = self.embree.new_device(dr.thread_count())
        self.layouts = {w: abi.probe_layout(self.embree, self.device, w) for w in abi.WIDTHS}
        self.created = 0
        #: Why Embree's instances are not used (pbr's BVH then traces instances), or None.
        self.instances_refused = None
        try:
            for w, layout in self.layouts.items():
                abi.probe_instances(self.embree, self.device, w, layout)
        except OSError as e:
            self.instances_refused = str(e)

    def _map(self, pointer: int):
        index = self.jit.var_mem_map(self.llvm, dr.VarType.UInt64.value, pointer, 1, 0)
        out = dr.detail.update_indices(jt.UInt64(0), [index])     # borrows: one more reference
        self.jit.dec_ref(index)
        return out

    @functools.cached_property
    def adapter(self) -> abi.Adapter:
        """The adapter, compiled when the first scene's BVH is built: LLVM's code generator
        then takes its memory (11 MiB) after the build's peak rather than under it."""
        return abi.Adapter(self.embree, self.node, self.layouts)

    @functools.cached_property
    def entries(self) -> dict:
        """Each entry point (shadow, width) as a 1-element UInt64 array mapped at its address,
        for the process: the dependency of the node's function pointer (dr.freeze records a
        pointer through the array whose data it is, an input of the frozen function)."""
        return {(shadow, w): self._map(fn)
                for shadow, fns in ((False, self.adapter.intersect), (True, self.adapter.occluded))
                for w, fn in fns.items()}

    def width(self) -> int:
        """Dr.Jit's LLVM vector width now (``jit_llvm_set_target`` may change it)."""
        w = self.jit.llvm_vector_width()
        if w not in abi.WIDTHS:
            raise OSError(f"Dr.Jit's LLVM vector width is {w}; Embree packets are "
                          f"{', '.join(map(str, abi.WIDTHS))} wide")
        return w


_libs: _Libraries | None = None
_reason: str | None = None


def available() -> tuple[bool, str]:
    """(True, '') if Embree can trace pbr's rays here, else (False, why not)."""
    global _libs, _reason
    if jt.backend != "llvm":
        return False, f"Embree traces on the CPU only (backend is {jt.backend!r})"
    if _libs is None and _reason is None:
        try:
            _libs = _Libraries()
        except (OSError, AttributeError, ImportError) as e:
            _reason = str(e)
    return (True, "") if _libs is not None else (False, _reason)


def vector_width() -> int:
    """Rays per Embree packet call: Dr.Jit's LLVM vector width."""
    return _require().width()


def live_scenes() -> int:
    """Embree scenes built by this process and not yet released (0 before Embree loads).
    A release is queued behind the kernels that may trace the scene: sync first."""
    if _libs is None or not _libs.created:
        return 0
    return _libs.created - _libs.adapter.released()


def _require() -> _Libraries:
    ok, why = available()
    if not ok:
        raise RuntimeError(f"Embree is not available: {why}")
    return _libs


class EmbreeHit(NamedTuple):
    """Closest hit along each ray; t = inf, u = v = 0, prim = geom = sub = 0 where nothing is
    hit."""
    valid: object   # jt.Bool
    t: object       # jt.Float
    u: object       # jt.Float, triangles: p = (1 - u - v) v0 + u v1 + v v2
    v: object       # jt.Float
    prim: object    # jt.UInt32, primitive within its geometry (row of ``faces``; an instance)
    geom: object    # jt.UInt32, position of the geometry in the scene's list
    sub: object     # jt.UInt32, in an instance: the primitive in its shapegroup's Accel


#: Embree geometry type and buffers of each NativeGeometry kind (rtcore_geometry.h,
#: rtcore_buffer.h): (type, [(buffer type, format, floats per item)]), one item per primitive
#: except triangles' and curves' vertices.
_KINDS = {
    "triangles": (abi.GEOMETRY_TYPE_TRIANGLE, None),
    "linear_curves": (abi.GEOMETRY_TYPE_ROUND_LINEAR_CURVE, None),
    "bspline_curves": (abi.GEOMETRY_TYPE_ROUND_BSPLINE_CURVE, None),
    "spheres": (abi.GEOMETRY_TYPE_SPHERE_POINT, [(abi.BUFFER_TYPE_VERTEX, abi.FORMAT_FLOAT4, 4)]),
    "discs": (abi.GEOMETRY_TYPE_ORIENTED_DISC_POINT,
              [(abi.BUFFER_TYPE_VERTEX, abi.FORMAT_FLOAT4, 4),
               (abi.BUFFER_TYPE_NORMAL, abi.FORMAT_FLOAT3, 3)]),
}


def _buffers(geometry):
    """[(buffer type, format, stride, count, uint32 words)] of one NativeGeometry; the words
    are the geometry's own arrays where they already have Embree's types (no copy)."""
    if geometry.kind == "triangles":
        positions, faces = geometry.arrays
        p = np.ascontiguousarray(positions, np.float32)
        f = np.asarray(faces)
        if p.ndim != 2 or p.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
            raise ValueError(f"EmbreeScene: positions must be (V, 3) and faces (F, 3), got "
                             f"{p.shape} and {f.shape}")
        if f.size and (f.min() < 0 or f.max() >= len(p)):
            raise ValueError(f"EmbreeScene: face index outside [0, {len(p)})")
        return [(abi.BUFFER_TYPE_VERTEX, abi.FORMAT_FLOAT3, 12, len(p), p.view(np.uint32)),
                (abi.BUFFER_TYPE_INDEX, abi.FORMAT_UINT3, 12, len(f), np.ascontiguousarray(f, np.uint32))]
    if geometry.kind in ("linear_curves", "bspline_curves"):
        return _curve_buffers(geometry)
    if geometry.kind not in _KINDS:
        raise ValueError(f"EmbreeScene: unknown geometry kind {geometry.kind!r}")
    out = []
    for (buffer, fmt, width), a in zip(_KINDS[geometry.kind][1], geometry.arrays):
        a = np.ascontiguousarray(a, np.float32)
        if a.ndim != 2 or a.shape[1] != width:
            raise ValueError(f"EmbreeScene: {geometry.kind} need ({len(a)}, {width}) arrays, "
                             f"got {a.shape}")
        out.append((buffer, fmt, 4 * width, len(a), a.view(np.uint32)))
    return out


def _curve_buffers(geometry):
    """B-spline curves' buffers: control points float4 (x, y, z, r) and, per segment, the uint index of
    its first control point (Mitsuba's embree_geometry()); no flags buffer: Embree takes
    segments whose first points are consecutive as neighbours."""
    points, first = geometry.arrays
    p = np.ascontiguousarray(points, np.float32)
    f = np.ascontiguousarray(first).reshape(-1)
    span = 2 if geometry.kind == "linear_curves" else 4
    if p.ndim != 2 or p.shape[1] != 4:
        raise ValueError(f"EmbreeScene: {geometry.kind} need (V, 4) control points, got {p.shape}")
    if f.size and (f.min() < 0 or f.max() + span > len(p)):
        raise ValueError(f"EmbreeScene: {geometry.kind} segment index outside [0, {len(p) - span}]")
    return [(abi.BUFFER_TYPE_VERTEX, abi.FORMAT_FLOAT4, 16, len(p), p.view(np.uint32)),
            (abi.BUFFER_TYPE_INDEX, abi.FORMAT_UINT, 4, len(f), f.astype(np.uint32))]


class EmbreeScene:
    """One Embree scene of native geometries (``pbr.shapes.base.NativeGeometry``: triangles,
    spheres, oriented discs, round B-spline curves, and instances of shapegroups of triangles,
    ``embree_instances.py``); closest-hit and any-hit queries for Dr.Jit rays."""

    def __init__(self, geometries):
        start = time.perf_counter()
        libs = _require()
        self._instances = None
        if any(g.kind == "instances" for g in geometries):
            if libs.instances_refused:
                raise RuntimeError(f"Embree's instances are not used: {libs.instances_refused}")
            self._instances = EmbreeInstances(geometries)
        plain = [g for g in geometries if g.kind != "instances"]
        # Buffers of the scene's own geometries, then of the instanced ones (its prototypes').
        natives = plain + (self._instances.geometries if self._instances else [])
        buffers = [_buffers(g) for g in natives]
        for g, bufs in zip(natives, buffers):
            if any(not np.isfinite(w.view(np.float32)).all()
                   for kind, fmt, _, _, w in bufs if fmt not in (abi.FORMAT_UINT3, abi.FORMAT_UINT)):
                raise ValueError(f"EmbreeScene: non-finite {g.kind} data")
        sizes = iter([bufs[-1][3] if _KINDS[g.kind][1] is None else bufs[0][3]
                      for g, bufs in zip(plain, buffers)])
        self.sizes = [len(g.arrays[0]) if g.kind == "instances" else next(sizes)
                      for g in geometries]
        # Embree reads every buffer in place: 16-byte aligned and followed by at least one free
        # word (it reads a float3's last item with a 16-byte load); others are copied so.
        buffers = [[(*b[:4], _in_place(b[4])) for b in bufs] for bufs in buffers]
        holder = _holder([w for bufs in buffers for *_, w in bufs])

        rtc = libs.rtc
        made = [_new_geometry(libs, g, bufs) for g, bufs in zip(natives, buffers)]
        scene = rtc.rtcNewScene(libs.device)
        rtc.rtcSetSceneBuildQuality(scene, abi.BUILD_QUALITY_HIGH)
        rtc.rtcSetSceneFlags(scene, abi.SCENE_FLAG_NONE)
        own = iter(made[:len(plain)])
        for k, g in enumerate(geometries):
            if g.kind != "instances":
                geom = next(own)
                rtc.rtcAttachGeometryByID(scene, geom, k)   # geomID: the position in the list
                rtc.rtcReleaseGeometry(geom)                # the scene holds it
        if self._instances is not None:
            self._instances.attach(libs, scene, made[len(plain):])
        rtc.rtcCommitScene(scene)
        error = libs.embree.error(libs.device)
        if error:
            rtc.rtcReleaseScene(scene)
            raise RuntimeError(f"Embree: building the BVH failed ({error})")
        self._scene = scene
        self._handle = _scene_handle(libs, scene, [holder])
        self._entries = libs.entries        # frozen passes' inputs (pbr.freeze walks them)
        self.build_seconds = time.perf_counter() - start

    def intersect(self, o, d, maxt, active=True, coherent=False, mint=0.0) -> EmbreeHit:
        """Nearest hit with mint <= t <= maxt (0 < t for mint = 0) of rays o + t d
        (jt.Array3f, any non-zero d)."""
        out = self._trace(o, d, maxt, active, coherent, shadow=False, mint=mint)
        valid, t = _steal(jt.Bool, out[0]), _steal(jt.Float, out[1])
        u, v = _steal(jt.Float, out[2]), _steal(jt.Float, out[3])
        prim, geom = _steal(jt.UInt32, out[4]), _steal(jt.UInt32, out[5])
        inst, in_instance = _steal(jt.UInt32, out[6]), _steal(jt.Bool, out[7])
        sub = dr.zeros(jt.UInt32, dr.width(valid))
        if self._instances is not None:
            geom, prim, sub = self._instances.hit(geom, prim, inst, in_instance)
        return EmbreeHit(valid, t, dr.select(valid, u, 0.0), dr.select(valid, v, 0.0),
                         dr.select(valid, prim, 0), dr.select(valid, geom, 0), sub)

    def occluded(self, o, d, maxt, active=True, coherent=False):
        """Whether anything is hit with 0 < t <= maxt (jt.Bool)."""
        return _steal(jt.Bool, self._trace(o, d, maxt, active, coherent, shadow=True)[0])

    def _trace(self, o, d, maxt, active, coherent, shadow, mint=0.0):
        libs = _libs
        o, d = jt.Array3f(o), jt.Array3f(d)
        maxt, active, coherent = jt.Float(maxt), jt.Bool(active), jt.Bool(coherent)
        zero, ones, tnear = jt.Float(0.0), jt.UInt32(0xFFFFFFFF), jt.Float(mint)
        none = jt.UInt32(0)
        # Inputs in the node's order; mask = all ones, so that rays meet every geometry
        # whether or not this Embree build tests ray masks.
        inputs = (coherent, active, o.x, o.y, o.z, tnear, d.x, d.y, d.z, zero, maxt,
                  ones, none, none)
        # Checked here: the node's own error is a C++ exception, which ctypes cannot pass on.
        widths = {dr.width(a) for a in inputs} - {1}
        if len(widths) > 1:
            raise ValueError(f"EmbreeScene: ray arrays of different widths {sorted(widths)}")
        ins = (c_uint32 * 14)(*(a.index for a in inputs))
        outs = (c_uint32 * 8)()
        jit = libs.jit
        # The node sizes its packet by the vector width of the kernel being traced.
        adapter = libs.adapter.occluded if shadow else libs.adapter.intersect
        width = libs.width()
        entry = libs.entries[shadow, width]
        func = jit.var_pointer(libs.llvm, adapter[width], entry.index, 0)
        scene = jit.var_pointer(libs.llvm, self._scene, self._handle.index, 0)
        try:
            jit.ray_trace(func, scene, int(shadow), ins, outs)
        finally:
            jit.dec_ref(func)
            jit.dec_ref(scene)
        return list(outs)


def _new_geometry(libs, geometry, buffers) -> int:
    """A committed Embree geometry of one NativeGeometry over its buffers, read in place (the
    caller releases it once attached)."""
    rtc = libs.rtc
    geom = rtc.rtcNewGeometry(libs.device, _KINDS[geometry.kind][0])
    for buffer, fmt, stride, count, w in buffers:
        rtc.rtcSetSharedGeometryBuffer(geom, buffer, 0, fmt, w.ctypes.data, 0, stride, count)
    rtc.rtcCommitGeometry(geom)
    return geom


def _scene_handle(libs, scene: int, arrays):
    """Embree scene ``scene`` mapped as one UInt64, the dependency of its pointer variable.
    Its free callback (the adapter's native scene_freed) queues rtcReleaseScene behind the
    queued kernels and then drops a reference of each of ``arrays`` (the Dr.Jit arrays whose
    memory Embree reads), so that their memory outlives the scene."""
    references = [a.index for a in arrays]
    payload = libs.adapter.scene_payload(scene, references)
    for r in references:
        libs.jit.inc_ref(r)
    handle = libs.jit.var_mem_map(libs.llvm, dr.VarType.UInt64.value, scene, 1, 0)
    libs.jit.var_set_callback(handle, libs.adapter.scene_freed, payload)
    libs.created += 1
    return _steal(jt.UInt64, handle)


def _in_place(words: np.ndarray) -> np.ndarray:
    """words where Embree may read them as they lie, else an aligned copy with a free word after."""
    if readable_in_place(words):
        return words
    out = native_array(words.shape, words.dtype)
    out[...] = words
    return out


class _Holder:
    """The buffers Embree reads, behind numpy's array interface: an array of it views the
    first of four aligned words of the holder's own and keeps the holder (all buffers) alive."""

    def __init__(self, buffers: list):
        self.buffers = buffers
        self.anchor = native_array((4,), np.uint32)
        self.anchor.fill(0)
        self.__array_interface__ = {"shape": (4,), "typestr": "<u4", "version": 3,
                                    "data": (self.anchor.ctypes.data, False)}


def _holder(buffers: list):
    """A jt.UInt32 that maps (Dr.Jit copies nothing; it holds the numpy array) a _Holder of
    ``buffers``: while it lives, so does their memory."""
    holder = _Holder(buffers)
    out = jt.UInt32(np.asarray(holder))
    # var_data returns a new reference to the variable whose memory ptr is (``out`` itself).
    _libs.jit.dec_ref(_libs.jit.var_data(out.index, ctypes.byref(ptr := c_void_p())))
    if ptr.value != holder.anchor.ctypes.data:
        raise RuntimeError("EmbreeScene: Dr.Jit copied a numpy array instead of mapping it; "
                           "the buffers Embree reads would not be kept alive")
    return out


def _steal(tp, index: int):
    """A Dr.Jit array of type tp that takes over the reference ``index``."""
    out = dr.detail.update_indices(tp(0), [index])    # borrows: one more reference
    _libs.jit.dec_ref(index)
    return out


class EmbreeTriangles(EmbreeScene):
    """An Embree scene of one triangle geometry."""

    def __init__(self, positions, faces):
        """positions: (V, 3) world-space vertices (as float32); faces: (F, 3) vertex indices."""
        super().__init__([NativeGeometry("triangles", (positions, faces))])
        self.n_vertices, self.n_triangles = len(positions), self.sizes[0]
