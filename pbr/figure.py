"""Figures of reference scenes: pbr | Mitsuba | error, with the test statistics.

* one scene (``pbr figure --scene NAME``): a row of three panels, written to
  ``reference_scenes/NAME/comparison.png``;
* several scenes (``pbr figure --scenes 'bsdf_*' tex_* material_preview``, names or shell-style
  patterns over the reference scene folders): one such row per scene, written to
  ``reference_scenes/materials_comparison.png``.

The error panel is the per-pixel z-score of the luminance Y, (Y_pbr − Y_ref) · sqrt(spp / σ²_ref),
σ²_ref the reference's per-sample variance floored at 1e-4 as in the Z-test (pbr.compare); the
title of each row gives the outcome of pbr.compare for that render.
"""
from __future__ import annotations

import argparse
import fnmatch
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

import pbr
from .compare import VAR_FLOOR, compare
from .image import to_srgb
from .reference import REFERENCE_SCENES, load_reference, rgb_to_xyz, scenes_with_reference

Z_RANGE = 4.0                   # colour scale of the z-score panels: [-4, 4]
GRID_FILE = "materials_comparison.png"


@dataclass
class Row:
    name: str
    image: np.ndarray           # pbr's mean, linear RGB (H, W, 3)
    reference: object           # pbr.reference.Reference
    z: np.ndarray               # luminance z-score (H, W)
    result: object              # pbr.compare.ComparisonResult
    spp: int


def render_row(name: str, spp: int, seed: int) -> Row:
    """Render reference scene ``name`` with pbr and compare it with its Mitsuba reference."""
    folder = REFERENCE_SCENES / name
    scene = pbr.load_file(str(folder / "scene.xml"))
    img = np.asarray(pbr.render(scene, spp=spp, seed=seed), dtype=np.float64)[..., :3]
    ref = load_reference(folder)
    return Row(name, img, ref, luminance_z(img, spp, ref), compare(img, spp, ref), spp)


def luminance_z(image_rgb: np.ndarray, spp: int, ref) -> np.ndarray:
    """Per-pixel z of the luminance, (Y − Y_ref) · sqrt(spp / max(σ²_ref, VAR_FLOOR)): the
    error panel (noise alone gives |z| ≲ 3 almost everywhere)."""
    var_y = np.maximum(ref.var_xyz[..., 1], VAR_FLOOR)
    return (rgb_to_xyz(image_rgb)[..., 1] - ref.mean_xyz[..., 1]) * np.sqrt(spp / var_y)


def _display(rgb: np.ndarray) -> np.ndarray:
    """sRGB encoding of linear RGB clipped to [0, 1] (what the PNG panels show)."""
    return np.clip(to_srgb(np.clip(rgb, 0.0, 1.0)), 0.0, 1.0)


def _summary(row: Row) -> str:
    r = row.result
    return (f"{'PASS' if r.passed else 'FAIL'}: {100 * r.pixel_fraction:.2f} % pixels pass, "
            f"relMSE {r.relmse:.2e}, FLIP {r.flip:.3f}")


def _draw_row(ax, row: Row, titles: bool):
    ax[0].imshow(_display(row.image), interpolation="nearest")
    ax[1].imshow(_display(row.reference.mean_rgb), interpolation="nearest")
    im = ax[2].imshow(row.z, cmap="coolwarm", vmin=-Z_RANGE, vmax=Z_RANGE, interpolation="nearest")
    if titles:
        ax[0].set_title(f"pbr, {row.spp} spp", fontsize=9)
        meta = row.reference.meta
        who = (f"pbr {meta['pbr_version']} (reference)" if meta.get("renderer") == "pbr"
               else f"Mitsuba {meta.get('mitsuba_version', '?')}")
        ax[1].set_title(f"{who}, {meta['spp']} spp", fontsize=9)
        ax[2].set_title("z-score of luminance", fontsize=9)
    for a in ax:
        a.set_xticks([])
        a.set_yticks([])
    return im


