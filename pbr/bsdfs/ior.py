"""Indices of refraction: Mitsuba's named dielectric presets (include/mitsuba/render/ior.h)
and its measured conductor spectra (data/ior/<material>.{eta,k}.spd), as RGB.

A conductor's spectra become RGB as in Mitsuba's RGB variants (``complex_ior_from_file``):
integrated against the CIE matching functions without an illuminant, unbounded (only
negative components clamped) -- pbr.core.spectrum.spectrum_list_to_srgb(bounded=False,
d65=False).
"""
from __future__ import annotations

import difflib
import functools
import importlib.util
import os

import numpy as np

from ..errors import SceneError
from ..core import spectrum as spectra
from ..kinds import Batchable
from ..spectral import dispersion
from ..textures import modal
from ..textures.constant import ConstantTexture

#: Hecht, "Optics" (4th ed.), at ~589 nm and 0–20 °C; the values Mitsuba stores as float32.
IOR_PRESETS: dict[str, float] = {
    "vacuum": 1.0,
    "helium": 1.000036,
    "hydrogen": 1.000132,
    "air": 1.000277,
    "carbon dioxide": 1.00045,
    "water": 1.3330,
    "acetone": 1.36,
    "ethanol": 1.361,
    "carbon tetrachloride": 1.461,
    "glycerol": 1.4729,
    "benzene": 1.501,
    "silicone oil": 1.52045,
    "bromine": 1.661,
    "water ice": 1.31,
    "fused quartz": 1.458,
    "pyrex": 1.470,
    "acrylic glass": 1.49,
    "polypropylene": 1.49,
    "bk7": 1.5046,
    "sodium chloride": 1.544,
    "amber": 1.55,
    "pet": 1.5750,
    "diamond": 2.419,
}


