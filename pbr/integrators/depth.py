"""Distance to the first surface along the camera ray (Mitsuba's `depth`).

=============  =======  =======  =================================================
Parameter      Type     Default  Meaning
=============  =======  =======  =================================================
hide_emitters  boolean  false    read, as by every Mitsuba sampling integrator; no
                                 effect (a depth is a depth)
=============  =======  =======  =================================================

L = (t, t, t), t the ray parameter of the first hit, 0 where the ray hits nothing: the
sample is valid exactly where it hits. The camera ray starts on the near clip plane and
has unit direction, so t is the distance from there, as Mitsuba's (src/integrators/depth.cpp
returns ``select(pi.is_valid(), pi.t, 0)`` as a Spectrum, i.e. three equal RGB channels).
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..registry import register
from .base import Integrator


@register("integrator", "depth")
class DepthIntegrator(Integrator):
    def __init__(self, props):
        self._read_common(props)     # hide_emitters: read and, as in Mitsuba, unused

    def sample(self, scene, rng, ray, active=True):
        si = scene.ray_intersect(ray, active, coherent=True)     # camera rays, as Mitsuba's
        valid = si.is_valid()
        t = dr.select(valid, si.t, 0.0)
        return jt.Spectrum(t, t, t), valid
