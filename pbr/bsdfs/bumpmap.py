"""Bump mapping (Mitsuba's `bumpmap`): a height texture h(u, v), scaled, displaces the
surface along the shading normal n, and the nested BSDF sees the displaced surface's normal:

====================== ======= ========== ==================================================
Parameter              Type    Default    Meaning
====================== ======= ========== ==================================================
(texture)              texture (required) exactly one nested height texture with a uv
                                          gradient (a bitmap)
scale                  float   1          factor on the height
flip_invalid_normals   boolean true       mirror a perturbed normal on the other side of wi
                                          than the shading normal
use_shadowing_function boolean true       scale by the shadow-terminator function of Estevez
                                          et al. 2019
(bsdf)                 bsdf    (required) exactly one nested BSDF
====================== ======= ========== ==================================================

    ∂p'/∂u = ∂p/∂u + n (scale·∂h/∂u − n·∂p/∂u),   ∂p'/∂v likewise,
    n' = normalize(∂p'/∂u × ∂p'/∂v), turned to the side of the geometric normal,

expressed relative to the shading frame; s' is ∂p/∂u made orthogonal to n' (Gram–Schmidt,
with the world-space ∂p/∂u and the local n', as Mitsuba 3.9 does), t' = n' × s'. The
texture must provide eval_1_grad (bitmap); the interaction must carry ∂p/∂v (``dp_dv``).
flip_invalid_normals and use_shadowing_function as in normalmap.
"""
from __future__ import annotations

from dataclasses import replace

import drjit as dr

from ..frame import Frame
from ..registry import register
from .normalmap import PerturbedFrame, flip_to_wi_side


@register("bsdf", "bumpmap")
class BumpMap(PerturbedFrame):
    kind_params = ("scale",)

    def __init__(self, props):
        self._init_common(props, "bumpmap")
        textures = props.get_objects("texture")
        if len(textures) != 1:
            props.error(f"bumpmap needs exactly one nested texture, got {len(textures)}")
        self.height = textures[0]
        if not hasattr(self.height, "eval_1_grad"):
            props.error(f"bumpmap needs a texture with a uv gradient (bitmap), got {self.height!r}")
        self.scale = props.get_float("scale", 1.0)

    def frames(self, si, active):
        if si.dp_dv is None:
            raise TypeError("bumpmap needs the surface derivative dp_dv, which this "
                            f"{type(si).__name__} does not carry")
        grad = self.height.eval_1_grad(si, active) * self.scale
        n = si.sh_frame.n
        dp_du = dr.fma(n, grad.x - dr.dot(n, si.dp_du), si.dp_du)
        dp_dv = dr.fma(n, grad.y - dr.dot(n, si.dp_dv), si.dp_dv)
        n_b = dr.normalize(dr.cross(dp_du, dp_dv))
        n_b = dr.select(dr.dot(si.n, n_b) < 0, -n_b, n_b)
        n_b = si.to_local(n_b)
        if self.flip_invalid_normals:
            n_b = flip_to_wi_side(n_b, si.wi)
        s = dr.normalize(si.dp_du - n_b * dr.dot(n_b, si.dp_du))
        local = Frame(s, dr.cross(n_b, s), n_b)
        return local, replace(si, sh_frame=local, wi=local.to_local(si.wi))
