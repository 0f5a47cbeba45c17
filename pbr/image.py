"""Images: a float32 (H, W, C) array with channel names, and its file formats.

EXR (float32, any channels, names kept: 'R', 'nested.R', 'm2_nested.R'...) through the
OpenEXR module; PNG/JPEG through Pillow; Radiance .hdr (RGBE) with a reader of our own.
PNG output is linear RGB encoded with the sRGB transfer function. Writes are atomic
(temporary file, then rename) and refuse non-finite pixels.
"""
from __future__ import annotations

import contextlib
import ctypes
import io
import os
import re
import struct
import sys
from pathlib import Path

import numpy as np

from pbr.color import from_srgb, to_srgb  # noqa: F401  (part of this module's API)
from pbr.errors import SceneError
from pbr.io.files import atomic_output, scene_error

_DEFAULT_CHANNELS = {1: ("Y",), 2: ("Y", "A"), 3: ("R", "G", "B"), 4: ("R", "G", "B", "A")}


class Image:
    """A float32 (H, W, C) image; `channels` names the C channels (default by C: Y, YA, RGB, RGBA).

    `metadata` (str -> int, float or str) is written into the EXR header, e.g. ``pbr_spp``,
    the samples per pixel that `pbr compare` reads.
    """

    def __init__(self, array, channels=None, metadata=None):
        a = np.asarray(array, dtype=np.float32)
        if a.ndim == 2:
            a = a[:, :, None]
        if a.ndim != 3:
            raise ValueError(f"an image needs a (H, W) or (H, W, C) array, got shape {a.shape}")
        if channels is None:
            if a.shape[2] not in _DEFAULT_CHANNELS:
                raise ValueError(f"an image with {a.shape[2]} channels needs channel names")
            channels = _DEFAULT_CHANNELS[a.shape[2]]
        channels = tuple(channels)
        if len(channels) != a.shape[2]:
            raise ValueError(f"{len(channels)} channel names {channels} for an array with {a.shape[2]} channels")
        if len(set(channels)) != len(channels):
            raise ValueError(f"duplicate channel names in {channels}")
        self.array: np.ndarray = np.ascontiguousarray(a)
        self.channels: tuple[str, ...] = channels
        self.metadata: dict = dict(metadata or {})
        #: What the render that made it did (pbr.renderer.RenderStats), or None.
        self.stats = None

    @property
    def height(self) -> int:
        return self.array.shape[0]

    @property
    def width(self) -> int:
        return self.array.shape[1]

    @property
    def shape(self) -> tuple[int, int, int]:
        return self.array.shape

    def __array__(self, dtype=None, copy=None):
        if copy is False and dtype is not None and np.dtype(dtype) != self.array.dtype:
            raise ValueError("converting an Image to another dtype needs a copy")
        a = self.array if dtype is None else self.array.astype(dtype, copy=False)
        return a.copy() if copy else a

    def numpy(self) -> np.ndarray:
        """The (H, W, C) float32 array itself (not a copy)."""
        return self.array

    def channel(self, name: str) -> Image:
        """The single channel `name` as an (H, W, 1) image."""
        return Image(self.array[:, :, [self._index(name)]], (name,), self.metadata)

    def rgb(self, layer: str = "") -> Image:
        """Channels R, G, B (of `layer`, e.g. 'nested' for 'nested.R' ...) as an RGB image."""
        prefix = f"{layer}." if layer else ""
        return Image(self.array[:, :, [self._index(prefix + c) for c in "RGB"]], ("R", "G", "B"),
                     self.metadata)

    def write(self, path) -> None:
        """Write as .exr (float32, all channels) or .png (sRGB, 8 bit), chosen by extension."""
        suffix = Path(path).suffix.lower()
        if suffix == ".exr":
            write_exr(path, self)
        elif suffix == ".png":
            write_png(path, self)
        else:
            raise ValueError(f"{os.fspath(path)}: cannot write images as {suffix!r} (use .exr or .png)")

    def _repr_png_(self) -> bytes | None:
        """The notebook view: RGB(A), or a single channel as grey, clamped and sRGB encoded."""
        if {"R", "G", "B"} <= set(self.channels):
            names = ("R", "G", "B", "A") if "A" in self.channels else ("R", "G", "B")
            view = Image(self.array[:, :, [self._index(c) for c in names]], names)
        elif len(self.channels) == 1:
            view = Image(self.array, ("Y",))
        else:
            return None   # no natural picture of these channels; IPython falls back to repr()
        return _png_bytes("<notebook view>", view)

    def __repr__(self) -> str:
        bad = _count_bad_pixels(self.array)
        extra = f", {bad} non-finite pixels" if bad else ""
        return f"Image({self.height}x{self.width}, channels={' '.join(self.channels)}{extra})"

    def _index(self, name: str) -> int:
        if name not in self.channels:
            raise ValueError(f"image has no channel {name!r}; channels: {', '.join(self.channels)}")
        return self.channels.index(name)


