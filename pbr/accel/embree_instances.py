"""Shapegroups' instances in an Embree scene: one Embree scene per shapegroup (its prototype),
placed by one ``RTC_GEOMETRY_TYPE_INSTANCE`` geometry per instance, as Mitsuba's
scene_embree.inl places its shapegroups.

An ``"instances"`` NativeGeometry (``pbr.shapes.instance.InstanceGroup.native``) has arrays
(to_world (N, 4, 4) affine, group_of (N,), prototypes): one prototype per shapegroup, a tuple
of (first, NativeGeometry) -- the group's triangle geometries in its own space, each with the
index of its first primitive in the shapegroup's Accel -- or None where the group holds shapes
Embree does not take. Only the instances in ``held`` are placed (the others stay in pbr's BVH).

Embree ids: a geometry of the scene's own list at position k has id k; the instances of the
list's j-th "instances" geometry follow the list, instance i at ``base_j + i``. The geometries
of all prototypes are numbered 0, 1, ... across the prototypes (each attached to its own
prototype's scene by that id), so one table gives each its first primitive.

Hits (RTCHit of Embree 4.4, ``rtcore_ray.h``, checked by ``embree_abi.probe_instances``): in an
instance, geomID is the geometry's id in the prototype, primID its triangle, instID[0] the
instance's id; t is the world ray's (Embree takes the ray into the instance's space by the
inverse transform without normalising it, as ``InstanceGroup.hit``; Mitsuba's
instance.cpp likewise reads the world t), u, v the triangle's barycentrics. ``hit`` turns
them into what pbr's own traversal of the instance gives: the "instances" geometry's
position, the instance's index in it, and the primitive in the shapegroup's Accel
(first + primID).

Lifetime: each instance geometry holds its prototype's scene (Embree counts references);
pbr's own reference is dropped once the scene that instances it is built, so a prototype is
released with that scene (``embree.live_scenes`` counts the scene alone).
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt
from . import embree_abi as abi

__all__ = ["EmbreeInstances"]


@dataclass(frozen=True)
class _Placement:
    """One "instances" geometry: its position in the scene's list, the Embree id of its
    instance 0, and what each placed instance needs."""
    position: int
    base: int
    count: int
    held: np.ndarray        # (H,) indices of the instances placed in Embree
    prototype: np.ndarray   # (count,) index of each instance's prototype in EmbreeInstances
    transform: np.ndarray   # (count, 12) float32, [A | b] column by column (FLOAT3X4_COLUMN_MAJOR)


class EmbreeInstances:
    """The instances of a scene's "instances" geometries and their prototypes' geometries
    (``geometries``: plain NativeGeometry, Embree ids 0, 1, ... in that order)."""

    def __init__(self, geometries):
        self.placements: list[_Placement] = []
        self.geometries = []
        #: Per prototype: the ids of its geometries, or None (not taken by Embree).
        self.prototypes: list[list[int] | None] = []
        first = []
        base = len(geometries)
        for k, g in enumerate(geometries):
            if g.kind != "instances":
                continue
            to_world, group_of, prototypes = g.arrays
            m = np.asarray(to_world, np.float64).reshape(-1, 4, 4)
            group_of = np.asarray(group_of, np.int64).reshape(len(m))
            held = np.arange(len(m)) if g.held is None else np.asarray(g.held, np.int64)
            if not np.isfinite(m[held]).all():
                raise ValueError("EmbreeScene: non-finite instance transform")
            if held.size and not all(prototypes[s] for s in group_of[held]):
                raise ValueError("EmbreeScene: an instance held by Embree of a shapegroup "
                                 "without Embree geometry")
            offset = len(self.prototypes)
            for proto in prototypes:
                if proto is None:
                    self.prototypes.append(None)
                    continue
                ids = []
                for start, geometry in proto:
                    if geometry.kind != "triangles":
                        raise ValueError(f"EmbreeScene: instanced {geometry.kind} are not "
                                         f"supported (triangles only)")
                    ids.append(len(self.geometries))
                    self.geometries.append(geometry)
                    first.append(start)
                self.prototypes.append(ids)
            transform = np.ascontiguousarray(m[:, :3, :].transpose(0, 2, 1).reshape(-1, 12),
                                             np.float32)
            self.placements.append(_Placement(k, base, len(m), held, group_of + offset, transform))
            base += len(m)
        #: First primitive (in its shapegroup's Accel) of each prototype geometry, by id.
        self._first = jt.uints(first or [0])     # (an aligned buffer: the kernel's IR does not vary)

    def attach(self, libs, scene: int, made: list) -> None:
        """One committed Embree scene per prototype over ``made`` (the committed Embree
        geometries of ``self.geometries``, whose references it takes over), and one instance
        geometry per held instance attached to ``scene``; pbr's references to the prototypes
        are dropped (the instances hold them)."""
        rtc = libs.rtc
        scenes = []
        for ids in self.prototypes:
            if ids is None:
                scenes.append(None)
                continue
            proto = rtc.rtcNewScene(libs.device)
            rtc.rtcSetSceneBuildQuality(proto, abi.BUILD_QUALITY_HIGH)
            rtc.rtcSetSceneFlags(proto, abi.SCENE_FLAG_NONE)
            for i in ids:
                rtc.rtcAttachGeometryByID(proto, made[i], i)
                rtc.rtcReleaseGeometry(made[i])
            rtc.rtcCommitScene(proto)
            scenes.append(proto)
        for p in self.placements:
            for i in p.held.tolist():
                instance = rtc.rtcNewGeometry(libs.device, abi.GEOMETRY_TYPE_INSTANCE)
                rtc.rtcSetGeometryInstancedScene(instance, scenes[p.prototype[i]])
                rtc.rtcSetGeometryTransform(instance, 0, abi.FORMAT_FLOAT3X4_COLUMN_MAJOR,
                                            p.transform[i].ctypes.data)
                rtc.rtcCommitGeometry(instance)
                rtc.rtcAttachGeometryByID(scene, instance, p.base + i)
                rtc.rtcReleaseGeometry(instance)
        for proto in scenes:
            if proto is not None:
                rtc.rtcReleaseScene(proto)

    def hit(self, geom, prim, inst, in_instance):
        """(geom, prim, sub) of Embree's (geomID, primID, instID[0]) where ``in_instance``:
        the "instances" geometry's position, the instance, its shapegroup's primitive; the
        inputs elsewhere, and sub = 0."""
        sub = dr.gather(jt.UInt32, self._first, geom, in_instance) + prim
        for p in self.placements:
            mine = in_instance if len(self.placements) == 1 else \
                in_instance & (inst >= p.base) & (inst < p.base + p.count)
            geom = dr.select(mine, p.position, geom)
            prim = dr.select(mine, inst - p.base, prim)
        return geom, prim, dr.select(in_instance, sub, 0)
