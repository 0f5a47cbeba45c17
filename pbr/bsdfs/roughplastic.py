"""Rough plastic, as Mitsuba's `roughplastic`: a diffuse base under a rough dielectric
coating (isotropic Beckmann or GGX of constant roughness α). One-sided.

==================== =============== ============= =========================================
Parameter            Type            Default       Meaning
==================== =============== ============= =========================================
int_ior              float or string polypropylene interior (coating) index of refraction: a
                                                   number > 0 or a preset name; must differ
                                                   from ext_ior
ext_ior              float or string air           exterior index of refraction, likewise
diffuse_reflectance  texture         0.5           albedo of the diffuse base, >= 0
specular_reflectance texture         1             factor on the coating's reflection
distribution         string          beckmann      microfacet distribution: beckmann or ggx
                                                   (any case)
alpha                float           0.1           roughness α of the coating, >= 0, a
                                                   constant (0 is clamped, with a warning)
alpha_u, alpha_v     float           --            accepted when equal (instead of alpha):
                                                   no anisotropic roughness
sample_visible       boolean         true          sample the visible normals (else the
                                                   whole distribution)
nonlinear            boolean         false         Mitsuba's nonlinear: account for internal
                                                   scattering, which darkens and saturates
                                                   the diffuse colour
==================== =============== ============= =========================================

    f cos θo = F(wi·h) D G / (4 cos θi) · specular
             + ρ/(1 − R_int) · T(θi) T(θo) / η² · cos θo / π

T(θ) is the fraction of light from direction θ that the rough coating transmits,

    T(θ) = ∫ D_wi(m) (1 − F(wi·m)) G1(wt, m) dm       (wt: wi refracted at m),

tabulated at 64 cosines in [0, 1] and interpolated linearly; R_int is the coating's
reflectance for diffuse light from inside, R_int = 2 ∫ R(μ) μ dμ with R(μ) the
analogous reflected fraction at relative IOR 1/η. The integrals over visible normals
use Gauss–Legendre rules on the sampler's unit square (32² nodes when the relative IOR
is > 1, else 128²), exactly as Mitsuba precomputes them; R_int's outer integral is
Mitsuba's mean over the 64 cosines. ``nonlinear`` replaces R_int by ρ·R_int.

Lobe choice: specular with probability ∝ (1 − T(θi)) w_s, diffuse ∝ T(θi) (1 − w_s),
w_s = mean(specular) / (mean(diffuse) + mean(specular)).
"""
from __future__ import annotations

import functools

import drjit as dr
import numpy as np

from .. import jit as jt
from .. import kinds, warp
from ..core.spectrum import ALL_MODES
from ..registry import register
from .base import BSDF, BSDFContext, BSDFFlags, BSDFSample, has_flag, optional_texture, scale_by
from .fresnel import fresnel, reflect_about, refract_about
from .ior import relative_ior
from .microfacet import BECKMANN, MIN_ALPHA, GGX, MicrofacetDistribution, check_alpha
from .plastic_coat import check_reflectance, specular_probability, specular_sampling_weight

TABLE_RES = 64   # cosines at which T(θ) is tabulated