# -------------------------------------------------------------------------- writing

def _as_image(image_or_array, channels=None) -> Image:
    if isinstance(image_or_array, Image):
        return image_or_array if channels is None else Image(image_or_array.array, channels)
    return Image(image_or_array, channels)


def _count_bad_pixels(a: np.ndarray) -> int:
    return int((~np.isfinite(a)).any(axis=2).sum())


def _check_finite(path, image: Image) -> None:
    bad = _count_bad_pixels(image.array)
    if bad:
        raise ValueError(f"{os.fspath(path)}: refusing to write an image with {bad} pixels "
                         f"containing NaN or infinity")


def write_exr(path, image_or_array, channels=None) -> None:
    """Write float32 OpenEXR (ZIP compressed), one channel per name."""
    import OpenEXR  # lean start-up: 10 ms of imports that only EXR files need
    image = _as_image(image_or_array, channels)
    _check_finite(path, image)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    for key, value in image.metadata.items():
        if key in header or not isinstance(value, (int, float, str)) or isinstance(value, bool):
            raise ValueError(f"{os.fspath(path)}: cannot write header attribute {key!r} = {value!r}")
        header[key] = value
    planes = {name: np.ascontiguousarray(image.array[:, :, k]) for k, name in enumerate(image.channels)}
    with atomic_output(path) as tmp:
        with OpenEXR.File(header, planes) as f:
            f.write(str(tmp))


def write_png(path, image_or_array) -> None:
    """Write an 8-bit PNG: colour (R, G, B or Y) clamped to [0, 1] and sRGB encoded, alpha linear."""
    image = _as_image(image_or_array)
    data = _png_bytes(path, image)
    with atomic_output(path) as tmp:
        Path(tmp).write_bytes(data)


def _png_bytes(path, image: Image) -> bytes:
    from PIL import Image as PILImage  # lean start-up: Pillow loads only for PNG/JPEG I/O

    modes = {("Y",): "L", ("Y", "A"): "LA", ("R", "G", "B"): "RGB", ("R", "G", "B", "A"): "RGBA"}
    if image.channels not in modes:
        raise ValueError(f"{os.fspath(path)}: PNG needs channels Y, YA, RGB or RGBA, got "
                         f"{' '.join(image.channels)} (use Image.rgb() to select)")
    _check_finite(path, image)
    values = np.clip(image.array.astype(np.float64), 0.0, 1.0)
    colour = slice(0, 3) if image.channels[0] == "R" else slice(0, 1)
    values[:, :, colour] = to_srgb(values[:, :, colour])
    pixels = np.round(values * 255.0).astype(np.uint8)
    buffer = io.BytesIO()
    PILImage.fromarray(pixels[:, :, 0] if pixels.shape[2] == 1 else pixels, modes[image.channels]).save(
        buffer, format="PNG")
    return buffer.getvalue()


# -------------------------------------------------------------------------- reading

