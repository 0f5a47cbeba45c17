"""High dynamic range film: filtered accumulation of samples into pixels, as Mitsuba's hdrfilm.

================ ======= ======== ==========================================================
Parameter        Type    Default  Meaning
================ ======= ======== ==========================================================
width            integer 768      film width in pixels, >= 1
height           integer 576      film height in pixels, >= 1
crop_offset_x    integer 0        left column of the crop window, >= 0
crop_offset_y    integer 0        top row of the crop window, >= 0
crop_width       integer width    crop window width, >= 1; offset + size must fit in the
                                  film
crop_height      integer height   crop window height, >= 1
file_format      string  openexr  openexr, exr, rgbe or pfm (any case); recorded for the
                                  image writer
pixel_format     string  rgb      rgb, rgba, luminance, luminance_alpha, xyz or xyza (any
                                  case)
component_format string  float16  float16, float32 or uint32 (any case)
sample_border    boolean false    also sample the filter's border around the crop window
banner           boolean false    accepted and ignored, as in Mitsuba 3
compensate       boolean false    accepted and ignored (the sums are exact fixed point, see
                                  below)
(rfilter)        rfilter gaussian the reconstruction filter (at most one)
================ ======= ======== ==========================================================

Pixel (i, j) of the crop window has its centre at (i + 1/2, j + 1/2). A sample at position p
with values v adds w·v and w to every pixel it reaches, w = f(i + 1/2 - p.x)·f(j + 1/2 - p.y)
for the reconstruction filter f; the developed pixel is sum(w·v) / sum(w) (0 if no weight).

The sums are kept in fixed point, as integers, so that they do not depend on the order in
which samples arrive (threads, pass sizes): integer addition is associative, float addition
is not. Each contribution x = w·v is rounded to a multiple of 2^-40 and split into two int64
words, hi = sign(x)·floor(|x|·2^8) and lo = sign(x)·round(|x|·2^40 - floor(|x|·2^8)·2^32),
|lo| < 2^32; each word is summed on its own and the sum is hi·2^-8 + lo·2^-40. So:

- precision: every contribution is within 2^-41 (4.5e-13) of its float32 value;
- range: an entry reached by at most N samples holds |x| up to X = 2^(54 - ceil(log2 N))
  without overflow (N < 2^31). Larger |x| are clamped to ±X and counted (``clamped_count``).
  The renderer takes N = spp × the pixels whose samples reach a pixel (25 for the default
  Gaussian), so X is 2^39 (5e11) at 1024 spp and 2^29 (5e8) at 2^20 spp.

A pixel's words lie together, the hi words of its entries, then the lo words (and zeros up
to a multiple of 4 words): a sample adds them to a pixel with one packet scatter, a single
read-modify-write of a cache line per lane where Dr.Jit gives each thread its own copy of
the film (ReduceMode.Expand: LLVM, films of up to 2·dr.expand_threshold() words), instead of
2·(channels + 1) scalar scatters that each first reduce the lanes sharing an address.
Samples then visit only the ceil(2r)² pixels their filter reaches: coalescing (5x5 pixels
for the Gaussian, so that lanes of one pixel share addresses) costs more than it merges.
On veach_mis at 32 spp (786k samples, AVX-512) the Gaussian costs 23 ms of CPU time more
than the box filter, as in Mitsuba (24 ms); as 200 coalesced scalar scatters it cost 82 ms.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt
from ..color import LUMINANCE, RGB_TO_XYZ
from ..core import load_dict
from ..core.spectrum import ALL_MODES
from ..image import Image
from ..registry import register
from .rfilter import ReconstructionFilter

PIXEL_FORMATS = ("rgb", "rgba", "luminance", "luminance_alpha", "xyz", "xyza")
#: The colour channels an image of each pixel format holds (alpha: pbr's integrators give none).
FORMAT_CHANNELS = {"rgb": ("R", "G", "B"), "rgba": ("R", "G", "B"), "xyz": ("X", "Y", "Z"),
                   "xyza": ("X", "Y", "Z"), "luminance": ("Y",), "luminance_alpha": ("Y",)}
COMPONENT_FORMATS = ("float16", "float32", "uint32")

FRACTION_BITS = 40          # one unit of the low word is 2^-40
LOW_BITS = 32               # the low word holds the 32 bits below 2^-8, the high word the rest
MAX_ENTRY_SAMPLES = 2 ** 31 - 1   # N·2^32 (the low words' sum) must stay below 2^63
DEFAULT_ENTRY_SAMPLES = 2 ** 24   # N when prepare() is not told: X = 2^30
SCALE = float(2 ** (FRACTION_BITS - LOW_BITS))   # x·2^8: one unit of the high word
FILE_FORMATS = ("openexr", "exr", "rgbe", "pfm")


def _default(plugin_type: str):
    """The plugin built with no parameters, as Mitsuba builds a film's default filter."""
    return load_dict({"type": plugin_type})


