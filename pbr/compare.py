"""Is a pbr image statistically consistent with a Mitsuba reference render?

Two tests decide; both work in CIE XYZ, where the reference's per-sample variance lives:

1. Mitsuba's per-pixel Z-test, as in its ``src/render/tests/test_renders.py``: with the
   reference variance floored, ``var = max(var_ref, 1e-4)``, each pixel-channel gets
   ``z = |mean - ref| sqrt(spp / var)`` and the two-sided normal p-value; it passes when
   p > alpha = 1 - (1 - 0.01)^(1 / pixel count) (Sidak over pixels, as Mitsuba), and the
   image passes when at least 99.75 % of the pixel-channels pass.
2. Block means, which see a bias too small for any one pixel but spread over many: the
   mean of every channel over each block of a grid (default 8 x 8 blocks) and over the
   whole image, against the reference's, with z = difference / sqrt(se_img^2 + se_ref^2).
   se^2 = (sum of the block's per-sample variances / spp) / pixels^2 for either image
   (pixels independent, as with a box filter); pbr's variances are its own (``moment``
   integrator) when given, else the reference's, both floored at 1e-4 like Mitsuba's.
   Every p must exceed the Sidak-corrected alpha = 0.01 over all (blocks + 1) x 3 tests.

With a filter that has negative lobes (mitchell, catmullrom, lanczos) test 1 is not valid:
Mitsuba's ``moment`` variance m2 - m1² weights the squared deviations by the signed filter
weights w, which cancel at edges, so Mitsuba's own render at another seed fails it in
0.3-0.8 % of pixel-channels. A pixel is then the weighted mean I = Σ w f / Σ w of its
samples, whose variance (delta method, independent samples) is

    Var I ≈ Σ w² (f - I)² / (Σ w)² = s² · Σ w² / (Σ w)²,   s² = Σ w² (f - I)² / Σ w²

(Σ w² / (Σ w)² = 1/spp for the box filter). It treats the samples as independent over the
footprint; with a fixed number per pixel (as both renderers place them) it can only
overestimate (by up to 1.6x next to a Lanczos edge, tests/test_rfilter_reference.py), where
m2 - m1² underestimates by up to 0.6x. pbr measures both factors for its own render
(:func:`pixel_variance`; a second render with the squared filter w², same samples, gives
the Σ w² sums), and test 1 then takes ``z = |mean - ref| / sqrt(V (1 + spp / spp_ref))``
with V = max(s², 1e-4) Σ w² / (Σ w)², the reference's own variance included; the same
alpha and pass fraction.

Reported besides, not tested: relMSE = mean((img - ref)^2 / (ref^2 + 1e-2)) over RGB
pixel-channels, and mean FLIP (flip-evaluator, 'LDR') between the sRGB encodings of the
images clipped to [0, 1].

Mitsuba computes the p-values with float32 erf; here they are float64 (the two differ
only where p is within float32 rounding of alpha).
"""
from __future__ import annotations

import argparse
import math
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import flip_evaluator
import numpy as np
import OpenEXR

from .image import from_srgb, read_exr, to_srgb, write_exr, write_png
from .reference import RGB_TO_XYZ, Reference, ReferenceError, load_reference, rgb_to_xyz

PIXEL_ALPHA = 0.01
PIXEL_PASS_FRACTION = 0.9975
VAR_FLOOR = 1e-4  # Mitsuba's floor on the per-sample variance
BLOCK_ALPHA = 0.01
DEFAULT_BLOCKS = (8, 8)  # rows x columns of the block grid
RELMSE_EPS = 1e-2
SPP_ATTRIBUTE = "pbr_spp"  # EXR header attribute holding an image's samples per pixel
XYZ = "XYZ"


@dataclass
class PixelVariance:
    """The variance of each pixel's estimate, V = sample_var · inv_neff (see the module
    docstring): for images whose pixels are weighted means with signed weights."""
    sample_var: np.ndarray   # (H, W, 3) XYZ: Σ w² (f - I)² / Σ w²
    inv_neff: np.ndarray     # (H, W): Σ w² / (Σ w)², inf where Σ w = 0


