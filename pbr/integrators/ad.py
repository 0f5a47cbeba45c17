"""What the differentiable integrators share (Mitsuba's ADIntegrator / RBIntegrator).

A differentiable integrator's ``sample_ad(mode, scene, rng, ray, dL, state_in, active)``
runs one of three passes over the same random numbers (Vicini et al. 2021, path replay
backpropagation):

- ``dr.ADMode.Primal``: the radiance L along the ray, detached (what ``sample`` returns);
- ``dr.ADMode.Forward``: replays the path with ``state_in`` = the primal L and returns
  dL = ∂L/∂θ·δθ, the derivative along the parameters' gradients (dr.forward_to);
- ``dr.ADMode.Backward``: replays it with the adjoint radiance ``dL`` = ∂loss/∂L and adds
  ∂loss/∂θ to the parameters' gradients (dr.backward_from), vertex by vertex.

In the replay, L is what the path gathers beyond the current vertex (the primal total minus
the vertices behind), so that vertex k's contribution to the derivative is
∂Le_k + ∂Lr_dir,k + L·∂f_k/f_k, with f_k the BSDF value (× cos) of the sampled direction: the
memory a lane needs does not grow with the path's length. Sampling stays detached (the
estimator's pdfs are those the samples were drawn from), and nothing differentiates the
motion of geometry: gradients with respect to vertex positions or transforms are interior
terms only, without the boundary terms of silhouettes.

pbr.differentiable drives the passes (camera rays, the film's float splats).
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from .base import UNBOUNDED, Integrator


def read_depths(integ, props) -> None:
    """max_depth (Mitsuba's default 6; -1: unbounded) and rr_depth (>= 1, default 5) of the
    differentiable integrators (Mitsuba's ADIntegrator)."""
    d = props.get_int("max_depth", 6, min=-1)
    integ.max_depth = UNBOUNDED if d < 0 else d
    integ.rr_depth = props.get_int("rr_depth", 5, min=1)


def relative_grad(x):
    """A value of 1 whose derivative is ∂x / x (0 where x is 0): multiplies a detached
    value by the relative change of x."""
    xd = dr.detach(x)
    return dr.replace_grad(dr.full(type(x), 1.0, dr.width(x)), dr.select(xd != 0, x / xd, 0.0))


def propagate(mode, dL, Lo):
    """A replay step for one term Lo of a vertex's radiance: dL + ∂Lo (forward), or
    ∂loss/∂Lo = dL pushed back into the parameters (backward); returns the new dL.

    One term per dispatch (scene.bsdf_*, scene.*emitter*) that reads the parameters: a
    forward traversal through two dr.switch calls that read the same AD leaf fails in
    Dr.Jit 1.5 (an edge "outside of the current dr.isolate_grad() scope"), one per call
    does not."""
    if not dr.grad_enabled(Lo):          # (traced once) no parameter reaches this term
        return dL
    if mode == dr.ADMode.Backward:
        dr.backward_from(dL * Lo, flags=dr.ADFlag.Default | dr.ADFlag.AllowNoGrad)
        return dL
    return dL + dr.forward_to(Lo, flags=dr.ADFlag.Default | dr.ADFlag.AllowNoGrad)


class DifferentiableIntegrator(Integrator):
    """An integrator with sample_ad (module docstring); sample() is its primal pass. RGB
    mode only, as Mitsuba's (the loader refuses the others: no ``modes``)."""
    differentiable = True

    def sample(self, scene, rng, ray, active=True):
        with dr.suspend_grad():
            L = self.sample_ad(dr.ADMode.Primal, scene, rng, ray, None, None, active)
        return L, dr.full(jt.Bool, True, dr.width(L))

    def sample_ad(self, mode, scene, rng, ray, dL, state_in, active=True):
        raise NotImplementedError
