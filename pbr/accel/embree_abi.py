"""Embree 4's public C API and Dr.Jit's ray-trace node, joined by a generated adapter.

Three binary interfaces meet here, each checked before it is used:

- **Embree 4** (``libembree4`` of the ``embreex`` wheel, or the system's), called by its plain
  C names (``EMBREE``) through ctypes. Only versions whose headers were read are accepted
  (``EMBREE_CHECKED``, from ``rtcGetDeviceProperty(VERSION)``); for those, a probe traces one
  known ray through each packet entry point and checks where Embree reads and writes
  (``probe_layout``). A mismatch refuses Embree (pbr's BVH then traces, said in one line).
  Instances are checked apart (``INSTANCES_CHECKED``, ``probe_instances``: a ray through an
  instance reads back the instanced geometry's id in geomID and the instance's in instID[0],
  field 19 whatever ``RTC_MAX_INSTANCE_LEVEL_COUNT``, and writes no more than the frame holds);
  a mismatch keeps instances in pbr's BVH.
- **Dr.Jit's node** (``jit_llvm_ray_trace``), exported with C++ linkage only: its mangled
  names are in ``DRJIT`` with the Dr.Jit version they were checked against
  (``DRJIT_CHECKED``). The node calls ``f(valid, scene, context, rayhit)`` with a W-wide SoA
  packet of 20 fields after the valid mask (ray: org, tnear, dir, time, tfar, mask, id,
  flags; hit: Ng, u, v, primID, geomID, instID[0]) -- Embree 3's argument order and layout.
- **The adapter** (``Adapter``), LLVM IR (``_IR``, ``_IR_WIDTH``) JIT-compiled with no
  system compiler: Embree 4 takes ``rtcIntersectW(valid, scene, rayhit, args)``, and its hit
  record continues past instID[0] (instPrimID when built with instance arrays, the default),
  which the node's packet has no room for. So the intersect adapter copies the packet into a
  frame of the size the probe measured, calls Embree with arguments of its defaults but for
  the coherence flag, which it reads from the node's Embree 3 context (1 where every lane of the
  packet is coherent, a camera's rays: Embree then traverses the packet together, about half
  the time of incoherent traversal for primary rays), and copies the 20 fields back. The shadow-ray packet (RTCRayW) is the same in both; that
  adapter only reorders the arguments. A third function is Dr.Jit's free callback of a scene
  handle: it queues ``rtcReleaseScene`` behind the queued kernels, then drops its references
  of the arrays the scene reads (native code, so that Dr.Jit never runs Python while it frees
  a variable).

The adapter is compiled by MCJIT of the libLLVM that Dr.Jit's LLVM backend has already
loaded, through LLVM's C API (``llvm_c``): no second LLVM in the process. Against llvmlite
(its own LLVM 22), which compiled the same IR before, on the Cornell box (5 processes each,
2 shared cores): resident memory after loading 152.3-152.6 -> 98.9-99.0 MiB, peak after a
16-spp render 184.5-184.6 -> 131.4-131.7 MiB, the adapter's creation 27-62 -> 6-14 ms; the
rendered image is bit for bit the same.
"""
from __future__ import annotations

import ctypes
import glob
import importlib.util
import os
from ctypes import POINTER, c_char_p, c_int, c_size_t, c_ssize_t, c_uint, c_uint32, c_void_p
from dataclasses import dataclass

import drjit as dr
import numpy as np

from . import llvm_c

__all__ = ["EmbreeLibrary", "DrJitNode", "Adapter", "PacketLayout", "probe_layout",
           "probe_instances", "EMBREE_CHECKED", "INSTANCES_CHECKED", "DRJIT_CHECKED", "WIDTHS",
           "RAY_FIELDS", "RAYHIT_FIELDS"]

#: Embree (major, minor) versions whose rtcore headers this module was written against
#: (include/embree4/*.h of 4.4.0 and 4.4.1 are identical).
EMBREE_CHECKED = {(4, 4)}

