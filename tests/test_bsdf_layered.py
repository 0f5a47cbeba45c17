"""The layered BSDFs coateddiffuse and coatedconductor (pbr.bsdfs.layered, pbrt-v4's
LayeredBxDF): energy conservation, reciprocity, sample() against eval(), and closed-form
limits. eval(), pdf() and sample() are Monte-Carlo estimates seeded by the directions, so
independent estimates come from directions jittered by ~1e-5 rad (other bits, other seeds);
every comparison is within 3 standard errors (or exact where the walk is deterministic).
"""
from __future__ import annotations

import drjit as dr
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.bsdfs.base import BSDFContext, BSDFFlags
from pbr.bsdfs.fresnel import fresnel
from test_bsdf_properties import local_si

N = 1 << 15


def unit(v):
    return v / np.linalg.norm(v, axis=0)


def direction(theta, phi=0.0):
    return np.array([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)])


def jittered(v, n, rng, eps=1e-5):
    return unit(v[:, None] + eps * rng.normal(size=(3, n))).astype(np.float32)


def mean_se(x):
    x = np.asarray(x, np.float64)
    return x.mean(), x.std() / np.sqrt(x.size)


def sample_weights(bsdf, wi, rng):
    si = local_si(wi, rng)
    u = rng.random((3, wi.shape[1])).astype(np.float32)
    bs, w = bsdf.sample(BSDFContext(), si, jt.Float(u[0]), jt.Array2f(u[1:]))
    return np.asarray(bs.wo), np.asarray(w), np.asarray(bs.pdf), np.asarray(bs.sampled_type)


def evaluate(bsdf, wi, wo, rng):
    si = local_si(wi, rng)
    return np.asarray(bsdf.eval(BSDFContext(), si, jt.Array3f(wo)))


# -- energy ------------------------------------------------------------------------------

def coat_reflectance(theta):
    return float(fresnel(jt.Float(np.cos(theta)), 1.5)[0][0])


@pytest.mark.parametrize("d, delta", [
    ({"type": "coateddiffuse", "reflectance": 1.0}, coat_reflectance),
    ({"type": "coateddiffuse", "reflectance": 1.0, "albedo": 1.0, "thickness": 0.5, "g": 0.4}, coat_reflectance),
    ({"type": "coatedconductor", "reflectance": 1.0}, None),
    ({"type": "coatedconductor", "interface_eta": 1.0, "conductor_eta": 0.0, "conductor_k": 1.0, "albedo": 1.0,
      "thickness": 0.5, "g": -0.3}, lambda theta: np.exp(-2 * 0.5 / np.cos(theta))),
    ({"type": "coatedconductor", "conductor_eta": 0.0, "conductor_k": 1.5, "albedo": 1.0, "thickness": 0.5},
     None),
], ids=["smooth", "medium", "mirror-base", "slab-over-mirror", "slab-over-mirror-coated"])
def test_white_furnace(d, delta):
    """A white base (Lambertian, a perfect mirror, or pbrt's reflectance-mode conductor at
    its r = 0.9999 clamp) under a smooth clear coat with a non-absorbing (or no) medium loses
    nothing (a rough coat does: its single-scattering microfacet lobes lose energy): the mean
    sample weight is 1 (the walk long enough that maxdepth truncates nothing measurable), and
    so is ∫ eval over the hemisphere plus the delta reflection ``delta(θ)`` that eval leaves
    out: the coat's Fresnel reflection, or the unscattered mirror path through a slab under
    an index-matched coat (exp(−2t/cos θ)). A mirror of η + ik = 0 + 1.5i under the coat is
    a perfect one relative to it (η/1.5, k/1.5 = 0 + 1i)."""
    bsdf = pbr.load_dict({**d, "thickness": d.get("thickness", 0.0), "maxdepth": 400})
    rng = np.random.default_rng(5)
    for theta in (0.2, 1.0, 1.4):
        wi = jittered(direction(theta), N, rng)
        _, w, _, kind = sample_weights(bsdf, wi, rng)
        m, se = mean_se(w[0])
        assert abs(m - 1.0) <= 3 * se + 2e-3, (theta, m, se)
        wo = unit(rng.normal(size=(3, N)))
        wo[2] = np.abs(wo[2])
        f = evaluate(bsdf, wi, wo.astype(np.float32), rng)[0] * 2 * np.pi       # uniform hemisphere
        m, se = mean_se(f)
        if delta is not None:
            assert abs(m - (1.0 - delta(theta))) <= 3 * se + 2e-3, (theta, m, se)
        # else the delta part as sample() finds it: the weights of its delta samples
        m_d, se_d = mean_se(np.where(kind & int(BSDFFlags.Delta), w[0], 0.0))
        assert abs(m + m_d - 1.0) <= 3 * np.hypot(se, se_d) + 2e-3, (theta, m, m_d, se, se_d)