def named_ior(name: str) -> float:
    """The preset IOR of a material name (any case); ValueError listing the choices."""
    key = name.lower()
    if key not in IOR_PRESETS:
        close = difflib.get_close_matches(key, list(IOR_PRESETS), n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        raise ValueError(f"no IOR preset named '{name}'{hint}; valid choices: {', '.join(IOR_PRESETS)}")
    return float(np.float32(IOR_PRESETS[key]))


def lookup_ior(props, name: str, default: str | float) -> float:
    """An IOR parameter given as a number or a preset name (Mitsuba's ``lookup_ior``);
    ``default`` likewise. It must be positive."""
    if not props.has(name):
        return named_ior(default) if isinstance(default, str) else float(default)
    try:
        preset = props.get_string(name)
    except SceneError:                     # not a string: it must be a number
        return props.get_float(name, min=0.0, min_exclusive=True)
    try:
        return named_ior(preset)
    except ValueError as e:
        props.error(f"'{name}': {e}")


def relative_ior(props, default_int: str = "bk7", default_ext: str = "air", *,
                 interior: float | None = None) -> float:
    """η = int_ior / ext_ior from the ``int_ior``/``ext_ior`` parameters (in float32, as
    Mitsuba stores and divides them); ``interior``: the interior IOR, given otherwise."""
    iors = {}
    for name, default in (("int_ior", default_int), ("ext_ior", default_ext)):
        value = interior if name == "int_ior" and interior is not None else lookup_ior(props, name, default)
        with np.errstate(over="ignore", under="ignore"):
            iors[name] = np.float32(value)
        if not (0 < iors[name] < np.inf):      # (beyond what Mitsuba checks: it divides by 0)
            props.error(f"'{name}' = {value!r} is {float(iors[name])!r} in single precision")
    with np.errstate(over="ignore", under="ignore", divide="ignore"):
        eta = iors["int_ior"] / iors["ext_ior"]
        usable = 0 < eta * eta < np.inf and 0 < 1 / (eta * eta) < np.inf
    if not usable:     # η² and 1/η² scale the transmitted radiance
        props.error(f"int_ior / ext_ior = {float(eta):g}: η² over- or underflows single precision")
    return float(eta)


def dielectric_ior(props, default_int: str = "bk7", default_ext: str = "air"):
    """(η, dispersion) of a dielectric interface: η as relative_ior; a dispersive interior
    (pbr.spectral.dispersion: a named glass, Cauchy or Sellmeier coefficients) gives η at
    n_d, and in spectral mode also its DispersiveIOR relative to ``ext_ior`` (else None)."""
    ior = dispersion.read_dispersive_ior(props, "int_ior")
    if ior is None:
        return relative_ior(props, default_int, default_ext), None
    eta = relative_ior(props, default_int, default_ext, interior=ior.n_d)
    if not props.mode.is_spectral:
        return eta, None
    exterior = float(np.float32(lookup_ior(props, "ext_ior", default_ext)))
    return eta, InteriorIOR(ior.formula, ior.coefficients, exterior)


class InteriorIOR(dispersion.DispersiveIOR, Batchable):
    """A dielectric BSDF's dispersive interior as part of its kind (pbr.kinds): the formula
    decides the code; the coefficients and 1/exterior, all the kernel reads, are gathered per
    instance, so BSDFs of one glass, or of one formula with other coefficients, are one kind."""
    kind_params = ("coefficients", "rcp_exterior")
    kind_ignore = ("exterior",)


def eta_at(bsdf, si):
    """The relative IOR a dielectric BSDF refracts lanes ``si`` with: its constant η, or
    where it disperses η(λ₀) of the path's primary wavelength (n_d without wavelengths)."""
    if bsdf.dispersion is None or si.wavelengths is None:
        return bsdf.eta
    return bsdf.dispersion.eta(si.wavelengths[0])


# -- conductors ---------------------------------------------------------------------------

def _mitsuba_ior_dir() -> str:
    spec = importlib.util.find_spec("mitsuba")
    if spec is None or not spec.origin:
        raise FileNotFoundError("conductor presets need Mitsuba's data/ior folder, but the "
                                "'mitsuba' package is not installed")
    return os.path.join(os.path.dirname(spec.origin), "data", "ior")


@functools.lru_cache(maxsize=1)
def conductor_materials() -> tuple[str, ...]:
    """Names with both an .eta.spd and a .k.spd file in Mitsuba's data/ior folder."""
    files = set(os.listdir(_mitsuba_ior_dir()))
    return tuple(sorted(f[:-8] for f in files if f.endswith(".eta.spd") and f[:-8] + ".k.spd" in files))


@functools.lru_cache(maxsize=None)
def conductor_ior(material: str) -> tuple[np.ndarray, np.ndarray]:
    """(η, k) of a measured conductor as linear-sRGB triples; ValueError for unknown names."""
    if material not in conductor_materials():
        close = difflib.get_close_matches(material, conductor_materials(), n=3)
        hint = f" (did you mean {', '.join(repr(c) for c in close)}?)" if close else ""
        raise ValueError(f"no conductor material '{material}'{hint}; valid choices: "
                         f"{', '.join(conductor_materials())}, or 'none'")
    out = []
    for part in ("eta", "k"):
        s = spectra.read_spd(os.path.join(_mitsuba_ior_dir(), f"{material}.{part}.spd"))
        rgb, _ = spectra.spectrum_list_to_srgb(s.wavelengths, s.values, bounded=False, d65=False)
        out.append(rgb)
    return out[0], out[1]


def read_conductor_ior(props, eta_name: str = "eta", k_name: str = "k", default_material: str = "none"):
    """(η texture, k texture) of a conductor: ``eta``/``k`` (default 0 and 1: a perfect
    mirror), or a measured ``material``; giving both is an error, as in Mitsuba. The
    layered BSDFs read theirs under other names, with a measured default."""
    given = props.has(eta_name)
    material = props.get_string("material", "none" if given else default_material)
    if given or material == "none":
        if material != "none":
            props.error(f"specify either '{eta_name}'/'{k_name}' or 'material' (got material '{material}'), not both")
        eta = props.get_texture(eta_name, 0.0, unbounded=True)
        k = props.get_texture(k_name, 1.0, unbounded=True)
        for name, tex in ((eta_name, eta), (k_name, k)):
            if tex.is_constant and np.any(tex.value < 0):
                props.error(f"'{name}' = {tex.value.tolist()} must be >= 0")
        return eta, k
    try:
        eta, k = conductor_ior(material)
    except ValueError as e:
        props.error(str(e))
    if not props.mode.is_rgb:          # Mitsuba's ior_from_file: the measured spectra themselves
        parts = [spectra.read_spd(os.path.join(_mitsuba_ior_dir(), f"{material}.{p}.spd")) for p in ("eta", "k")]
        return tuple(modal.sampled(props.mode, s.wavelengths, s.values, bounded=False, d65=False) for s in parts)
    return ConstantTexture(eta), ConstantTexture(k)
