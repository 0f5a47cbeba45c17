"""The emitters of many_triangles_1k.xml and many_triangles_10k.xml: 1000 or 10 000 small
emissive triangles, scattered in the air over a floor, in 10 meshes of different radiance.

Each triangle is its own light for the power and BVH emitter samplers (10 emitters: the
default is the light BVH). Triangles have edges of about 0.02 to 0.2 (log-uniform, smaller
for 10 000 so that the total area is similar), random orientations and centres in
[-3, 3] × [0.2, 2.4] × [-3, 3]; mesh k has radiance 4·1.5^k in a hue of its own, so the
meshes' powers span a factor of 38 and Mitsuba's uniform choice (by emitter, then by area)
differs from the power choice. Seeded: the same files on every machine.

    python -m benchmarks.scenes.many_triangles   # -> benchmarks/results/cache/many_triangles_*
"""
from __future__ import annotations

import colorsys
from pathlib import Path

import numpy as np

from pbr.io import MeshData, write_ply

from ._common import cache_path, fmt, is_fresh, write_xml

COUNTS = {"1k": 1000, "10k": 10_000}
MESHES = 10


def triangles(count: int, seed: int = 20):
    """(positions (3·count, 3), mesh index per triangle)."""
    rng = np.random.default_rng(seed)
    scale = 1.0 if count <= 1000 else (1000 / count) ** 0.5       # similar total area
    size = scale * np.exp(rng.uniform(np.log(0.02), np.log(0.2), count))
    centre = np.stack([rng.uniform(-3, 3, count), rng.uniform(0.2, 2.4, count), rng.uniform(-3, 3, count)], 1)
    corners = centre[:, None, :] + size[:, None, None] * rng.normal(size=(count, 3, 3))
    return corners.reshape(-1, 3).astype(np.float32), rng.integers(0, MESHES, count)


def lights(name: str, count: int) -> list[str]:
    positions, mesh = triangles(count)
    lines = []
    for k in range(MESHES):
        idx = np.flatnonzero(mesh == k)
        faces = np.arange(3 * len(idx), dtype=np.uint32).reshape(-1, 3)
        pos = positions.reshape(-1, 3, 3)[idx].reshape(-1, 3)
        ply = cache_path(f"many_triangles_{name}_{k}.ply")
        write_ply(ply, MeshData(pos, faces, None, None, ply.name))
        rgb = [4.0 * 1.5 ** k * c for c in colorsys.hsv_to_rgb(k / MESHES, 0.5, 1.0)]
        lines += ['<shape type="ply">',
                  f'    <string name="filename" value="../results/cache/{ply.name}"/>',   # from scenes/
                  '    <emitter type="area">',
                  f'        <rgb name="radiance" value="{fmt(rgb)}"/>',
                  '    </emitter>',
                  '</shape>']
    return lines


def ensure() -> Path:
    """The generated XML and meshes of both sizes, written if missing or older than this script;
    -> the 1k lights' XML."""
    paths = {}
    for name, count in COUNTS.items():
        path = paths[name] = cache_path(f"many_triangles_{name}_lights.xml")
        if not is_fresh(path, Path(__file__).name):
            write_xml(path, f"{count} emissive triangles in {MESHES} meshes, written by "
                            f"benchmarks/scenes/many_triangles.py", lights(name, count))
    return paths["1k"]


if __name__ == "__main__":
    print(ensure())
