"""Triangles traced by Embree from inside Dr.Jit kernels (LLVM backend), as Mitsuba does.

Dr.Jit's ray-tracing node (``jit_llvm_ray_trace`` in libdrjit-core) places a call into the
kernel being traced; the kernel then calls ``f(valid, scene, context, rayhit)`` with a
W-wide SoA packet, W = ``jit_llvm_vector_width()``: the convention of Embree 3's
``rtcIntersectW`` / ``rtcOccludedW``. So a closest-hit or shadow query is one more
operation in the caller's kernel, also inside ``dr.while_loop`` and ``@dr.syntax`` loops.

The Embree 3 library is the one that the ``mitsuba`` wheel (a pbr dependency) ships,
``libembree3.so`` (Embree 3.13). It is built with its API inside the C++ namespace
``mitsuba``, so its functions are found by their mangled names (``_ZN7mitsuba...``) and
called through ctypes; Dr.Jit's C++ API is reached the same way. Nothing is compiled.

Node interface (Dr.Jit 1.5; ``jit.h`` still lists 13 inputs): 14 input variables --
coherent, active, o.x, o.y, o.z, tnear, d.x, d.y, d.z, time, tfar, mask, id, flags --
and, for a closest-hit query, 8 output variables (new references): valid, t, u, v, primID,
geomID, instID, hit_inst; for a shadow query one: occluded. On a miss only valid and t
(= inf) are defined.

Hits: Embree accepts 0 = tnear < t <= tfar (pbr's BVH: 0 < t < maxt; they differ only
where a hit lies exactly at maxt), both faces of every triangle, and returns
barycentrics with p = (1 - u - v) v0 + u v1 + v v2, as pbr's ``ray_triangle``.

Lifetime: kernels run asynchronously, after the Python call that queued them returned.
Each query's node depends on two pointer variables: the scene pointer, which depends on a
handle variable (the scene mapped as one UInt64), and the entry point, which depends on
the Dr.Jit array of vertices and faces that Embree reads in place (shared buffers). So
both outlive every query traced with them, even one evaluated after this object is gone.
When the handle is freed, a callback queues ``rtcReleaseScene`` behind the work already
queued (``jit_enqueue_host_func``, as Mitsuba's ``EmbreeAccel::release``); Dr.Jit
likewise defers freeing the array's memory until the queued work has run.
"""
from __future__ import annotations

import ctypes
import os
import platform
import sys
import time
from ctypes import POINTER, c_char_p, c_int, c_size_t, c_uint, c_uint32, c_void_p
from typing import NamedTuple

import drjit as dr
import numpy as np

from .. import jit as jt

__all__ = ["EmbreeHit", "EmbreeTriangles", "available", "vector_width"]

# Embree 3 enumerations (embree3/rtcore_*.h).
_GEOMETRY_TYPE_TRIANGLE = 0
_BUFFER_TYPE_INDEX, _BUFFER_TYPE_VERTEX = 0, 1
_FORMAT_UINT3, _FORMAT_FLOAT3 = 0x5003, 0x9003
_BUILD_QUALITY_HIGH = 2      # Mitsuba's choice (scene_embree.inl)
_SCENE_FLAG_NONE = 0         # not ROBUST: Mitsuba's default (embree_use_robust_intersections)
_ERRORS = {1: "unknown", 2: "invalid argument", 3: "invalid operation", 4: "out of memory",
           5: "unsupported CPU", 6: "cancelled"}

#: Embree 3 functions: name -> (symbol in the mitsuba wheel's libembree3.so, result, arguments).
_RTC = {
    "rtcNewDevice": ("_ZN7mitsuba12rtcNewDeviceEPKc", c_void_p, [c_char_p]),
    "rtcGetDeviceError": ("_ZN7mitsuba17rtcGetDeviceErrorEPNS_11RTCDeviceTyE", c_int, [c_void_p]),
    "rtcNewScene": ("_ZN7mitsuba11rtcNewSceneEPNS_11RTCDeviceTyE", c_void_p, [c_void_p]),
    "rtcSetSceneFlags": ("_ZN7mitsuba16rtcSetSceneFlagsEPNS_10RTCSceneTyENS_13RTCSceneFlagsE",
                         None, [c_void_p, c_int]),
    "rtcSetSceneBuildQuality": (
        "_ZN7mitsuba23rtcSetSceneBuildQualityEPNS_10RTCSceneTyENS_15RTCBuildQualityE",
        None, [c_void_p, c_int]),
    "rtcNewGeometry": ("_ZN7mitsuba14rtcNewGeometryEPNS_11RTCDeviceTyENS_15RTCGeometryTypeE",
                       c_void_p, [c_void_p, c_int]),
    "rtcSetSharedGeometryBuffer": (
        "_ZN7mitsuba26rtcSetSharedGeometryBufferEPNS_13RTCGeometryTyENS_13RTCBufferTypeEj"
        "NS_9RTCFormatEPKvmmm",
        None, [c_void_p, c_int, c_uint, c_int, c_void_p, c_size_t, c_size_t, c_size_t]),
    "rtcCommitGeometry": ("_ZN7mitsuba17rtcCommitGeometryEPNS_13RTCGeometryTyE", None, [c_void_p]),
    "rtcAttachGeometry": ("_ZN7mitsuba17rtcAttachGeometryEPNS_10RTCSceneTyEPNS_13RTCGeometryTyE",
                          c_uint, [c_void_p, c_void_p]),
    "rtcReleaseGeometry": ("_ZN7mitsuba18rtcReleaseGeometryEPNS_13RTCGeometryTyE",
                           None, [c_void_p]),
    "rtcCommitScene": ("_ZN7mitsuba14rtcCommitSceneEPNS_10RTCSceneTyE", None, [c_void_p]),
    "rtcReleaseScene": ("_ZN7mitsuba15rtcReleaseSceneEPNS_10RTCSceneTyE", None, [c_void_p]),
}

