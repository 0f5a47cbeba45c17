"""Shape interface: geometry the scene intersects, samples, and attaches a BSDF and emitter to."""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr

from .. import jit as jt
from ..interaction import DirectionSample


@dataclass
class PositionSample:
    p: object    # jt.Array3f
    n: object    # jt.Array3f, unit normal (after flip_normals)
    uv: object   # jt.Array2f
    pdf: object  # jt.Float, area density


class Shape:
    """Subclasses set ``kind`` ('mesh', 'sphere' or 'disk') and implement sampling."""
    kind: str = ""
    bsdf = None
    emitter = None
    sensor = None
    flip_normals: bool = False
    id: str | None = None
    index: int = -1   # position in scene.shapes, set by the scene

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

    def sample_direction(self, it, sample, active=True) -> DirectionSample:
        """Sample a point by area and convert its density to solid angle at it.p: p_ω = p_A·r²/|cos θ|."""
        ps = self.sample_position(sample, active)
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
