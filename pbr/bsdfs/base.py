"""BSDF interface, in the local shading frame (n = +z), with Mitsuba's conventions.

``eval`` returns f(wi, wo)·|cos θo| (the cosine is folded in, as in Mitsuba), ``sample``
returns the sampled direction with its weight f·|cos θo|/pdf. ``si.wi`` is the local
direction towards the previous vertex.
"""
from __future__ import annotations

import enum
from dataclasses import dataclass

import drjit as dr

from .. import jit as jt
from ..kinds import Batchable
from ..spectral.mode import RGB


class BSDFFlags(enum.IntFlag):
    Empty = 0
    Null = 1 << 0
    DiffuseReflection = 1 << 1
    DiffuseTransmission = 1 << 2
    GlossyReflection = 1 << 3
    GlossyTransmission = 1 << 4
    DeltaReflection = 1 << 5
    DeltaTransmission = 1 << 6
    Anisotropic = 1 << 7
    SpatiallyVarying = 1 << 8
    NonSymmetric = 1 << 9
    FrontSide = 1 << 10
    BackSide = 1 << 11
    #: pbr's, not Mitsuba's: the lobes' directions depend on the wavelength (a dispersive
    #: IOR in spectral mode), so a path through it keeps its primary wavelength only
    Dispersive = 1 << 16

    Reflection = DiffuseReflection | GlossyReflection | DeltaReflection
    Transmission = DiffuseTransmission | GlossyTransmission | DeltaTransmission | Null
    Diffuse = DiffuseReflection | DiffuseTransmission
    Glossy = GlossyReflection | GlossyTransmission
    Smooth = Diffuse | Glossy
    Delta = Null | DeltaReflection | DeltaTransmission
    All = Diffuse | Glossy | Delta


def has_flag(flags, f) -> object:
    """Per-lane test of a flag in a jt.UInt32 (or Python int) flag word."""
    if isinstance(flags, int):
        return (flags & int(f)) != 0
    return (flags & jt.UInt32(int(f))) != 0


class TransportMode(enum.IntEnum):
    Radiance = 0    # paths traced from the sensor (adjoint of importance)
    Importance = 1  # paths traced from the emitters


@dataclass
class BSDFContext:
    mode: TransportMode = TransportMode.Radiance
    type_mask: int = int(BSDFFlags.All)   # lobes that may be sampled/evaluated


@dataclass
class BSDFSample:
    wo: object             # jt.Array3f, local
    pdf: object            # jt.Float (solid angle; for delta lobes the discrete probability)
    eta: object            # jt.Float, relative IOR along the sampled direction (1 for reflection)
    sampled_type: object   # jt.UInt32, BSDFFlags of the sampled lobe
    sampled_component: object  # jt.UInt32


class BSDF(Batchable):
    #: Union of the lobes' flags (a Python int; per-lane flags come from the scene's table).
    flags: int = 0
    id: str | None = None
    #: The colour mode its Spectrum is of (pbr.spectral.mode); a plugin that supports the
    #: other modes sets its own from props.mode.
    mode = RGB

    def sample(self, ctx: BSDFContext, si, sample1, sample2, active=True):
        """-> (BSDFSample, weight f·|cos θo|/pdf as jt.Spectrum)."""
        raise NotImplementedError

    def eval(self, ctx: BSDFContext, si, wo, active=True):
        """f(si.wi, wo)·|cos θo| as jt.Spectrum."""
        raise NotImplementedError

    def pdf(self, ctx: BSDFContext, si, wo, active=True):
        raise NotImplementedError

    def eval_pdf(self, ctx: BSDFContext, si, wo, active=True):
        return self.eval(ctx, si, wo, active), self.pdf(ctx, si, wo, active)

    def eval_null_transmission(self, si, active=True):
        """Transmittance along the unchanged direction wo = -wi (the Null lobe), what shadow
        rays through index-matched boundaries are weighted by; 0 without a Null lobe."""
        return dr.zeros(self.mode.Spectrum, dr.width(si.p))

    def albedo(self, si, active=True):
        """Diffuse-like reflectance for the 'albedo' AOV (0 where undefined)."""
        return dr.zeros(self.mode.Spectrum, dr.width(si.p))

    def sh_normal(self, si, active=True):
        """World-space normal of the shading frame this BSDF uses (Mitsuba's sh_frame(si).n;
        the 'sh_normal' AOV): the interaction's, unless the BSDF perturbs it."""
        return jt.Array3f(si.sh_frame.n)

    def __repr__(self):
        return f"{type(self).__name__}(id={self.id!r})"


def optional_texture(props, name: str):
    """A [0, 1] texture that scales a lobe, or None when the scene does not give it."""
    return props.get_texture(name, 1.0) if props.has(name) else None


def scale_by(weight, texture, si, active):
    return weight if texture is None else weight * texture.eval(si, active)


def choose_lobe(bsdf, si, r, has_r: bool, has_t: bool, sample1, active):
    """Reflect with probability r, transmit with 1 − r (one lobe alone where the context
    asks for one): returns (active, selected_r, selected_t, pdf, weight), weight the lobe's
    (r or 1 − r) over its pdf, times the BSDF's specular_reflectance/_transmittance."""
    n = dr.width(si.wi)
    if has_r and has_t:
        selected_r = active & (sample1 <= r)
        pdf = dr.select(selected_r, r, 1.0 - r)
        weight = dr.full(bsdf.mode.Spectrum, 1.0, n)   # r/r or (1 − r)/(1 − r)
    elif has_r or has_t:
        selected_r = active & has_r
        pdf = dr.full(jt.Float, 1.0, n)
        weight = bsdf.mode.Spectrum(r if has_r else 1.0 - r)
    else:
        active = dr.zeros(jt.Bool, n)
        selected_r = active
        pdf = dr.zeros(jt.Float, n)
        weight = dr.zeros(bsdf.mode.Spectrum, n)
    selected_t = active & ~selected_r
    weight = dr.select(selected_r, scale_by(weight, bsdf.specular_reflectance, si, selected_r),
                       scale_by(weight, bsdf.specular_transmittance, si, selected_t))
    return active, selected_r, selected_t, dr.select(active, pdf, 0.0), weight
