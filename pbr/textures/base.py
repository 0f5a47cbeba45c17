"""Texture interface: a spatially varying value looked up at a surface interaction."""
from __future__ import annotations

from ..errors import SceneError
from ..core.spectrum import SPECTRAL_ONLY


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


class SpectralOnlyTexture(Texture):
    """A spectrum plugin that Mitsuba's RGB variants build but cannot evaluate (its eval()
    throws): loading it succeeds, and every evaluation raises SceneError with Mitsuba's
    reason, so a render that uses it fails, as Mitsuba's does."""

    def __init__(self, props):
        self.id = props.id
        self.location = props.location

    def _refuse(self):
        raise SceneError(f"plugin '{self.plugin_name}': {SPECTRAL_ONLY[self.plugin_name]}", self.location)

    def eval(self, si, active=True):
        self._refuse()

    def eval_1(self, si, active=True):
        self._refuse()

    def mean(self) -> float:
        self._refuse()


def read_spectral_values(props, name: str, what: str, min_count: int = 2) -> list[float]:
    """A string of numbers separated by commas or spaces (Mitsuba's 'values' and
    'wavelengths'), at least ``min_count`` of them."""
    text = props.get_string(name)
    values = []
    for token in text.replace(",", " ").split():
        try:
            values.append(float(token))
        except ValueError:
            props.error(f"could not parse floating point value \"{token}\" in '{name}'")
    if len(values) < min_count:
        props.error(f"{what} requires at least {min_count} values in '{name}', got {len(values)}")
    return values


def check_distribution(props, values: list[float]) -> None:
    """Mitsuba builds a sampling distribution from the values: none negative, some positive."""
    if any(v < 0 for v in values):
        props.error(f"spectrum values must be non-negative, got {values}")
    if not any(v > 0 for v in values):
        props.error(f"spectrum values {values} have no probability mass (all zero)")
