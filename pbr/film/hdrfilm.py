"""High dynamic range film: filtered accumulation of samples into pixels, as Mitsuba's hdrfilm.

Pixel (i, j) of the crop window has its centre at (i + 1/2, j + 1/2). A sample at position p
with values v adds w·v and w to every pixel it reaches, w = f(i + 1/2 - p.x)·f(j + 1/2 - p.y)
for the reconstruction filter f; the developed pixel is sum(w·v) / sum(w) (0 if no weight).
"""
from __future__ import annotations

import math

import drjit as dr
import numpy as np

from .. import jit as jt
from ..registry import register
from .rfilter import ReconstructionFilter

PIXEL_FORMATS = ("rgb", "rgba", "luminance", "luminance_alpha", "xyz", "xyza")
COMPONENT_FORMATS = ("float16", "float32", "uint32")
FILE_FORMATS = ("openexr", "exr", "rgbe", "pfm")


def _default(plugin_type: str):
    """The plugin built with no parameters, as Mitsuba builds a film's default filter."""
    from ..scene import load_dict
    return load_dict({"type": plugin_type})


def _choice(props, name: str, default: str, choices: tuple) -> str:
    value = props.get_string(name, default).lower()   # Mitsuba ignores case
    if value not in choices:
        props.error(f"{name} {value!r} must be one of {', '.join(choices)}")
    return value


