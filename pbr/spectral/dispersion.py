"""Wavelength-dependent indices of refraction (dispersion), which Mitsuba 3 lacks: the
interior IOR of ``dielectric``, ``roughdielectric`` and ``thindielectric`` as a formula in
the wavelength λ (in µm in the formulas, in nm in the code's arguments).

=================  ===========================================================================
formula            n(λ)
=================  ===========================================================================
Cauchy             A + B/λ² + C/λ⁴                            (B in µm², C in µm⁴)
Sellmeier          √(1 + Σᵢ Bᵢ λ² / (λ² − Cᵢ)),  i = 1…3       (Cᵢ in µm²)
=================  ===========================================================================

Named glasses, by their published Sellmeier coefficients:

======================  ==========================================================  =========
name                    source                                                      n_d
======================  ==========================================================  =========
``glass-bk7``           Schott N-BK7, Schott optical glass catalogue (data sheet;    1.5168
                        refractiveindex.info "SCHOTT N-BK7")
``glass-sf11``          Schott SF11, Schott optical glass catalogue                 1.78472
                        (refractiveindex.info "SCHOTT SF11")
``glass-fused-silica``  fused silica, I. H. Malitson, "Interspecimen comparison of  1.4585
                        the refractive index of fused silica", JOSA 55, 1205 (1965)
======================  ==========================================================  =========

(named after pbrt-v4's ``glass-BK7`` etc.; Mitsuba's non-dispersive preset ``bk7`` = 1.5046
stays what it is). RGB and mono paths carry no wavelength: there a dispersive IOR is its
n_d, its value at the helium d line λ_d = 587.5618 nm, where glass catalogues quote it.

In spectral mode a BSDF with a dispersive IOR refracts every wavelength of a path along the
primary wavelength's direction (``wavelengths[0]``) and sets BSDFFlags.Dispersive; the
integrator then terminates the secondary wavelengths (pbr.spectral.wavelengths
.terminate_secondary, pbrt-v4's ``SampledWavelengths::TerminateSecondary``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import drjit as dr
import numpy as np

#: The helium d line (nm), where catalogues quote n_d: a dispersive IOR's value in RGB and mono.
D_LINE_NM = 587.5618

#: Sellmeier coefficients (B1, B2, B3, C1, C2, C3), C in µm² (module docstring).
GLASSES: dict[str, tuple[float, ...]] = {
    "glass-bk7": (1.03961212, 0.231792344, 1.01046945, 0.00600069867, 0.0200179144, 103.560653),
    "glass-sf11": (1.73759695, 0.313747346, 1.89878101, 0.013188707, 0.0623068142, 155.23629),
    "glass-fused-silica": (0.6961663, 0.4079426, 0.8974794, 0.0684043 ** 2, 0.1162414 ** 2,
                           9.896161 ** 2),
}

CAUCHY = ("cauchy_a", "cauchy_b", "cauchy_c")
SELLMEIER = ("sellmeier_b1", "sellmeier_b2", "sellmeier_b3",
             "sellmeier_c1", "sellmeier_c2", "sellmeier_c3")
#: where the formula must give a real, finite n > 0 (nm): the wavelengths a path samples
CHECK_RANGE_NM = (360.0, 830.0)


@dataclass
class DispersiveIOR:
    """n(λ) by one of the formulas: ``formula`` 'cauchy' (coefficients A, B, C) or
    'sellmeier' (B1, B2, B3, C1, C2, C3); ``exterior`` the (constant) exterior IOR, and
    ``rcp_exterior`` its float32 reciprocal, which η(λ) multiplies by (a product, so that a
    kind's gathered value gives the literal's result: pbr.bsdfs.ior.InteriorIOR)."""
    formula: str
    coefficients: tuple
    exterior: float = 1.0
    rcp_exterior: float = field(init=False)

    def __post_init__(self):
        self.coefficients = tuple(float(c) for c in self.coefficients)
        self.rcp_exterior = float(np.float32(1.0) / np.float32(self.exterior))

    def n(self, nm):
        """n at wavelengths in nm: float64 for numbers and numpy arrays, float32 for jt.Float."""
        jit = not isinstance(nm, (int, float, np.ndarray, np.generic))
        lam2 = (nm * 1e-3) * (nm * 1e-3)
        c = self.coefficients
        if self.formula == "cauchy":
            inv = 1.0 / lam2
            return c[0] + inv * (c[1] + inv * c[2])
        n2 = 1.0 + sum(c[i] * lam2 / (lam2 - c[3 + i]) for i in range(3))
        return dr.sqrt(n2) if jit else np.sqrt(n2)

    def eta(self, nm):
        """Relative IOR n(λ)/exterior (a jt.Float for a jt.Float λ)."""
        return self.n(nm) * self.rcp_exterior

    @property
    def n_d(self) -> float:
        return float(self.n(D_LINE_NM))


def read_dispersive_ior(props, name: str = "int_ior"):
    """The interior's DispersiveIOR (exterior 1) from a named glass in ``name`` or the
    ``cauchy_*``/``sellmeier_*`` coefficients; None where the IOR is a number or preset.
    Two ways of giving it at once, or a formula without a real n on 360–830 nm: SceneError."""
    glass = None
    if props.has(name) and props.kind(name) == "string":
        key = props.get_string(name).lower()
        if key.startswith("glass-"):
            if key not in GLASSES:
                props.error(f"'{name}': no dispersive glass named '{key}'; valid choices: "
                            f"{', '.join(GLASSES)}")
            glass = key
    given = [k for k in CAUCHY + SELLMEIER if props.has(k)]
    families = {k.split("_")[0] for k in given}
    sources = ([f"'{name}' = '{glass}'"] if glass else []) + sorted(f"'{f}_*'" for f in families)
    if len(sources) > 1 or (given and props.has(name) and glass is None):
        what = sources + ([f"'{name}'"] if props.has(name) and glass is None else [])
        props.error(f"give the interior IOR one way only: got {', '.join(what)}")
    if glass:
        ior = DispersiveIOR("sellmeier", GLASSES[glass])
    elif "cauchy" in families:
        if "cauchy_a" not in given:
            props.error("a Cauchy IOR needs 'cauchy_a' (n = A + B/λ² + C/λ⁴, λ in µm)")
        ior = DispersiveIOR("cauchy", tuple(props.get_float(k, 0.0) for k in CAUCHY))
    elif "sellmeier" in families:
        ior = DispersiveIOR("sellmeier", tuple(props.get_float(k, 0.0) for k in SELLMEIER))
    else:
        return None
    grid = np.linspace(*CHECK_RANGE_NM, 471)
    with np.errstate(all="ignore"):
        n = ior.n(grid)
    if not np.all(np.isfinite(n) & (n > 0)):
        bad = float(grid[np.argmin(np.where(np.isfinite(n) & (n > 0), 1, 0))])
        props.error(f"the {ior.formula} IOR {list(ior.coefficients)} has no real positive n at "
                    f"{bad:g} nm (it must have one on {CHECK_RANGE_NM[0]:g}–{CHECK_RANGE_NM[1]:g} nm)")
    return ior
