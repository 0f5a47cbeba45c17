"""SGGX microflake phase function (Mitsuba's ``sggx``, specular flakes).

=========  ======  ==========  ==========================================================
Parameter  Type    Default     Meaning
=========  ======  ==========  ==========================================================
S          volume  (required)  six-channel volume (a gridvolume with 6 channels) of the
                               SGGX matrix entries S_xx, S_yy, S_zz, S_xy, S_xz, S_yz;
                               the matrix must be positive definite
=========  ======  ==========  ==========================================================

Sampling picks a flake normal m from the distribution visible from wi and reflects wi
about it: wo = 2 (wi·m) m - wi. p(wo) = D(h) / (4 sigma(wi)) with h = (wi + wo)/|wi + wo|.
Media using this phase function scale sigma_t by the projected area sigma(wi)
(``projected_area``). As in Mitsuba 3.9.1, a constvolume cannot give the six values.

Differences from Mitsuba:

- pbr samples it correctly off-axis, where Mitsuba 3.9.1's sampling is wrong: its
  sggx_sample expresses S in the frame of wi as F S Fᵀ (F the matrix with columns s, t, n)
  instead of Fᵀ S F, so its samples follow its pdf only when the frame is axis-aligned
  (wi = ±z, the case its tests use) and fail the chi^2 test otherwise (tests/test_phase.py).
  pbr uses Fᵀ S F: eval_pdf and projected_area equal Mitsuba's everywhere, sample equals it
  for wi = ±z.
"""
from __future__ import annotations

import drjit as dr

from ..registry import register
from .base import PhaseFunction, PhaseFunctionFlags, grey, unit_weight
from .microflake import sggx_pdf, sggx_projected_area, sggx_sample


@register("phase", "sggx")
class SGGXPhase(PhaseFunction):
    flags = int(PhaseFunctionFlags.Anisotropic | PhaseFunctionFlags.Microflake)
    components = ()          # Mitsuba's sggx declares no component

    def __init__(self, props):
        self.mode = props.mode
        self.S = props.get_object("S", "volume")
        if getattr(self.S, "channel_count", 0) != 6:
            props.error(f"'S' must be a volume with 6 channels (S_xx, S_yy, S_zz, S_xy, S_xz, "
                        f"S_yz), got {self.S!r} with {getattr(self.S, 'channel_count', 0)} channel(s)")

    def sample(self, ctx, mei, sample1, sample2, active=True):
        s = self.S.eval_6(mei, active)
        m = sggx_sample(mei.sh_frame, sample2, s)
        pdf = 0.25 * sggx_pdf(m, s) / sggx_projected_area(mei.wi, s)
        wo = dr.normalize(2.0 * dr.dot(mei.wi, m) * m - mei.wi)
        return wo, unit_weight(dr.width(wo), self.mode), pdf

    def eval_pdf(self, ctx, mei, wo, active=True):
        s = self.S.eval_6(mei, active)
        h = wo + mei.wi
        pdf = 0.25 * sggx_pdf(dr.normalize(h), s) / sggx_projected_area(mei.wi, s)
        pdf = dr.select(dr.squared_norm(h) > 0, pdf, 0.0)     # wo = -wi: no half vector (Mitsuba: NaN)
        return grey(pdf, self.mode), pdf

    def projected_area(self, mei, active=True):
        return sggx_projected_area(mei.wi, self.S.eval_6(mei, active))

    def __repr__(self):
        return f"SGGXPhase(S={self.S!r})"
