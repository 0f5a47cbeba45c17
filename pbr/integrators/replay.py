"""The path loop of the replayed integrators (`prb`, `prb_basic`): the state a lane carries
from vertex to vertex, the loop, and the base class whose ``_bounce`` is one vertex.

The state holds no per-vertex history, so a lane's memory does not grow with the path's
length (pbr.integrators.ad: path replay backpropagation).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import drjit as dr

from .. import jit as jt
from ..interaction import Interaction
from ..textures import differentials
from .ad import DifferentiableIntegrator, read_depths
from .base import ray_past_area_emitters


@dataclass
class ReplayState:
    """What the replayed path loop carries from one vertex to the next."""
    ray: object              # pbr.ray.Ray to the current vertex
    rng: object
    beta: object             # β: path throughput (detached)
    L: object                # primal: radiance so far; replay: radiance beyond this vertex
    dL: object               # replay: the derivative (forward) or adjoint (backward) radiance
    eta: object              # η: product of relative IORs (for Russian roulette)
    depth: object            # vertices so far (jt.UInt32)
    prev: Interaction        # the previous vertex
    prev_pdf: object         # pdf of the BSDF sample that led here
    prev_delta: object       # ...and whether it was a delta lobe
    active: object


def initial_state(scene, rng, ray, dL, state_in, active) -> ReplayState:
    """The loop's state at the camera: the first ray (past area emitters if hidden: the
    caller), β = 1, L = 0 (primal) or the primal L (replay)."""
    n = dr.width(ray.o)
    spectrum = scene.mode.Spectrum
    return ReplayState(ray=ray, rng=rng, beta=dr.full(spectrum, 1.0, n),
                       L=dr.zeros(spectrum, n) if state_in is None else spectrum(state_in),
                       dL=dr.zeros(spectrum, n) if dL is None else spectrum(dL),
                       eta=dr.full(jt.Float, 1.0, n), depth=dr.zeros(jt.UInt32, n),
                       prev=Interaction(dr.zeros(jt.Array3f, n), dr.zeros(jt.Array3f, n), ray.time, None),
                       prev_pdf=dr.full(jt.Float, 1.0, n), prev_delta=dr.full(jt.Bool, True, n),
                       active=jt.Bool(active) | dr.zeros(jt.Bool, n))


def replay_loop(integ, scene, rng, ray, dL, state_in, active, mode, bounce, label) -> ReplayState:
    """The path loop of a differentiable integrator: ``bounce(scene, state, mode, footprint)``
    a vertex (footprint: the camera's, for mip-filtered bitmaps, as `path`'s)."""
    ray = replace(ray, wavelengths=None)
    if integ.hide_emitters:
        ray = ray_past_area_emitters(scene, ray, jt.Bool(active) | dr.zeros(jt.Bool, dr.width(ray.o)))
    state = initial_state(scene, rng, ray, dL, state_in, active)
    footprint = differentials.camera_footprint(scene)
    state, = dr.while_loop((state,), lambda s: s.active, lambda s: (bounce(scene, s, mode, footprint),),
                           label=f"{label} ({mode.name})")
    return state


def intersect(scene, s: ReplayState, footprint):
    """The surface interaction at the state's ray (with the uv footprint where bitmaps need it)."""
    si = scene.ray_intersect(s.ray, s.active, coherent=s.depth == 0)   # camera rays: a coherent packet
    if footprint is not None:
        differentials.attach(si, *footprint)
    return si



class ReplayIntegrator(DifferentiableIntegrator):
    """A differentiable integrator whose ``_bounce(scene, state, mode, footprint)`` is one
    vertex of replay_loop; ``label`` names its loop."""
    label = "replay"

    def __init__(self, props):
        self._read_common(props)
        read_depths(self, props)

    def sample_ad(self, mode, scene, rng, ray, dL, state_in, active=True):
        n = dr.width(ray.o)
        if self.max_depth == 0:
            return dr.zeros(scene.mode.Spectrum, n) if mode == dr.ADMode.Primal else scene.mode.Spectrum(dL)
        s = replay_loop(self, scene, rng, ray, dL, state_in, active, mode, self._bounce, self.label)
        return s.L if mode == dr.ADMode.Primal else s.dL

    def _bounce(self, scene, s: ReplayState, mode, footprint) -> ReplayState:
        raise NotImplementedError
