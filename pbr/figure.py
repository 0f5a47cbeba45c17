"""Side-by-side figure of a reference scene: pbr | Mitsuba | error, with the test statistics."""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from .image import to_srgb
from .reference import REFERENCE_SCENES, load_reference, rgb_to_xyz


def comparison_figure(name: str, spp: int = 256, seed: int = 0, out: str | None = None) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import pbr
    from .compare import compare
    folder = REFERENCE_SCENES / name
    scene = pbr.load_file(str(folder / "scene.xml"))
    img = np.asarray(pbr.render(scene, spp=spp, seed=seed), dtype=np.float64)[..., :3]
    ref = load_reference(folder)
    result = compare(img, spp, ref)
    # per-pixel z of the luminance Y against the reference's per-sample variance
    z = (rgb_to_xyz(img)[..., 1] - ref.mean_xyz[..., 1]) * np.sqrt(spp / np.maximum(ref.var_xyz[..., 1], 1e-4))

    fig, ax = plt.subplots(1, 3, figsize=(10.5, 3.9), constrained_layout=True)
    ax[0].imshow(np.clip(to_srgb(np.clip(img, 0, 1)), 0, 1))
    ax[0].set_title(f"pbr, {spp} spp")
    ax[1].imshow(np.clip(to_srgb(np.clip(ref.mean_rgb, 0, 1)), 0, 1))
    ax[1].set_title(f"Mitsuba {ref.meta.get('mitsuba_version', '?')}, {ref.meta['spp']} spp")
    im = ax[2].imshow(z, cmap="coolwarm", vmin=-4, vmax=4)
    ax[2].set_title("z-score of luminance")
    fig.colorbar(im, ax=ax[2], shrink=0.8)
    for a in ax:
        a.set_axis_off()
    fig.suptitle(f"{name}: {'PASS' if result.passed else 'FAIL'} — {100 * result.pixel_fraction:.2f} % pixels pass, "
                 f"relMSE {result.relmse:.2e}, FLIP {result.flip:.3f}", fontsize=10)
    path = Path(out) if out else folder / "comparison.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main_figure(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="pbr figure", description=__doc__)
    ap.add_argument("--scene", default="cbox", help="reference scene name (default: cbox)")
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("-o", "--output", help="PNG path (default: reference_scenes/<scene>/comparison.png)")
    args = ap.parse_args(argv)
    print(comparison_figure(args.scene, args.spp, args.seed, args.output))
    return 0