def _choice(props, name: str, default: str, choices: tuple) -> str:
    value = props.get_string(name, default).lower()   # Mitsuba ignores case
    if value not in choices:
        props.error(f"{name} {value!r} must be one of {', '.join(choices)}")
    return value


@register("film", "hdrfilm")
class HDRFilm:
    """Accumulator for a (crop) image of ``size`` = (width, height) pixels."""
    modes = ALL_MODES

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
        if props.mode.is_mono and self.pixel_format not in ("luminance", "luminance_alpha"):
            warnings.warn(f"{props.location}: mono mode: the film writes luminance (pixel_format was "
                          f"{self.pixel_format!r}), as Mitsuba's mono variants", stacklevel=2)
            self.pixel_format = "luminance"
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
        self._acc = None             # int64 words, _pixel_words a pixel (see above)
        self._pixel_words = 0
        self._mode = dr.ReduceMode.Auto
        self._counts = None          # [non-finite samples, clamped samples]
        self.max_value = 0.0

    def output(self, image: Image) -> Image:
        """The developed image in the film's pixel format: its R, G, B channels (linear sRGB,
        what the film accumulates in every mode) become X, Y, Z (xyz, xyza) or Y (luminance,
        luminance_alpha; mono mode), as Mitsuba's hdrfilm develops them (srgb_to_xyz,
        luminance); other channels follow unchanged."""
        names = FORMAT_CHANNELS[self.pixel_format]
        if image.channels[:3] != ("R", "G", "B") or names[0] == "R":
            return image
        rgb = np.asarray(image.array[..., :3], dtype=np.float64)
        m = np.array(RGB_TO_XYZ) if len(names) == 3 else np.array([LUMINANCE])
        colour = (rgb @ m.T).astype(np.float32)
        out = Image(np.concatenate([colour, image.array[..., 3:]], axis=-1), names + image.channels[3:],
                    metadata=image.metadata)
        out.spp, out.stats = getattr(image, "spp", None), image.stats
        return out

    # ------------------------------------------------------------------ the renderer's hooks

    def sample_wavelengths(self, mode, sample):
        """(λ, weights) of a camera ray's wavelength sample (spectral mode): the mode's
        visible-range density; a film with response functions (specfilm) draws its own."""
        return mode.sample_wavelengths(sample)

    def channels_for(self, integrator) -> tuple:
        """The channels the film accumulates for ``integrator``: its own."""
        return tuple(integrator.channels())

    def sample_values(self, integrator, scene, rng, ray, weight) -> list:
        """The channel values of one camera sample (the integrator's sample_channels)."""
        return integrator.sample_channels(scene, rng, ray, weight, True)

    # ------------------------------------------------------------------ sampling region

    def sample_window(self) -> tuple[tuple[int, int], tuple[int, int]]:
        """(offset, size) in crop pixels of the pixels the renderer should sample: the crop,
        grown by the filter's border when ``sample_border`` is set (Mitsuba's integrator)."""
        b = self.rfilter.border_size if self.sample_border else 0
        w, h = self.size
        return (-b, -b), (w + 2 * b, h + 2 * b)

    # ------------------------------------------------------------------ accumulation

    def prepare(self, n_channels: int, spp: int | None = None) -> None:
        """Zero the accumulator: n_channels values plus one weight per pixel.

        ``spp``: samples per pixel the film will receive (sets the range X, see above);
        None: the film allows DEFAULT_ENTRY_SAMPLES per pixel entry."""
        if n_channels < 1:
            raise ValueError(f"film needs at least one channel, got {n_channels}")
        w, h = self.size
        words = -(-2 * (n_channels + 1) // 4) * 4       # 2 words an entry, packets of 4 or 8
        n = w * h * words
        if n >= 2 ** 32:
            raise ValueError(f"film of {w}x{h} pixels with {n_channels} channels exceeds "
                             "2^32 accumulator words")
        entry_samples = DEFAULT_ENTRY_SAMPLES if spp is None else spp * self.source_pixels()
        if entry_samples > MAX_ENTRY_SAMPLES:
            raise ValueError(f"{spp} spp with {type(self.rfilter).__name__} reach a pixel "
                             f"{entry_samples} times, over the film's limit of {MAX_ENTRY_SAMPLES}: "
                             "render fewer samples at a time and average the images")
        self.channels = n_channels
        self.max_value = float(2 ** (54 - math.ceil(math.log2(max(entry_samples, 1)))))
        self._max = dr.opaque(jt.Float, self.max_value)   # a kernel parameter: no recompiling per spp
        self._max_scaled = dr.opaque(jt.Float, self.max_value * SCALE)
        self._pixel_words = words
        self._acc = dr.zeros(jt.Int64, n)
        # Expand: packet scatters with plain loads and stores into per-thread copies, for films
        # whose two words an entry Auto would expand as two arrays of hi and lo words; beyond
        # (copies too large) Auto's Local: atomics, one per address among a packet's lanes.
        expand = jt.backend == "llvm" and n <= 2 * dr.expand_threshold()
        self._mode = dr.ReduceMode.Expand if expand else dr.ReduceMode.Auto
        self._counts = dr.zeros(jt.UInt32, 2)
        dr.make_opaque(self._acc, self._counts)   # evaluated: every pass's film inputs look alike (dr.freeze)

    def source_pixels(self) -> int:
        """Most pixels whose samples reach one pixel: its own for the box, else the pixels
        whose squares meet the filter's support, at most (ceil(2r) + 1) per axis."""
        return 1 if self.rfilter.is_box else (math.ceil(2.0 * self.rfilter.radius) + 1) ** 2

    def put(self, pos, values: list, active=True, coalesce: bool = False) -> None:
        """Splat one wavefront of samples: ``pos`` (jt.Array2f) in crop pixel units, one
        jt.Float per channel. Samples with a NaN or infinite value or position are counted
        (``nonfinite_count``) and dropped; values beyond ±``max_value`` are clamped to it and
        counted (``clamped_count``). The scatters run at the next dr.eval().

        With a box filter pass integer pixel positions, as Mitsuba does: pixel + u for u
        close to 1 rounds to the next pixel in float32 once the pixel index is large.

        ``coalesce``: for wavefronts whose consecutive lanes are samples of the same pixel
        (Mitsuba does this from 4 samples per pixel per pass). Every sample of a pixel then
        visits the same footprint, so Dr.Jit can merge their atomic adds; the image is the same.
        Ignored where the film is expanded (see above): there nothing merges.
        """
        if self._acc is None:
            raise RuntimeError("HDRFilm.put() before prepare()")
        if len(values) != self.channels:
            raise ValueError(f"film was prepared for {self.channels} channels, got {len(values)}")
        active = jt.Bool(active)
        finite = dr.isfinite(pos.x) & dr.isfinite(pos.y)
        for v in values:
            finite &= dr.isfinite(v)
        dr.scatter_reduce(dr.ReduceOp.Add, self._counts, jt.UInt32(1), jt.UInt32(0),
                          active & ~finite)
        active &= finite
        big = jt.Bool(False)
        for v in values:
            big |= dr.abs(v) > self._max
        dr.scatter_reduce(dr.ReduceOp.Add, self._counts, jt.UInt32(1), jt.UInt32(1), active & big)
        values = [dr.clip(v, -self._max, self._max) for v in values]

        if self.rfilter.is_box:
            # Each sample lands on the one pixel that contains it, with weight 1.
            p = jt.Array2i(dr.floor(pos))
            index, inside = self._footprint(p, None, 1, active)
            self._add(index[0][0], [v * SCALE for v in values] + [jt.Float(SCALE)], inside[0][0], bounded=True)
            return

        r = self.rfilter.radius
        if coalesce and self._mode != dr.ReduceMode.Expand:
            # ceil(r - 1/2) pixels either side of the sample's own pixel hold every pixel
            # centre within r; the filter is zero on the others.
            n = math.ceil(r - 0.5)
            first, last, count = jt.Array2i(dr.floor(pos)) - n, None, 2 * n + 1
        else:
            first, last, count = self.filter_support(pos)
        # w = f(i + 1/2 - p.x)·f(j + 1/2 - p.y), times SCALE on the y factor
        weights_x, weights_y = self.filter_weights(pos, first, count)
        weights_y = [w * SCALE for w in weights_y]
        index, inside = self._footprint(first, last, count, active)
        for ky in range(count):
            for kx in range(count):
                w = weights_y[ky] * weights_x[kx]
                self._add(index[ky][kx], [v * w for v in values] + [w], inside[ky][kx])

    def splat(self, pos, values: list, active=True) -> None:
        """Add values·w(i, j)/Σw to every pixel a sample at ``pos`` reaches, and nothing to the
        pixels' weights: Mitsuba's normalised ImageBlock of the adjoint integrators (ptracer),
        whose image is the plain sum of what was splatted (develop() leaves pixels of weight
        0 undivided). Σw runs over every pixel centre within the filter radius, inside the
        crop or not, so what falls beyond the edge is lost, as in Mitsuba. The box filter adds
        the values to the one pixel that contains ``pos``. Non-finite and out-of-range samples
        are counted and dropped or clamped as in put()."""
        if self._acc is None:
            raise RuntimeError("HDRFilm.splat() before prepare()")
        if len(values) != self.channels:
            raise ValueError(f"film was prepared for {self.channels} channels, got {len(values)}")
        active = jt.Bool(active)
        finite = dr.isfinite(pos.x) & dr.isfinite(pos.y)
        big = jt.Bool(False)
        for v in values:
            finite &= dr.isfinite(v)
            big |= dr.abs(v) > self.max_value
        dr.scatter_reduce(dr.ReduceOp.Add, self._counts, jt.UInt32(1), jt.UInt32(0), active & ~finite)
        active &= finite
        dr.scatter_reduce(dr.ReduceOp.Add, self._counts, jt.UInt32(1), jt.UInt32(1), active & big)
        values = [dr.clip(v, -self.max_value, self.max_value) for v in values]
        no_weight = jt.Float(0.0)

        if self.rfilter.is_box:
            index, inside = self._footprint(jt.Array2i(dr.floor(pos)), None, 1, active)
            self._add(index[0][0], [v * SCALE for v in values] + [no_weight], inside[0][0], bounded=True)
            return
        first, last, count = self.filter_support(pos)
        weights_x, weights_y = self.filter_weights(pos, first, count)
        # 1/Σw = 1/(Σ_x w_x · Σ_y w_y), over all ceil(2r) terms as Mitsuba's ImageBlock::put
        total = sum(weights_x[1:], weights_x[0]) * sum(weights_y[1:], weights_y[0])
        inv_total = dr.select(total != 0, dr.rcp(total), 0.0)
        index, inside = self._footprint(first, last, count, active)
        for ky in range(count):
            for kx in range(count):
                w = weights_x[kx] * weights_y[ky] * inv_total * SCALE
                self._add(index[ky][kx], [v * w for v in values] + [no_weight], inside[ky][kx])

    def filter_support(self, pos) -> tuple:
        """(first, last, count): exactly the pixels whose centres lie within the filter's radius
        r of ``pos``, ceil(p - 1/2 - r) .. floor(p - 1/2 + r), at most count = ceil(2r) per axis."""
        r = self.rfilter.radius
        first = jt.Array2i(dr.ceil(pos - (0.5 + r)))
        last = jt.Array2i(dr.floor(pos + (r - 0.5)))
        return first, last, math.ceil(2.0 * r)

    def filter_weights(self, pos, first, count: int) -> tuple:
        """([f(i + 1/2 - p.x)], [f(j + 1/2 - p.y)]) for the ``count`` columns and rows from
        ``first``: the separable factors of a sample's weight w = f_x·f_y."""
        f = self.rfilter.eval
        return ([f(jt.Float(first.x + k) + (0.5 - pos.x)) for k in range(count)],
                [f(jt.Float(first.y + k) + (0.5 - pos.y)) for k in range(count)])

    def _footprint(self, first, last, count: int, active):
        """Pixels first + (kx, ky), kx, ky < count: [ky][kx] lists of their UInt32 indices and of
        whether to add to them (active, within the crop and, unless last is None, <= last).
        Per axis once: a pixel costs one add and one and."""
        (w, h), ks = self.size, range(count)
        xs, ys = [first.x + k for k in ks], [first.y + k for k in ks]
        in_x = [(x >= 0) & (x < w) for x in xs]
        in_y = [active & (y >= 0) & (y < h) for y in ys]
        if last is not None:
            in_x = [m & (x <= last.x) for m, x in zip(in_x, xs)]
            in_y = [m & (y <= last.y) for m, y in zip(in_y, ys)]
        rows = [y * w for y in ys]
        return ([[jt.UInt32(row + x) for x in xs] for row in rows],
                [[my & mx for mx in in_x] for my in in_y])

    def _add(self, index, entries: list, active, bounded: bool = False) -> None:
        """Add entries (channels + 1 jt.Float, each x·SCALE) to pixel ``index`` in fixed point,
        one packet of words; ``bounded``: the entries are known to lie within ±max_value·SCALE
        (values clipped to ±max_value times the power of two SCALE, exactly), so they are not
        clipped again. With c = x·2^8 (x within ±max_value), hi = trunc(c) and
        lo = round((c - hi)·2^32): ±floor(|x|·2^8) and ±round of the rest in units of 2^-40.
        c - hi, the fraction of c, is exact in float32. The factor 2^8, folded into the weights,
        commutes with float32 rounding but for subnormal products (below 2^-126), whose words
        are 0 either way."""
        his, los = [], []
        for c in entries:
            if not bounded:
                c = dr.clip(c, -self._max_scaled, self._max_scaled)
            hi = dr.trunc(c)
            his.append(jt.Int64(hi))
            los.append(jt.Int64(dr.round((c - hi) * float(2 ** LOW_BITS))))
        padding = [jt.Int64(0)] * (self._pixel_words - 2 * len(entries))
        dr.scatter_reduce(dr.ReduceOp.Add, self._acc, jt.ArrayXi64(*his, *los, *padding),
                          index, active, mode=self._mode)

    def accumulators(self) -> tuple:
        """The arrays that put and splat add to (a frozen pass returns them: adopt)."""
        return self._acc, self._counts

    def adopt(self, acc, counts) -> None:
        """Take the arrays a (replayed) frozen pass returned as accumulators()."""
        self._acc, self._counts = acc, counts

    # ------------------------------------------------------------------ results

    @property
    def nonfinite_count(self) -> int:
        """Samples dropped since prepare() because a value or the position was NaN or infinite."""
        return 0 if self._counts is None else int(self._counts.numpy()[0])

    @property
    def clamped_count(self) -> int:
        """Samples since prepare() with a value beyond ±max_value, clamped to it."""
        return 0 if self._counts is None else int(self._counts.numpy()[1])

    def weights(self) -> np.ndarray:
        """(H, W) sum of filter weights per pixel."""
        return self._sums()[..., -1].astype(np.float32)

    def develop(self) -> np.ndarray:
        """(H, W, channels) float32 image: sum(w·v) / sum(w), and 0 where sum(w) == 0."""
        if self._acc is None:
            raise RuntimeError("HDRFilm.develop() before prepare()")
        words = self._acc.numpy().reshape(-1, self._pixel_words)
        e = self.channels + 1
        return _develop(words[:, :e], words[:, e:2 * e], self.size, self.channels)

    def counts(self) -> np.ndarray:
        """uint32 [non-finite samples, clamped samples] since prepare()."""
        return self._counts.numpy()

    def _sums(self) -> np.ndarray:
        return _sums(self.state(), self.size, self.channels)

    # ------------------------------------------------------------------ checkpoints

    def state(self, window: Window | None = None) -> dict:
        """The accumulator as numpy arrays (int64 words 'hi' and 'lo', entry k of pixel
        (x, y) at (y·width + x)·(channels + 1) + k; uint32 'counts'): exact, so that a film
        restored from it continues bit for bit. ``window``: only the entries of these pixels of
        the crop, row by row (the counters are the whole film's)."""
        if self._acc is None:
            raise RuntimeError("HDRFilm.develop() before prepare()")
        dr.eval(self._acc, self._counts)
        if window is None:
            words = self._acc.numpy()
        else:
            index = window.entries(self.size[0], self._pixel_words)
            if isinstance(index, slice):
                index = dr.arange(jt.UInt32, index.start, index.stop)
            words = dr.gather(jt.Int64, self._acc, jt.UInt32(index)).numpy()
        words, e = words.reshape(-1, self._pixel_words), self.channels + 1
        return {"hi": words[:, :e].ravel(), "lo": words[:, e:2 * e].ravel(), "counts": self._counts.numpy()}

    def window_reached(self, rows: range, cols: range) -> Window:
        """The crop pixels that samples in pixels rows × cols of the crop can reach: those and
        the filter's border, within the crop."""
        b = 0 if self.rfilter.is_box else math.ceil(self.rfilter.radius)
        (w, h) = self.size
        return Window(range(max(0, rows.start - b), min(h, rows.stop + b)),
                      range(max(0, cols.start - b), min(w, cols.stop + b)))

    def restore(self, state: dict) -> None:
        """Continue from ``state()`` of a film prepared for the same size and channels."""
        hi, lo, counts = (np.asarray(state[k]) for k in ("hi", "lo", "counts"))
        e, pixels = self.channels + 1, self.size[0] * self.size[1]
        if self._acc is None or hi.shape != (pixels * e,) or lo.shape != hi.shape \
                or counts.shape != (2,):
            raise ValueError(f"film state of {hi.shape[0]} entries does not fit this film "
                             f"({self.size[0]}x{self.size[1]} pixels, {self.channels} channels)")
        words = np.zeros((pixels, self._pixel_words), np.int64)
        words[:, :e], words[:, e:2 * e] = hi.reshape(pixels, e), lo.reshape(pixels, e)
        self._acc = jt.Int64(words.ravel())
        self._counts = jt.uints(counts)

    def __repr__(self):
        return (f"HDRFilm(size={self.size}, full_size={self.full_size}, "
                f"crop_offset={self.crop_offset}, rfilter={type(self.rfilter).__name__})")


def _sums(state: dict, size: tuple, channels: int) -> np.ndarray:
    """(H, W, channels + 1) float64 sums of a film state: hi·2^-8 + lo·2^-40."""
    w, h = size
    total = (state["hi"].astype(np.float64) * 2.0 ** (LOW_BITS - FRACTION_BITS)
             + state["lo"].astype(np.float64) * 2.0 ** -FRACTION_BITS)
    return total.reshape(h, w, channels + 1)


def develop_state(state: dict, size: tuple, channels: int) -> np.ndarray:
    """(H, W, channels) float32 image of a film state (HDRFilm.state()): sum(w·v) / sum(w),
    and 0 where sum(w) == 0."""
    e = channels + 1
    return _develop(state["hi"].reshape(-1, e), state["lo"].reshape(-1, e), size, channels)


#: Pixels per block of _develop: its float64 temporaries stay below 2 MiB.
DEVELOP_BLOCK = 1 << 14


def _develop(hi: np.ndarray, lo: np.ndarray, size: tuple, channels: int) -> np.ndarray:
    """The image of (pixels, channels + 1) hi and lo words (views of a film's accumulator or
    of a state), a block of pixels at a time: the values of _sums and develop_state's
    formula, without whole-film float64 temporaries."""
    w, h = size
    out = np.empty((h * w, channels), np.float32)
    for start in range(0, h * w, DEVELOP_BLOCK):
        block = slice(start, start + DEVELOP_BLOCK)
        sums = (hi[block].astype(np.float64) * 2.0 ** (LOW_BITS - FRACTION_BITS)
                + lo[block].astype(np.float64) * 2.0 ** -FRACTION_BITS)
        weight = sums[:, -1:]
        out[block] = sums[:, :-1] / np.where(weight == 0, 1.0, weight)
    return out.reshape(h, w, channels)


@dataclass(frozen=True)
class Window:
    """The pixels rows × cols of a film's crop."""
    rows: range
    cols: range

    def entries(self, width: int, stride: int) -> np.ndarray | slice:
        """The window's accumulator entries, row by row, in a film ``width`` pixels wide with
        ``stride`` entries a pixel (pixel (x, y), entry k: (y·width + x)·stride + k)."""
        first = (self.rows.start * width + self.cols.start) * stride
        if len(self.cols) == width:              # whole rows: one run of entries
            return slice(first, first + len(self.rows) * width * stride)
        y, x, k = np.meshgrid(np.asarray(self.rows), np.asarray(self.cols), np.arange(stride), indexing="ij")
        return ((y * width + x) * stride + k).ravel()


def add_state(total: dict, part: dict, window: Window | None = None, width: int = 0, stride: int = 0) -> None:
    """Add the film state ``part`` to the whole film's state ``total``, in place: integer sums,
    so films add exactly in any order. ``window``: part is HDRFilm.state(window) of a film
    ``width`` pixels wide with ``stride`` (channels + 1) entries a pixel."""
    for word in ("hi", "lo"):
        if window is None:
            total[word] += part[word]
        else:              # (rows, width, stride) views: a strided add, no index array
            rows, cols = window.rows, window.cols
            block = total[word].reshape(-1, width, stride)[rows.start:rows.stop, cols.start:cols.stop]
            block += part[word].reshape(len(rows), len(cols), stride)
    total["counts"] += part["counts"]