def pixel_variance(mean_rgb, weight_sum, sq_mean_rgb, sq_m2_xyz, sq_weight_sum) -> PixelVariance:
    """From a render with filter w (pixel means I in RGB, Σ w) and one of the same samples
    with w² and pbr's ``moment`` channels (m1' = Σ w² f / Σ w² in RGB, m2' = Σ w² f² / Σ w²
    in XYZ, Σ w²): s² = m2' - 2 I m1' + I² (in XYZ), clamped at 0 where rounding makes it
    negative, and Σ w² / (Σ w)²."""
    mu = rgb_to_xyz(mean_rgb)
    m1 = rgb_to_xyz(sq_mean_rgb)
    s2 = np.maximum(np.asarray(sq_m2_xyz, np.float64) - 2.0 * mu * m1 + mu * mu, 0.0)
    w = np.asarray(weight_sum, np.float64)
    w2 = np.asarray(sq_weight_sum, np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_neff = np.where(w != 0, w2 / np.square(w), np.inf)
    return PixelVariance(sample_var=s2, inv_neff=inv_neff)


@dataclass
class ComparisonResult:
    """Outcome of :func:`compare`; ``str()`` gives a readable report."""
    passed: bool
    pixel_fraction: float        # fraction of pixel-channels whose p > pixel_alpha
    pixel_threshold: float       # the fraction needed (0.9975)
    pixel_alpha: float
    pixel_p_min: float
    block_p_min: float           # over the blocks and the whole image
    block_alpha: float
    whole_z: np.ndarray          # (3,) z of the whole-image mean, X Y Z
    whole_rel: np.ndarray        # (3,) image mean / reference mean - 1, X Y Z
    relmse: float
    flip: float | None           # None where it could not be computed (non-finite image)
    spp: int
    reference_spp: int
    messages: list[str] = field(default_factory=list)
    weighted: bool = False       # test 1 used the weighted-mean variance (pixel_var)
    # Per-pixel and per-block data for write_diagnostics().
    pixel_p: np.ndarray = field(default=None, repr=False)       # (H, W, 3), X Y Z
    block_z: np.ndarray = field(default=None, repr=False)       # (rows, cols, 3), X Y Z
    block_rows: np.ndarray = field(default=None, repr=False)    # row edges (rows + 1,)
    block_cols: np.ndarray = field(default=None, repr=False)    # column edges (cols + 1,)
    image_rgb: np.ndarray = field(default=None, repr=False)
    reference_rgb: np.ndarray = field(default=None, repr=False)

    def __str__(self) -> str:
        h, w = self.image_rgb.shape[:2]
        nb = self.block_z.shape[0] * self.block_z.shape[1]
        pixel_test = "weighted-mean variance" if self.weighted else "Mitsuba's"
        lines = [
            f"{'PASS' if self.passed else 'FAIL'}: {w}x{h} image at {self.spp} spp vs reference "
            f"at {self.reference_spp} spp",
            f"  per-pixel Z-test ({pixel_test}): {100 * self.pixel_fraction:.3f} % of pixel-channels "
            f"pass (need {100 * self.pixel_threshold:.2f} %), alpha = {self.pixel_alpha:.3g} "
            f"(Sidak over {h * w} pixels), min p = {self.pixel_p_min:.3g}",
            f"  block means ({self.block_z.shape[0]}x{self.block_z.shape[1]} blocks + whole "
            f"image, XYZ): min p = {self.block_p_min:.3g}, alpha = {self.block_alpha:.3g} "
            f"(Sidak over {3 * (nb + 1)} tests)",
            "  whole image: " + ", ".join(f"{c} {100 * r:+.3f} % (z = {z:+.2f})"
                                          for c, r, z in zip(XYZ, self.whole_rel, self.whole_z)),
            f"  relMSE = {self.relmse:.4g} (eps = {RELMSE_EPS:g}), FLIP = "
            + (f"{self.flip:.4f}" if self.flip is not None else "n/a")
            + " (LDR: sRGB of clip(rgb, 0, 1))",
        ]
        lines += [f"  {m}" for m in self.messages]
        return "\n".join(lines)


def compare(image: np.ndarray, spp: int, reference: Reference | str | os.PathLike,
            image_var: np.ndarray | None = None, blocks: tuple[int, int] = DEFAULT_BLOCKS,
            flip: bool = True, pixel_var: PixelVariance | None = None) -> ComparisonResult:
    """Compare ``image`` (linear RGB, (H, W, 3)) rendered at ``spp`` samples per pixel with
    a reference (a folder or a loaded :class:`pbr.reference.Reference`).

    ``image_var``: the image's own per-sample variance in XYZ, (H, W, 3) (see
    :func:`xyz_variance_bound` for RGB moments); used by the block test only.
    ``pixel_var``: the variance of the image's pixel estimates (:func:`pixel_variance`); test
    1 then uses it instead of the reference's variance / spp (filters with negative lobes).
    """
    ref = reference if isinstance(reference, Reference) else load_reference(reference)
    ref_spp = reference_spp(ref)
    rgb = np.asarray(image, dtype=np.float64)
    _check_inputs(rgb, spp, ref, image_var)
    messages: list[str] = []
    finite = _check_finite(rgb, "image", "RGB", messages)
    ref_var = np.maximum(ref.var_xyz, VAR_FLOOR)
    if image_var is not None:
        image_var = np.asarray(image_var, dtype=np.float64)
        finite &= _check_finite(image_var, "image variance", XYZ, messages)
        image_var = np.maximum(image_var, VAR_FLOOR)
    xyz = rgb_to_xyz(rgb)

    # 1. Mitsuba's per-pixel Z-test, or the same with the weighted-mean variance.
    h, w = rgb.shape[:2]
    if pixel_var is None:
        pixel_p = two_sided_p(np.abs(xyz - ref.mean_xyz) * np.sqrt(spp / ref_var))
    else:
        if (np.shape(pixel_var.sample_var) != rgb.shape
                or np.shape(pixel_var.inv_neff) != rgb.shape[:2]):
            raise ValueError(f"compare: pixel_var has shapes {np.shape(pixel_var.sample_var)}, "
                             f"{np.shape(pixel_var.inv_neff)}; the image {rgb.shape}")
        finite &= _check_finite(pixel_var.sample_var, "pixel variance", XYZ, messages)
        var_mean = (np.maximum(pixel_var.sample_var, VAR_FLOOR) * pixel_var.inv_neff[..., None]
                    * (1.0 + spp / ref_spp))
        pixel_p = two_sided_p(np.abs(xyz - ref.mean_xyz) / np.sqrt(var_mean))
    pixel_alpha = sidak(PIXEL_ALPHA, h * w)
    pixel_ok = pixel_p > pixel_alpha  # NaN fails
    pixel_fraction = float(np.mean(pixel_ok))
    if pixel_fraction < PIXEL_PASS_FRACTION:
        messages.append(f"per-pixel Z-test failed: {np.count_nonzero(~pixel_ok)} of {pixel_ok.size} "
                        f"pixel-channels reject (allowed: {1 - PIXEL_PASS_FRACTION:.2%})")

    # 2. Block and whole-image means.
    grid = (min(blocks[0], h), min(blocks[1], w))
    rows = np.linspace(0, h, grid[0] + 1).round().astype(int)
    cols = np.linspace(0, w, grid[1] + 1).round().astype(int)
    # pbr's own variance estimate, but never below the reference's: with heavy-tailed
    # estimators (Russian roulette) a block's sample variance is low exactly when its sample
    # mean is low, which would inflate |z|; the 16k-spp reference variance is the better
    # estimate wherever pbr's estimator is no noisier than Mitsuba's.
    var_img = ref_var if image_var is None else np.maximum(image_var, ref_var)
    block_z = _block_z(xyz, ref.mean_xyz, var_img / spp, ref_var / ref_spp, rows, cols)
    whole_z = _block_z(xyz, ref.mean_xyz, var_img / spp, ref_var / ref_spp,
                       np.array([0, h]), np.array([0, w]))[0, 0]
    block_p, whole_p = two_sided_p(block_z), two_sided_p(whole_z)
    block_alpha = sidak(BLOCK_ALPHA, 3 * (block_z.shape[0] * block_z.shape[1] + 1))
    messages += _block_failures(block_z, block_p, block_alpha, rows, cols)
    with np.errstate(divide="ignore", invalid="ignore"):  # a black reference: inf / nan
        whole_rel = xyz.mean(axis=(0, 1)) / ref.mean_xyz.mean(axis=(0, 1)) - 1
    for c in range(3):
        if not whole_p[c] > block_alpha:
            messages.append(f"whole image {XYZ[c]}: mean off by {100 * whole_rel[c]:+.3f} % "
                            f"(z = {whole_z[c]:+.2f}, p = {whole_p[c]:.3g})")
    blocks_ok = bool(np.all(block_p > block_alpha) and np.all(whole_p > block_alpha))

    # 3. Informational error metrics.
    relmse = float(np.mean((rgb - ref.mean_rgb) ** 2 / (ref.mean_rgb ** 2 + RELMSE_EPS)))
    flip_mean = None
    if flip and finite:
        flip_mean = float(_flip(ref.mean_rgb, rgb, magma=False)[1])

    return ComparisonResult(
        passed=bool(finite and pixel_fraction >= PIXEL_PASS_FRACTION and blocks_ok),
        pixel_fraction=pixel_fraction, pixel_threshold=PIXEL_PASS_FRACTION,
        pixel_alpha=pixel_alpha, pixel_p_min=float(np.min(pixel_p)),  # NaN if any is
        block_p_min=float(np.min(np.concatenate([block_p.ravel(), whole_p]))),
        block_alpha=block_alpha, whole_z=whole_z, whole_rel=whole_rel, relmse=relmse,
        flip=flip_mean, spp=int(spp), reference_spp=ref_spp, messages=messages,
        weighted=pixel_var is not None,
        pixel_p=pixel_p, block_z=block_z, block_rows=rows, block_cols=cols,
        image_rgb=rgb, reference_rgb=ref.mean_rgb)


def _check_inputs(rgb: np.ndarray, spp, ref: Reference, image_var) -> None:
    """Raise ValueError for malformed arguments (non-finite image pixels are a failed
    comparison, not an error)."""
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"compare: image must be (height, width, 3) RGB, got shape {rgb.shape}")
    if rgb.shape != ref.mean_rgb.shape:
        raise ValueError(f"compare: image is {rgb.shape[1]}x{rgb.shape[0]} but the reference is "
                         f"{ref.mean_rgb.shape[1]}x{ref.mean_rgb.shape[0]}")
    if image_var is not None and np.shape(image_var) != rgb.shape:
        raise ValueError(f"compare: image_var has shape {np.shape(image_var)}, the image {rgb.shape}")
    if isinstance(spp, bool) or not isinstance(spp, (int, np.integer)) or spp < 1:
        raise ValueError(f"compare: spp must be a positive integer, got {spp!r}")
    for name, arr in (("reference mean", ref.mean_rgb), ("reference variance", ref.var_xyz)):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"compare: {name} has {np.count_nonzero(~np.isfinite(arr))} "
                             f"non-finite values")