def test_absorbing_medium_conserves_less():
    rng = np.random.default_rng(6)
    wi = jittered(direction(0.5), N, rng)
    base = {"type": "coateddiffuse", "reflectance": 1.0, "thickness": 0.3, "maxdepth": 400}
    w_clear = sample_weights(pbr.load_dict({**base, "albedo": 1.0}), wi, rng)[1][0]
    w_dark = sample_weights(pbr.load_dict({**base, "albedo": 0.5}), wi, rng)[1][0]
    assert mean_se(w_dark)[0] < mean_se(w_clear)[0] - 0.05


# -- reciprocity -------------------------------------------------------------------------

@pytest.mark.parametrize("d", [
    {"type": "coateddiffuse", "reflectance": {"type": "rgb", "value": [0.8, 0.4, 0.1]}, "roughness": 0.2, "albedo": 0.7, "thickness": 0.2},
    {"type": "coatedconductor", "interface_roughness": 0.1, "conductor_roughness": 0.2, "albedo": 0.5,
     "thickness": 0.1, "g": -0.3},
    {"type": "coatedconductor", "material": "Au", "albedo": 0.9, "thickness": 0.4, "g": 0.5},
], ids=["coateddiffuse", "coatedconductor", "coatedconductor-smooth"])
def test_reciprocity(d):
    """f(a, b) = f(b, a) in expectation (eval returns f·|cos θo|)."""
    bsdf = pbr.load_dict(d)
    rng = np.random.default_rng(7)
    for ta, tb, phi in ((0.3, 1.1, 2.0), (1.3, 0.6, 0.7)):
        a, b = jittered(direction(ta), N, rng), jittered(direction(tb, phi), N, rng)
        f_ab = evaluate(bsdf, a, b, rng) / np.abs(b[2])
        f_ba = evaluate(bsdf, b, a, rng) / np.abs(a[2])
        for c in range(3):
            (m1, s1), (m2, s2) = mean_se(f_ab[c]), mean_se(f_ba[c])
            assert abs(m1 - m2) <= 3 * np.hypot(s1, s2), (ta, tb, c, m1, m2, s1, s2)