def _visible_normal_quadrature(eta: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nodes (u1, u2) in [0, 1]² and weights of the 2D Gauss–Legendre rule Mitsuba uses."""
    x, w = np.polynomial.legendre.leggauss(32 if eta > 1 else 128)
    x, w = x.astype(np.float32), w.astype(np.float32)
    nx, ny = np.meshgrid(x, x)
    wx, wy = np.meshgrid(w, w)
    return (nx.ravel() * 0.5 + 0.5), (ny.ravel() * 0.5 + 0.5), (wx * wy).ravel() * 0.25


def _scattered_fraction(distr_type: str, alpha: float, eta: float, mu: np.ndarray, transmit: bool):
    """For each cosine μ, the fraction of light from wi = (√(1−μ²), 0, μ) that the rough
    interface transmits (or reflects) and that leaves unshadowed: the quadrature of
    ∫ D_wi(m) · (1 − F or F) · G1(wo, m) dm over visible normals m."""
    ux, uy, weight = _visible_normal_quadrature(eta)
    k = ux.size
    mu_l = jt.floats(np.repeat(mu.astype(np.float32), k))
    wi = jt.Array3f(dr.sqrt(1.0 - mu_l * mu_l), 0.0, mu_l)
    u = jt.Array2f(jt.floats(np.tile(ux, mu.size)), jt.floats(np.tile(uy, mu.size)))
    distr = MicrofacetDistribution(distr_type, jt.Float(alpha), jt.Float(alpha), True, True)
    m, _ = distr.sample(wi, u)
    F, cos_theta_t, _, eta_ti = fresnel(dr.dot(wi, m), eta)
    if transmit:
        wo = refract_about(wi, m, cos_theta_t, eta_ti)
        f = dr.select(wo.z * wi.z >= 0, 0.0, distr.smith_g1(wo, m) * (1.0 - F))
    else:
        wo = reflect_about(wi, m)
        f = dr.select((wo.z <= 0) | (wi.z <= 0), 0.0, distr.smith_g1(wo, m) * F)
    f = f.numpy().astype(np.float64).reshape(mu.size, k)
    return f @ weight.astype(np.float64)


@functools.lru_cache(maxsize=None)
def coating_tables(distr_type: str, alpha: float, eta: float) -> tuple[np.ndarray, float]:
    """(T at the TABLE_RES cosines linspace(0, 1) (0 clamped to 1e-6), R_int)."""
    mu = np.maximum(np.linspace(0.0, 1.0, TABLE_RES, dtype=np.float32), np.float32(1e-6))
    transmittance = _scattered_fraction(distr_type, alpha, eta, mu, transmit=True)
    inner = _scattered_fraction(distr_type, alpha, 1.0 / eta, mu, transmit=False)
    internal_reflectance = float(np.mean(inner * mu) * 2.0)
    return transmittance.astype(np.float32), internal_reflectance


def read_scalar_alpha(props) -> float:
    """Mitsuba's roughplastic takes one constant ``alpha`` (or equal ``alpha_u``/``alpha_v``)."""
    if props.has("alpha_u") or props.has("alpha_v"):
        if not (props.has("alpha_u") and props.has("alpha_v")):
            props.error("both 'alpha_u' and 'alpha_v' must be specified")
        if props.has("alpha"):
            props.error("specify either 'alpha' or 'alpha_u'/'alpha_v', not both")
        a_u, a_v = props.get_float("alpha_u"), props.get_float("alpha_v")
        if a_u != a_v:
            props.error(f"roughplastic does not support anisotropic roughness "
                        f"(alpha_u = {a_u}, alpha_v = {a_v})")
        name, alpha = "alpha_u", a_u
    else:
        name, alpha = "alpha", props.get_float("alpha", 0.1)
    check_alpha(props, name, alpha)
    return float(np.float32(max(alpha, MIN_ALPHA)))


@register("bsdf", "roughplastic")
class RoughPlastic(BSDF):
    modes = ALL_MODES
    flags = int(BSDFFlags.GlossyReflection | BSDFFlags.DiffuseReflection | BSDFFlags.FrontSide)
    # Gathered per lane in a kind: instances that differ only in these share one code path
    # (the table through an atlas, pbr.kinds.gather).
    kind_params = ("alpha", "eta", "inv_eta_2", "specular_weight", "internal_reflectance",
                   "transmittance_table")

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.eta = relative_ior(props, "polypropylene", "air")
        if self.eta == 1.0:
            props.error("'int_ior' and 'ext_ior' must differ")
        self.diffuse_reflectance = props.get_texture("diffuse_reflectance", 0.5)
        self.specular_reflectance = optional_texture(props, "specular_reflectance")
        check_reflectance(props, "diffuse_reflectance", self.diffuse_reflectance)
        self.nonlinear = props.get_bool("nonlinear", False)
        kind = props.get_string("distribution", BECKMANN)
        if kind.lower() not in (BECKMANN, GGX):
            props.error(f"invalid distribution '{kind}': must be 'beckmann' or 'ggx'")
        self.type = kind.lower()
        self.alpha = read_scalar_alpha(props)
        self.sample_visible = props.get_bool("sample_visible", True)
        self.parameters_changed()

    def parameters_changed(self):
        """The terms derived from α, η and the reflectances (again after pbr.traverse edits)."""
        if self.eta == 1.0:
            raise ValueError("'int_ior' and 'ext_ior' must differ (eta = 1)")
        self.inv_eta_2 = 1.0 / (self.eta * self.eta)
        self.specular_weight = specular_sampling_weight(self.diffuse_reflectance, self.specular_reflectance)
        table, self.internal_reflectance = coating_tables(self.type, self.alpha, self.eta)
        self.transmittance_table = jt.floats(table)

    def distribution(self) -> MicrofacetDistribution:
        return MicrofacetDistribution(self.type, self.alpha, self.alpha, self.sample_visible, True)

    def transmittance(self, cos_theta, active):
        """T(θ), linear between the tabulated cosines."""
        x = cos_theta * (TABLE_RES - 1)
        i = dr.minimum(jt.UInt32(x), TABLE_RES - 2)
        v0 = kinds.gather(jt.Float, self.transmittance_table, i, active)
        v1 = kinds.gather(jt.Float, self.transmittance_table, i + 1, active)
        return dr.lerp(v0, v1, x - jt.Float(i))

    def _prob_specular(self, ctx, t_i):
        has_s = has_flag(ctx.type_mask, BSDFFlags.GlossyReflection)
        has_d = has_flag(ctx.type_mask, BSDFFlags.DiffuseReflection)
        if has_s != has_d:
            return jt.Float(1.0 if has_s else 0.0)
        return specular_probability(1.0 - t_i, self.specular_weight)

    def sample(self, ctx: BSDFContext, si, sample1, sample2, active=True):
        has_s = has_flag(ctx.type_mask, BSDFFlags.GlossyReflection)
        has_d = has_flag(ctx.type_mask, BSDFFlags.DiffuseReflection)
        n = dr.width(si.wi)
        active = (jt.Bool(active) | dr.zeros(jt.Bool, n)) & (si.wi.z > 0)
        if not (has_s or has_d):
            active = dr.zeros(jt.Bool, n)
        prob_s = self._prob_specular(ctx, self.transmittance(si.wi.z, active))
        spec = active & (sample1 < prob_s)
        m, _ = self.distribution().sample(si.wi, sample2)
        wo = dr.select(spec, reflect_about(si.wi, m), warp.square_to_cosine_hemisphere(sample2))
        value, pdf = self.eval_pdf(ctx, si, wo, active)
        active &= pdf > 0
        bs = BSDFSample(
            wo=wo,
            pdf=dr.select(active, pdf, 0.0),
            eta=dr.full(jt.Float, 1.0, n),
            sampled_type=dr.select(spec, jt.UInt32(int(BSDFFlags.GlossyReflection)),
                                   jt.UInt32(int(BSDFFlags.DiffuseReflection))),
            sampled_component=dr.select(spec, jt.UInt32(0), jt.UInt32(1)))
        return bs, dr.select(active, value / pdf, 0.0)

    def eval(self, ctx, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[0]

    def pdf(self, ctx, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[1]

    def eval_pdf(self, ctx, si, wo, active=True):
        has_s = has_flag(ctx.type_mask, BSDFFlags.GlossyReflection)
        has_d = has_flag(ctx.type_mask, BSDFFlags.DiffuseReflection)
        n = dr.width(wo)
        if not (has_s or has_d):
            return dr.zeros(self.mode.Spectrum, n), dr.zeros(jt.Float, n)
        cos_theta_i, cos_theta_o = si.wi.z, wo.z
        active = active & (cos_theta_i > 0) & (cos_theta_o > 0)
        t_i = self.transmittance(cos_theta_i, active)
        prob_s = self._prob_specular(ctx, t_i)

        distr = self.distribution()
        h = dr.normalize(wo + si.wi)
        D = distr.eval(h)
        g1_wi = distr.smith_g1(si.wi, h)
        if self.sample_visible:
            pdf_s = D * g1_wi / (4.0 * cos_theta_i)
        else:
            pdf_s = distr.pdf(si.wi, h) / (4.0 * dr.dot(wo, h))
        pdf = prob_s * pdf_s + (1.0 - prob_s) * warp.square_to_cosine_hemisphere_pdf(wo)

        value = dr.zeros(self.mode.Spectrum, n)
        if has_s:
            F = fresnel(dr.dot(si.wi, h), self.eta)[0]
            specular = F * D * g1_wi * distr.smith_g1(wo, h) / (4.0 * cos_theta_i)
            value = scale_by(self.mode.Spectrum(specular), self.specular_reflectance, si, active)
        if has_d:
            t_o = self.transmittance(cos_theta_o, active)
            rho = self.diffuse_reflectance.eval(si, active)
            rho = rho / (1.0 - (rho * self.internal_reflectance if self.nonlinear else self.internal_reflectance))
            value = value + rho * (dr.inv_pi * self.inv_eta_2 * cos_theta_o * t_i * t_o)
        return dr.select(active, value, 0.0), dr.select(active, pdf, 0.0)

    def albedo(self, si, active=True):
        return self.mode.Spectrum(self.diffuse_reflectance.eval(si, active))