def reference_spp(ref: Reference) -> int:
    """The reference's samples per pixel, from its meta.json."""
    spp = ref.meta.get("spp")
    if isinstance(spp, bool) or not isinstance(spp, int) or spp < 1:
        raise ReferenceError(f"reference meta.json: 'spp' must be a positive integer, got {spp!r}")
    return spp


def sidak(alpha: float, tests: int) -> float:
    """Per-test level giving family-wise level ``alpha`` over ``tests`` independent tests."""
    return 1.0 - (1.0 - alpha) ** (1.0 / tests)


_erfc = np.vectorize(math.erfc, otypes=[np.float64])


def two_sided_p(z: np.ndarray) -> np.ndarray:
    """P(|N(0, 1)| >= |z|) = erfc(|z| / sqrt 2); NaN stays NaN."""
    return _erfc(np.abs(np.asarray(z, dtype=np.float64)) / math.sqrt(2.0))


def xyz_variance_bound(var_rgb: np.ndarray) -> np.ndarray:
    """Per-sample XYZ variance from per-channel RGB variances, (..., 3).

    The RGB covariances are unknown; sigma_X <= sum_j |M_Xj| sigma_j (Cauchy-Schwarz), with
    equality when the channels are perfectly correlated, as they nearly are in renders.
    """
    sigma = np.sqrt(np.maximum(np.asarray(var_rgb, dtype=np.float64), 0.0))
    return (sigma @ np.abs(RGB_TO_XYZ).T) ** 2


