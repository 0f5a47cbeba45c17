"""The media of a scene, called per lane by medium index (Mitsuba's MediumPtr calls).

A path's current medium is a jt.UInt32 index into the table (INVALID: none, e.g. in
vacuum); each method calls the medium of its lane with ``dr.switch`` over the media's
kinds (pbr.kinds: homogeneous media of one structure share a code path, their parameters
gathered; directly when there is one kind), and lanes with INVALID get what Mitsuba's null
pointer calls give: no collision (t = inf), zero coefficients, zero phase values.
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..interaction import INVALID
from ..kinds import dispatch, group_by_kind


class MediumTable:
    def __init__(self, media, opaque: bool = False):
        self.media = list(media)
        for i, m in enumerate(self.media):
            m.index = i
        self._homogeneous = jt.Bool([m.is_homogeneous for m in self.media] or [False])
        self._spectral = jt.Bool([m.has_spectral_extinction for m in self.media] or [False])
        self._emitter_sampling = jt.Bool([m.use_emitter_sampling() for m in self.media] or [False])
        self.kinds, kind, local = group_by_kind(self.media, opaque)   # (opaque: pbr.traverse)
        self._kind, self._local = jt.uints(kind or [0]), jt.uints(local or [0])

    def __len__(self):
        return len(self.media)

    def _valid(self, index, active):
        return jt.Bool(active) & (jt.UInt32(index) < len(self.media))

    def _call(self, fn, index, *args, active):
        """fn(medium index, *args, active) for the lanes where ``active`` and index is valid."""
        valid = self._valid(index, active)
        index = dr.select(valid, jt.UInt32(index), 0)
        kind = dr.gather(jt.UInt32, self._kind, index)
        local = dr.gather(jt.UInt32, self._local, index)
        return dispatch(kind, [k.apply(fn) for k in self.kinds], local, *args, valid), valid

    # -- per-lane flags -------------------------------------------------------------------------

    def is_homogeneous(self, index, active=True):
        valid = self._valid(index, active)
        return dr.gather(jt.Bool, self._homogeneous, dr.select(valid, index, 0), valid)

    def has_spectral_extinction(self, index, active=True):
        valid = self._valid(index, active)
        return dr.gather(jt.Bool, self._spectral, dr.select(valid, index, 0), valid)

    def use_emitter_sampling(self, index, active=True):
        valid = self._valid(index, active)
        return dr.gather(jt.Bool, self._emitter_sampling, dr.select(valid, index, 0), valid)

    # -- the media --------------------------------------------------------------------------------

    def sample_interaction(self, index, ray, sample, channel, active=True, wavelengths=None):
        """``wavelengths``: the path's (spectral mode), carried by mei."""
        if wavelengths is None:
            mei, valid = self._call(lambda m, *a: m.sample_interaction(*a), index, ray, sample,
                                    jt.UInt32(channel), active=active)
        else:
            mei, valid = self._call(lambda m, r, u, c, w, a: m.sample_interaction(r, u, c, a, w), index, ray,
                                    sample, jt.UInt32(channel), wavelengths, active=active)
        mei.t = dr.select(valid, mei.t, dr.inf)
        mei.medium = dr.select(valid, mei.medium, INVALID)
        return mei

    def get_majorant(self, mei, active=True):
        out, _ = self._call(lambda m, *a: m.get_majorant(*a), mei.medium, mei, active=active)
        return out

    def get_scattering_coefficients(self, mei, active=True):
        out, _ = self._call(lambda m, *a: m.get_scattering_coefficients(*a), mei.medium, mei,
                            active=active)
        return out

    def transmittance_eval_pdf(self, mei, si, active=True):
        """The same formula for every medium (it reads only mei's majorant and distances)."""
        from .base import Medium  # lean start-up: scenes without media never load media.base, pbr.phase
        return Medium.transmittance_eval_pdf(None, mei, si, active)

    # -- their phase functions ----------------------------------------------------------------

    def phase_sample(self, ctx, mei, sample1, sample2, active=True):
        """(wo, weight, pdf) of the phase function of mei.medium."""
        return self._call(lambda m, *a: m.phase.sample(ctx, *a), mei.medium, mei,
                          sample1, sample2, active=active)[0]

    def phase_eval_pdf(self, ctx, mei, wo, active=True):
        """(value, pdf) of the phase function of mei.medium."""
        return self._call(lambda m, *a: m.phase.eval_pdf(ctx, *a), mei.medium, mei, wo,
                          active=active)[0]
