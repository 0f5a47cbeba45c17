"""The plastic family's smooth or rough dielectric coat over a diffuse base: the checks and
the probability of sampling the coat (plastic, roughplastic, pplastic)."""
from __future__ import annotations

import drjit as dr


def check_reflectance(props, name: str, texture) -> None:
    if texture is not None and texture.is_constant and (texture.value < 0).any():
        props.error(f"'{name}' = {texture.value.tolist()} must be >= 0")


def specular_sampling_weight(diffuse, specular) -> float:
    """w_s = mean(specular) / (mean(diffuse) + mean(specular)), specular 1 when not given."""
    s_mean = 1.0 if specular is None else specular.mean()
    total = diffuse.mean() + s_mean
    return float(s_mean / total) if total > 0 else 0.5     # (a black BSDF: either lobe)


def specular_probability(f_spec, weight: float):
    """P(specular) = f_s w_s / (f_s w_s + (1 − f_s)(1 − w_s)), f_s the light the coating
    reflects; f_s itself where both terms vanish (e.g. w_s = 0 under total internal
    reflection, f_s = 1: the BSDF is black there, but the probability must be finite)."""
    p_s = f_spec * weight
    p_d = (1.0 - f_spec) * (1.0 - weight)
    total = p_s + p_d
    return dr.select(total > 0, p_s / dr.select(total > 0, total, 1.0), f_spec)
