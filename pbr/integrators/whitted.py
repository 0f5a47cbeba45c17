"""Whitted-style recursive ray tracing (`whitted`; Mitsuba 3 has no such plugin).

=============== ======= ======= ==================================================================
Parameter       Type    Default Meaning
=============== ======= ======= ==================================================================
max_depth       integer 6       longest path, in segments from the camera (as `path`'s max_depth:
                                1 shows emitters only, 2 adds direct light); must be finite
hide_emitters   boolean false   emitters seen directly by the camera are black
=============== ======= ======= ==================================================================

At each surface point x reached along a chain of specular bounces with throughput β:

    L += β · Le(x)                                   (area lights and the environment seen)
    L += β · Σ_delta lights f(x, ωi, ωl) |cos θl| · E_l(x) · V(x, l)    (shadow ray to each light)

and, for the delta lobes of x's BSDF (conductor, dielectric, the specular coat of plastic,
thindielectric), the recursion follows the mirror direction with weight r and the refracted
one with weight t (the lobes' weights f·|cos|/pdf of a single-lobe sample: r = F·specular
reflectance, t = (1 − F)·specular transmittance/η² for radiance). Both branches are traced,
deterministically: one continues, the other waits on a per-lane stack of at most
max_depth − 1 entries. Every hit carries the camera's uv footprint (pbr.textures.differentials,
as pbrt-v4), which `bitmap` textures with filter_type 'trilinear' or 'ewa' filter by. Diffuse and glossy lobes get the direct light only — there is no
indirect illumination and no area-light sampling, which is what global illumination adds.
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr

from .. import jit as jt
from ..bsdfs.base import BSDFContext, BSDFFlags, has_flag
from ..emitters.base import EmitterFlags
from ..ray import Ray
from ..registry import register
from ..textures import differentials
from .base import Integrator, skip_area_emitters

REFLECT = BSDFContext(type_mask=int(BSDFFlags.DeltaReflection))
TRANSMIT = BSDFContext(type_mask=int(BSDFFlags.DeltaTransmission | BSDFFlags.Null))


@dataclass
class Branch:
    """A ray waiting to be traced, with its throughput and depth."""
    o: object
    d: object
    beta: object
    depth: object


def _select_branch(m, a: Branch, b: Branch) -> Branch:
    return Branch(dr.select(m, a.o, b.o), dr.select(m, a.d, b.d), dr.select(m, a.beta, b.beta),
                  dr.select(m, a.depth, b.depth))


def _no_branch(n) -> Branch:
    return Branch(dr.zeros(jt.Array3f, n), dr.zeros(jt.Array3f, n), dr.zeros(jt.Spectrum, n),
                  dr.zeros(jt.UInt32, n))


@dataclass
class WhittedState:
    """What the Whitted loop carries from one hit to the next."""
    si: object               # the hit of the current branch
    cur: Branch              # the branch being traced
    L: object                # radiance gathered so far
    top: object              # branches waiting on the stack (jt.UInt32)
    stack: list              # the waiting branches (max_depth - 1 slots)
    active: object           # lanes with a branch to trace


@register("integrator", "whitted")
class WhittedIntegrator(Integrator):
    def __init__(self, props):
        self._read_common(props)
        self.max_depth = props.get_int("max_depth", 6, min=-1)
        if self.max_depth < 1:
            props.error(f"whitted needs a finite max_depth >= 1 (its branch stack), got {self.max_depth}")

    def sample(self, scene, rng, ray, active=True):
        n = dr.width(ray.o)
        active = jt.Bool(active) | dr.zeros(jt.Bool, n)
        footprint = differentials.camera_footprint(scene)
        if self.hide_emitters:       # the first surface without an area light, as path does
            si = skip_area_emitters(scene, ray, active)
        else:
            si = scene.ray_intersect(ray, active)
        start = Branch(jt.Array3f(ray.o), jt.Array3f(ray.d), dr.full(jt.Spectrum, 1.0, n), dr.zeros(jt.UInt32, n))
        state = WhittedState(si, start, dr.zeros(jt.Spectrum, n), dr.zeros(jt.UInt32, n),
                             [_no_branch(n) for _ in range(max(self.max_depth - 1, 1))], active)
        state, = dr.while_loop((state,), lambda s: s.active,
                               lambda s: (self._step(scene, s, footprint),), label="whitted")
        return state.L, dr.full(jt.Bool, True, n)

    def _step(self, scene, s: WhittedState, footprint) -> WhittedState:
        """One hit: its emission and delta lights, then the next branch."""
        n = dr.width(s.active)
        if footprint is not None:       # unused (and so never computed) without mip-filtered bitmaps
            differentials.attach(s.si, *footprint)
        si, cur = s.si, s.cur
        em = scene.emitter_index(si)
        if self.hide_emitters:
            em = dr.select(cur.depth == 0, 0xFFFFFFFF, em)
        L = dr.fma(cur.beta, scene.eval_emitter(em, si, s.active), s.L)

        more = s.active & si.is_valid() & (cur.depth + 1 < self.max_depth)
        flags = scene.bsdf_flags(si)
        smooth = more & has_flag(flags, BSDFFlags.Smooth)
        it = si.interaction()
        for light in (e for e in scene.emitters if e.flags & EmitterFlags.Delta):
            ds, e_l = light.sample_direction(it, dr.zeros(jt.Array2f, n), smooth)   # a shadow ray each
            lit = smooth & dr.any(e_l != 0)
            lit &= ~scene.ray_test(it.spawn_ray_to(ds.p), lit)
            f, _ = scene.bsdf_eval_pdf(si, si.to_local(ds.d), lit)
            L = dr.select(lit, dr.fma(cur.beta, f * e_l, L), L)

        # the delta lobes' branches: reflected and transmitted
        delta = more & has_flag(flags, BSDFFlags.Delta)
        half = dr.full(jt.Float, 0.5, n)
        branches = []
        for ctx in (REFLECT, TRANSMIT):
            bs, w = scene.bsdf_sample(si, half, jt.Array2f(half, half), delta, ctx)
            ok = delta & has_flag(bs.sampled_type, ctx.type_mask) & dr.any(w != 0)
            r = si.spawn_ray(si.to_world(bs.wo))
            branches.append((ok, Branch(r.o, r.d, cur.beta * w, cur.depth + 1)))
        (has_r, refl), (has_t, trans) = branches

        # continue with the transmitted branch (else the reflected one); push the reflected
        # one when both exist; pop a waiting branch when neither does
        push = has_r & has_t
        stack = [_select_branch(push & (s.top == k), refl, b) for k, b in enumerate(s.stack)]
        top = dr.select(push, s.top + 1, s.top)
        pop = s.active & ~has_r & ~has_t & (top > 0)
        popped = _no_branch(n)
        for k, b in enumerate(stack):
            popped = _select_branch(pop & (top == k + 1), b, popped)
        top = dr.select(pop, top - 1, top)
        cur = _select_branch(pop, popped, _select_branch(has_t, trans, refl))
        active = has_r | has_t | pop
        # (every branch of a camera ray keeps its time)
        si = scene.ray_intersect(Ray(cur.o, cur.d, dr.full(jt.Float, dr.largest(jt.Float), n), si.time), active)
        return WhittedState(si, cur, L, top, stack, active)
