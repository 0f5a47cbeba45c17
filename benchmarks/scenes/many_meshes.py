"""The cubes of many_meshes.xml: 1000 separate `cube` meshes scattered on the floor.

Each cube has half-size in [0.04, 0.12], a random turn about the vertical axis, rests on
the floor (y = 0) and takes one of four diffuse BSDFs declared in many_meshes.xml (ids
c0..c3). Positions are seeded, so the file is the same on every machine.

    python -m benchmarks.scenes.many_meshes    # -> benchmarks/results/cache/many_meshes_cubes.xml
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ._common import cache_path, fmt, is_fresh, write_xml

COUNT = 1000
EXTENT = 2.0                # cubes lie in [-EXTENT, EXTENT]^2
FILE = "many_meshes_cubes.xml"


def cubes(count: int = COUNT, seed: int = 7) -> list[str]:
    rng = np.random.default_rng(seed)
    half = rng.uniform(0.04, 0.12, count)
    xz = rng.uniform(-EXTENT, EXTENT, (count, 2))
    angle = rng.uniform(0.0, 90.0, count)
    bsdf = rng.integers(0, 4, count)
    lines = []
    for k in range(count):
        lines += ['<shape type="cube">',
                  '    <transform name="to_world">',
                  f'        <scale value="{half[k]:.7g}"/>',
                  f'        <rotate y="1" angle="{angle[k]:.7g}"/>',
                  f'        <translate value="{fmt((xz[k, 0], half[k], xz[k, 1]))}"/>',
                  '    </transform>',
                  f'    <ref id="c{bsdf[k]}"/>',
                  '</shape>']
    return lines


def ensure() -> Path:
    """The generated XML, written if missing or older than this script."""
    path = cache_path(FILE)
    if not is_fresh(path, Path(__file__).name):
        write_xml(path, f"{COUNT} cubes, written by benchmarks/scenes/many_meshes.py", cubes())
    return path


if __name__ == "__main__":
    print(ensure())