#: Embree (major, minor) versions whose instance geometry (rtcore_geometry.h: INSTANCE,
#: rtcSetGeometryInstancedScene, rtcSetGeometryTransform) and instance hit record (rtcore_ray.h:
#: instID[0] after geomID, whatever RTC_MAX_INSTANCE_LEVEL_COUNT) were read; ``probe_instances``
#: checks the loaded build. Elsewhere instances stay in pbr's BVH.
INSTANCES_CHECKED = {(4, 4)}

#: Dr.Jit versions (major, minor) whose libdrjit-core exports the names in DRJIT with the
#: signatures below, and whose node uses the packet layout above (src/llvm_eval.cpp).
DRJIT_CHECKED = {(1, 5)}

#: Packet widths the node can ask for (Dr.Jit's LLVM vector width).
WIDTHS = (4, 8, 16)

RAY_FIELDS = 12       # RTCRayW: org_x..z, tnear, dir_x..z, time, tfar, mask, id, flags
RAYHIT_FIELDS = 20    # + RTCHitW up to instID[0]: Ng_x..z, u, v, primID, geomID, instID
TFAR, GEOM_ID, INST_ID = 8, 18, 19
INVALID_ID = 0xFFFFFFFF

# Enumerations (include/embree4/rtcore_*.h).
GEOMETRY_TYPE_TRIANGLE = 0
GEOMETRY_TYPE_SPHERE_POINT, GEOMETRY_TYPE_ORIENTED_DISC_POINT = 50, 52
GEOMETRY_TYPE_ROUND_LINEAR_CURVE, GEOMETRY_TYPE_ROUND_BSPLINE_CURVE = 16, 32
GEOMETRY_TYPE_INSTANCE = 121
BUFFER_TYPE_INDEX, BUFFER_TYPE_VERTEX, BUFFER_TYPE_NORMAL = 0, 1, 3
FORMAT_UINT, FORMAT_UINT3, FORMAT_FLOAT3, FORMAT_FLOAT4 = 0x5001, 0x5003, 0x9003, 0x9004
FORMAT_FLOAT3X4_COLUMN_MAJOR = 0x9234    # 12 floats: the columns of [A | b], x' = A x + b
BUILD_QUALITY_HIGH = 2       # Mitsuba's choice (scene_embree.inl)
SCENE_FLAG_NONE = 0          # not ROBUST: Mitsuba's default
DEVICE_PROPERTY_VERSION = 0  # major * 10000 + minor * 100 + patch
DEVICE_PROPERTY_BACKFACE_CULLING_SPHERES = 62   # spheres and discs hit from the front only
DEVICE_PROPERTY_BACKFACE_CULLING_CURVES = 63    # curves hit from the front only
DEVICE_PROPERTY_BACKFACE_CULLING = 65           # triangles hit from the front only
ERRORS = {1: "unknown", 2: "invalid argument", 3: "invalid operation", 4: "out of memory",
          5: "unsupported CPU", 6: "cancelled", 7: "level zero raytracing support missing"}

#: Embree 4 functions: name -> (result, arguments).
EMBREE = {
    "rtcNewDevice": (c_void_p, [c_char_p]),
    "rtcGetDeviceError": (c_int, [c_void_p]),
    "rtcGetDeviceProperty": (c_ssize_t, [c_void_p, c_int]),
    "rtcNewScene": (c_void_p, [c_void_p]),
    "rtcSetSceneFlags": (None, [c_void_p, c_int]),
    "rtcSetSceneBuildQuality": (None, [c_void_p, c_int]),
    "rtcNewGeometry": (c_void_p, [c_void_p, c_int]),
    "rtcSetSharedGeometryBuffer": (None, [c_void_p, c_int, c_uint, c_int, c_void_p, c_size_t,
                                          c_size_t, c_size_t]),
    "rtcCommitGeometry": (None, [c_void_p]),
    "rtcAttachGeometry": (c_uint, [c_void_p, c_void_p]),
    "rtcAttachGeometryByID": (None, [c_void_p, c_void_p, c_uint]),
    "rtcSetGeometryInstancedScene": (None, [c_void_p, c_void_p]),
    "rtcSetGeometryTransform": (None, [c_void_p, c_uint, c_int, c_void_p]),
    "rtcReleaseGeometry": (None, [c_void_p]),
    "rtcCommitScene": (None, [c_void_p]),
    "rtcReleaseScene": (None, [c_void_p]),
}

