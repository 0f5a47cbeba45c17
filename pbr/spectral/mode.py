"""The colour mode a scene is loaded in: what a radiometric quantity is along a path, how a
path's wavelengths are drawn and how its value reaches the film, as Mitsuba 3.9's variants
``*_rgb``, ``*_spectral`` and ``*_mono`` do it.

=========  =================  ====================================  ==========================
mode       Spectrum           a path carries                        the film receives
=========  =================  ====================================  ==========================
rgb        ``jt.Array3f``     linear sRGB                           the value
spectral   ``jt.Array4f``     L(λ_k) at 4 wavelengths λ_k ~ p(λ)    spectrum_to_srgb(L w, λ)
mono       ``jt.Array1f``     a luminance                           (L, L, L)
=========  =================  ====================================  ==========================

In spectral mode a camera ray draws one uniform u after its time sample and takes the
wavelengths and weights of pbr.spectral.wavelengths.sample_wavelengths(u) (Mitsuba's
``Sensor::sample_wavelengths`` without a response function); its weight is multiplied by
w_k = 1/p(λ_k). The film then gets, per sample, linear sRGB through the CIE 1931 matching
functions (pbr.spectral.cie.spectrum_to_srgb: Mitsuba's render_sample), and develops XYZ and
luminance from it as in RGB. In mono mode the film gets (L, L, L) and writes luminance.

The mode is chosen at load (``pbr.load_file(..., mode=...)``) and carried by the scene's
Document and the Scene (``scene.mode``); plugins read it from their Properties. How each
colour parameter becomes a Spectrum in a mode: pbr.textures.modal.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from .. import jit as jt
from . import cie, wavelengths

NAMES = ("rgb", "spectral", "mono")


@dataclass(frozen=True)
class SpectralMode:
    """One of NAMES; compare modes by ``name``."""
    name: str
    #: Dr.Jit tables the film's conversion reads, per backend (curves): made once, so that a
    #: traced pass neither maps nor frees numpy buffers (dr.freeze cannot record that).
    _tables: dict = field(default_factory=dict, compare=False, repr=False)

    def curves(self) -> tuple:
        """The linear sRGB matching functions' columns as jt.Float (cie.device_columns)."""
        if jt.backend not in self._tables:
            self._tables[jt.backend] = cie.device_columns(cie.srgb_table())
        return self._tables[jt.backend]

    @property
    def is_rgb(self) -> bool:
        return self.name == "rgb"

    @property
    def is_spectral(self) -> bool:
        return self.name == "spectral"

    @property
    def is_mono(self) -> bool:
        return self.name == "mono"

    @property
    def Spectrum(self) -> type:
        """The Dr.Jit type of radiometric quantities, of the active backend."""
        return {"rgb": jt.Array3f, "spectral": jt.Array4f, "mono": jt.Array1f}[self.name]

    def sample_wavelengths(self, sample):
        """(λ as jt.Array4f in nm, weights 1/p(λ)) of a camera ray's sample (spectral only)."""
        if not self.is_spectral:
            raise ValueError(f"{self.name} mode samples no wavelengths")
        return wavelengths.sample_wavelengths(sample)

    def film_rgb(self, value, wavelengths=None) -> list:
        """The three film channels (linear sRGB, jt.Float each) of a sample's value (already
        times the ray's weight), as Mitsuba's render_sample converts it."""
        if self.is_spectral:
            rgb = cie.spectrum_to_srgb(value, wavelengths, columns=self.curves())
            return [rgb.x, rgb.y, rgb.z]
        if self.is_mono:
            return [value.x, value.x, value.x]
        return [value.x, value.y, value.z]

    def __repr__(self) -> str:
        return f"SpectralMode({self.name!r})"


RGB, SPECTRAL, MONO = (SpectralMode(n) for n in NAMES)


def named(name) -> SpectralMode:
    """The mode called ``name`` (a SpectralMode passes through)."""
    if isinstance(name, SpectralMode):
        return name
    for m in (RGB, SPECTRAL, MONO):
        if m.name == name:
            return m
    raise ValueError(f"unknown mode {name!r}: expected one of {', '.join(map(repr, NAMES))}")