def _check_finite(arr: np.ndarray, name: str, channels: str, messages: list[str]) -> bool:
    bad = ~np.isfinite(arr)
    if not bad.any():
        return True
    y, x, c = np.argwhere(bad)[0]
    messages.append(f"{name} has {np.count_nonzero(bad)} non-finite values (NaN or inf), "
                    f"first at pixel x={x}, y={y}, channel {channels[c]}: {arr[y, x, c]}")
    return False


def _block_sums(a: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    return np.add.reduceat(np.add.reduceat(a, rows[:-1], axis=0), cols[:-1], axis=1)


def _block_z(img, ref, var_mean_img, var_mean_ref, rows, cols) -> np.ndarray:
    """z of each block's mean difference; var_mean_* are the variances of the pixel means."""
    n = np.outer(np.diff(rows), np.diff(cols))[..., None]
    diff = _block_sums(img - ref, rows, cols) / n
    se2 = _block_sums(var_mean_img + var_mean_ref, rows, cols) / n ** 2
    return diff / np.sqrt(se2)


def _block_failures(z, p, alpha, rows, cols, shown=5) -> list[str]:
    failed = np.argwhere(~(p > alpha))
    if failed.size == 0:
        return []
    order = np.argsort(-np.nan_to_num(np.abs(z[tuple(failed.T)]), nan=np.inf))
    out = [f"block test failed in {len(failed)} block-channels"]
    for i, j, c in failed[order[:shown]]:
        out.append(f"  block rows {rows[i]}-{rows[i + 1] - 1}, cols {cols[j]}-{cols[j + 1] - 1}, "
                   f"{XYZ[c]}: z = {z[i, j, c]:+.2f} (p = {p[i, j, c]:.3g})")
    return out


# ---------------------------------------------------------------------------------------------
# Images: sRGB encoding, FLIP, EXR/PNG files
# ---------------------------------------------------------------------------------------------

def _ldr(linear: np.ndarray) -> np.ndarray:
    """The sRGB encoding of linear values clipped to [0, 1], as float32."""
    return to_srgb(np.clip(linear, 0.0, 1.0)).astype(np.float32)


def _flip(reference_rgb, test_rgb, magma: bool):
    """(error map, mean) of FLIP between the sRGB-encoded LDR images."""
    error_map, mean, _ = flip_evaluator.evaluate(
        _ldr(reference_rgb), _ldr(test_rgb), "LDR", inputsRGB=True, applyMagma=magma,
        computeMeanError=True)
    return error_map, mean


def write_diagnostics(result: ComparisonResult, out_dir: str | os.PathLike) -> list[Path]:
    """Write images locating the failures into ``out_dir``; returns the paths written.

    error.{exr,png}: the image at 25 % brightness, pixels failing the Z-test in red.
    pvalue.{exr,png}: per-pixel p (X, Y, Z); the PNG shows the lowest p as grey
    log10(p) / log10(alpha), white at alpha and below. blocks.{exr,png}: each block's
    |z| (X, Y, Z); the PNG shows the largest over channels / z at alpha, clipped at 1.
    flip.png: FLIP's error map (magma), when the image is finite.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []

    failing = ~np.all(result.pixel_p > result.pixel_alpha, axis=2)
    error = 0.25 * np.nan_to_num(result.image_rgb)
    error[failing] = (1.0, 0.0, 0.0)

    p = np.nan_to_num(result.pixel_p, nan=0.0)
    shade = np.log10(np.maximum(p.min(axis=2), 1e-300)) / math.log10(result.pixel_alpha)

    rows, cols = np.diff(result.block_rows), np.diff(result.block_cols)
    block_z = np.repeat(np.repeat(np.abs(result.block_z), rows, axis=0), cols, axis=1)
    block_z = np.nan_to_num(block_z, nan=1e30, posinf=1e30)
    block_shade = block_z.max(axis=2) / _z_at(result.block_alpha)

    # PNGs get linear values: from_srgb() makes the stored 8-bit value the shade itself.
    files = {"error.exr": (error, "RGB"), "error.png": (error, "RGB"),
             "pvalue.exr": (p, XYZ), "pvalue.png": (from_srgb(np.clip(shade, 0, 1)), "Y"),
             "blocks.exr": (block_z, XYZ), "blocks.png": (from_srgb(np.clip(block_shade, 0, 1)), "Y")}
    if np.all(np.isfinite(result.image_rgb)):
        flip_map = _flip(result.reference_rgb, result.image_rgb, magma=True)[0]
        files["flip.png"] = (from_srgb(flip_map), "RGB")
    written = []
    for name, (data, channels) in files.items():
        path = out / name
        if name.endswith(".exr"):
            write_exr(path, data, tuple(channels))
        else:
            write_png(path, data if data.ndim == 3 else data[..., None])
        written.append(path)
    return written


def _z_at(alpha: float) -> float:
    """The |z| whose two-sided p is alpha (bisection on erfc)."""
    lo, hi = 0.0, 40.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if math.erfc(mid / math.sqrt(2.0)) > alpha else (lo, mid)
    return 0.5 * (lo + hi)


# ---------------------------------------------------------------------------------------------
# `pbr compare`
# ---------------------------------------------------------------------------------------------

def read_image_for_compare(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray | None, int | None]:
    """(RGB (H, W, 3), XYZ per-sample variance or None, spp or None) of a pbr EXR.

    The variance comes from 'm2.R', 'm2.G', 'm2.B' channels (pbr's ``moment`` integrator:
    per-sample variance = m2 - mean^2) via :func:`xyz_variance_bound`; spp from the
    header attribute 'pbr_spp'.
    """
    image = read_exr(path)
    missing = [c for c in "RGB" if c not in image.channels]
    if missing:
        raise ValueError(f"{os.fspath(path)}: channel(s) {', '.join(missing)} missing; it has "
                         f"{', '.join(image.channels)}")
    rgb = image.rgb().array.astype(np.float64)
    var = None
    if all(f"m2.{c}" in image.channels for c in "RGB"):
        m2 = image.rgb("m2").array.astype(np.float64)
        var = xyz_variance_bound(m2 - rgb ** 2)
    return rgb, var, _header_spp(path)


def _header_spp(path: str | os.PathLike) -> int | None:
    """The EXR header attribute 'pbr_spp', or None."""
    with OpenEXR.File(os.fspath(path), header_only=True) as f:
        spp = f.header().get(SPP_ATTRIBUTE)
    if spp is not None and (isinstance(spp, bool) or not isinstance(spp, (int, np.integer)) or spp < 1):
        raise ValueError(f"{os.fspath(path)}: header attribute '{SPP_ATTRIBUTE}' must be a "
                         f"positive integer, got {spp!r}")
    return None if spp is None else int(spp)


def main_compare(argv: Sequence[str] | None = None) -> int:
    """``pbr compare IMAGE.exr REFERENCE_DIR [--spp N] [--out DIR] [--blocks R C] [--no-flip]``.

    Exit status 0 when the image passes, 1 when it fails (diagnostics are written), 2 on
    bad input.
    """
    parser = argparse.ArgumentParser(
        prog="pbr compare", description="Test a pbr render against a Mitsuba reference.")
    parser.add_argument("image", help="pbr EXR (channels R, G, B; optional m2.R, m2.G, m2.B)")
    parser.add_argument("reference_dir", help="folder with reference.exr, reference_var.exr, meta.json")
    parser.add_argument("--spp", type=int, help=f"samples per pixel of IMAGE (default: its "
                                                f"'{SPP_ATTRIBUTE}' header attribute)")
    parser.add_argument("--out", help="where diagnostics go on failure (default: IMAGE_compare/)")
    parser.add_argument("--blocks", type=int, nargs=2, metavar=("ROWS", "COLS"),
                        default=DEFAULT_BLOCKS, help="block grid of the block test (default 8 8)")
    parser.add_argument("--no-flip", action="store_true", help="skip the FLIP metric")
    args = parser.parse_args(argv)
    if args.spp is not None and args.spp < 1:
        parser.error(f"--spp must be a positive integer, got {args.spp}")
    if min(args.blocks) < 1:
        parser.error(f"--blocks must be positive, got {args.blocks}")
    try:
        rgb, var, header_spp = read_image_for_compare(args.image)
        spp = args.spp if args.spp is not None else header_spp
        if spp is None:
            raise ValueError(f"{args.image} has no '{SPP_ATTRIBUTE}' header attribute: pass --spp")
        result = compare(rgb, spp, args.reference_dir, image_var=var, blocks=tuple(args.blocks),
                         flip=not args.no_flip)
    except (ValueError, FileNotFoundError) as e:  # ReferenceError is a ValueError
        print(f"pbr compare: error: {e}", file=sys.stderr)
        return 2
    print(result)
    if result.passed:
        return 0
    out = Path(args.out) if args.out else Path(args.image).with_suffix("").with_name(
        Path(args.image).stem + "_compare")
    for path in write_diagnostics(result, out):
        print(f"wrote {path}")
    return 1
