"""pbr's query records for the emitter tests: a point to light, a ray that left the scene,
and a direction sample to ask a pdf about."""
import drjit as dr
import numpy as np
from pbr import jit as jt
from pbr.frame import Frame
from pbr.interaction import INVALID, DirectionSample, Interaction, SurfaceInteraction


def _time(t):
    return None if t is None else jt.Float(np.asarray(t, np.float32))


def interaction(p, time=None):
    """Interactions at the points p (n, 3), at the times ``time`` (n,) if given."""
    return Interaction(jt.Array3f(*p.T), dr.zeros(jt.Array3f, len(p)), _time(time))


def miss(d, time=None):
    """pbr's interaction of rays along d (n, 3) that leave the scene (wi = −d in world space),
    at the times ``time`` (n,) if given."""
    n = len(d)
    z3 = dr.zeros(jt.Array3f, n)
    return SurfaceInteraction(dr.full(jt.Float, dr.inf, n), z3, z3, Frame(z3, z3, z3),
                              dr.zeros(jt.Array2f, n), z3, jt.Array3f(*(-d).T),
                              dr.full(jt.UInt32, INVALID, n), dr.zeros(jt.UInt32, n), time=_time(time))


def direction_sample(d):
    """Direction samples along the unit directions d (n, 3): p and n zero, dist 1, pdf 0."""
    n = len(d)
    z3 = dr.zeros(jt.Array3f, n)
    return DirectionSample(z3, z3, jt.Array3f(*d.T), dr.ones(jt.Float, n), dr.zeros(jt.Float, n),
                           dr.zeros(jt.Bool, n), dr.zeros(jt.UInt32, n))