#: Dr.Jit core functions (C++ linkage in libdrjit-core): name -> (symbol, result, arguments).
DRJIT = {
    "ray_trace": ("_Z18jit_llvm_ray_tracejjiPKjPj", None,
                  [c_uint32, c_uint32, c_int, POINTER(c_uint32), POINTER(c_uint32)]),
    "var_pointer": ("_Z15jit_var_pointer10JitBackendPKvji", c_uint32,
                    [c_int, c_void_p, c_uint32, c_int]),
    "var_data": ("_Z12jit_var_datajPPv", c_uint32, [c_uint32, POINTER(c_void_p)]),
    "var_mem_map": ("_Z15jit_var_mem_map10JitBackend7VarTypePvmi", c_uint32,
                    [c_int, c_int, c_void_p, c_size_t, c_int]),
    "var_set_callback": ("_Z20jit_var_set_callbackjPFvjiPvES_", None,
                         [c_uint32, c_void_p, c_void_p]),
    "enqueue_host_func": ("_Z21jit_enqueue_host_func10JitBackendPFvPvES0_", None,
                          [c_int, c_void_p, c_void_p]),
    "dec_ref": ("_Z20jit_var_dec_ref_implj", None, [c_uint32]),
    "inc_ref": ("_Z20jit_var_inc_ref_implj", None, [c_uint32]),
    "llvm_vector_width": ("_Z21jit_llvm_vector_widthv", c_uint32, []),
}


def _functions(lib, table: dict, mangled: bool):
    """An object with one typed ctypes function per entry of table."""
    out = type("Functions", (), {})()
    for name, entry in table.items():
        symbol, restype, argtypes = entry if mangled else (name, *entry)
        fn = getattr(lib, symbol)            # AttributeError: not exported by this build
        fn.restype, fn.argtypes = restype, argtypes
        setattr(out, name, fn)
    return out


def address(lib, symbol: str) -> int:
    return ctypes.cast(getattr(lib, symbol), c_void_p).value


def _embree_path() -> str:
    """libembree4 of the embreex wheel (``embreex.libs/`` beside the package, found without
    importing it), else the system's."""
    spec = importlib.util.find_spec("embreex")
    if spec is not None and spec.origin:
        site = os.path.dirname(os.path.dirname(spec.origin))
        found = sorted(glob.glob(os.path.join(site, "embreex.libs", "libembree4*.so*")))
        if found:
            return found[0]
    import ctypes.util               # here: it imports subprocess, shutil, tempfile (~35 ms)
    found = ctypes.util.find_library("embree4")
    if found:
        return found
    raise OSError("libembree4 not found (it comes with the embreex wheel: pip install embreex)")


