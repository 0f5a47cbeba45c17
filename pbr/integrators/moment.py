"""Mean and per-sample second moment of a nested integrator (Mitsuba's `moment`).

============ ========== ========== =========================================================
Parameter    Type       Default    Meaning
============ ========== ========== =========================================================
(integrator) integrator (required) exactly one nested integrator, whose channels and squares
                                   are returned
============ ========== ========== =========================================================
"""
from __future__ import annotations

from ..color import RGB_TO_XYZ
from ..registry import register
from .base import Integrator


@register("integrator", "moment")
class MomentIntegrator(Integrator):
    """Channels: the nested integrator's, then the mean of each squared sample.

    Colour (R, G, B) is squared in CIE XYZ, as Mitsuba's moment integrator does, giving
    channels m2.X, m2.Y, m2.Z (in mono mode, where the film gets (L, L, L), XYZ is (L, L, L)
    as in Mitsuba's mono variants); other channels c give m2.c. With the box filter the
    per-sample variance of a pixel is m2 − mean² (after converting the mean to XYZ).
    """

    def __init__(self, props):
        self.id = props.id
        nested = props.get_objects("integrator")
        if len(nested) != 1:
            props.error(f"moment takes exactly one nested integrator, got {len(nested)}")
        self.nested = nested[0]

    @classmethod
    def wrap(cls, nested) -> "MomentIntegrator":
        """A moment integrator around an already constructed integrator."""
        self = cls.__new__(cls)
        self.id, self.nested = None, nested
        return self

    def _rgb_first(self) -> bool:
        return self.nested.channels()[:3] == ["R", "G", "B"]

    def channels(self):
        c = self.nested.channels()
        if self._rgb_first():
            return c + ["m2.X", "m2.Y", "m2.Z"] + [f"m2.{x}" for x in c[3:]]
        return c + [f"m2.{x}" for x in c]

    def sample(self, scene, rng, ray, active=True):
        return self.nested.sample(scene, rng, ray, active)

    def sample_channels(self, scene, rng, ray, weight, active=True):
        v = self.nested.sample_channels(scene, rng, ray, weight, active)
        if self._rgb_first():
            # mono mode: Mitsuba's moment takes the luminance L as XYZ = (L, L, L)
            xyz = v[:3] if scene.mode.is_mono else [m[0] * v[0] + m[1] * v[1] + m[2] * v[2] for m in RGB_TO_XYZ]
            return v + [x * x for x in xyz] + [x * x for x in v[3:]]
        return v + [x * x for x in v]