@register("film", "hdrfilm")
class HDRFilm:
    """Accumulator for a (crop) image of ``size`` = (width, height) pixels."""

    def __init__(self, props):
        self.id = props.id
        width = props.get_int("width", 768, min=1)
        height = props.get_int("height", 576, min=1)
        self.full_size = (width, height)
        crop_w = props.get_int("crop_width", width, min=1)
        crop_h = props.get_int("crop_height", height, min=1)
        crop_x = props.get_int("crop_offset_x", 0, min=0)
        crop_y = props.get_int("crop_offset_y", 0, min=0)
        if crop_x + crop_w > width or crop_y + crop_h > height:
            props.error(f"crop window offset ({crop_x}, {crop_y}) + size ({crop_w}, {crop_h}) "
                        f"exceeds the film size ({width}, {height})")
        self.size = (crop_w, crop_h)
        self.crop_offset = (crop_x, crop_y)

        # Recorded for the image writer; the film itself accumulates whatever channels it is given.
        self.file_format = _choice(props, "file_format", "openexr", FILE_FORMATS)
        self.pixel_format = _choice(props, "pixel_format", "rgb", PIXEL_FORMATS)
        self.component_format = _choice(props, "component_format", "float16", COMPONENT_FORMATS)
        self.has_alpha = self.pixel_format in ("rgba", "luminance_alpha", "xyza")
        # Accepted and ignored, as in Mitsuba 3 (no banner; no compensated summation).
        props.get_bool("banner", False)
        props.get_bool("compensate", False)

        self.sample_border = props.get_bool("sample_border", False)

        filters = props.get_objects("rfilter")
        if len(filters) > 1:
            props.error(f"a film takes one reconstruction filter, got {len(filters)}")
        self.rfilter: ReconstructionFilter = filters[0] if filters else _default("gaussian")

        self.channels = 0
        self._accum = None
        self._nonfinite = None

    # ------------------------------------------------------------------ sampling region

    def sample_window(self) -> tuple[tuple[int, int], tuple[int, int]]:
        """(offset, size) in crop pixels of the pixels the renderer should sample: the crop,
        grown by the filter's border when ``sample_border`` is set (Mitsuba's integrator)."""
        b = self.rfilter.border_size if self.sample_border else 0
        w, h = self.size
        return (-b, -b), (w + 2 * b, h + 2 * b)

    # ------------------------------------------------------------------ accumulation

    def prepare(self, n_channels: int) -> None:
        """Zero the accumulator: n_channels values plus one weight per pixel."""
        if n_channels < 1:
            raise ValueError(f"film needs at least one channel, got {n_channels}")
        w, h = self.size
        n = w * h * (n_channels + 1)
        if n >= 2 ** 32:
            raise ValueError(f"film of {w}x{h} pixels with {n_channels} channels exceeds "
                             "2^32 accumulator entries")
        self.channels = n_channels
        self._accum = dr.zeros(jt.Float, n)
        self._nonfinite = dr.zeros(jt.UInt32, 1)

    def put(self, pos, values: list, active=True, coalesce: bool = False) -> None:
        """Splat one wavefront of samples: ``pos`` (jt.Array2f) in crop pixel units, one
        jt.Float per channel. Samples with a NaN or infinite value or position are counted
        (``nonfinite_count``) and dropped. The scatters run at the next dr.eval().

        With a box filter pass integer pixel positions, as Mitsuba does: pixel + u for u
        close to 1 rounds to the next pixel in float32 once the pixel index is large.

        ``coalesce``: for wavefronts whose consecutive lanes are samples of the same pixel
        (Mitsuba does this from 4 samples per pixel per pass). Every sample of a pixel then
        visits the same footprint, so Dr.Jit can merge their atomic adds; the image is the same.
        """
        if self._accum is None:
            raise RuntimeError("HDRFilm.put() before prepare()")
        if len(values) != self.channels:
            raise ValueError(f"film was prepared for {self.channels} channels, got {len(values)}")
        active = jt.Bool(active)
        finite = dr.isfinite(pos.x) & dr.isfinite(pos.y)
        for v in values:
            finite &= dr.isfinite(v)
        dr.scatter_reduce(dr.ReduceOp.Add, self._nonfinite, jt.UInt32(1), jt.UInt32(0),
                          active & ~finite)
        active &= finite

        if self.rfilter.is_box:
            # Each sample lands on the one pixel that contains it, with weight 1.
            self._splat(jt.Array2i(dr.floor(pos)), values, None, active)
            return

        r = self.rfilter.radius
        if coalesce:
            # ceil(r - 1/2) pixels either side of the sample's own pixel hold every pixel
            # centre within r; the filter is zero on the others.
            n = math.ceil(r - 0.5)
            first, last, count = jt.Array2i(dr.floor(pos)) - n, None, 2 * n + 1
        else:
            # Exactly the pixels whose centres lie within r: ceil(p - 1/2 - r) .. floor(p - 1/2 + r),
            # at most ceil(2r) per axis.
            first = jt.Array2i(dr.ceil(pos - (0.5 + r)))
            last = jt.Array2i(dr.floor(pos + (r - 0.5)))
            count = math.ceil(2.0 * r)
        # w = f(i + 1/2 - p.x)·f(j + 1/2 - p.y)
        weights_x = [self.rfilter.eval(jt.Float(first.x + k) + (0.5 - pos.x)) for k in range(count)]
        weights_y = [self.rfilter.eval(jt.Float(first.y + k) + (0.5 - pos.y)) for k in range(count)]
        for ky in range(count):
            for kx in range(count):
                p = jt.Array2i(first.x + kx, first.y + ky)
                inside = active if last is None else active & (p.x <= last.x) & (p.y <= last.y)
                self._splat(p, values, weights_x[kx] * weights_y[ky], inside)

    def _splat(self, p, values, weight, active) -> None:
        """Add weight·values and weight to pixel p (weight None: 1); pixels outside are skipped."""
        w, h = self.size
        active = active & (p.x >= 0) & (p.x < w) & (p.y >= 0) & (p.y < h)
        stride = self.channels + 1
        base = jt.UInt32(p.y * w + p.x) * stride
        for c, v in enumerate(values):
            dr.scatter_reduce(dr.ReduceOp.Add, self._accum, v if weight is None else v * weight,
                              base + c, active)
        dr.scatter_reduce(dr.ReduceOp.Add, self._accum, jt.Float(1.0) if weight is None else weight,
                          base + self.channels, active)

    # ------------------------------------------------------------------ results

    @property
    def nonfinite_count(self) -> int:
        """Samples dropped since prepare() because a value or the position was NaN or infinite."""
        return 0 if self._nonfinite is None else int(self._nonfinite.numpy()[0])

    def weights(self) -> np.ndarray:
        """(H, W) sum of filter weights per pixel."""
        return self._raw()[..., -1]

    def develop(self) -> np.ndarray:
        """(H, W, channels) float32 image: sum(w·v) / sum(w), and 0 where sum(w) == 0."""
        raw = self._raw()
        weight = raw[..., -1:]
        return raw[..., :-1] / np.where(weight == 0, np.float32(1), weight)

    def _raw(self) -> np.ndarray:
        if self._accum is None:
            raise RuntimeError("HDRFilm.develop() before prepare()")
        dr.eval(self._accum)
        w, h = self.size
        return self._accum.numpy().reshape(h, w, self.channels + 1)

    def __repr__(self):
        return (f"HDRFilm(size={self.size}, full_size={self.full_size}, "
                f"crop_offset={self.crop_offset}, rfilter={type(self.rfilter).__name__})")