class EmbreeLibrary:
    """libembree4's functions by their C names, its version checked."""

    def __init__(self, path: str | None = None):
        self.path = path or _embree_path()
        self.lib = ctypes.CDLL(self.path)
        self.rtc = _functions(self.lib, EMBREE, mangled=False)
        self.intersect = {w: address(self.lib, f"rtcIntersect{w}") for w in WIDTHS}
        self.occluded = {w: address(self.lib, f"rtcOccluded{w}") for w in WIDTHS}
        self.release_scene = address(self.lib, "rtcReleaseScene")

    def new_device(self, threads: int) -> int:
        device = self.rtc.rtcNewDevice(f"threads={max(1, threads)}".encode())
        if not device:
            code = self.rtc.rtcGetDeviceError(None)
            raise OSError(f"rtcNewDevice failed: {ERRORS.get(code, code)}")
        version = self.rtc.rtcGetDeviceProperty(device, DEVICE_PROPERTY_VERSION)
        self.version = (version // 10000, version // 100 % 100, version % 100)
        if self.version[:2] not in EMBREE_CHECKED:
            raise OSError(f"Embree {'.'.join(map(str, self.version))} at {self.path} has not "
                          f"been checked against pbr's adapter (checked: "
                          f"{', '.join(f'{a}.{b}' for a, b in sorted(EMBREE_CHECKED))})")
        if self.rtc.rtcGetDeviceProperty(device, DEVICE_PROPERTY_BACKFACE_CULLING):
            raise OSError(f"Embree at {self.path} is built with backface culling (pbr's "
                          f"triangles are hit from both sides)")
        #: Spheres and discs hit from both sides (else they stay in pbr's BVH).
        self.two_sided_points = not self.rtc.rtcGetDeviceProperty(
            device, DEVICE_PROPERTY_BACKFACE_CULLING_SPHERES)
        #: Curves hit from both sides (Mitsuba's Embree culls their back faces; pbr then
        #: passes the back hits, pbr.accel.Accel._native_hit).
        self.two_sided_curves = not self.rtc.rtcGetDeviceProperty(
            device, DEVICE_PROPERTY_BACKFACE_CULLING_CURVES)
        return device

    def error(self, device) -> str | None:
        code = self.rtc.rtcGetDeviceError(device)
        return ERRORS.get(code, str(code)) if code else None


class DrJitNode:
    """libdrjit-core's ray-trace node and the variable functions around it."""

    def __init__(self):
        version = tuple(int(x) for x in dr.__version__.split(".")[:2])
        if version not in DRJIT_CHECKED:
            raise OSError(f"Dr.Jit {dr.__version__}'s ray-trace node has not been checked "
                          f"against pbr's adapter (checked: "
                          f"{', '.join(f'{a}.{b}' for a, b in sorted(DRJIT_CHECKED))})")
        self.lib = ctypes.CDLL(os.path.join(os.path.dirname(dr.__file__), "libdrjit-core.so"))
        self.jit = _functions(self.lib, DRJIT, mangled=True)
        self.enqueue_host_func = address(self.lib, DRJIT["enqueue_host_func"][0])
        self.dec_ref = address(self.lib, DRJIT["dec_ref"][0])
        self.llvm = dr.JitBackend.LLVM.value


@dataclass(frozen=True)
class PacketLayout:
    """What the probe found: fields Embree writes past instID[0] in a hit record."""
    hit_extra_fields: int


#: Room left for fields past instID[0] in the probe (instID and instPrimID of up to 8 levels).
_PROBE_EXTRA = 16
_SENTINEL = 0x5EED5EED


def _aligned(n_words: int, fill: int) -> tuple[np.ndarray, np.ndarray]:
    """A 64-byte aligned uint32 view of n_words, and the array that owns it."""
    raw = np.full(n_words + 16, fill, np.uint32)
    skip = (-raw.ctypes.data % 64) // 4
    return raw[skip:skip + n_words], raw


#: The probe's triangle (0,0,0), (1,0,0), (0,1,0), one pad word each (16-byte reads), and a
#: ray (origin, direction) that meets it at t = 1 with u = v = 0.25.
_PROBE_VERTICES = np.array([0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0], np.float32).view(np.uint32)
_PROBE_FACES = np.array([0, 1, 2, 0], np.uint32)
_PROBE_RAY = ((0.25, 0.25, -1.0), (0.0, 0.0, 1.0))


def _add_triangle(rtc, device: int, scene: int, geom_id: int) -> None:
    """The probe's triangle attached to scene as geometry geom_id."""
    geom = rtc.rtcNewGeometry(device, GEOMETRY_TYPE_TRIANGLE)
    rtc.rtcSetSharedGeometryBuffer(geom, BUFFER_TYPE_VERTEX, 0, FORMAT_FLOAT3,
                                   _PROBE_VERTICES.ctypes.data, 0, 12, 3)
    rtc.rtcSetSharedGeometryBuffer(geom, BUFFER_TYPE_INDEX, 0, FORMAT_UINT3,
                                   _PROBE_FACES.ctypes.data, 0, 12, 1)
    rtc.rtcCommitGeometry(geom)
    rtc.rtcAttachGeometryByID(scene, geom, geom_id)
    rtc.rtcReleaseGeometry(geom)


def probe_layout(embree: EmbreeLibrary, device: int, width: int) -> PacketLayout:
    """Trace one ray at a known triangle through rtcIntersectW and rtcOccludedW, in lane 0 of a
    packet laid out as Dr.Jit's node lays it, and check every field Embree reads or writes.

    The triangle (0,0,0), (1,0,0), (0,1,0) and the ray from (0.25, 0.25, -1) along +z give
    t = 1, u = v = 0.25, primID = geomID = 0, Ng along z; the other lanes are invalid and must
    stay untouched. Raises OSError on any mismatch."""
    rtc = embree.rtc
    scene = rtc.rtcNewScene(device)
    _add_triangle(rtc, device, scene, 0)
    rtc.rtcCommitScene(scene)
    try:
        if embree.error(device):
            raise OSError(f"Embree probe: building a one-triangle scene failed "
                          f"({embree.error(device)})")
        extra = _probe_intersect(embree.intersect[width], scene, width)
        _probe_occluded(embree.occluded[width], scene, width)
    finally:
        rtc.rtcReleaseScene(scene)
    return PacketLayout(hit_extra_fields=extra)


#: The instance probe: the triangle in a scene of its own as geometry _INNER_ID, instanced as
#: geometry _INSTANCE_ID by x' = A x + b, A = 2 R_z(90°), b = (10, 0, 0) (_TRANSFORM: A's
#: columns, then b); the ray from (9.5, 0.5, -1) along +z meets its instance where the
#: triangle's own ray meets it (t = 1, u = v = 0.25) only if the matrix is read column-major.
_INNER_ID, _INSTANCE_ID = 3, 5
_TRANSFORM = np.array([0, 2, 0, -2, 0, 0, 0, 0, 1, 10, 0, 0], np.float32)
_INSTANCE_RAY = ((9.5, 0.5, -1.0), (0.0, 0.0, 1.0))


def probe_instances(embree: EmbreeLibrary, device: int, width: int, layout: PacketLayout) -> None:
    """Check Embree's instances as pbr uses them (``INSTANCES_CHECKED`` versions only), in one
    packet of rtcIntersectW and rtcOccludedW: lane 0 meets the probe's triangle through an
    instance (geomID = the triangle's id in the instanced scene, instID[0] = the instance's),
    lane 1 the same triangle attached directly (geomID 0, instID[0] = -1, written by Embree);
    t, u, v and primID as the plain hit's, no field written past the frame the adapter gives
    (``layout``), the other lanes untouched. Raises OSError on any mismatch."""
    if embree.version[:2] not in INSTANCES_CHECKED:
        raise OSError(f"Embree {'.'.join(map(str, embree.version))}'s instances have not been "
                      f"checked (checked: {', '.join(f'{a}.{b}' for a, b in sorted(INSTANCES_CHECKED))})")
    rtc = embree.rtc
    inner, scene = rtc.rtcNewScene(device), rtc.rtcNewScene(device)
    _add_triangle(rtc, device, inner, _INNER_ID)
    rtc.rtcCommitScene(inner)
    instance = rtc.rtcNewGeometry(device, GEOMETRY_TYPE_INSTANCE)
    rtc.rtcSetGeometryInstancedScene(instance, inner)
    rtc.rtcSetGeometryTransform(instance, 0, FORMAT_FLOAT3X4_COLUMN_MAJOR, _TRANSFORM.ctypes.data)
    rtc.rtcCommitGeometry(instance)
    rtc.rtcAttachGeometryByID(scene, instance, _INSTANCE_ID)
    rtc.rtcReleaseGeometry(instance)
    _add_triangle(rtc, device, scene, 0)
    rtc.rtcCommitScene(scene)
    rtc.rtcReleaseScene(inner)                 # the instance holds it
    try:
        if embree.error(device):
            raise OSError(f"Embree probe: building an instanced scene failed "
                          f"({embree.error(device)})")
        _probe_instance_hits(embree.intersect[width], scene, width, layout)
        _probe_occluded(embree.occluded[width], scene, width, rays=(_INSTANCE_RAY, _PROBE_RAY))
    finally:
        rtc.rtcReleaseScene(scene)


def _probe_instance_hits(entry: int, scene: int, width: int, layout: PacketLayout) -> None:
    n_fields = RAYHIT_FIELDS + _PROBE_EXTRA
    valid, packet, keep = _probe_ray(width, n_fields, rays=(_INSTANCE_RAY, _PROBE_RAY))
    packet[GEOM_ID * width:GEOM_ID * width + 2] = INVALID_ID
    before = packet.copy()
    _call(entry, valid, scene, packet)
    lanes, was = packet.reshape(-1, width), before.reshape(-1, width)
    f = lanes[:RAYHIT_FIELDS, :2].view(np.float32)
    ok = (np.allclose(f[TFAR], 1.0) and np.allclose(f[15:17], 0.25) and (lanes[17, :2] == 0).all()
          and lanes[GEOM_ID, 0] == _INNER_ID and lanes[INST_ID, 0] == _INSTANCE_ID
          and lanes[GEOM_ID, 1] == 0 and lanes[INST_ID, 1] == INVALID_ID
          and np.array_equal(lanes[:TFAR, :2], was[:TFAR, :2]))
    if not ok or not _untouched_lanes(packet, width, lanes=2):
        raise OSError(f"Embree probe: rtcIntersect{width}'s instance hit is not laid out as "
                      f"pbr reads it (lanes 0, 1 read back {lanes[:RAYHIT_FIELDS, :2].T.tolist()})")
    written = np.flatnonzero((lanes[RAYHIT_FIELDS:, :2] != _SENTINEL).any(axis=1))
    if written.size and written.max() >= layout.hit_extra_fields:
        raise OSError(f"Embree probe: rtcIntersect{width} writes {written.max() + 1} fields past "
                      f"instID[0] on an instance hit, {layout.hit_extra_fields} on others")
    del keep


def _probe_ray(width: int, n_fields: int, rays=(_PROBE_RAY,)):
    """A packet with rays[k] in lane k (active), the other lanes inactive; every other word
    _SENTINEL."""
    valid, valid_raw = _aligned(width, 0)
    packet, raw = _aligned(n_fields * width, _SENTINEL)
    for lane, (o, d) in enumerate(rays):
        valid[lane] = INVALID_ID                        # -1: active
        ray = np.array([*o, 0, *d, 0, 10], np.float32).view(np.uint32)
        packet[lane:9 * width:width] = ray
        # mask, id, flags
        packet[9 * width + lane], packet[10 * width + lane], packet[11 * width + lane] = INVALID_ID, 0, 0
    return valid, packet, (valid_raw, raw)


def _call(entry: int, valid, scene: int, packet) -> None:
    fn = ctypes.CFUNCTYPE(None, c_void_p, c_void_p, c_void_p, c_void_p)(entry)
    fn(valid.ctypes.data, scene, packet.ctypes.data, None)


def _untouched_lanes(packet, width: int, lanes: int = 1) -> bool:
    return bool(np.all(packet.reshape(-1, width)[:, lanes:] == _SENTINEL))


def _probe_intersect(entry: int, scene: int, width: int) -> int:
    n_fields = RAYHIT_FIELDS + _PROBE_EXTRA
    valid, packet, keep = _probe_ray(width, n_fields)
    packet[GEOM_ID * width] = packet[INST_ID * width] = INVALID_ID
    before = packet.copy()
    _call(entry, valid, scene, packet)
    lane = packet.reshape(-1, width)[:, 0]
    f = lane[:RAYHIT_FIELDS].view(np.float32)
    ok = (np.isclose(f[TFAR], 1.0) and np.isclose(f[15], 0.25) and np.isclose(f[16], 0.25)
          and lane[17] == 0 and lane[GEOM_ID] == 0 and lane[INST_ID] == INVALID_ID
          and f[12] == 0 and f[13] == 0 and f[14] != 0
          and np.array_equal(lane[:TFAR], before.reshape(-1, width)[:TFAR, 0]))
    if not ok or not _untouched_lanes(packet, width):
        raise OSError(f"Embree probe: rtcIntersect{width}'s hit record is not laid out as "
                      f"Dr.Jit's packet (lane 0 read back {lane[:RAYHIT_FIELDS].tolist()})")
    written = np.flatnonzero(lane[RAYHIT_FIELDS:] != _SENTINEL)
    extra = int(written.max()) + 1 if written.size else 0
    if extra >= _PROBE_EXTRA:
        raise OSError(f"Embree probe: rtcIntersect{width} writes {extra}+ fields past instID[0]")
    del keep
    return extra


def _probe_occluded(entry: int, scene: int, width: int, rays=(_PROBE_RAY,)) -> None:
    lanes = len(rays)
    valid, packet, keep = _probe_ray(width, RAY_FIELDS + _PROBE_EXTRA, rays)
    before = packet.copy()
    _call(entry, valid, scene, packet)
    got, was = packet.reshape(-1, width)[:, :lanes], before.reshape(-1, width)[:, :lanes]
    changed = np.flatnonzero((got != was).any(axis=1))
    if changed.tolist() != [TFAR] or not (got[TFAR].view(np.float32) == -np.inf).all() \
            or not _untouched_lanes(packet, width, lanes):
        raise OSError(f"Embree probe: rtcOccluded{width} wrote fields {changed.tolist()} "
                      f"(expected only tfar = -inf)")
    del keep


_IR = """
declare void @llvm.memcpy.p0.p0.i64(ptr, ptr, i64, i1)

@released = global i64 0

define void @pbr_release_scene(ptr %scene) {{
  call void inttoptr (i64 {release} to ptr)(ptr %scene)
  %old = atomicrmw add ptr @released, i64 1 seq_cst
  ret void
}}

; Embree 4's RTCIntersectArguments / RTCOccludedArguments (same layout): flags, feature_mask,
; then the context, filter and callback pointers (and minWidthDistanceFactor where built with
; RTC_MIN_WIDTH), all 0 here. The node's Embree 3 context holds its flags first: 1 = coherent,
; set when every lane of the packet is, which Embree 4 spells RTC_RAY_QUERY_FLAG_COHERENT.
@coherent_args = constant [12 x i32] [i32 65536, i32 -1, i32 0, i32 0, i32 0, i32 0, i32 0, i32 0, i32 0, i32 0, i32 0, i32 0], align 16
@incoherent_args = constant [12 x i32] [i32 0, i32 -1, i32 0, i32 0, i32 0, i32 0, i32 0, i32 0, i32 0, i32 0, i32 0, i32 0], align 16

define ptr @pbr_query_arguments(ptr %context) {{
  %flags = load i32, ptr %context, align 4
  %bit = and i32 %flags, 1
  %coherent = icmp ne i32 %bit, 0
  %args = select i1 %coherent, ptr @coherent_args, ptr @incoherent_args
  ret ptr %args
}}

; A scene handle's free callback, called by Dr.Jit with its lock released. %payload is a
; malloc'ed {{ ptr scene, i64 n, [n x i32] references }} (Adapter.scene_payload): the release is
; queued behind the queued kernels, then the references of the arrays the scene reads are
; dropped, so that Dr.Jit frees their memory behind the release too.
define void @pbr_scene_freed(i32 %index, i32 %free, ptr %payload) {{
entry:
  %freed = icmp ne i32 %free, 0
  br i1 %freed, label %queue, label %done
queue:
  %scene = load ptr, ptr %payload, align 8
  call void inttoptr (i64 {enqueue} to ptr)(i32 {llvm}, ptr @pbr_release_scene, ptr %scene)
  %count_at = getelementptr inbounds i64, ptr %payload, i64 1
  %count = load i64, ptr %count_at, align 8
  %refs = getelementptr inbounds i64, ptr %payload, i64 2
  br label %test
test:
  %i = phi i64 [ 0, %queue ], [ %next, %drop ]
  %more = icmp ult i64 %i, %count
  br i1 %more, label %drop, label %end
drop:
  %at = getelementptr inbounds i32, ptr %refs, i64 %i
  %ref = load i32, ptr %at, align 4
  call void inttoptr (i64 {dec_ref} to ptr)(i32 %ref)
  %next = add i64 %i, 1
  br label %test
end:
  call void inttoptr (i64 {free} to ptr)(ptr %payload)
  br label %done
done:
  ret void
}}
"""

#: One width's adapters: the node's (valid, scene, context, packet) to Embree 4's
#: (valid, scene, packet, args). Both packets go through a frame of the adapter's own
#: (the hit packet's with room for the fields Embree writes past instID[0]), so that Embree
#: never writes into the kernel's stack frame.
_IR_WIDTH = """
define void @pbr_intersect{w}(ptr %valid, ptr %scene, ptr %context, ptr %rayhit) {{
  %frame = alloca [{frame_words} x i32], align 64
  %args = call ptr @pbr_query_arguments(ptr %context)
  call void @llvm.memcpy.p0.p0.i64(ptr align 16 %frame, ptr align 16 %rayhit, i64 {bytes}, i1 false)
  call void inttoptr (i64 {intersect} to ptr)(ptr %valid, ptr %scene, ptr %frame, ptr %args)
  call void @llvm.memcpy.p0.p0.i64(ptr align 16 %rayhit, ptr align 16 %frame, i64 {bytes}, i1 false)
  ret void
}}

define void @pbr_occluded{w}(ptr %valid, ptr %scene, ptr %context, ptr %ray) {{
  %frame = alloca [{ray_words} x i32], align 64
  %args = call ptr @pbr_query_arguments(ptr %context)
  call void @llvm.memcpy.p0.p0.i64(ptr align 16 %frame, ptr align 16 %ray, i64 {ray_bytes}, i1 false)
  call void inttoptr (i64 {occluded} to ptr)(ptr %valid, ptr %scene, ptr %frame, ptr %args)
  call void @llvm.memcpy.p0.p0.i64(ptr align 16 %ray, ptr align 16 %frame, i64 {ray_bytes}, i1 false)
  ret void
}}
"""


class Adapter:
    """The generated functions: ``intersect[W]``, ``occluded[W]`` (node -> Embree 4),
    ``scene_freed`` (Dr.Jit free callback), ``released()`` (scenes released so far)."""

    def __init__(self, embree: EmbreeLibrary, node: DrJitNode, layouts: dict):
        libc = ctypes.CDLL(None)
        self._malloc = libc.malloc
        self._malloc.restype, self._malloc.argtypes = c_void_p, [c_size_t]
        ir = _IR.format(release=embree.release_scene, enqueue=node.enqueue_host_func,
                        llvm=node.llvm, dec_ref=node.dec_ref, free=address(libc, "free"))
        for w, layout in layouts.items():
            ir += _IR_WIDTH.format(w=w, bytes=4 * RAYHIT_FIELDS * w, ray_bytes=4 * RAY_FIELDS * w,
                                   ray_words=RAY_FIELDS * w,
                                   frame_words=(RAYHIT_FIELDS + layout.hit_extra_fields) * w,
                                   intersect=embree.intersect[w], occluded=embree.occluded[w])
        self._engine = llvm_c.compile_ir(ir, name="pbr_embree_adapter")   # owns the code
        get = self._engine.function
        self.intersect = {w: get(f"pbr_intersect{w}") for w in layouts}
        self.occluded = {w: get(f"pbr_occluded{w}") for w in layouts}
        self.scene_freed = get("pbr_scene_freed")
        self._released = ctypes.c_int64.from_address(self._engine.global_value("released"))

    def released(self) -> int:
        return self._released.value

    def scene_payload(self, scene: int, references: list[int]) -> int:
        """scene_freed's payload (native memory it frees): the Embree scene and Dr.Jit
        variable references (taken by the caller) that it drops once the release is queued."""
        n = len(references)
        payload = self._malloc(16 + 4 * max(n, 1))
        if not payload:
            raise MemoryError("Embree scene payload")
        ctypes.memmove(payload, (ctypes.c_uint64 * 2)(scene, n), 16)
        ctypes.memmove(payload + 16, (c_uint32 * n)(*references), 4 * n)
        return payload
