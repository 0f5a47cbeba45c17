"""Medium interface (Mitsuba's Medium), for null-scattering volumetric path tracing.

A medium gives, at a MediumInteraction ``mei``, its extinction majorant (what free-flight
distances are sampled against) and its coefficients sigma_s (scattering), sigma_t
(extinction) and sigma_n = majorant - sigma_t (null collisions). ``sample_interaction``
samples a tentative collision along a ray against the majorant of one colour channel;
the integrator decides whether it is real or null.

``index`` is the medium's position in the scene's medium table (INVALID until the
scene assigns it); sample_interaction writes it to ``mei.medium``.

In spectral and mono mode (pbr.spectral.mode) the coefficients are of the mode's Spectrum,
evaluated at ``mei.wavelengths``, and free flights are sampled against the majorant of the
first wavelength (channel 0: Mitsuba's ``sample_interaction`` indexes the channel in RGB
variants only).
"""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import jit as jt
from ..core.loader import instantiate_default
from ..core.spectrum import ALL_MODES
from ..frame import Frame
from ..interaction import INVALID
from ..phase.base import PhaseFunctionFlags
from .interaction import MediumInteraction


class Medium:
    is_homogeneous: bool = False
    has_spectral_extinction: bool = True
    index: int = INVALID
    modes = ALL_MODES

    def __init__(self, props):
        self.mode = props.mode
        phases = props.get_objects("phase")
        if len(phases) > 1:
            props.error(f"only a single phase function can be specified per medium, got {len(phases)}")
        self.phase = phases[0] if phases else instantiate_default("phase", "isotropic", props.mode)
        self.sample_emitters = props.get_bool("sample_emitters", True)
        self.location = props.location

    # -- Mitsuba's accessors ------------------------------------------------------------------

    def phase_function(self):
        return self.phase

    def use_emitter_sampling(self) -> bool:
        return self.sample_emitters

    @property
    def _microflake(self) -> bool:
        return self.phase.has_flag(PhaseFunctionFlags.Microflake)

    # -- the model ------------------------------------------------------------------------------

    def intersect_aabb(self, ray):
        """(hit, mint, maxt): where the ray is inside the medium's extent (all t)."""
        raise NotImplementedError

    def get_majorant(self, mei, active=True):
        """jt.Spectrum: the extinction bound free-flight distances are sampled against."""
        raise NotImplementedError

    def get_scattering_coefficients(self, mei, active=True):
        """(sigma_s, sigma_n, sigma_t) at mei.p, each a jt.Spectrum."""
        raise NotImplementedError

    # -- sampling ---------------------------------------------------------------------------------

    def sample_interaction(self, ray, sample, channel, active=True, wavelengths=None) -> MediumInteraction:
        """A tentative collision along ``ray``: t = mint - log(1 - sample) / majorant[channel],
        with [mint, maxt] the ray's overlap with the medium's extent and (0, ray.maxt).
        mei.t is inf when t > maxt (no collision) or the ray misses the extent; p,
        coefficients and combined_extinction (the majorant) are filled in either way.
        ``wavelengths``: the path's (spectral mode), which the coefficients are evaluated at."""
        n = max(dr.width(ray.d), dr.width(ray.o), dr.width(sample))
        mei = MediumInteraction.zeros(n, spectrum=self.mode.Spectrum, wavelengths=wavelengths)
        mei.wi = -jt.Array3f(ray.d) + dr.zeros(jt.Array3f, n)
        mei.sh_frame = Frame.from_normal(mei.wi)

        hit, mint, maxt = self.intersect_aabb(ray)
        hit &= dr.isfinite(mint) | dr.isfinite(maxt)
        active = jt.Bool(active) & hit
        mint = dr.select(active, mint, 0.0)
        maxt = dr.select(active, maxt, dr.inf)
        mint = dr.maximum(0.0, mint)
        maxt = dr.minimum(ray.maxt, maxt)

        channel = jt.UInt32(channel)
        combined = self.get_majorant(mei, active)
        m = majorant_channel(combined, channel)
        sampled_t = mint + (-dr.log(1.0 - sample) / m)
        valid = active & (sampled_t <= maxt)
        mei.t = dr.select(valid, sampled_t, dr.inf)
        mei.p = ray(sampled_t) + dr.zeros(jt.Array3f, n)
        mei.medium = jt.UInt32(self.index) + dr.zeros(jt.UInt32, n)   # a gather in a kind's proxy
        mei.mint = mint + dr.zeros(jt.Float, n)
        mei.sigma_s, mei.sigma_n, mei.sigma_t = self.get_scattering_coefficients(mei, valid)
        mei.combined_extinction = combined + dr.zeros(self.mode.Spectrum, n)
        return mei

    def transmittance_eval_pdf(self, mei, si, active=True):
        """(transmittance, pdf) of the majorant from mei.mint to min(mei.t, si.t): the pdf is
        the transmittance where the surface came first, else transmittance x majorant.
        ``si``: anything with a ``t`` (a SurfaceInteraction), or the distance itself."""
        si_t = getattr(si, "t", si)
        t = dr.minimum(mei.t, si_t) - mei.mint
        tr = dr.exp(-t * mei.combined_extinction)
        pdf = dr.select(si_t < mei.t, tr, tr * mei.combined_extinction)
        return tr, pdf


def majorant_channel(combined, channel):
    """combined[channel] per lane in RGB; the first wavelength's (or the luminance) otherwise,
    whatever ``channel``, as Mitsuba's index_spectrum."""
    if len(combined) != 3:
        return combined[0]
    return dr.select(channel == 1, combined[1], dr.select(channel == 2, combined[2], combined[0]))


def check_volume(props, name: str, volume, *, at_most_one: bool = False) -> None:
    """SceneError (naming the medium and the volume's file) for a volume a medium cannot use
    as ``name``: six channels, negative values, or (albedos) values above 1."""
    channels = getattr(volume, "channel_count", 0)
    if channels not in (0, 1, 3):
        props.error(f"'{name}' must be a colour or scalar volume, got {channels} channels "
                    f"({volume.location or volume!r})")
    lo, hi = np.min(volume.min_per_channel()), np.max(volume.max_per_channel())
    where = volume.location or repr(volume)
    if not (np.isfinite(lo) and np.isfinite(hi)):
        props.error(f"'{name}' must be finite, got values in [{lo}, {hi}] ({where})")
    if lo < 0:
        props.error(f"'{name}' must be >= 0, got {lo:g} ({where})")
    if at_most_one and hi > 1:
        props.error(f"albedo '{name}' must lie in [0, 1], got values up to {hi:g} ({where})")
