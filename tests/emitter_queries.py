"""pbr's query records for the emitter tests: a point to light, a ray that left the scene,
and a direction sample to ask a pdf about."""
import drjit as dr
from pbr import jit as jt
from pbr.frame import Frame
from pbr.interaction import INVALID, DirectionSample, Interaction, SurfaceInteraction


def interaction(p):
    """Interactions at the points p (n, 3)."""
    return Interaction(jt.Array3f(*p.T), dr.zeros(jt.Array3f, len(p)))


def miss(d):
    """pbr's interaction of rays along d (n, 3) that leave the scene (wi = −d in world space)."""
    n = len(d)
    z3 = dr.zeros(jt.Array3f, n)
    return SurfaceInteraction(dr.full(jt.Float, dr.inf, n), z3, z3, Frame(z3, z3, z3),
                              dr.zeros(jt.Array2f, n), z3, jt.Array3f(*(-d).T),
                              dr.full(jt.UInt32, INVALID, n), dr.zeros(jt.UInt32, n))


def direction_sample(d):
    """Direction samples along the unit directions d (n, 3): p and n zero, dist 1, pdf 0."""
    n = len(d)
    z3 = dr.zeros(jt.Array3f, n)
    return DirectionSample(z3, z3, jt.Array3f(*d.T), dr.ones(jt.Float, n), dr.zeros(jt.Float, n),
                           dr.zeros(jt.Bool, n), dr.zeros(jt.UInt32, n))