def read_image(path) -> Image:
    """Read .exr (read_exr), .hdr (read_hdr), or .png/.jpg/.jpeg/.bmp/.tga via Pillow.

    8-bit (and 16-bit grey) files become floats in [0, 1] as stored: no sRGB decoding
    (see from_srgb).
    """
    suffix = Path(path).suffix.lower()
    if suffix == ".exr":
        return read_exr(path)
    if suffix in (".hdr", ".rgbe", ".pic"):
        return read_hdr(path)
    if suffix in (".png", ".jpg", ".jpeg", ".bmp", ".tga"):
        return _read_pillow(path)
    raise scene_error(f"{os.fspath(path)}", f"unknown image format {suffix!r}")


def _read_pillow(path) -> Image:
    from PIL import Image as PILImage, UnidentifiedImageError  # lean start-up: Pillow loads only for PNG/JPEG I/O

    name = os.fspath(path)
    _check_png(name)
    try:
        with PILImage.open(name) as im:
            im.load()
            if im.mode in ("I;16", "I;16B", "I;16L"):
                return Image(np.asarray(im, dtype=np.float32) / 65535.0, ("Y",))
            if im.mode not in ("L", "LA", "RGB", "RGBA"):
                has_alpha = "A" in im.getbands() or "transparency" in im.info
                im = im.convert("RGBA" if has_alpha else "RGB")
            mode = im.mode
            pixels = np.asarray(im)
    except (OSError, UnidentifiedImageError) as e:
        raise scene_error(name, f"cannot read image: {e}") from None
    except Exception as e:   # Pillow's decoders also raise SyntaxError, ValueError, zlib.error, ...
        raise scene_error(name, f"cannot read image: {type(e).__name__}: {e}") from None
    channels = {"L": ("Y",), "LA": ("Y", "A"), "RGB": ("R", "G", "B"), "RGBA": ("R", "G", "B", "A")}[mode]
    values = pixels.astype(np.float32)
    values /= 255.0
    return Image(values, channels)


_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_PNG_CHANNELS = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}       # by colour type


