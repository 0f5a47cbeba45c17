"""The building blocks of a spectral mode, as Mitsuba 3.9's ``*_spectral`` variants compute
them (issue #22), and the colour mode a scene is loaded in:

* ``mode``: rgb, spectral or mono (SpectralMode: the Spectrum type, the wavelengths a camera
  ray draws, what the film receives); docs/spectral.md;
* ``srgb_model``: RGB → smooth reflectance spectrum (Jakob & Hanika 2019), Mitsuba's
  ``srgb_model_fetch`` / ``srgb_model_eval`` / ``srgb_model_mean`` and its ``srgb.coeff`` table;
* ``wavelengths``: the visible-range importance sampling of wavelengths
  (``sample_rgb_spectrum``, ``pdf_rgb_spectrum``) and the 4 stratified wavelengths a sensor draws;
* ``cie``: the CIE 1931 colour matching functions as Mitsuba interpolates them, and the
  estimators that turn 4 spectral samples into XYZ, linear sRGB and luminance;
* ``blackbody``: Planck's law with Mitsuba's constants and units (W·m⁻²·sr⁻¹·nm⁻¹).

pbr.core (the format layer) does not import this package (its loader reaches ``mode.named``
through pbr.plugins.WRAPPERS); it sits with the math the plugins
share (tests/test_imports.py's floors).
"""