#: Packet entry points by width: rtcIntersectW(valid, scene, context, RTCRayHitW) and
#: rtcOccludedW(valid, scene, context, RTCRayW). Not width 1: there the node stores the ray
#: at the offsets of the packet layout (after a valid mask it leaves out) with 4-byte
#: alignment, which rtcIntersect1's RTCRayHit does not match (it crashed).
_ENTRY = {
    4: ("_ZN7mitsuba13rtcIntersect4EPKiPNS_10RTCSceneTyEPNS_19RTCIntersectContextEPNS_10RTCRayHit4E",
        "_ZN7mitsuba12rtcOccluded4EPKiPNS_10RTCSceneTyEPNS_19RTCIntersectContextEPNS_7RTCRay4E"),
    8: ("_ZN7mitsuba13rtcIntersect8EPKiPNS_10RTCSceneTyEPNS_19RTCIntersectContextEPNS_10RTCRayHit8E",
        "_ZN7mitsuba12rtcOccluded8EPKiPNS_10RTCSceneTyEPNS_19RTCIntersectContextEPNS_7RTCRay8E"),
    16: ("_ZN7mitsuba14rtcIntersect16EPKiPNS_10RTCSceneTyEPNS_19RTCIntersectContextEPNS_11RTCRayHit16E",
         "_ZN7mitsuba13rtcOccluded16EPKiPNS_10RTCSceneTyEPNS_19RTCIntersectContextEPNS_8RTCRay16E"),
}

_FREE_CALLBACK = ctypes.CFUNCTYPE(None, c_uint32, c_int, c_void_p)

#: Dr.Jit core functions (C++ linkage in libdrjit-core): name -> (symbol, result, arguments).
_JIT = {
    "ray_trace": ("_Z18jit_llvm_ray_tracejjiPKjPj", None,
                  [c_uint32, c_uint32, c_int, POINTER(c_uint32), POINTER(c_uint32)]),
    "var_pointer": ("_Z15jit_var_pointer10JitBackendPKvji", c_uint32,
                    [c_int, c_void_p, c_uint32, c_int]),
    "var_data": ("_Z12jit_var_datajPPv", c_uint32, [c_uint32, POINTER(c_void_p)]),
    "var_mem_map": ("_Z15jit_var_mem_map10JitBackend7VarTypePvmi", c_uint32,
                    [c_int, c_int, c_void_p, c_size_t, c_int]),
    "var_set_callback": ("_Z20jit_var_set_callbackjPFvjiPvES_", None,
                         [c_uint32, _FREE_CALLBACK, c_void_p]),
    "enqueue_host_func": ("_Z21jit_enqueue_host_func10JitBackendPFvPvES0_", None,
                          [c_int, c_void_p, c_void_p]),
    "dec_ref": ("_Z20jit_var_dec_ref_implj", None, [c_uint32]),
    "llvm_vector_width": ("_Z21jit_llvm_vector_widthv", c_uint32, []),
}


