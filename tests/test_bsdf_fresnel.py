"""pbr.bsdfs.fresnel and pbr.bsdfs.ior: against Mitsuba's functions and IOR tables, and
against the physics (double-precision Fresnel formulas, Snell's law, limits)."""
import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

from pbr import jit as jt
from pbr.bsdfs import ior
from pbr.bsdfs.fresnel import (fresnel, fresnel_conductor, fresnel_diffuse_reflectance, reflect,
                               reflect_about, refract, refract_about)
from pbr.errors import SceneError

import pbr

mi.set_variant("llvm_ad_rgb")

# Same float32 formulas with the same fused multiply-adds: agreement to a few ulps. Near
# the critical angle cos θt = √(1 − sin²θi η²) amplifies one ulp of its argument, hence
# the absolute tolerance on cos θt.
F_ATOL = 2e-6
COS_T_ATOL = 5e-4
ETAS = (1.5046, 1.33, 1 / 1.5046, 2.419, 1.0, 1.000277)


def cosines(n=20_001):
    """cos θi on a grid of [-1, 1] (±1, ±0 and grazing values included) plus random ones."""
    grid = np.linspace(-1.0, 1.0, n)
    rnd = np.random.default_rng(0).uniform(-1, 1, 5000)
    return np.concatenate([grid, rnd, [0.05, -0.05, 1e-4, -1e-4, 0.0]]).astype(np.float32)