def _check_png(name: str) -> None:
    """Walk a PNG's chunks (length, type, data, CRC) without reading their data: a chunk
    longer than the rest of the file, or an image larger than its compressed data can
    hold (deflate expands at most 1032:1), is refused before Pillow allocates for it."""
    try:
        with open(name, "rb") as f:
            if f.read(8) != _PNG_SIGNATURE:
                return                                  # not a PNG: Pillow decides
            size, pos, raw, compressed = os.fstat(f.fileno()).st_size, 8, 0, 0
            while pos + 8 <= size:
                f.seek(pos)
                length, kind = struct.unpack(">I4s", f.read(8))
                if pos + 12 + length > size:
                    raise scene_error(name, f"PNG chunk {kind!r} at byte {pos} claims {length} bytes, "
                                            f"the file has {size - pos - 12} left (truncated?)")
                if kind == b"IHDR" and length >= 10:
                    width, height, depth, colour = struct.unpack(">IIBB", f.read(10))
                    bits = depth * _PNG_CHANNELS.get(colour, 4)
                    raw = height * (1 + (width * bits + 7) // 8)   # filtered scanlines
                elif kind == b"IDAT":
                    compressed += length
                elif kind == b"IEND":
                    break                               # (what follows is not read)
                pos += 12 + length
    except OSError as e:
        raise scene_error(name, f"cannot read image: {e.strerror}") from None
    if raw > 1100 * compressed + 1024:
        raise scene_error(name, f"PNG of {raw} bytes of scanlines in {compressed} compressed bytes: "
                                f"more than deflate can hold (corrupt header?)")


def read_exr(path) -> Image:
    """Read a single-part OpenEXR file as float32, keeping every channel and its name.

    Channels are ordered as Mitsuba orders them: the unnamed layer first, then layers by
    name; within a layer R, G, B, A, then the rest by name.
    """

    import OpenEXR  # lean start-up, as in write_exr
    name = os.fspath(path)
    if not os.path.isfile(name):
        raise scene_error(name, "image file not found")
    # OpenEXR's module reports damaged pixel data on stdout (the library on stderr) and
    # returns the planes anyway: its output is captured, and any report is an error.
    with _captured_output() as report:
        try:
            with OpenEXR.File(name, header_only=True) as f:
                if len(f.parts) != 1:
                    raise scene_error(name, f"multi-part EXR files ({len(f.parts)} parts) are not supported")
                _check_exr_size(name, f.header())
            with OpenEXR.File(name, separate_channels=True) as f:
                planes = {c: ch.pixels for c, ch in f.channels().items()}
                sampling = {c: (ch.xSampling, ch.ySampling) for c, ch in f.channels().items()}
        except SceneError:
            raise
        except Exception as e:   # RuntimeError for unreadable files; also UnicodeDecodeError, ...
            raise scene_error(name, f"cannot read EXR file: {e}") from None
    damaged = [line for line in report.text.splitlines() if "Exception" in line or "ERR" in line]
    if damaged:
        raise scene_error(name, f"cannot read EXR pixel data: {damaged[0].strip()}")
    subsampled = [c for c, s in sampling.items() if s != (1, 1)]
    if subsampled:
        raise scene_error(name, f"subsampled EXR channels are not supported: {', '.join(subsampled)}")
    names = sorted(planes, key=_channel_order)
    return Image(np.stack([planes[c].astype(np.float32) for c in names], axis=-1), names)


#: Deflate expands at most ~1032:1; no compressed EXR holds more float32 samples per file byte.
_EXR_MAX_RATIO = 1100
_EXR_SMALL = 1 << 26                 # samples any file may claim (256 MiB of float32)


def _check_exr_size(name: str, header: dict) -> None:
    """Refuse a data window the file cannot hold before its planes are allocated."""
    (x0, y0), (x1, y1) = (np.asarray(c, dtype=np.int64) for c in header["dataWindow"])
    width, height, channels = int(x1 - x0 + 1), int(y1 - y0 + 1), len(header.get("channels", ()))
    if width <= 0 or height <= 0:
        raise scene_error(name, f"EXR data window {width} x {height} is empty")
    samples = width * height * max(channels, 1)
    if samples > _EXR_SMALL + _EXR_MAX_RATIO * os.path.getsize(name):
        raise scene_error(name, f"EXR data window {width} x {height} with {channels} channels needs more "
                                f"pixel data than the file can hold (truncated, or a corrupt header?)")


class _Captured:
    text = ""


@contextlib.contextmanager
def _captured_output():
    """Capture what C code writes to file descriptors 1 and 2 (``.text`` after the block)."""
    import tempfile  # lean start-up: 8 ms of imports (random, shutil)
    report = _Captured()
    sys.stdout.flush()
    sys.stderr.flush()
    libc = ctypes.CDLL(None)
    saved = os.dup(1), os.dup(2)
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 1)
        os.dup2(tmp.fileno(), 2)
        try:
            yield report
        finally:
            libc.fflush(None)
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            tmp.seek(0)
            report.text = tmp.read().decode("utf-8", errors="replace")


def _channel_order(name: str):
    layer, _, channel = name.rpartition(".")
    rank = "RGBA".index(channel) if channel in ("R", "G", "B", "A") else 4
    return (layer != "", layer, rank, channel)


