"""Lobes and parameter helpers shared by the principled and principledthin BSDFs (Mitsuba's
principledhelpers.h): Schlick's Fresnel, the principled tint, the GGX of roughness and
anisotropy, Burley's diffuse with retro-reflection and flatness, sheen, GTR1 for the
clearcoat, and how their parameters are read."""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import jit as jt
from ..color import luminance_jit
from ..spectral import cie
from .microfacet import GGX, MicrofacetDistribution

luminance = luminance_jit


def schlick_weight(cos_theta):
    """(1 − cos θ)⁵, with 1 − cos θ clipped to [0, 1]."""
    m = dr.clip(1.0 - cos_theta, 0.0, 1.0)
    return dr.square(dr.square(m)) * m


def schlick_r0(eta):
    """Normal-incidence reflectance ((η − 1)/(η + 1))² of relative IOR η."""
    return dr.square((eta - 1.0) / (eta + 1.0))


def schlick_fresnel(r0, cos_theta_i, eta):
    """Schlick's F = R0 + (1 − R0)(1 − cos)⁵, with cos θi where the ray enters the denser
    medium (η_it > 1) and the refracted |cos θt| otherwise (Mitsuba's calc_schlick)."""
    outside = cos_theta_i >= 0
    eta_it = dr.select(outside, eta, dr.rcp(eta))
    eta_ti = dr.select(outside, dr.rcp(eta), eta)
    cos_theta_t = dr.safe_sqrt(1.0 - (1.0 - dr.square(cos_theta_i)) * dr.square(eta_ti))
    return dr.select(eta_it > 1.0, dr.lerp(schlick_weight(dr.abs(cos_theta_i)), 1.0, r0),
                     dr.lerp(schlick_weight(cos_theta_t), 1.0, r0))


def tint(base_color, lum):
    """Base colour normalised to unit luminance (white where it is black)."""
    return dr.select(lum > 0, base_color / dr.select(lum > 0, lum, 1.0), 1.0)


def microfacet_compatible(m, wi, wo, cos_theta_i, reflection: bool):
    """wi and wo on the sides of the microfacet m that reflection (both on wi's side of
    the macro-surface) or refraction (wo on the other side) requires."""
    m_i = dr.mulsign(m, cos_theta_i)
    if reflection:
        return (dr.dot(wi, m_i) > 0) & (dr.dot(wo, m_i) > 0)
    return (dr.dot(wi, m_i) > 0) & (dr.dot(wo, -m_i) > 0)


def ggx_alphas(anisotropic, roughness, has_anisotropic: bool):
    """Disney's roughness remapping: α = roughness², stretched by aspect = √(1 − 0.9 anisotropic)
    into (α/aspect, α·aspect); both at least 0.001."""
    r2 = dr.square(roughness)
    if not has_anisotropic:
        a = dr.maximum(0.001, r2)
        return a, a
    aspect = dr.sqrt(1.0 - 0.9 * anisotropic)
    return dr.maximum(0.001, r2 / aspect), dr.maximum(0.001, r2 * aspect)


def ggx(anisotropic, roughness, has_anisotropic: bool) -> MicrofacetDistribution:
    ax, ay = ggx_alphas(anisotropic, roughness, has_anisotropic)
    return MicrofacetDistribution(GGX, ax, ay, sample_visible=True)


def diffuse_terms(cos_theta_i, cos_theta_o, cos_theta_d, roughness, flatness, has_flatness: bool):
    """Burley's diffuse + retro-reflection, (1 − F_i/2)(1 − F_o/2) + R_r (F_o + F_i + F_o F_i (R_r − 1))
    with R_r = 2 roughness cos²θd, blended by flatness towards the fake subsurface term
    1.25 (F_ss (1/(|cos θo| + |cos θi|) − ½) + ½), F_ss = lerp(1, R_r/2, F_o) lerp(1, R_r/2, F_i).
    (Multiply by base_color/π · |cos θo|.)"""
    fo = schlick_weight(dr.abs(cos_theta_o))
    fi = schlick_weight(dr.abs(cos_theta_i))
    f_diff = (1.0 - 0.5 * fi) * (1.0 - 0.5 * fo)
    rr = 2.0 * roughness * dr.square(cos_theta_d)
    f_retro = rr * (fo + fi + fo * fi * (rr - 1.0))
    if not has_flatness:
        return f_diff + f_retro
    fss90 = 0.5 * rr
    fss = dr.lerp(1.0, fss90, fo) * dr.lerp(1.0, fss90, fi)
    f_ss = 1.25 * (fss * (1.0 / (dr.abs(cos_theta_o) + dr.abs(cos_theta_i)) - 0.5) + 0.5)
    return dr.lerp(f_diff + f_retro, f_ss, flatness)


