"""Image textures (Mitsuba's `bitmap`): PNG, JPEG, EXR or Radiance HDR looked up at (u, v).

=========== ========= ========== ===========================================================
Parameter   Type      Default    Meaning
=========== ========= ========== ===========================================================
filename    string    (required) PNG, JPEG, BMP, TGA, EXR or HDR file, found on the scene's
                                 search path
filter_type string    bilinear   bilinear, nearest, trilinear or ewa (the last two: pbr's
                                 mip-mapped filters)
wrap_mode   string    repeat     repeat, mirror or clamp
raw         boolean   false      keep 8/16-bit values as stored (no sRGB decoding)
format      string    auto       texel storage: auto (by the file's precision), variant,
                                 float16, fp16 or uint8
accel       boolean   true       accepted; no effect (lookups here are exact)
to_uv       transform identity   uv' = to_uv · (u, v, 1)
=========== ========= ========== ===========================================================

Conventions, as Mitsuba's: uv' = to_uv · (u, v, 1); texel (i, j) of a W×H image (row j
from the top of the file, no flip) covers [i, i+1]/W × [j, j+1]/H, so its centre is at
((i + ½)/W, (j + ½)/H). Bilinear filtering weighs the four texels around p = uv'·(W, H) − ½;
nearest picks texel ⌊uv'·(W, H)⌋. Indices outside the image wrap by `wrap_mode`. 8-bit
and 16-bit files (PNG, JPEG) are sRGB-encoded and decoded to linear per texel, before
interpolation, unless `raw`; EXR and HDR data are linear. Alpha is dropped; grey images
stay one channel. eval_1 is the value of a grey image and the luminance of an RGB one.
filter_type 'trilinear' and 'ewa' filter the mip
pyramid (pbr.textures.mipmap) by the uv footprint ``si.duv_dxy`` from the camera's ray
differentials (pbr.textures.differentials), and are bilinear where an interaction has none.

In spectral mode, as Mitsuba's spectral variants: texels are stored as float32 (``format``
uint8 is refused; float16 rounds the texels and then their coefficients to half precision,
as Mitsuba's upsample_spectral in place); an RGB image's texels are turned into
Jakob–Hanika coefficients at load, and a lookup evaluates the spectra of the four texels
around p at the path's wavelengths before weighting them (nearest: the one texel); a grey
image is its value at every wavelength; eval_1 of an RGB image is refused, and its mean is
that of the texels' upsampled spectra (pbr.textures.modal). filter_type trilinear
and ewa are not yet supported there. An RGB image with raw=true keeps its texels: eval_3 (a
normal map) reads them and eval is refused, as Mitsuba's. In mono mode eval is eval_1.

Differences from Mitsuba:

- filter_type 'trilinear' and 'ewa' are pbr's (as pbrt-v4's; not in Mitsuba). The footprint
  is attached at every hit by the ``path`` and ``whitted`` integrators and the rasterizer;
  other integrators look up bilinearly.
"""
from __future__ import annotations

import warnings
from pathlib import Path

import drjit as dr
import numpy as np

from ..color import LUMINANCE, luminance_jit
from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..errors import SceneError
from ..image import from_srgb, read_image
from ..registry import register
from . import modal
from .base import Texture
from .mipmap import MipMap

#: Rec. 709 luminance weights of linear sRGB (Mitsuba's luminance()).

_FILTERS = {"bilinear": dr.FilterMode.Linear, "nearest": dr.FilterMode.Nearest,
            "trilinear": dr.FilterMode.Linear, "ewa": dr.FilterMode.Linear}   # the last two: level 0
_WRAPS = {"repeat": dr.WrapMode.Repeat, "mirror": dr.WrapMode.Mirror, "clamp": dr.WrapMode.Clamp}
_SRGB_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tga")


def uv_matrix(transform) -> np.ndarray:
    """The 3×3 affine uv transform of a 4×4 one: rows and columns x, y, w (z is dropped)."""
    return transform.matrix[np.ix_([0, 1, 3], [0, 1, 3])]


def uv_entry(m, i: int, j: int):
    """Entry (i, j) of a to_uv: a Python float of a numpy matrix, a jt.Float of a jt.Matrix3f
    (the kernel input that pbr.traverse makes of it)."""
    return m[i][j] if dr.is_array_v(m) else float(m[i, j])


