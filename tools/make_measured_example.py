"""Writes synthetic RGL measured-BSDF files (the ``measured`` plugin's format, pbr/bsdfs/measured.py)
from an analytic material: a GGX microfacet conductor with Schlick's Fresnel term, tabulated
on the paper's parameterization. Used by tests/test_bsdf_measured.py and for
reference_scenes/bsdf_measured; run by hand:
``python tools/make_measured_example.py`` (rewrites the reference scene's files).

Tables, per incident grid direction wi (θi in ``theta_i``, φi in ``phi_i``):

* ``ndf`` D(m) and ``sigma`` σ(wi) = cos θi (1 + Λ(wi)) on grids over u = (√(2θ/π), (φ+π)/2π);
* ``vndf`` D_wi(m) · dω_m/du_m = max(0, wi·m) D(m)/σ(wi) · 2π² u_x sin θm (φm relative to
  φi when the file is isotropic, ``phi_i`` = [0]);
* ``rgb`` at the sample points s of the vndf warp (m = warp(s), wo = reflect(wi, m)):
  F(wi·m) G1(wo), which is f·cos θo / (D(m)/(4σ(wi))) (``jacobian`` = 1), or f·cos θo
  itself (``jacobian`` = 0);
* ``luminance``: the Rec. 709 luminance of ``rgb`` (0 where wo is below the horizon).

Everything is a deterministic function of the arguments, so the files are reproducible.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import pbr  # noqa: E402,F401  (configures libLLVM before drjit)
from pbr import jit as jt  # noqa: E402
from pbr.distribution2d import MarginalContinuous2D  # noqa: E402
from pbr.io.tensorfile import write_tensor_file  # noqa: E402

SCENE_DIR = ROOT / "reference_scenes" / "bsdf_measured"


def _lambda(w, ax, ay):
    """Smith's Λ of GGX for unit vectors w (3, ...)."""
    t2 = (np.square(ax * w[0]) + np.square(ay * w[1])) / np.maximum(np.square(w[2]), 1e-12)
    return 0.5 * (np.sqrt(1.0 + t2) - 1.0)


def _ggx_d(m, ax, ay):
    mz2 = np.maximum(np.square(m[2]), 1e-12)
    e = (np.square(m[0] / ax) + np.square(m[1] / ay)) / mz2
    return np.where(m[2] > 0, 1.0 / (np.pi * ax * ay * mz2 * mz2 * np.square(1.0 + e)), 0.0)


def _sph(theta, phi):
    return np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)])


def _u_grid(h, w):
    """(θ, φ) at the vertices of an (h, w) grid over u: rows φ, columns θ."""
    ux, uy = np.meshgrid(np.linspace(0, 1, w), np.linspace(0, 1, h))
    return ux, np.square(ux) * (np.pi / 2), (2 * uy - 1) * np.pi


def synthesize(theta_i, phi_i, alpha=(0.25, 0.25), f0=(0.95, 0.64, 0.54), res=16, sample_res=16,
               jacobian=True, description="synthetic GGX conductor"):
    """The fields of a measured file (name -> array), for the incident grid given; without
    ``jacobian``, ``rgb`` holds f·cos θo itself."""
    theta_i, phi_i = np.asarray(theta_i, np.float32), np.asarray(phi_i, np.float32)
    ax, ay = alpha
    isotropic = len(phi_i) <= 2
    ux, th, ph = _u_grid(res, res)
    ndf = _ggx_d(_sph(th, ph), ax, ay)
    wi_grid = _sph(th, ph)
    sigma = wi_grid[2] * (1 + _lambda(wi_grid, ax, ay))
    vndf = np.zeros((len(phi_i), len(theta_i), res, res))
    for k, p in enumerate(phi_i):
        for j, t in enumerate(theta_i):
            wi = _sph(t, p)[:, None, None]
            m = _sph(th, ph + (p if isotropic else 0.0))
            dwi = np.maximum(np.sum(wi * m, axis=0), 0) * _ggx_d(m, ax, ay) / (wi[2] * (1 + _lambda(wi, ax, ay)))
            vndf[k, j] = dwi * 2 * np.pi ** 2 * ux * np.sin(th)
    vndf = vndf.astype(np.float32)
    rgb = _reflectance(vndf, theta_i, phi_i, isotropic, ax, ay, np.asarray(f0), sample_res, jacobian)
    luminance = np.einsum("kjcyx,c->kjyx", rgb, [0.2126, 0.7152, 0.0722]).astype(np.float32)
    return {"description": description, "jacobian": np.array([int(jacobian)], np.uint8),
            "theta_i": theta_i, "phi_i": phi_i, "ndf": ndf.astype(np.float32),
            "sigma": sigma.astype(np.float32), "vndf": vndf, "luminance": luminance,
            "rgb": rgb.astype(np.float32)}


def _reflectance(vndf, theta_i, phi_i, isotropic, ax, ay, f0, n, jacobian):
    """F(wi·m) G1(wo) at the (n, n) sample points of each slice's vndf warp, times
    D(m)/(4σ(wi)) without ``jacobian``."""
    warp = MarginalContinuous2D(vndf, [phi_i, theta_i])
    sx, sy = np.meshgrid(np.linspace(0, 1, n, dtype=np.float32), np.linspace(0, 1, n, dtype=np.float32))
    out = np.zeros((len(phi_i), len(theta_i), 3, n, n))
    for k, p in enumerate(phi_i):
        for j, t in enumerate(theta_i):
            params = [jt.Float(np.full(n * n, p, np.float32)), jt.Float(np.full(n * n, t, np.float32))]
            u_m, _ = warp.sample(jt.Array2f(sx.ravel(), sy.ravel()), params)
            u_m = np.array(u_m, np.float64).reshape(2, n, n)
            m = _sph(np.square(u_m[0]) * (np.pi / 2), (2 * u_m[1] - 1) * np.pi + (p if isotropic else 0.0))
            wi = _sph(t, p)[:, None, None]
            cos_d = np.sum(wi * m, axis=0)
            wo = 2 * cos_d * m - wi
            g1 = np.where(wo[2] > 0, 1 / (1 + _lambda(wo, ax, ay)), 0.0)
            fresnel = f0[:, None, None] + (1 - f0[:, None, None]) * np.clip(1 - cos_d, 0, 1) ** 5
            out[k, j] = fresnel * g1
            if not jacobian:
                out[k, j] *= _ggx_d(m, ax, ay) / (4 * wi[2] * (1 + _lambda(wi, ax, ay)))
    return out


def write_example(path, **kwargs) -> Path:
    write_tensor_file(path, synthesize(**kwargs))
    return Path(path)


def main():
    SCENE_DIR.mkdir(exist_ok=True)
    theta = np.radians(np.linspace(0, 85, 6))
    write_example(SCENE_DIR / "ggx_copper_iso.bsdf", theta_i=theta, phi_i=[0.0], alpha=(0.2, 0.2),
                  description="synthetic isotropic GGX copper, alpha 0.2")
    write_example(SCENE_DIR / "ggx_gold_aniso.bsdf", theta_i=theta,
                  phi_i=np.linspace(-np.pi, -np.pi / 2, 4), alpha=(0.1, 0.35), f0=(1.0, 0.78, 0.34),
                  res=24, sample_res=24, description="synthetic anisotropic GGX gold, alpha 0.1 x 0.35")


if __name__ == "__main__":
    main()
