"""phong (Lambert + normalised Blinn–Phong; no Mitsuba counterpart): χ² of its mixture
sampling, the normalisation by quadrature, energy conservation down to grazing incidence,
a white-furnace albedo, reciprocity and parameter errors.
"""
import numpy as np
import pytest
from test_bsdf_principled import (assert_energy_conserving, assert_reciprocal, chi2_test, direction,
                                  sample_albedo, tiled_si)

import pbr
from pbr import jit as jt
from pbr.bsdfs.base import BSDFContext
from pbr.errors import SceneError


def phong(kd, ks, exponent):
    return pbr.load_dict({"type": "phong", "diffuse_reflectance": kd, "specular_reflectance": ks,
                          "exponent": exponent})


def hemisphere_albedo(bsdf, wi, res=400):
    """∫ f |cos θo| dωo by the midpoint rule in (θo, φ), dω = sin θ dθ dφ: deterministic, with
    error < 1e-4 for the lobes tested (the n = 1000 lobe, ~0.09 rad wide, spans ~20 cells)."""
    theta = (np.arange(res) + 0.5) / res * (np.pi / 2)
    phi = (np.arange(4 * res) + 0.5) / (4 * res) * 2 * np.pi
    T, P = np.meshgrid(theta, phi, indexing="ij")
    wo = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)]).reshape(3, -1).astype(np.float32)
    value = np.array(bsdf.eval(BSDFContext(), tiled_si(wi, wo.shape[1]), jt.Array3f(*wo)), np.float64)
    return (value * np.sin(T).reshape(1, -1)).sum(axis=1) * (np.pi / 2 / res) * (2 * np.pi / (4 * res))


@pytest.mark.parametrize("n", [0.0, 1.0, 10.0, 100.0, 1000.0])
def test_specular_lobe_albedo_is_one_at_normal_incidence(n):
    """The closed-form c(n) normalises ∫ c (n·h)ⁿ cos θo dωo to 1 at wi = z (quadrature, 1e-3)."""
    a = hemisphere_albedo(phong(0.0, 1.0, n), direction(0.0))
    assert np.allclose(a, 1.0, atol=1e-3), a


def test_the_usual_factor_would_overshoot():
    """With (n + 8)/(8π) instead of c(n) the albedo at n = 10 would be ≈ 1.075: the reason
    for the exact normalisation (docstring of pbr/bsdfs/phong.py)."""
    from pbr.bsdfs.phong import lobe_normalization
    n = 10.0
    exact = float(lobe_normalization(jt.Float(n))[0])
    a = hemisphere_albedo(phong(0.0, 1.0, n), direction(0.0))[0]
    assert 1.07 < a * ((n + 8) / (8 * np.pi)) / exact < 1.08


@pytest.mark.slow
@pytest.mark.parametrize("theta", [0.0, 60.0, 85.0, 89.9])
@pytest.mark.parametrize("n", [0.0, 2.0, 20.0, 200.0])
def test_energy_conservation(n, theta):
    """kd + ks = 1: albedo ≤ 1 at every incidence, by quadrature (≤ 1 + 1e-3) and by
    sampling (≤ 1 + 4σ); normal incidence is the maximum."""
    bsdf = phong(0.4, 0.6, n)
    a = hemisphere_albedo(bsdf, direction(theta))
    assert np.all(a <= 1.0 + 1e-3), a
    assert np.all(a <= hemisphere_albedo(bsdf, direction(0.0)) + 1e-3)
    assert_energy_conserving(bsdf, direction(theta), n=200_000)


@pytest.mark.parametrize("n", [1.0, 30.0, 500.0])
def test_white_furnace(n):
    """A white Phong surface (kd + ks = 1 per channel, coloured split) returns all light
    at normal incidence: sampled albedo = 1 within 4σ (the estimator's own variance)."""
    bsdf = pbr.load_dict({"type": "phong", "exponent": n,
                          "diffuse_reflectance": {"type": "rgb", "value": [0.2, 0.5, 0.9]},
                          "specular_reflectance": {"type": "rgb", "value": [0.8, 0.5, 0.1]}})
    a, se = sample_albedo(bsdf, direction(0.0), n=400_000)
    assert np.all(np.abs(a - 1.0) <= 4 * se + 1e-4), (a, se)


@pytest.mark.slow
@pytest.mark.parametrize("theta", [0.0, 45.0, 80.0, 89.0])
@pytest.mark.parametrize("kd, ks, n", [(0.5, 0.2, 30.0), (0.1, 0.9, 5.0), (0.3, 0.7, 300.0), (0.0, 1.0, 0.5),
                                       (0.8, 0.0, 10.0)])
def test_chi2(kd, ks, n, theta):
    chi2_test(phong(kd, ks, n), direction(theta))


@pytest.mark.parametrize("n", [0.0, 7.0, 80.0])
def test_reciprocity(n):
    assert_reciprocal(phong(0.3, 0.6, n))


def test_textured_parameters():
    """Every parameter takes a texture: values follow it lane by lane. On the two squares
    of a checkerboard (uv (¼, ¼) and (¾, ¼)) the colours are 0.1 and 0.4 and the scalar
    exponent 50 and 5 (checkerboard.py: eval_1 swaps the colours, as Mitsuba)."""
    checker = {"type": "checkerboard", "color0": 0.1, "color1": 0.4}
    bsdf = pbr.load_dict({"type": "phong", "diffuse_reflectance": checker, "specular_reflectance": checker,
                          "exponent": {"type": "checkerboard", "color0": 5.0, "color1": 50.0}})
    wi, wo = direction(20.0), jt.Array3f(*direction(25.0, 200.0).tolist())
    si = tiled_si(wi, 2)
    si.uv = jt.Array2f([0.25, 0.75], [0.25, 0.25])
    got = np.array(bsdf.eval(BSDFContext(), si, wo))[0]
    for k, (k_ds, n) in enumerate([(0.1, 50.0), (0.4, 5.0)]):
        ref = np.array(phong(k_ds, k_ds, n).eval(BSDFContext(), tiled_si(wi, 1), wo))[0, 0]
        assert got[k] == pytest.approx(ref, rel=1e-6)


@pytest.mark.parametrize("d, message", [
    ({"diffuse_reflectance": 0.6, "specular_reflectance": 0.5}, "exceeds 1"),
    ({"diffuse_reflectance": {"type": "rgb", "value": [0.2, 0.9, 0.2]}, "specular_reflectance": 0.2}, "exceeds 1"),
    ({"exponent": -1.0}, "exponent"),
])
def test_bad_parameters(d, message):
    with pytest.raises(SceneError, match=message):
        pbr.load_dict({"type": "phong", **d})