class _Libraries:
    """The resolved functions of libembree3 and libdrjit-core, and the Embree device."""

    def __init__(self):
        embree = ctypes.CDLL(_embree_path())
        self.rtc = _functions(embree, _RTC)
        self.jit = _functions(ctypes.CDLL(os.path.join(os.path.dirname(dr.__file__),
                                                       "libdrjit-core.so")), _JIT)
        self.llvm = dr.JitBackend.LLVM.value
        #: width -> (rtcIntersectW, rtcOccludedW) addresses
        self.entry = {w: tuple(_address(embree, s) for s in names) for w, names in _ENTRY.items()}
        self.release_scene_fn = _address(embree, _RTC["rtcReleaseScene"][0])
        jt.Float(0).index                       # starts the LLVM backend: it sets the width
        self.width()
        # One device for the process, as Mitsuba: its threads build the BVHs.
        self.device = self.rtc.rtcNewDevice(f"threads={max(1, dr.thread_count())}".encode())
        if not self.device:
            raise OSError("rtcNewDevice failed: " + _ERRORS.get(self.rtc.rtcGetDeviceError(None),
                                                                "no error code"))

    def width(self) -> int:
        """Dr.Jit's LLVM vector width now (``jit_llvm_set_target`` may change it)."""
        w = self.jit.llvm_vector_width()
        if w not in _ENTRY:
            raise OSError(f"Dr.Jit's LLVM vector width is {w}; Embree 3 packets are "
                          f"{', '.join(map(str, _ENTRY))} wide")
        return w

    def check(self, what: str):
        code = self.rtc.rtcGetDeviceError(self.device)
        if code:
            raise RuntimeError(f"Embree: {what} failed ({_ERRORS.get(code, code)})")


def _embree_path() -> str:
    """libembree3 of the mitsuba wheel: <site-packages>/mitsuba/. Found on sys.path rather than
    through the import system, since ``import mitsuba`` replaces the package in sys.modules
    by an extension module that has no package folder."""
    name = {"Linux": "libembree3.so", "Darwin": "libembree3.dylib"}.get(platform.system())
    if name is None:
        raise OSError(f"no Embree 3 bridge on {platform.system()} (the API's C++ symbol names "
                      f"are resolved for the Itanium ABI only)")
    for folder in sys.path:
        path = os.path.join(folder or os.curdir, "mitsuba", name)
        if os.path.isfile(path):
            return path
    raise OSError(f"mitsuba/{name} not found on sys.path (it comes with the mitsuba wheel)")


def _address(lib, symbol: str) -> int:
    return ctypes.cast(getattr(lib, symbol), c_void_p).value


def _functions(lib, table: dict):
    """An object with one typed ctypes function per entry of table."""
    out = type("Functions", (), {})()
    for name, (symbol, restype, argtypes) in table.items():
        fn = getattr(lib, symbol)            # AttributeError: not exported by this build
        fn.restype, fn.argtypes = restype, argtypes
        setattr(out, name, fn)
    return out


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
        except (OSError, AttributeError) as e:
            _reason = str(e)
    return (True, "") if _libs is not None else (False, _reason)


def vector_width() -> int:
    """Rays per Embree packet call: Dr.Jit's LLVM vector width."""
    return _require().width()


def _require() -> _Libraries:
    ok, why = available()
    if not ok:
        raise RuntimeError(f"Embree is not available: {why}")
    return _libs


def _queue_release(index: int, free: int, scene: int) -> None:
    """Dr.Jit's callback when the scene handle is freed: release the Embree scene after the
    work queued so far (which may still trace it)."""
    if free and _libs is not None:
        _libs.jit.enqueue_host_func(_libs.llvm, _libs.release_scene_fn, scene)


_queue_release_c = _FREE_CALLBACK(_queue_release)     # module-level: must outlive every scene


class EmbreeHit(NamedTuple):
    """Closest hit along each ray; t = inf, u = v = 0 and prim = 0 where nothing is hit."""
    valid: object   # jt.Bool
    t: object       # jt.Float
    u: object       # jt.Float, p = (1 - u - v) v0 + u v1 + v v2
    v: object       # jt.Float
    prim: object    # jt.UInt32, row of ``faces``