def apply_uv(m, uv):
    """m · (u, v, 1) with a 3×3 affine matrix (a numpy identity: uv unchanged)."""
    if not dr.is_array_v(m) and np.array_equal(m, np.eye(3)):
        return uv
    return jt.Array2f(uv_entry(m, 0, 0) * uv.x + uv_entry(m, 0, 1) * uv.y + uv_entry(m, 0, 2),
                      uv_entry(m, 1, 0) * uv.x + uv_entry(m, 1, 1) * uv.y + uv_entry(m, 1, 2))


def _bits_per_channel(path: str) -> int:
    """Stored precision of an 8/16-bit image file (read from its header)."""
    from PIL import Image as PILImage  # lean start-up: Pillow loads only for PNG/JPEG I/O
    with PILImage.open(path) as im:
        return 16 if im.mode.startswith("I;16") or im.mode == "I" else 8


def _texels(props, path: str, raw: bool, storage: str) -> np.ndarray:
    """(H, W, 1 or 3) float32 linear texel values, as Mitsuba stores them."""
    image = read_image(path)
    ch = image.channels
    if ch[:3] == ("R", "G", "B"):
        data = image.array[:, :, :3]
    elif ch[0] == "Y":
        data = image.array[:, :, :1]
    else:
        props.error(f"{path}: bitmap needs Y, YA, RGB or RGBA channels, got {', '.join(ch)}")
    data = data.astype(np.float64)
    if not np.all(np.isfinite(data)):
        props.error(f"{path}: image has non-finite pixels")
    integer_file = Path(path).suffix.lower() in _SRGB_SUFFIXES
    bits = _bits_per_channel(path) if integer_file else 32
    if storage == "auto":
        storage = {8: "uint8", 16: "float16"}.get(bits, "variant")
    if storage == "uint8" and bits != 8:
        data = np.round(np.clip(data, 0.0, 1.0) * 255.0) / 255.0   # 8-bit quantisation of the stored code
    if integer_file and not raw:
        data = from_srgb(data)
    if storage == "float16":
        data = data.astype(np.float16)
    # Bilinear lookups need a cell: smaller images are padded by repeating the last row/column.
    h, w = data.shape[:2]
    if h < 2 or w < 2:
        data = np.pad(data, ((0, max(0, 2 - h)), (0, max(0, 2 - w)), (0, 0)), mode="edge")
    return np.ascontiguousarray(data, dtype=np.float32)


def _spectral_storage(props, storage: str, filter_type: str) -> str:
    """The texel storage of a spectral mode bitmap: float32 (Mitsuba's 'auto' there), or
    float16 when asked (texels and coefficients then rounded to half precision)."""
    if storage == "uint8":
        props.error("format=\"uint8\" is not supported in spectral mode (as in Mitsuba: 8-bit storage "
                    "cannot hold spectral upsampling coefficients)")
    if filter_type in ("trilinear", "ewa"):
        props.error(f"filter_type '{filter_type}' is not yet supported in spectral mode (docs/spectral.md)")
    return "float16" if storage in ("float16", "fp16") else "variant"


