"""Mitsuba's merge: its child meshes that share a BSDF and everything else a mesh carries
become one mesh; other children are passed on unchanged.

========== ===== ======= =============================================================
Parameter  Type  Default Meaning
========== ===== ======= =============================================================
(nested)   shape none    the shapes to merge (meshes; any other shape is passed on)
========== ===== ======= =============================================================

As Mitsuba 3.9.1's src/shapes/merge.cpp: the meshes are grouped by (BSDF, interior and
exterior medium, emitter, sensor: the same objects, not equal ones; whether they have vertex
normals, vertex uvs, face normals), and each group becomes one mesh, its vertices and faces
concatenated in child order (Mesh::merge). Meshes with mesh attributes (``vertex_*``,
``face_*``) and shapes that are not meshes (sphere, disk, cylinder) are passed on as they
are; rectangle and cube are meshes in Mitsuba as in pbr. Since every shape written
without a BSDF gets its own default one, only meshes that reference one BSDF merge. Meshes
of one group that differ in flip_normals are an error (Mesh::merge refuses them). If the
merge has an id and yields a single mesh, the mesh takes the id. The merge takes no
to_world or other parameter of its own; nested merges are expanded first.

The merge object is expanded where its parent reads its shapes (``Properties.get_objects``),
as Mitsuba's parser replaces an object by what its ``expand()`` returns.
"""
from __future__ import annotations

import numpy as np

from ..registry import CATEGORIES, register
from .mesh import Mesh


class MergedMesh(Mesh):
    """The concatenation of compatible world-space meshes (Mitsuba's Mesh::merge)."""

    def __init__(self, meshes):
        first = meshes[0]
        self.id = None
        self.bsdf, self.emitter, self.sensor = first.bsdf, first.emitter, first.sensor
        self.interior_medium = getattr(first, "interior_medium", None)
        self.exterior_medium = getattr(first, "exterior_medium", None)
        self.flip_normals = first.flip_normals
        offsets = np.cumsum([0] + [len(m.positions) for m in meshes])[:-1]
        self.positions = np.concatenate([m.positions for m in meshes]).astype(np.float32)
        self.faces = np.concatenate([m.faces.astype(np.int64) + off
                                     for m, off in zip(meshes, offsets)]).astype(np.uint32)
        self.normals = None if first.normals is None else np.concatenate([m.normals for m in meshes])
        self.uvs = None if first.uvs is None else np.concatenate([m.uvs for m in meshes])
        self.attributes = {}
        self.name = " + ".join(str(m.name) for m in meshes)
        self._build_sampling()


def _key(mesh):
    """What Mitsuba's merge groups meshes by: the objects they carry, and their vertex data
    (a pbr mesh has vertex normals exactly when it has no face normals)."""
    return (id(mesh.bsdf), id(getattr(mesh, "interior_medium", None)),
            id(getattr(mesh, "exterior_medium", None)), id(mesh.emitter), id(mesh.sensor),
            mesh.normals is not None, mesh.uvs is not None)


@register("shape", "merge")
class Merge:
    kind = "merge"

    def __init__(self, props):
        for category in CATEGORIES:
            if category not in ("shape", "scene"):
                props.get_objects(category)       # Mitsuba passes them on; their parents ignore them
        passed, groups = [], {}
        for s in props.get_objects("shape"):
            if not isinstance(s, Mesh) or s.attributes:
                passed.append(s)
                continue
            groups.setdefault(_key(s), []).append(s)
        merged = []
        for meshes in groups.values():
            flips = {m.flip_normals for m in meshes}
            if len(flips) > 1:
                names = ", ".join(repr(m.id or m.name) for m in meshes)
                props.error(f"cannot merge meshes that differ in flip_normals ({names}; "
                            f"Mitsuba: Mesh::merge(): the two meshes are incompatible)")
            merged.append(meshes[0] if len(meshes) == 1 else MergedMesh(meshes))
        if len(merged) == 1 and props.id:
            merged[0].id = props.id
        self._shapes = passed + merged

    def expand(self) -> list:
        """The shapes that replace the merge in its parent."""
        return list(self._shapes)
