"""Microfacet distributions (Beckmann, GGX) with Smith shadowing, as Mitsuba's
include/mitsuba/render/microfacet.h, in the local frame (n = +z).

Anisotropic roughness: α_u along the tangent s (local x), α_v along the bitangent (y).

    Beckmann  D(m) = exp(−((m_x/α_u)² + (m_y/α_v)²)/cos²θm) / (π α_u α_v cos⁴θm)
    GGX       D(m) = 1 / (π α_u α_v ((m_x/α_u)² + (m_y/α_v)² + m_z²)²)

Sampling draws either the visible normals from wi (Heitz & d'Eon 2014: density
D_wi(m) = G1(wi, m) |wi·m| D(m) / cos θi) or, with ``sample_visible=False``, the
normal distribution itself (density D(m) cos θm).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import drjit as dr

from .. import jit as jt
from .. import warp

BECKMANN, GGX = "beckmann", "ggx"
MIN_ALPHA = 1e-4          # Mitsuba clamps the roughness to this
_EPSILON = 2.0 ** -24     # Dr.Jit's float epsilon (sincos_phi's degenerate case)
_INV_SQRT_PI = 0.5641895835477563


def sincos_phi(v):
    """(sin φ, cos φ) of a direction; (0, 1) when it is (nearly) the pole."""
    sin_theta_2 = dr.fma(v.x, v.x, dr.square(v.y))
    inv = dr.rsqrt(sin_theta_2)
    degenerate = dr.abs(sin_theta_2) <= 4.0 * _EPSILON
    cos_phi = dr.select(degenerate, 1.0, dr.clip(v.x * inv, -1.0, 1.0))
    sin_phi = dr.select(degenerate, 0.0, dr.clip(v.y * inv, -1.0, 1.0))
    return sin_phi, cos_phi


@dataclass
class MicrofacetDistribution:
    """One distribution per lane (α may come from a texture). ``isotropic`` says α_u and
    α_v are the same quantity (one ``alpha`` parameter): it selects Mitsuba's isotropic
    mapping in plain (non-visible) sampling. Both mappings have the same density."""
    type: str
    alpha_u: object            # jt.Float
    alpha_v: object            # jt.Float
    sample_visible: bool = True
    isotropic: bool = False

    def __post_init__(self):
        if self.type not in (BECKMANN, GGX):
            raise ValueError(f"unknown microfacet distribution {self.type!r}")
        self.alpha_u = dr.maximum(jt.Float(self.alpha_u), MIN_ALPHA)
        self.alpha_v = self.alpha_u if self.isotropic else dr.maximum(jt.Float(self.alpha_v), MIN_ALPHA)

    def scaled(self, factor) -> "MicrofacetDistribution":
        """The same distribution with both roughnesses multiplied by ``factor``."""
        return MicrofacetDistribution(self.type, self.alpha_u * factor, self.alpha_v * factor,
                                      self.sample_visible, self.isotropic)

    # -- density of normals -----------------------------------------------------------

    def eval(self, m):
        """D(m) (the formulas in the module docstring); 0 below the horizon."""
        cos2 = dr.square(m.z)
        ex = dr.square(m.x / self.alpha_u) + dr.square(m.y / self.alpha_v)
        if self.type == BECKMANN:
            d = dr.exp(-ex / cos2) / (dr.pi * self.alpha_u * self.alpha_v * dr.square(cos2))
        else:
            d = dr.rcp(dr.pi * self.alpha_u * self.alpha_v * dr.square(ex + cos2))
        return dr.select(d * m.z > 1e-20, d, 0.0)

    def smith_g1(self, v, m):
        """Smith's masking G1(v, m) = 1 / (1 + Λ(v)), with tan²θ_α = ((α_u v_x)² + (α_v v_y)²)/v_z²:

            GGX       G1 = 2 / (1 + √(1 + tan²θ_α))
            Beckmann  a = 1/tan θ_α;  G1 = (3.535a + 2.181a²)/(1 + 2.276a + 2.577a²), 1 for a ≥ 1.6
                      (Walter et al. 2007's rational fit)

        and 0 where v sees the back of the microfacet (v·m and cos θv differ in sign)."""
        xy_alpha_2 = dr.square(self.alpha_u * v.x) + dr.square(self.alpha_v * v.y)
        tan_theta_alpha_2 = xy_alpha_2 / dr.square(v.z)
        if self.type == BECKMANN:
            a = dr.rsqrt(tan_theta_alpha_2)
            a2 = dr.square(a)
            g = dr.select(a >= 1.6, 1.0, (3.535 * a + 2.181 * a2) / (1.0 + 2.276 * a + 2.577 * a2))
        else:
            g = 2.0 / (1.0 + dr.sqrt(1.0 + tan_theta_alpha_2))
        g = dr.select(xy_alpha_2 == 0, 1.0, g)
        return dr.select(dr.dot(v, m) * v.z <= 0, 0.0, g)

    def G(self, wi, wo, m):
        """Separable shadowing-masking G1(wi, m) G1(wo, m)."""
        return self.smith_g1(wi, m) * self.smith_g1(wo, m)

    # -- sampling ---------------------------------------------------------------------

    def pdf(self, wi, m):
        """Solid-angle density of :meth:`sample` at normal m."""
        d = self.eval(m)
        if self.sample_visible:
            return d * self.smith_g1(wi, m) * dr.abs(dr.dot(wi, m)) / wi.z
        return d * m.z

    def sample(self, wi, u):
        """A microfacet normal for the incident direction wi (upper hemisphere) and its
        density, from the uniform 2D sample ``u``."""
        if self.sample_visible:
            return self._sample_visible(wi, u)
        return self._sample_normals(u)

    def _sample_normals(self, u):
        """Normals with density D(m) cos θm: φ from u.y, then tan²θm by inverting the
        marginal CDF in θ, with the azimuth's effective α² = 1/(cos²φ/α_u² + sin²φ/α_v²):
        Beckmann tan²θm = −α² ln(1 − u.x), GGX tan²θm = α² u.x / (1 − u.x)."""
        if self.isotropic:
            sin_phi, cos_phi = dr.sincos(2.0 * dr.pi * u.y)
            alpha_2 = dr.square(self.alpha_u)
        else:
            # tan φ = (α_v/α_u) tan 2πu.y, in the quadrant of 2πu.y
            tmp = (self.alpha_v / self.alpha_u) * dr.tan(2.0 * dr.pi * u.y)
            cos_phi = dr.mulsign(dr.rsqrt(dr.fma(tmp, tmp, 1.0)), dr.abs(u.y - 0.5) - 0.25)
            sin_phi = cos_phi * tmp
            alpha_2 = dr.rcp(dr.square(cos_phi / self.alpha_u) + dr.square(sin_phi / self.alpha_v))

        ab = dr.pi * self.alpha_u * self.alpha_v
        if self.type == BECKMANN:
            cos_theta = dr.rsqrt(1.0 - alpha_2 * dr.log(1.0 - u.x))
            cos2 = dr.square(cos_theta)
            # D(m) cos θm = (1 − u.x) / (π α_u α_v cos³θm)
            pdf = (1.0 - u.x) / (ab * dr.maximum(cos2 * cos_theta, 1e-20))
        else:
            tan2 = alpha_2 * u.x / (1.0 - u.x)
            cos_theta = dr.rsqrt(1.0 + tan2)
            cos2 = dr.square(cos_theta)
            # D(m) cos θm = 1 / (π α_u α_v cos³θm (1 + tan²θm/α²)²)
            pdf = dr.rcp(ab * dr.maximum(cos2 * cos_theta, 1e-20) * dr.square(1.0 + tan2 / alpha_2))
        sin_theta = dr.sqrt(1.0 - cos2)
        return jt.Array3f(cos_phi * sin_theta, sin_phi * sin_theta, cos_theta), pdf

    def _sample_visible(self, wi, u):
        """Heitz & d'Eon 2014: stretch wi to the unit-roughness configuration, sample a
        visible slope there, rotate it back to wi's azimuth and unstretch."""
        wi_p = dr.normalize(jt.Array3f(self.alpha_u * wi.x, self.alpha_v * wi.y, wi.z))
        sin_phi, cos_phi = sincos_phi(wi_p)
        slope = self.sample_visible_11(wi_p.z, u)
        sx = dr.fma(cos_phi, slope.x, -sin_phi * slope.y) * self.alpha_u
        sy = dr.fma(sin_phi, slope.x, cos_phi * slope.y) * self.alpha_v
        m = dr.normalize(jt.Array3f(-sx, -sy, 1.0))
        pdf = self.eval(m) * self.smith_g1(wi, m) * dr.abs(dr.dot(wi, m)) / wi.z
        return m, pdf

    def sample_visible_11(self, cos_theta_i, u):
        """A slope (x, y) of the unit-roughness distribution, visible from the direction
        at cos θi in the xz-plane."""
        if self.type == BECKMANN:
            return self._visible_slope_beckmann(cos_theta_i, u)
        return self._visible_slope_ggx(cos_theta_i, u)

    @staticmethod
    def _visible_slope_beckmann(cos_theta_i, u):
        # The marginal CDF of the visible slope x, in the variable t = erf(x):
        #   C(t) ∝ 1 + t + tan θi e^{−erfinv(t)²}/√π,  t ∈ (−1, erf(cot θi)].
        # Solve C(t) = u.x·C(max) by 3 Newton steps (dC/dt ∝ 1 − erfinv(t) tan θi) from the
        # exact solution at θi = π/2; the y slope is independent: erfinv(2u.y − 1).
        tan_theta_i = dr.safe_sqrt(1.0 - cos_theta_i * cos_theta_i) / cos_theta_i
        cot_theta_i = dr.rcp(tan_theta_i)
        maxval = dr.erf(cot_theta_i)
        ux = dr.clip(u.x, 1e-6, 1.0 - 1e-6)
        uy = dr.clip(u.y, 1e-6, 1.0 - 1e-6)
        x = maxval - (maxval + 1.0) * dr.erf(dr.sqrt(-dr.log(ux)))
        target = ux * (1.0 + maxval + _INV_SQRT_PI * tan_theta_i * dr.exp(-dr.square(cot_theta_i)))
        for _ in range(3):
            slope = dr.erfinv(x)
            value = 1.0 + x + _INV_SQRT_PI * tan_theta_i * dr.exp(-dr.square(slope)) - target
            x -= value / (1.0 - slope * tan_theta_i)
        return jt.Array2f(dr.erfinv(x), dr.erfinv(2.0 * uy - 1.0))

    @staticmethod
    def _visible_slope_ggx(cos_theta_i, u):
        # A point of the unit disk, squeezed onto the part of the projected hemisphere
        # facing the direction (Heitz 2018's construction), lifted to the hemisphere,
        # then expressed as a slope relative to the direction at θi.
        p = warp.square_to_uniform_disk_concentric(u)
        s = 0.5 * (1.0 + cos_theta_i)
        py = dr.lerp(dr.safe_sqrt(1.0 - dr.square(p.x)), p.y, s)
        x, y = p.x, py
        z = dr.safe_sqrt(1.0 - dr.square(x) - dr.square(y))
        sin_theta_i = dr.safe_sqrt(1.0 - dr.square(cos_theta_i))
        norm = dr.rcp(dr.fma(sin_theta_i, y, cos_theta_i * z))
        return jt.Array2f(dr.fma(cos_theta_i, y, -sin_theta_i * z) * norm, x * norm)


# -- scene parameters ---------------------------------------------------------------------

def read_type_and_sampling(props) -> tuple[str, bool]:
    """``distribution`` (beckmann | ggx, any case; default beckmann) and ``sample_visible``."""
    kind = props.get_string("distribution", BECKMANN)
    if kind.lower() not in (BECKMANN, GGX):
        props.error(f"invalid distribution '{kind}': must be 'beckmann' or 'ggx'")
    return kind.lower(), props.get_bool("sample_visible", True)


def read_alpha_textures(props, default: float = 0.1):
    """(α_u texture, α_v texture, isotropic): one ``alpha``, or both ``alpha_u`` and
    ``alpha_v`` (anisotropic), as Mitsuba's rough BSDFs take them."""
    has_u, has_v = props.has("alpha_u"), props.has("alpha_v")
    if has_u or has_v:
        if not (has_u and has_v):
            props.error("both 'alpha_u' and 'alpha_v' must be specified")
        if props.has("alpha"):
            props.error("specify either 'alpha' or 'alpha_u'/'alpha_v', not both")
        alpha_u = props.get_texture("alpha_u", unbounded=True)
        alpha_v = props.get_texture("alpha_v", unbounded=True)
        textures = [("alpha_u", alpha_u), ("alpha_v", alpha_v)]
        isotropic = False
    else:
        alpha_u = alpha_v = props.get_texture("alpha", default, unbounded=True)
        textures = [("alpha", alpha_u)]
        isotropic = True
    for name, tex in textures:
        check_alpha(props, name, tex.value if tex.is_constant else None)
    return alpha_u, alpha_v, isotropic


def check_alpha(props, name: str, value) -> None:
    """Reject a negative roughness; warn (as Mitsuba) that 0 is clamped to MIN_ALPHA."""
    if value is None:
        return
    v = [float(c) for c in (value if hasattr(value, "__len__") else [value])]
    if any(c < 0 for c in v):
        props.error(f"roughness '{name}' = {v} must be >= 0")
    if any(c == 0 for c in v):
        warnings.warn(f"{props.location}: roughness '{name}' = 0 is clamped to {MIN_ALPHA}; "
                      f"use the smooth model for a perfectly specular surface", stacklevel=3)