def spectrum_luminance(mode, value, wavelengths):
    """Mitsuba's luminance(value, wavelengths) in ``mode``: Y of an RGB colour, the value itself
    in mono, (1/4) Σₖ ȳ(λₖ) v(λₖ) in spectral (pbr.spectral.cie.luminance)."""
    if mode.is_spectral:
        return cie.luminance(value, wavelengths)
    if mode.is_mono:
        return value.x
    return luminance(value)


def sheen_color(base_color, sheen_tint, has_sheen_tint: bool, mode, wavelengths=None):
    """lerp(1, tint(base), sheen_tint): the sheen's colour."""
    if not has_sheen_tint:
        return mode.Spectrum(1.0)
    lum = spectrum_luminance(mode, base_color, wavelengths)
    return dr.lerp(mode.Spectrum(1.0), tint(base_color, lum), sheen_tint)


class GTR1:
    """Burley's GTR1 (γ = 1) normal distribution, D(m) = (α² − 1) / (π ln α² (1 + (α² − 1) cos²θm)),
    sampled in proportion to D(m) cos θm (not visible normals)."""

    def __init__(self, alpha):
        self.alpha_2 = dr.square(alpha)

    def eval(self, m):
        a2 = self.alpha_2
        d = (a2 - 1.0) / (dr.pi * dr.log(a2) * (1.0 + (a2 - 1.0) * dr.square(m.z)))
        return dr.select(d * m.z > 1e-20, d, 0.0)

    def pdf(self, m):
        return dr.select(m.z < 0, 0.0, m.z * self.eval(m))

    def sample(self, u):
        """cos²θm = (1 − α^{2(1 − u.y)})/(1 − α²), φ = 2π u.x."""
        sin_phi, cos_phi = dr.sincos(2.0 * dr.pi * u.x)
        cos2 = (1.0 - dr.power(self.alpha_2, 1.0 - u.y)) / (1.0 - self.alpha_2)
        sin_theta = dr.sqrt(dr.maximum(0.0, 1.0 - cos2))
        cos_theta = dr.sqrt(dr.maximum(0.0, cos2))
        return jt.Array3f(cos_phi * sin_theta, sin_phi * sin_theta, cos_theta)


def smith_ggx1(v, m, alpha):
    """Isotropic Smith GGX masking 2/(1 + √(1 + α² tan²θv)); 1 at normal incidence, 0 where
    v sees the back of m."""
    cos2 = dr.square(v.z)
    g = 2.0 / (1.0 + dr.sqrt(1.0 + alpha * alpha * (1.0 - cos2) / cos2))
    g = dr.select(v.z == 1.0, 1.0, g)
    return dr.select(dr.dot(v, m) * v.z <= 0, 0.0, g)


# ------------------------------------------------------------------------ parameters

def lobe_enabled(props, name: str) -> bool:
    """Mitsuba's get_flag: the parameter is given and is not the constant 0."""
    if not props.has(name):
        return False
    tex = props.get_texture(name)
    return not (tex.is_constant and np.all(tex.value == 0))


def weight_texture(props, name: str, default: float, hi: float = 1.0):
    """A scalar texture parameter; a constant one must lie in [0, hi]."""
    tex = props.get_texture(name, default)
    if tex.is_constant and (np.any(tex.value < 0) or np.any(tex.value > hi)):
        props.error(f"'{name}' = {tex.value.tolist()} must lie in [0, {hi:g}]")
    return tex


def sampling_rate(props, name: str) -> float:
    return props.get_float(name, 1.0, min=0.0)


def f32(x: float) -> float:
    """x rounded to float32 (Mitsuba stores these scalars in single precision)."""
    return float(np.float32(x))