def comparison_figure(name: str, spp: int = 256, seed: int = 0, out: str | None = None) -> Path:
    """pbr | Mitsuba | z-score of one reference scene; returns the PNG's path."""
    import matplotlib  # optional dependency: matplotlib (the test extra)
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    row = render_row(name, spp, seed)
    fig, ax = plt.subplots(1, 3, figsize=(10.5, 3.9), constrained_layout=True)
    im = _draw_row(ax, row, titles=True)
    fig.colorbar(im, ax=ax[2], shrink=0.8)
    fig.suptitle(f"{name}: {_summary(row)}", fontsize=10)
    path = Path(out) if out else REFERENCE_SCENES / name / "comparison.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def resolve_scenes(patterns: Sequence[str]) -> list[str]:
    """Reference scenes (folders with a reference) matching names or fnmatch patterns, in the
    order of the patterns, each once. A pattern that matches nothing is an error."""
    available = scenes_with_reference()
    chosen: list[str] = []
    for pattern in patterns:
        hits = [n for n in available if fnmatch.fnmatchcase(n, pattern)]
        if not hits:
            raise ValueError(f"pbr figure: no reference scene matches {pattern!r} "
                             f"(scenes with a reference: {', '.join(available)})")
        chosen += [n for n in hits if n not in chosen]
    return chosen


def grid_figure(names: Sequence[str], spp: int = 256, seed: int = 0, out: str | None = None,
                columns: int | None = None) -> Path:
    """pbr | Mitsuba | z-score triplets, one per scene, laid out ``columns`` triplets wide
    (default: 2 from four scenes on); returns the PNG's path."""
    import matplotlib  # optional dependency: matplotlib (the test extra)
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [render_row(n, spp, seed) for n in names]
    columns = columns or (1 if len(rows) < 4 else 2)
    lines = [rows[k:k + columns] for k in range(0, len(rows), columns)]
    aspects = [max(r.image.shape[0] / r.image.shape[1] for r in line) for line in lines]
    panel = 2.2                                       # inches per panel width
    fig, axes = plt.subplots(len(lines), 3 * columns, squeeze=False,
                             figsize=(3 * columns * panel, 0.9 + sum(panel * a + 0.3 for a in aspects)),
                             gridspec_kw={"height_ratios": aspects, "wspace": 0.04, "hspace": 0.25},
                             constrained_layout=True)
    im = None
    for i, line in enumerate(lines):
        for j in range(columns):
            ax = axes[i, 3 * j:3 * j + 3]
            if j >= len(line):
                for a in ax:
                    a.set_axis_off()
                continue
            row = line[j]
            im = _draw_row(ax, row, titles=(i == 0))
            ax[0].set_ylabel(row.name, fontsize=9)
            ax[1].set_xlabel(_summary(row), fontsize=7.5)
    fig.colorbar(im, ax=axes, shrink=0.4, location="bottom", label="z-score of luminance (pbr − Mitsuba)")
    path = Path(out) if out else REFERENCE_SCENES / GRID_FILE
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def main_figure(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="pbr figure", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    which = ap.add_mutually_exclusive_group()
    which.add_argument("--scene", help="one reference scene (default: cbox)")
    which.add_argument("--scenes", nargs="+", metavar="PATTERN",
                       help="several scenes, one row each (names or shell patterns, e.g. 'bsdf_*')")
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--columns", type=int, help="scenes side by side with --scenes (default 1, or 2 from four on)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("-o", "--output", help="PNG path (default: reference_scenes/<scene>/comparison.png, "
                                           f"or reference_scenes/{GRID_FILE} with --scenes)")
    args = ap.parse_args(argv)
    if args.spp < 1:
        ap.error(f"--spp must be positive, got {args.spp}")
    if args.columns is not None and args.columns < 1:
        ap.error(f"--columns must be positive, got {args.columns}")
    if args.scenes:
        try:
            names = resolve_scenes(args.scenes)
        except ValueError as e:
            ap.error(str(e))
        print(grid_figure(names, args.spp, args.seed, args.output, args.columns))
    else:
        print(comparison_figure(args.scene or "cbox", args.spp, args.seed, args.output))
    return 0
