"""Writes glossy.pbsdf (run from anywhere): a synthetic pBRDF in the layout of Baek et al.
2020's data set as Mitsuba's measured_polarized reads it, M (φd, θd, θh, λ, 4, 4) float32 on
φd ∈ [−π, π] (7), θd ∈ [0, π/2] (9), θh = (π/2) t², t ∈ [0, 1] (12, finer at the lobe) and
the data set's five wavelengths. Its intensity is a diffuse term rising with λ plus a GGX
lobe (α = 0.2) with Schlick's Fresnel (F0 = 0.04), Kelemen's 1/(4 cos²θd) for the
shadowing and cosines, modulated by 1 + 0.15 cos φd:

    M00 = kd(λ)/π + D(θh) F(θd) (1 + 0.15 cos φd) / (4 cos²θd),  kd(λ) = 0.15 + 0.6 (λ − 450)/200,

and its Mueller matrices M00 · diag(1, 0.3, 0.3, 0.1) (which RGB rendering does not read)."""
from pathlib import Path

import numpy as np

from pbr.io.tensorfile import write_tensor_file

HERE = Path(__file__).resolve().parent
ALPHA, F0 = 0.2, 0.04


def main(path=HERE / "glossy.pbsdf"):
    phi_d = np.linspace(-np.pi, np.pi, 7)
    theta_d = np.linspace(0, np.pi / 2, 9)
    theta_h = np.pi / 2 * np.linspace(0, 1, 12) ** 2
    wvls = np.array([450, 500, 550, 600, 650], np.uint16)
    pd, td, th, lam = np.meshgrid(phi_d, theta_d, theta_h, wvls.astype(np.float64), indexing="ij")
    cos_h = np.cos(th)
    d = ALPHA ** 2 / (np.pi * np.maximum(cos_h, 1e-6) ** 4 * (ALPHA ** 2 + np.tan(th) ** 2) ** 2)
    fresnel = F0 + (1 - F0) * (1 - np.cos(td)) ** 5
    kd = 0.15 + 0.6 * (lam - 450) / 200
    m00 = kd / np.pi + d * fresnel * (1 + 0.15 * np.cos(pd)) / (4 * np.maximum(np.cos(td) ** 2, 0.05))
    mueller = m00[..., None, None] * np.diag([1.0, 0.3, 0.3, 0.1])
    write_tensor_file(path, {
        "phi_d": phi_d.astype(np.float32)[None], "theta_d": theta_d.astype(np.float32)[None],
        "theta_h": theta_h.astype(np.float32)[None], "wvls": wvls, "M": mueller.astype(np.float32)})


if __name__ == "__main__":
    main()
