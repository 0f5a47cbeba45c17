"""Texture interface: a spatially varying value looked up at a surface interaction."""
from __future__ import annotations


class Texture:
    """Evaluated at ``si.uv`` (and whatever else it needs from ``si``) inside kernels."""

    #: True when eval() is the same everywhere; lets plugins fold it into constants.
    is_constant: bool = False

    def eval(self, si, active=True):
        """RGB value (jt.Spectrum)."""
        raise NotImplementedError

    def eval_1(self, si, active=True):
        """Scalar value (jt.Float), e.g. for roughness or opacity."""
        raise NotImplementedError

    def mean(self) -> float:
        """Average scalar value over the texture's domain (used for sampling weights)."""
        raise NotImplementedError
