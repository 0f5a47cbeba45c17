"""Mitsuba's shapegroup: shapes made available for instancing, not rendered themselves.

============== ======= ======= ======================================================
Parameter      Type    Default Meaning
============== ======= ======= ======================================================
(nested)       shape   none    the shapes (meshes, analytic shapes) the group holds
============== ======= ======= ======================================================

The group is declared once (with an ``id``) and placed any number of times by ``instance``
shapes. Its shapes keep their own ``to_world``, BSDF and ``flip_normals``; they are
intersected through one accelerator per group, built on first use and shared by all of its
instances (``instance.py``; with Embree, a group of meshes only is also one Embree scene
shared by its instances), so the geometry is held once.

Mitsuba's rules (src/render/shapegroup.cpp) apply: a group holds only shapes, and none of
them may be another shapegroup or an instance (no nested instancing) or carry an emitter or
a sensor. Like Mitsuba's, the group reads a ``to_world`` and ignores it. Beyond Mitsuba: a
shape of a group may not have a BSDF that reads mesh attributes (``mesh_attribute``), which
pbr evaluates for the scene's own meshes only.
"""
from __future__ import annotations

import numpy as np

from ..accel import Accel
from ..registry import CATEGORIES, register
from ..textures.mesh_attribute import mesh_attribute_textures
from .base import Shape


@register("shape", "shapegroup")
class ShapeGroupPlugin(Shape):
    kind = "shapegroup"
    visible = False

    def __init__(self, props):
        self.id = props.id
        self.location = props.location
        props.get_transform("to_world")            # read and ignored, as Mitsuba's Shape base does
        for category in CATEGORIES:
            if category != "shape" and category != "scene":
                others = props.get_objects(category)
                if others:
                    props.error(f"a shapegroup holds only shapes; got a {category} "
                                f"'{type(others[0]).__name__}' (Mitsuba: Tried to add an unsupported object)")
        self.shapes = props.get_objects("shape")
        self._bvh_width = props.bvh_width
        for s in self.shapes:
            what = f"shape '{s.kind}'" + (f" (id '{s.id}')" if s.id else "")
            if not s.visible:              # a shapegroup (seen only through instances)
                props.error(f"nested shapegroup {what}: nested ShapeGroup is not permitted")
            if s.nested_shapes():          # an instance (of a shapegroup's shapes)
                props.error(f"{what} inside a shapegroup: nested instancing is not permitted")
            if s.emitter is not None:
                props.error(f"{what} has an emitter: instancing of emitters is not supported")
            if s.sensor is not None:
                props.error(f"{what} has a sensor: instancing of sensors is not supported")
            if s.bsdf is not None and mesh_attribute_textures(s.bsdf):
                props.error(f"{what} has a BSDF that reads mesh attributes, which pbr does not "
                            f"evaluate on instanced shapes")
        self._accel = None
        self._bbox = None

    def nested_shapes(self) -> list:
        return self.shapes

    def bbox(self):
        """Union of the shapes' boxes, in the group's own space; (inf, -inf) when empty.
        Computed once: every instance asks."""
        if self._bbox is None:
            boxes = [s.bbox() for s in self.shapes]
            self._bbox = ((np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0))
                          if boxes else (np.full(3, np.inf), np.full(3, -np.inf)))
        return self._bbox

    def accel(self):
        """The accelerator over the group's shapes (one ShapeGroup per kind, in the group's
        space), built once, on the first call: after the scene has given the shapes their
        indices."""
        if self._accel is None:
            kinds: dict[type, list] = {}
            for s in self.shapes:
                kinds.setdefault(s.group, []).append(s)
            self._accel = Accel([group.of(shapes) for group, shapes in kinds.items()],
                                width=self._bvh_width)
        return self._accel

    def surface_area(self) -> float:
        return 0.0

    def __repr__(self):
        return f"ShapeGroupPlugin(id={self.id!r}, {len(self.shapes)} shapes)"