def fresnel_f64(cos_i, eta):
    """The textbook formulas in double precision (independent of both float32 codes), for
    the float32 value of η that the renderers see."""
    cos_i = np.asarray(cos_i, np.float64)
    eta = float(np.float32(eta))
    eta_ti = np.where(cos_i >= 0, 1.0 / eta, eta)
    eta_it = 1.0 / eta_ti
    ci = np.abs(cos_i)
    sin_t2 = (1.0 - ci ** 2) * eta_ti ** 2
    ct = np.sqrt(np.maximum(1.0 - sin_t2, 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):     # 0/0 at cos θi = 0
        rs = (ci - eta_it * ct) / (ci + eta_it * ct)
        rp = (ct - eta_it * ci) / (ct + eta_it * ci)
    F = np.where(sin_t2 >= 1.0, 1.0, 0.5 * (rs ** 2 + rp ** 2))
    return F, ct


@pytest.mark.parametrize("eta", ETAS)
def test_fresnel_matches_mitsuba(eta):
    c = cosines()
    ours = [np.asarray(a) for a in fresnel(jt.Float(c), eta)]
    theirs = [np.asarray(a) for a in mi.fresnel(mi.Float(c), mi.Float(eta))]
    for name, a, b, atol in zip(("F", "cos_theta_t", "eta_it", "eta_ti"), ours, theirs,
                                (F_ATOL, COS_T_ATOL, 1e-7, 1e-7)):
        b = np.broadcast_to(b, a.shape)
        np.testing.assert_allclose(a, b, rtol=1e-6, atol=atol, err_msg=f"{name}, eta={eta}")


@pytest.mark.parametrize("eta", [e for e in ETAS if e != 1.0])
def test_fresnel_physics(eta):
    c = cosines()
    F, cos_t, eta_it, eta_ti = (np.asarray(a, np.float64) for a in fresnel(jt.Float(c), eta))
    F_ref, ct_ref = fresnel_f64(c, eta)
    # Compared where F is well conditioned: away from grazing incidence (at exactly 0 the
    # code returns the limit 1) and from the critical angle, where cos θt = √(1 − sin²θt)
    # turns the float32 rounding of sin²θt (~1e-7) into errors ~1e-7/cos²θt.
    well_posed = (np.abs(c) > 1e-3) & ((ct_ref ** 2 > 1e-3) | (ct_ref == 0))
    well_posed &= np.abs(1.0 - (1.0 - c.astype(np.float64) ** 2) * np.where(c >= 0, 1 / eta, eta) ** 2) > 1e-3
    np.testing.assert_allclose(F[well_posed], F_ref[well_posed], atol=2e-5)
    assert np.all((F >= 0) & (F <= 1))
    # normal incidence: ((η − 1)/(η + 1))², from either side
    # (absolute 1e-7: η − 1 cancels in float32 for air)
    e32 = float(np.float32(eta))
    r0 = ((e32 - 1) / (e32 + 1)) ** 2
    assert np.asarray(fresnel(jt.Float([1.0, -1.0]), eta)[0]) == pytest.approx([r0, r0], rel=1e-5, abs=1e-7)
    # Snell: η_i sin θi = η_t sin θt wherever light is transmitted; cos θt opposite to cos θi
    t = (F < 1) & well_posed
    sin_i = np.sqrt(1 - c[t].astype(np.float64) ** 2)
    sin_t = np.sqrt(np.maximum(1 - cos_t[t] ** 2, 0))
    np.testing.assert_allclose(sin_i * eta_ti[t], sin_t, atol=2e-3)
    assert np.all(np.sign(cos_t[t]) == -np.sign(c[t]))
    assert np.all(eta_it * eta_ti == pytest.approx(1.0, rel=1e-6))


def test_fresnel_special_cases():
    F, _, _, _ = fresnel(jt.Float([0.3, -0.7, 0.0]), 1.0)
    assert np.all(np.asarray(F) == 0), "index-matched interfaces reflect nothing"
    F, _, _, _ = fresnel(jt.Float([0.0, -0.0]), 1.5)
    assert np.all(np.asarray(F) == 1), "grazing incidence reflects everything"
    # total internal reflection from inside, beyond the critical angle sin θc = 1/η
    F, cos_t, _, _ = fresnel(jt.Float([-0.5]), 1.5)      # sin θi = 0.866 > 1/1.5
    assert np.asarray(F)[0] == 1.0 and np.asarray(cos_t)[0] == 0.0


def conductor_inputs():
    rng = np.random.default_rng(1)
    n = 4000
    cos_i = np.concatenate([rng.random(n), [0.0, 0.05, 1.0]]).astype(np.float32)
    eta = rng.uniform(0.0, 3.0, cos_i.size).astype(np.float32)
    k = rng.uniform(0.0, 5.0, cos_i.size).astype(np.float32)
    return cos_i, eta, k


def test_fresnel_conductor_matches_mitsuba():
    cos_i, eta, k = conductor_inputs()
    ours = np.asarray(fresnel_conductor(jt.Float(cos_i), jt.Float(eta), jt.Float(k)))
    theirs = np.asarray(mi.fresnel_conductor(mi.Float(cos_i), mi.Complex2f(mi.Float(eta), mi.Float(k))))
    np.testing.assert_allclose(ours, theirs, rtol=1e-5, atol=1e-6)


def test_fresnel_conductor_physics():
    cos_i, eta, k = conductor_inputs()
    # Normal incidence: ((η − 1)² + k²) / ((η + 1)² + k²)
    r0 = np.asarray(fresnel_conductor(jt.Float(1.0), jt.Float(eta), jt.Float(k)))
    np.testing.assert_allclose(r0, ((eta - 1.0) ** 2 + k ** 2) / ((eta + 1.0) ** 2 + k ** 2), rtol=1e-4, atol=1e-6)
    # k = 0, η > 1: a dielectric seen from outside
    cos_d = cos_i[cos_i > 1e-3]
    ours = np.asarray(fresnel_conductor(jt.Float(cos_d), jt.Float(1.7), jt.Float(0.0)))
    np.testing.assert_allclose(ours, fresnel_f64(cos_d, 1.7)[0], atol=1e-5)
    # η = 0, k = 1 (the conductor plugin's default) is a perfect mirror
    mirror = np.asarray(fresnel_conductor(jt.Float(cos_i), jt.Float(0.0), jt.Float(1.0)))
    np.testing.assert_allclose(mirror, 1.0, atol=1e-6)
    # Spectrum-valued IORs act per channel
    rgb = fresnel_conductor(jt.Spectrum(jt.Float(cos_i)), jt.Spectrum(0.2, 0.9, 1.1), jt.Spectrum(3.9, 2.4, 2.1))
    green = np.asarray(fresnel_conductor(jt.Float(cos_i), jt.Float(0.9), jt.Float(2.4)))
    np.testing.assert_array_equal(np.asarray(rgb)[1], green)


@pytest.mark.parametrize("eta", [1.0 / 1.5, 1.33, 1.49, 2.0, 5.0])
def test_fresnel_diffuse_reflectance(eta):
    theirs = float(np.asarray(mi.fresnel_diffuse_reflectance(mi.Float(eta)))[0])
    # Mitsuba evaluates the quintic in float32; its terms (~7) cancel to ~0.1: rel 2e-5
    assert fresnel_diffuse_reflectance(eta) == pytest.approx(theirs, rel=2e-5)
    # The fits approximate F_dr = 2 ∫ F(μ) μ dμ: within 1 % on this range (Mitsuba's notes
    # give ≤ 0.6 % below η = 2, 0.2 % for d'Eon & Irving's fit)
    mu, w = np.polynomial.legendre.leggauss(400)
    mu = 0.5 * (mu + 1)
    exact = np.sum(w * 0.5 * 2 * fresnel_f64(mu, eta)[0] * mu)
    assert fresnel_diffuse_reflectance(eta) == pytest.approx(exact, rel=1e-2)


def unit_vectors(n, seed):
    v = np.random.default_rng(seed).normal(size=(3, n))
    return (v / np.linalg.norm(v, axis=0)).astype(np.float32)


def test_reflect_refract_match_mitsuba():
    wi, m = unit_vectors(5000, 2), unit_vectors(5000, 3)
    np.testing.assert_allclose(np.asarray(reflect(jt.Array3f(wi))), np.asarray(mi.reflect(mi.Vector3f(wi))), atol=0)
    np.testing.assert_allclose(np.asarray(reflect_about(jt.Array3f(wi), jt.Array3f(m))),
                               np.asarray(mi.reflect(mi.Vector3f(wi), mi.Normal3f(m))), atol=1e-6)
    for eta in (1.5, 1 / 1.5):
        _, ct, _, eti = fresnel(jt.Float(wi[2]), eta)
        ours = np.asarray(refract(jt.Array3f(wi), ct, eti))
        theirs = np.asarray(mi.refract(mi.Vector3f(wi), mi.Float(ct), mi.Float(eti)))
        np.testing.assert_allclose(ours, theirs, atol=1e-6)
        cos_m = np.sum(wi * m, axis=0)
        _, ct, _, eti = fresnel(jt.Float(cos_m), eta)
        ours = np.asarray(refract_about(jt.Array3f(wi), jt.Array3f(m), ct, eti))
        theirs = np.asarray(mi.refract(mi.Vector3f(wi), mi.Normal3f(m), mi.Float(ct), mi.Float(eti)))
        np.testing.assert_allclose(ours, theirs, atol=1e-5)


def test_refraction_obeys_snell_and_is_unit():
    wi, m = unit_vectors(5000, 4), unit_vectors(5000, 5)
    m = m * np.sign(m[2])
    cos_m = np.sum(wi * m, axis=0)
    F, ct, _, eti = fresnel(jt.Float(cos_m), 1.5)
    wt = np.asarray(refract_about(jt.Array3f(wi), jt.Array3f(m), ct, eti), np.float64)
    t = np.asarray(F) < 1
    np.testing.assert_allclose(np.linalg.norm(wt[:, t], axis=0), 1.0, atol=1e-5)
    # the tangential part flips and scales by η_ti; wt lies on the far side of the facet
    cos_t = np.sum(wt * m, axis=0)
    sin_i = np.sqrt(np.maximum(1 - cos_m ** 2, 0))
    np.testing.assert_allclose(np.sqrt(np.maximum(1 - cos_t[t] ** 2, 0)), (np.asarray(eti) * sin_i)[t], atol=1e-4)
    assert np.all(cos_t[t] * cos_m[t] <= 0)
    # and wi, m, wt are coplanar
    np.testing.assert_allclose(np.sum(np.cross(wi.T, m.T) * wt.T, axis=1)[t], 0.0, atol=1e-5)


# -- IOR presets and conductor materials --------------------------------------------------

@pytest.mark.parametrize("name", list(ior.IOR_PRESETS))
def test_ior_presets_match_mitsuba(name):
    d = {"type": "dielectric", "int_ior": name, "ext_ior": "vacuum"}
    theirs = mi.traverse(mi.load_dict(d))["eta"]
    ours = pbr.load_dict(d).eta
    assert ours == theirs


@pytest.mark.parametrize("int_ior, ext_ior", [(1.7, 1.2), ("DIAMOND", "water"), ("bk7", 1.0), (1.0, "pet")])
def test_relative_ior_matches_mitsuba(int_ior, ext_ior):
    d = {"type": "dielectric", "int_ior": int_ior, "ext_ior": ext_ior}
    assert pbr.load_dict(d).eta == pytest.approx(mi.traverse(mi.load_dict(d))["eta"], rel=1e-7)


def test_ior_errors_name_the_value():
    with pytest.raises(SceneError, match="no IOR preset named 'glas'.*valid choices"):
        pbr.load_dict({"type": "dielectric", "int_ior": "glas"})
    with pytest.raises(SceneError, match="did you mean 'diamond'"):
        pbr.load_dict({"type": "dielectric", "int_ior": "diamnd"})
    with pytest.raises(SceneError, match="'int_ior' must be > 0.0, got -1.5"):
        pbr.load_dict({"type": "dielectric", "int_ior": -1.5})


def test_all_conductor_materials_match_mitsuba():
    """Every measured material of data/ior, converted to RGB, as Mitsuba's conductor stores it."""
    names = ior.conductor_materials()
    assert {"Cu", "Au", "Ag", "Al", "Cr", "Cu_palik"} <= set(names)
    for name in names:
        params = mi.traverse(mi.load_dict({"type": "conductor", "material": name}))
        eta, k = ior.conductor_ior(name)
        np.testing.assert_allclose(eta, np.asarray(params["eta.value"]).ravel(), rtol=1e-5, atol=1e-6, err_msg=name)
        np.testing.assert_allclose(k, np.asarray(params["k.value"]).ravel(), rtol=1e-5, atol=1e-6, err_msg=name)


def test_conductor_material_errors():
    with pytest.raises(SceneError, match="no conductor material 'Cuu'.*did you mean 'Cu'"):
        pbr.load_dict({"type": "conductor", "material": "Cuu"})
    with pytest.raises(SceneError, match="either 'eta'/'k' or 'material'"):
        pbr.load_dict({"type": "roughconductor", "material": "Au", "eta": 0.2})
    with pytest.raises(SceneError, match="'k' = \\[-1.0, -1.0, -1.0\\] must be >= 0"):
        pbr.load_dict({"type": "conductor", "k": -1.0})
