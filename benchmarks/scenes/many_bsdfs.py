"""The spheres of many_bsdfs.xml: 1000 spheres on a 40 x 25 grid, each with a BSDF of its own.

Every sphere declares its BSDF inline, so the scene holds 1000 BSDF instances of three kinds
with distinct parameters: 500 ``diffuse`` (reflectance of a hue that turns with the index),
250 ``roughplastic`` (GGX, a diffuse colour of its own, alpha one of ten levels in
[0.05, 0.5]) and 250 ``roughconductor`` (Beckmann, alpha in [0.05, 0.5], one of four
measured metals), shuffled over the grid. The plastics' roughness takes ten levels only
because pbr's roughplastic tabulates its coating's transmittance per (alpha, eta) when the
scene loads (0.1 s to 0.2 s a table, cached by value): 250 levels would add 25 s to 50 s to
every load. Radii and parameters are seeded, so the file is the same on every machine.
pbr dispatches per BSDF kind (its parameters gathered per lane); Mitsuba calls each
instance's virtual methods: this scene measures the two against each other.

    python -m benchmarks.scenes.many_bsdfs     # -> benchmarks/results/cache/many_bsdfs_spheres.xml
"""
from __future__ import annotations

import colorsys
from pathlib import Path

import numpy as np

from ._common import cache_path, fmt, is_fresh, write_xml

COLUMNS, ROWS = 40, 25      # 1000 spheres
SPACING = 0.1               # grid pitch; the grid spans [-2, 2] x [-1.25, 1.25]
METALS = ("Au", "Cu", "Al", "Ag")
FILE = "many_bsdfs_spheres.xml"


def bsdf(k: int, kind: int, rng: np.random.Generator) -> list[str]:
    """The inline BSDF of sphere k: kind 0 diffuse, 1 roughplastic, 2 roughconductor."""
    rgb = colorsys.hsv_to_rgb((k * 0.618034) % 1.0, rng.uniform(0.3, 0.9), rng.uniform(0.5, 0.9))
    alpha = rng.uniform(0.05, 0.5)
    if kind == 0:
        return ['<bsdf type="diffuse">', f'    <rgb name="reflectance" value="{fmt(rgb)}"/>', '</bsdf>']
    if kind == 1:
        level = 0.05 * (1 + k % 10)                          # ten levels 0.05 .. 0.5
        return ['<bsdf type="roughplastic">', '    <string name="distribution" value="ggx"/>',
                f'    <float name="alpha" value="{level:.7g}"/>',
                f'    <rgb name="diffuse_reflectance" value="{fmt(rgb)}"/>', '</bsdf>']
    return ['<bsdf type="roughconductor">', f'    <string name="material" value="{METALS[k % 4]}"/>',
            f'    <float name="alpha" value="{alpha:.7g}"/>', '</bsdf>']


def spheres(seed: int = 11) -> list[str]:
    rng = np.random.default_rng(seed)
    count = COLUMNS * ROWS
    kinds = rng.permutation(np.repeat([0, 0, 1, 2], count // 4))
    radius = rng.uniform(0.03, 0.048, count)
    lines = []
    for k in range(count):
        i, j = k % COLUMNS, k // COLUMNS
        x = (i - (COLUMNS - 1) / 2) * SPACING
        z = (j - (ROWS - 1) / 2) * SPACING
        lines += ['<shape type="sphere">',
                  f'    <point name="center" value="{fmt((x, radius[k], z))}"/>',
                  f'    <float name="radius" value="{radius[k]:.7g}"/>',
                  *("    " + line for line in bsdf(k, kinds[k], rng)),
                  '</shape>']
    return lines


def ensure() -> Path:
    """The generated XML, written if missing or older than this script."""
    path = cache_path(FILE)
    if not is_fresh(path, Path(__file__).name):
        write_xml(path, f"{COLUMNS * ROWS} spheres with their own BSDFs, written by "
                        "benchmarks/scenes/many_bsdfs.py", spheres())
    return path


if __name__ == "__main__":
    print(ensure())
