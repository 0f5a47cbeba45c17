"""Mean and per-sample second moment of a nested integrator (Mitsuba's `moment`)."""
from __future__ import annotations

from ..registry import register
from .base import Integrator


@register("integrator", "moment")
class MomentIntegrator(Integrator):
    """Channels: the nested integrator's, then 'm2.<channel>' with the mean of squared samples.

    With the box filter, per-sample variance = m2 − mean² per pixel.
    """

    def __init__(self, props):
        self.id = props.id
        nested = props.get_objects("integrator")
        if len(nested) != 1:
            props.error(f"moment takes exactly one nested integrator, got {len(nested)}")
        self.nested = nested[0]

    def channels(self):
        c = self.nested.channels()
        return c + [f"m2.{x}" for x in c]

    def sample(self, scene, rng, ray, active=True):
        return self.nested.sample(scene, rng, ray, active)

    def sample_channels(self, scene, rng, ray, weight, active=True):
        v = self.nested.sample_channels(scene, rng, ray, weight, active)
        return v + [x * x for x in v]