@register("texture", "bitmap")
class Bitmap(Texture):
    modes = ALL_MODES

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.path = props.get_path("filename")
        self.filter_type = props.get_string("filter_type", "bilinear", choices=tuple(_FILTERS))
        self.wrap_mode = props.get_string("wrap_mode", "repeat", choices=tuple(_WRAPS))
        self.raw = props.get_bool("raw", False)
        storage = props.get_string("format", "auto", choices=("auto", "variant", "float16", "fp16", "uint8"))
        props.get_bool("accel", True)   # hardware interpolation on CUDA only; lookups here are exact
        self.to_uv = uv_matrix(props.get_transform("to_uv"))

        if self.mode.is_spectral:
            storage = _spectral_storage(props, storage, self.filter_type)
        #: spectral mode, format float16: the coefficients are stored in half precision too
        self.half_coefficients = self.mode.is_spectral and storage in ("float16", "fp16")
        texels = _texels(props, self.path, self.raw, "float16" if storage == "fp16" else storage)
        if not self.raw and (texels.min() < 0 or texels.max() > 1):
            warnings.warn(f"{props.location}: bitmap '{self.path}' has values outside [0, 1]", stacklevel=2)
        self.location = props.location
        self.set_texels(texels)

    def set_texels(self, texels: np.ndarray) -> None:
        """The (H, W, C) texels (linear), their mean and lookup texture (pbr.traverse's 'data')."""
        self.height, self.width, self.channels = texels.shape
        grey = texels[:, :, 0] if self.channels == 1 else texels @ np.array(LUMINANCE)
        #: spectral mode, RGB texels: they hold Jakob–Hanika coefficients (pbr.textures.modal)
        self.upsampled = self.mode.is_spectral and self.channels == 3 and not self.raw
        if self.upsampled:
            texels, grey = modal.upsample_texels(texels, half=getattr(self, "half_coefficients", False))
        self._mean = float(np.mean(grey.astype(np.float64)))
        self._mipmap = None
        self.texture = jt.Texture2f(jt.tensor(texels), use_accel=False,
                                    filter_mode=_FILTERS[self.filter_type], wrap_mode=_WRAPS[self.wrap_mode])

    def _lookup(self, si, active):
        duv = getattr(si, "duv_dxy", None)
        if duv is not None and self.filter_type in ("trilinear", "ewa"):
            if getattr(self, "_mipmap", None) is None:
                self._mipmap = MipMap(self)
            return self._mipmap.values(si.uv, duv[0], duv[1], self.filter_type, active)
        return self.texture.eval(apply_uv(self.to_uv, si.uv), active)

    def eval(self, si, active=True):
        if self.mode.is_mono:                   # Mitsuba: eval is eval_1 in mono variants
            return jt.Array1f(self.eval_1(si, active))
        if self.upsampled:
            return modal.eval_upsampled_bitmap(self, apply_uv(self.to_uv, si.uv), si.wavelengths, active)
        if self.mode.is_spectral and self.channels == 3:
            raise SceneError(f"bitmap '{self.path}' (raw=true) was queried for a spectrum in spectral mode: "
                             f"its RGB texels are not upsampled (as in Mitsuba: 'texture conversion into "
                             f"spectra was explicitly disabled'); only eval_3 (a normal map) reads them",
                             self.location)
        v = self._lookup(si, active)
        if self.mode.is_spectral:
            return jt.Array4f(v[0])
        if self.channels == 1:
            return jt.Spectrum(v[0], v[0], v[0])
        return jt.Spectrum(v[0], v[1], v[2])

    def eval_1(self, si, active=True):
        if self.upsampled:
            raise SceneError(f"bitmap '{self.path}' holds spectra in spectral mode: it has no scalar "
                             f"value (as in Mitsuba: 'conversion to color spectra had previously been "
                             f"requested')", self.location)
        v = self._lookup(si, active)
        if self.channels == 1:
            return jt.Float(v[0])
        return _luminance(v)

    def eval_3(self, si, active=True):
        """The RGB texel values at si.uv (a 3-channel bitmap not holding spectra: Mitsuba's
        eval_3, which normalmap reads)."""
        if self.channels != 3 or self.upsampled:
            why = "it is monochromatic" if self.channels != 3 else "it holds spectra in spectral mode (raw=false)"
            raise SceneError(f"bitmap '{self.path}' was queried for an RGB value, but {why}", self.location)
        v = self._lookup(si, active)
        return jt.Array3f(v[0], v[1], v[2])

    def eval_1_grad(self, si, active=True):
        """(∂f/∂u, ∂f/∂v) of eval_1 — Mitsuba's convention: the bilinear gradient in texel
        units, pulled back through to_uv's linear part, scaled by the resolution (W, H)."""
        if self.upsampled:
            raise SceneError(f"bitmap '{self.path}' holds spectra in spectral mode: it has no scalar "
                             f"gradient (as in Mitsuba's eval_1_grad)", self.location)
        n = dr.width(si.uv)
        if self.filter_type == "nearest":     # piecewise constant: zero almost everywhere
            return dr.zeros(jt.Array2f, n)
        uv = apply_uv(self.to_uv, si.uv)
        c00, c10, c01, c11 = (c[0] if self.channels == 1 else _luminance(c)
                              for c in self.texture.eval_fetch(uv, active))
        p = jt.Array2f(dr.fma(uv.x, self.width, -0.5), dr.fma(uv.y, self.height, -0.5))
        w1 = p - dr.floor(p)
        w0 = 1.0 - w1
        dfx = dr.fma(w0.y, c10 - c00, w1.y * (c11 - c01))
        dfy = dr.fma(w0.x, c01 - c00, w1.x * (c11 - c10))
        m = self.to_uv
        return jt.Array2f(self.width * (uv_entry(m, 0, 0) * dfx + uv_entry(m, 1, 0) * dfy),
                          self.height * (uv_entry(m, 0, 1) * dfx + uv_entry(m, 1, 1) * dfy))

    def mean(self) -> float:
        return self._mean

    def __repr__(self):
        return (f"Bitmap({self.path!r}, {self.width}x{self.height}x{self.channels}, "
                f"{self.filter_type}, {self.wrap_mode}, raw={self.raw})")


_luminance = luminance_jit
