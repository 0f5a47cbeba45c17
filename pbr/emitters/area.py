"""Area light: a shape emitting radiance L from its front side (cos θ > 0 w.r.t. its normal)."""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..registry import register
from .base import Emitter, EmitterFlags


@register("emitter", "area")
class AreaEmitter(Emitter):
    is_area = True
    flags = int(EmitterFlags.Surface)

    def __init__(self, props):
        self._read_common(props)
        self.radiance = props.get_texture("radiance")
        if self.radiance.is_constant and (self.radiance.value < 0).any():
            props.error(f"radiance {self.radiance.value.tolist()} is negative")
        if not self.radiance.is_constant:
            props.error("textured area-light radiance is not supported yet (needs texture-space sampling)")
        self.shape = None
        self._location = props.location

    def set_shape(self, shape) -> None:
        if self.shape is not None and self.shape is not shape:
            raise ValueError(f"{self._location}: an area emitter can be attached to one shape only")
        self.shape = shape

    def eval(self, si, active=True):
        """L where the ray arrives at the front side (local cos θi > 0)."""
        front = active & (si.wi.z > 0)
        return jt.Spectrum(dr.select(front, self.radiance.eval(si, front), 0.0))

    def sample_direction(self, it, sample, active=True):
        ds = self.shape.sample_direction(it, sample, active)
        ok = active & (dr.dot(ds.d, ds.n) < 0) & (ds.pdf != 0)
        ds.pdf = dr.select(ok, ds.pdf, 0.0)
        ds.emitter = dr.full(jt.UInt32, self.index, dr.width(ds.pdf))
        weight = dr.select(ok, self.radiance.eval(None, ok) / dr.select(ok, ds.pdf, 1.0), 0.0)
        return ds, jt.Spectrum(weight)

    def pdf_direction(self, it, ds, active=True):
        ok = active & (dr.dot(ds.d, ds.n) < 0)
        return dr.select(ok, self.shape.pdf_direction(it, ds, ok), 0.0)