def read_hdr(path) -> Image:
    """Read a Radiance RGBE (.hdr) image: flat or run-length encoded scanlines, '-Y H +X W' order.

    A pixel (r, g, b, e) with e > 0 is (r, g, b) * 2^(e - 136), divided by the header's
    EXPOSURE; this is Mitsuba's decoding (Radiance itself adds 0.5 to r, g, b).
    FORMAT=32-bit_rle_xyze files give channels X, Y, Z.
    """
    name = os.fspath(path)
    try:
        data = Path(name).read_bytes()
    except OSError as e:
        raise scene_error(name, f"cannot read image: {e.strerror}") from None
    if not data.startswith(b"#?"):
        raise scene_error(name, "not a Radiance file (it does not start with '#?')")
    pos, channels, exposure = 0, None, 1.0
    while True:   # header lines, up to an empty line
        end = data.find(b"\n", pos)
        if end < 0:
            raise scene_error(name, "truncated Radiance header")
        line = data[pos:end].decode("latin-1").strip()
        pos = end + 1
        if not line:
            break
        if line.startswith("FORMAT="):
            formats = {"32-bit_rle_rgbe": ("R", "G", "B"), "32-bit_rle_xyze": ("X", "Y", "Z")}
            channels = formats.get(line[7:])
            if channels is None:
                raise scene_error(name, f"unknown Radiance format {line!r}")
        elif line.startswith("EXPOSURE="):
            try:
                value = float(line[9:])
            except ValueError:
                value = 0.0
            if not (np.isfinite(value) and value > 0):
                raise scene_error(name, f"bad Radiance header line {line[:40]!r} (a positive number)")
            exposure *= value
    end = data.find(b"\n", pos)
    words = data[pos:end if end >= 0 else len(data)].decode("latin-1").split()
    if (len(words) != 4 or words[0] != "-Y" or words[2] != "+X"
            or not all(re.fullmatch("[0-9]+", w) for w in (words[1], words[3]))):
        raise scene_error(name, f"unsupported Radiance resolution line {' '.join(words)[:60]!r} "
                                f"(only '-Y <height> +X <width>')")
    if channels is None:
        raise scene_error(name, "Radiance header has no FORMAT line")
    height, width = int(words[1]), int(words[3])
    if height == 0 or width == 0:
        raise scene_error(name, f"Radiance image of {width} x {height} pixels")
    # A scanline takes 4 bytes per pixel, or run-length encoded at least 4 + 4 * 2 bytes per
    # 127 pixels: refuse sizes the rest of the file cannot hold before allocating them.
    smallest = 4 + 8 * -(-width // 127) if 8 <= width < 0x8000 else 4 * width
    if height * smallest > len(data) - end - 1:
        fit = (len(data) - end - 1) // smallest
        raise scene_error(name, f"file ends in scanline {fit} of {height} (truncated?)")
    rgbe = _decode_rgbe_scanlines(name, data, end + 1, height, width)
    scale = np.where(rgbe[:, :, 3] > 0, np.ldexp(1.0, rgbe[:, :, 3].astype(np.int32) - 136), 0.0) / exposure
    return Image(rgbe[:, :, :3] * scale[:, :, None], channels)


def _decode_rgbe_scanlines(name: str, data: bytes, pos: int, height: int, width: int) -> np.ndarray:
    """(H, W, 4) uint8 RGBE pixels. A run-length scanline starts 2, 2, width >> 8, width & 255
    and stores each of the 4 components as runs (count > 128: count - 128 copies of one byte)
    and literals (count <= 128 bytes)."""
    out = np.empty((height, width, 4), dtype=np.uint8)
    rle_possible = 8 <= width < 0x8000
    for y in range(height):
        head = data[pos:pos + 4]
        if not (rle_possible and len(head) == 4 and head[0] == 2 and head[1] == 2 and not head[2] & 0x80):
            flat = data[pos:pos + 4 * width]
            if len(flat) < 4 * width:
                raise scene_error(name, f"file ends in scanline {y} of {height} (truncated?)")
            out[y] = np.frombuffer(flat, np.uint8).reshape(width, 4)
            pos += 4 * width
            continue
        if (head[2] << 8 | head[3]) != width:
            raise scene_error(name, f"scanline {y} has width {head[2] << 8 | head[3]}, expected {width}")
        pos += 4
        line = bytearray(4 * width)
        for k in range(4):
            x, stop = k * width, (k + 1) * width
            while x < stop:
                if pos >= len(data):
                    raise scene_error(name, f"file ends in scanline {y} of {height} (truncated?)")
                count = data[pos]
                if count > 128:
                    count -= 128
                    if x + count > stop or pos + 1 >= len(data):
                        raise scene_error(name, f"bad run-length data in scanline {y}")
                    line[x:x + count] = data[pos + 1:pos + 2] * count
                    pos += 2
                else:
                    if count == 0 or x + count > stop or pos + 1 + count > len(data):
                        raise scene_error(name, f"bad run-length data in scanline {y}")
                    line[x:x + count] = data[pos + 1:pos + 1 + count]
                    pos += 1 + count
                x += count
        out[y] = np.frombuffer(bytes(line), np.uint8).reshape(4, width).T
    return out