# -- sampling against evaluation ---------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("d", [
    {"type": "coateddiffuse", "roughness": 0.3, "albedo": 0.5, "thickness": 0.2},
    {"type": "coatedconductor", "interface_roughness": 0.3, "conductor_roughness": 0.1},
], ids=["coateddiffuse", "coatedconductor"])
def test_sample_matches_eval_per_bin(d):
    """The sampled directions' weights, binned over (cos θ, φ), integrate the same f·cos as
    eval() over each bin (the exact sampling density is the walk's marginal, which pdf()
    only approximates, so the check is on the weighted histogram): a χ² over the bins of
    the difference over its standard error."""
    from pbr.chi2 import chi2_sf
    bsdf = pbr.load_dict(d)
    rng = np.random.default_rng(8)
    nt, nphi = 8, 8
    wi = jittered(direction(0.8), 4 * N, rng)
    wo, w, pdf, _ = sample_weights(bsdf, wi, rng)
    ok = w[1] > 0
    assert (pdf[ok] > 0).all()
    it = np.clip((wo[2] * nt).astype(int), 0, nt - 1)
    ip = np.clip(((np.arctan2(wo[1], wo[0]) % (2 * np.pi)) / (2 * np.pi) * nphi).astype(int), 0, nphi - 1)
    k = np.where(wo[2] > 0, it * nphi + ip, -1)
    n_s = wi.shape[1]
    hist = np.array([np.where(k == b, w[1], 0).sum() / n_s for b in range(nt * nphi)])
    var_h = np.array([np.var(np.where(k == b, w[1], 0)) / n_s for b in range(nt * nphi)])
    # eval integrated uniformly in (cos θ, φ) over each bin
    m = 2048
    est, var_e = np.zeros(nt * nphi), np.zeros(nt * nphi)
    for b in range(nt * nphi):
        c = (b // nphi + rng.random(m)) / nt
        p = (b % nphi + rng.random(m)) / nphi * 2 * np.pi
        s = np.sqrt(1 - c * c)
        wo_b = np.stack([s * np.cos(p), s * np.sin(p), c]).astype(np.float32)
        area = 2 * np.pi / (nt * nphi)
        f = evaluate(bsdf, wi[:, :m], wo_b, rng)[1] * area
        est[b], var_e[b] = f.mean(), f.var() / m
    stat = np.sum(np.square(hist - est) / (var_h + var_e + 1e-30))
    p_value = chi2_sf(stat, nt * nphi)
    assert p_value > 1e-3, (stat, p_value)


# -- closed-form limits ------------------------------------------------------------------

def internal_fresnel_average(eta, thickness):
    """F̄ = ∫ F(μ) exp(−2t/μ) 2μ dμ over the inside hemisphere (total internal reflection
    included): the fraction of the base's uniform radiance that the coat sends back."""
    mu = (np.arange(200000) + 0.5) / 200000
    F = np.asarray(fresnel(jt.Float(-mu.astype(np.float32)), eta)[0], np.float64)
    return np.mean(F * np.exp(-2 * thickness / mu) * 2 * mu)


@pytest.mark.parametrize("thickness", [0.0, 0.3])
def test_smooth_coat_over_lambertian(thickness):
    """No medium scattering (albedo 0), smooth coat: light refracts in (1 − F(θi)), crosses
    the slab (T = exp(−t/μ'), μ' the refracted cosine), reflects off the base R/π, and leaves
    (1 − F(θo)) T_o / η² (radiance compression), after any number of returns F̄ R:
    f = (1 − F(θi)) T_i (1 − F(θo)) T_o R / (π η² (1 − R F̄))."""
    eta, R = 1.5, 0.7
    bsdf = pbr.load_dict({"type": "coateddiffuse", "reflectance": R, "eta": eta, "thickness": thickness,
                          "maxdepth": 400})
    assert bsdf.flags & int(BSDFFlags.DeltaReflection)
    Fbar = internal_fresnel_average(eta, thickness)
    rng = np.random.default_rng(9)

    def through(theta):
        """(1 − F) and the slab's transmittance along the refracted direction."""
        mu_t = np.sqrt(1 - np.sin(theta) ** 2 / eta ** 2)
        return 1 - float(fresnel(jt.Float(np.cos(theta)), eta)[0][0]), np.exp(-thickness / mu_t)

    for ti, to in ((0.2, 0.9), (1.2, 0.4), (0.7, 1.45)):
        a, b = jittered(direction(ti), N, rng), jittered(direction(to, 1.0), N, rng)
        f = evaluate(bsdf, a, b, rng)[0] / np.abs(b[2])
        (ti_f, ti_t), (to_f, to_t) = through(ti), through(to)
        expected = ti_f * ti_t * to_f * to_t * R / (np.pi * eta ** 2 * (1 - R * Fbar))
        m, se = mean_se(f)
        assert abs(m - expected) <= 3 * se + 1e-4 * expected, (ti, to, m, expected, se)


@pytest.mark.parametrize("thickness", [0.0, 0.25])
def test_coatedconductor_without_coat_is_roughconductor(thickness):
    """interface_eta = 1: the coat passes everything; no medium: f = f_roughconductor(ggx)
    · exp(−thickness (1/cos θi + 1/cos θo)), exactly (the walk is deterministic)."""
    alpha = 0.3
    coated = pbr.load_dict({"type": "coatedconductor", "interface_eta": 1.0, "material": "Au",
                            "conductor_roughness": alpha ** 2, "thickness": thickness})
    plain = pbr.load_dict({"type": "roughconductor", "material": "Au", "distribution": "ggx", "alpha": alpha})
    rng = np.random.default_rng(10)
    wi = unit(rng.normal(size=(3, 4096)))
    wi[2] = np.abs(wi[2]) + 0.05
    wi = unit(wi).astype(np.float32)
    wo = unit(rng.normal(size=(3, 4096)))
    wo[2] = np.abs(wo[2]) + 0.05
    wo = unit(wo).astype(np.float32)
    att = np.exp(-thickness * (1 / wi[2] + 1 / wo[2]))
    f_c, f_p = evaluate(coated, wi, wo, rng), evaluate(plain, wi, wo, rng)
    np.testing.assert_allclose(f_c, f_p * att, rtol=2e-5, atol=1e-7)
    # sampling: the walk draws the conductor's normal from its own stream, so compare the
    # weight with the plain conductor's f·cos/pdf at the sampled direction, attenuated
    u = rng.random((3, 4096)).astype(np.float32)
    si = local_si(wi, rng)
    bs, w = coated.sample(BSDFContext(), si, jt.Float(u[0]), jt.Array2f(u[1:]))
    f_s, p_s = plain.eval_pdf(BSDFContext(), si, bs.wo)
    wo_s, w, f_s, p_s = np.asarray(bs.wo), np.asarray(w), np.asarray(f_s), np.asarray(p_s)
    ok = (w[0] > 0) & (np.abs(wo_s[2]) > 0.05) & (p_s > 0)
    assert ok.mean() > 0.9
    att_s = np.exp(-thickness * (1 / wi[2] + 1 / np.abs(wo_s[2])))
    np.testing.assert_allclose(w[:, ok], f_s[:, ok] / p_s[ok] * att_s[ok], rtol=1e-3, atol=1e-6)


def test_two_sided_and_opaque():
    bsdf = pbr.load_dict({"type": "coateddiffuse", "roughness": 0.2})
    rng = np.random.default_rng(11)
    a, b = jittered(direction(0.4), 4096, rng), jittered(direction(0.9, 2.0), 4096, rng)
    f_up = evaluate(bsdf, a, b, rng)
    f_down = evaluate(bsdf, -a, -b, rng)
    np.testing.assert_array_equal(f_up, f_down)             # mirrored directions, same seeds
    assert (evaluate(bsdf, a, -b, rng) == 0).all()           # no transmission through the base


@pytest.mark.parametrize("d, match", [
    ({"type": "coateddiffuse", "g": 1.0}, "'g'"),
    ({"type": "coateddiffuse", "roughness": -0.1}, "roughness"),
    ({"type": "coateddiffuse", "maxdepth": 0}, "maxdepth"),
    ({"type": "coatedconductor", "reflectance": 0.5, "conductor_eta": 1.0}, "reflectance"),
    ({"type": "coatedconductor", "material": "Xx"}, "Xx"),
])
def test_bad_parameters(d, match):
    from pbr.errors import SceneError
    with pytest.raises(SceneError, match=match):
        pbr.load_dict(d)


def test_path_integrator_furnace():
    """A non-absorbing coated sphere (white base, smooth coat, scattering slab) under a
    constant environment of radiance 1 disappears: every pixel converges to 1. The path
    integrator weighs emitter samples (eval and pdf estimates) against the walk's samples
    (pdf()'s estimate in bs.pdf) by MIS: a bias there would show."""
    from test_analytic import camera
    scene = pbr.load_dict({
        "type": "scene", "integrator": {"type": "path", "max_depth": -1},
        "sensor": camera(fov=20, origin=(0, 0, -4), target=(0, 0, 0), res=16),
        "env": {"type": "constant", "radiance": {"type": "rgb", "value": [1.0, 1.0, 1.0]}},
        "ball": {"type": "sphere", "radius": 0.6,
                 "bsdf": {"type": "coateddiffuse", "reflectance": 1.0, "albedo": 1.0, "thickness": 0.3,
                          "g": 0.3, "maxdepth": 400}},
    })
    img = np.asarray(pbr.render(scene, spp=256, seed=3), np.float64).reshape(-1, 3)
    m, se = img.mean(0), img.std(0) / np.sqrt(img.shape[0])
    assert np.all(np.abs(m - 1.0) <= 3 * se + 1e-4), (m, se)
