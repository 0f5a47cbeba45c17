"""Normal mapping (Mitsuba's `normalmap`): a texture gives the shading normal, relative to
the shading frame, and the nested BSDF is evaluated in the frame built on it.

====================== ======= ========== ==================================================
Parameter              Type    Default    Meaning
====================== ======= ========== ==================================================
normalmap              texture (required) the normal as RGB, n' = normalize(2·rgb − 1) in
                                          the shading frame
flip_invalid_normals   boolean true       mirror a perturbed normal on the other side of wi
                                          than the shading normal
use_shadowing_function boolean true       scale by the shadow-terminator function of Estevez
                                          et al. 2019
(bsdf)                 bsdf    (required) exactly one nested BSDF
====================== ======= ========== ==================================================

    n' = normalize(2·rgb − 1)            (tangent-space normal: x along s, y along t)
    s' = normalize(x̂ − n'·n'_x),  t' = n' × s'

With flip_invalid_normals, an n' on the other side of wi than the shading normal is
mirrored about it, (x, y, z) → (−x, −y, z). Directions below the original or the perturbed
surface (cos θ and cos θ' of different sign) get nothing. With use_shadowing_function,
values are scaled by the microfacet shadowing of Estevez et al. 2019 ("A Microfacet-Based
Shadowing Function to Solve the Bump Terminator Problem"), see shadow_terminator.
Rejected samples get pdf 0 (Mitsuba's bumpmap keeps the nested pdf; the weight is 0 either way).
"""
from __future__ import annotations

from dataclasses import replace

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..frame import Frame
from ..registry import register
from .base import BSDF


def tan_theta_2(v):
    """tan²θ of a local unit vector: (1 − z²)/z²."""
    return dr.maximum(1.0 - dr.square(v.z), 0.0) / dr.square(v.z)


def shadow_terminator(n_perturbed, wo):
    """G = 2 / (1 + √(1 + α² tan²θo)), with α² = min(tan²θ(n')/8, 1): the shadowing of a
    GGX-like microsurface whose roughness matches the tilt of the perturbed normal n'
    (both vectors relative to the unperturbed shading frame)."""
    alpha_2 = dr.minimum(0.125 * tan_theta_2(n_perturbed), 1.0)
    return 2.0 / (1.0 + dr.sqrt(1.0 + alpha_2 * tan_theta_2(wo)))


def nested_bsdf(props, plugin: str):
    children = props.get_objects("bsdf")
    if len(children) != 1:
        props.error(f"{plugin} needs exactly one nested BSDF, got {len(children)}")
    return children[0]


class PerturbedFrame(BSDF):
    """A nested BSDF seen through a shading frame perturbed per lane. Subclasses give
    ``frames(si, active) -> (frame relative to si's shading frame, si for the nested BSDF)``."""
    modes = ALL_MODES

    def _init_common(self, props, plugin):
        self.id = props.id
        self.mode = props.mode
        self.nested = nested_bsdf(props, plugin)
        self.flip_invalid_normals = props.get_bool("flip_invalid_normals", True)
        self.use_shadowing_function = props.get_bool("use_shadowing_function", True)
        self.flags = self.nested.flags

    def frames(self, si, active):
        raise NotImplementedError

    def _shadowing(self, frame, wo):
        return shadow_terminator(frame.n, wo) if self.use_shadowing_function else 1.0

    def sample(self, ctx, si, sample1, sample2, active=True):
        frame, psi = self.frames(si, active)
        bs, weight = self.nested.sample(ctx, psi, sample1, sample2, active)
        wo = frame.to_world(bs.wo)
        ok = active & dr.any(weight != 0) & (bs.wo.z * wo.z > 0)
        bs.wo = wo
        bs.pdf = dr.select(ok, bs.pdf, 0.0)
        return bs, dr.select(ok, weight * self._shadowing(frame, wo), 0.0)

    def eval(self, ctx, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[0]

    def pdf(self, ctx, si, wo, active=True):
        frame, psi = self.frames(si, active)
        wo_p = frame.to_local(wo)
        ok = active & (wo.z * wo_p.z > 0)
        return dr.select(ok, self.nested.pdf(ctx, psi, wo_p, ok), 0.0)

    def eval_pdf(self, ctx, si, wo, active=True):
        frame, psi = self.frames(si, active)
        wo_p = frame.to_local(wo)
        ok = active & (wo.z * wo_p.z > 0)
        value, pdf = self.nested.eval_pdf(ctx, psi, wo_p, ok)
        return dr.select(ok, value * self._shadowing(frame, wo), 0.0), dr.select(ok, pdf, 0.0)

    def albedo(self, si, active=True):
        return self.nested.albedo(si, active)

    def sh_normal(self, si, active=True):
        return si.to_world(self.frames(si, active)[0].n)


def flip_to_wi_side(n, wi):
    """Mirror n about the shading normal, (x, y, z) → (−x, −y, z), where it lies on the
    other side of wi than the shading normal does."""
    flip = wi.z * dr.dot(wi, n) <= 0
    return jt.Array3f(dr.select(flip, -n.x, n.x), dr.select(flip, -n.y, n.y), n.z)


@register("bsdf", "normalmap")
class NormalMap(PerturbedFrame):
    def __init__(self, props):
        self._init_common(props, "normalmap")
        self.normalmap = props.get_texture("normalmap")
        if not self.mode.is_rgb and not hasattr(self.normalmap, "eval_3"):
            props.error(f"in {self.mode.name} mode the normal map must be an RGB bitmap (raw=true), "
                        f"which Mitsuba reads with eval_3; got {self.normalmap!r}")

    def frames(self, si, active):
        rgb = self.normalmap.eval(si, active) if self.mode.is_rgb else self.normalmap.eval_3(si, active)
        n = dr.fma(rgb, 2.0, -1.0)
        if self.flip_invalid_normals:
            n = flip_to_wi_side(n, si.wi)
        n = dr.normalize(n)
        s = dr.normalize(jt.Array3f(1.0, 0.0, 0.0) - n * n.x)
        local = Frame(s, dr.cross(n, s), n)
        world = Frame(si.to_world(local.s), si.to_world(local.t), si.to_world(local.n))
        return local, replace(si, sh_frame=world, wi=local.to_local(si.wi))