class EmbreeTriangles:
    """One Embree triangle geometry; closest-hit and any-hit queries for Dr.Jit rays."""

    def __init__(self, positions, faces):
        """positions: (V, 3) world-space vertices (as float32); faces: (F, 3) vertex indices."""
        start = time.perf_counter()
        libs = _require()
        p = np.ascontiguousarray(positions, np.float32)
        f = np.ascontiguousarray(faces)
        if p.ndim != 2 or p.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
            raise ValueError(f"EmbreeTriangles: positions must be (V, 3) and faces (F, 3), got "
                             f"{p.shape} and {f.shape}")
        if not np.isfinite(p).all():
            raise ValueError("EmbreeTriangles: non-finite vertex position")
        if f.size and (f.min() < 0 or f.max() >= len(p)):
            raise ValueError(f"EmbreeTriangles: face index outside [0, {len(p)})")
        self.n_vertices, self.n_triangles = len(p), len(f)
        # One array, shared with Embree: vertices, one word of padding (Embree reads the last
        # vertex with a 16-byte load), then the faces.
        words = np.concatenate([p.view(np.uint32).ravel(), np.zeros(1, np.uint32),
                                f.astype(np.uint32).ravel()])
        self._geometry = jt.UInt32(words)
        index = libs.jit.var_data(self._geometry.index, ctypes.byref(ptr := c_void_p()))
        libs.jit.dec_ref(index)                 # var_data returned a new reference to it
        # The copy into that memory is queued like any kernel: Embree reads it right below.
        dr.sync_thread()
        faces_offset = 4 * (3 * self.n_vertices + 1)

        rtc = libs.rtc
        scene = rtc.rtcNewScene(libs.device)
        rtc.rtcSetSceneBuildQuality(scene, _BUILD_QUALITY_HIGH)
        rtc.rtcSetSceneFlags(scene, _SCENE_FLAG_NONE)
        if self.n_triangles:
            geom = rtc.rtcNewGeometry(libs.device, _GEOMETRY_TYPE_TRIANGLE)
            rtc.rtcSetSharedGeometryBuffer(geom, _BUFFER_TYPE_VERTEX, 0, _FORMAT_FLOAT3, ptr, 0,
                                           12, self.n_vertices)
            rtc.rtcSetSharedGeometryBuffer(geom, _BUFFER_TYPE_INDEX, 0, _FORMAT_UINT3, ptr,
                                           faces_offset, 12, self.n_triangles)
            rtc.rtcCommitGeometry(geom)
            rtc.rtcAttachGeometry(scene, geom)
            rtc.rtcReleaseGeometry(geom)        # the scene holds it
        rtc.rtcCommitScene(scene)
        libs.check("building the BVH")
        self._scene = scene
        handle = libs.jit.var_mem_map(libs.llvm, dr.VarType.UInt64.value, scene, 1, 0)
        libs.jit.var_set_callback(handle, _queue_release_c, scene)
        self._handle = _steal(jt.UInt64, handle)
        self.build_seconds = time.perf_counter() - start

    def intersect(self, o, d, maxt, active=True, coherent=False) -> EmbreeHit:
        """Nearest hit with 0 < t <= maxt of rays o + t d (jt.Array3f, any non-zero d)."""
        out = self._trace(o, d, maxt, active, coherent, shadow=False)
        valid, t = _steal(jt.Bool, out[0]), _steal(jt.Float, out[1])
        u, v = _steal(jt.Float, out[2]), _steal(jt.Float, out[3])
        prim = _steal(jt.UInt32, out[4])
        for k in (5, 6, 7):                     # geomID (always 0), instID, hit_inst
            _libs.jit.dec_ref(out[k])
        return EmbreeHit(valid, t, dr.select(valid, u, 0.0), dr.select(valid, v, 0.0),
                         dr.select(valid, prim, 0))

    def occluded(self, o, d, maxt, active=True, coherent=False):
        """Whether anything is hit with 0 < t <= maxt (jt.Bool)."""
        return _steal(jt.Bool, self._trace(o, d, maxt, active, coherent, shadow=True)[0])

    def _trace(self, o, d, maxt, active, coherent, shadow):
        libs = _libs
        o, d = jt.Array3f(o), jt.Array3f(d)
        maxt, active, coherent = jt.Float(maxt), jt.Bool(active), jt.Bool(coherent)
        zero, ones = jt.Float(0.0), jt.UInt32(0xFFFFFFFF)
        none = jt.UInt32(0)
        # Inputs in the node's order; mask = all ones, so that rays meet every geometry
        # whether or not this Embree build tests ray masks.
        inputs = (coherent, active, o.x, o.y, o.z, zero, d.x, d.y, d.z, zero, maxt,
                  ones, none, none)
        # Checked here: the node's own error is a C++ exception, which ctypes cannot pass on.
        widths = {dr.width(a) for a in inputs} - {1}
        if len(widths) > 1:
            raise ValueError(f"EmbreeTriangles: ray arrays of different widths {sorted(widths)}")
        ins = (c_uint32 * 14)(*(a.index for a in inputs))
        outs = (c_uint32 * 8)()
        jit = libs.jit
        # The node sizes its packet by the vector width of the kernel being traced.
        entry = libs.entry[libs.width()][1 if shadow else 0]
        func = jit.var_pointer(libs.llvm, entry, self._geometry.index, 0)
        scene = jit.var_pointer(libs.llvm, self._scene, self._handle.index, 0)
        try:
            jit.ray_trace(func, scene, int(shadow), ins, outs)
        finally:
            jit.dec_ref(func)
            jit.dec_ref(scene)
        return list(outs)


def _steal(tp, index: int):
    """A Dr.Jit array of type tp that takes over the reference ``index``."""
    out = dr.detail.update_indices(tp(0), [index])    # borrows: one more reference
    _libs.jit.dec_ref(index)
    return out
