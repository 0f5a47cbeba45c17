"""The 1 M-triangle terrain of mesh_1m.xml: a 708 x 708-cell height field, 1 002 528 triangles.

Height z = 0.15 sin(3x) cos(2y) + uniform noise of amplitude 0.005 over [-1, 1]^2: smooth hills
for the light to shade, with per-vertex jitter so that no two triangles are coplanar and the
BVH cannot merge them. No normals are stored: both renderers compute angle-weighted vertex
normals. Written as binary PLY on first use:

    python -m benchmarks.scenes.mesh_1m        # -> benchmarks/results/cache/mesh_1m.ply
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from pbr.io import MeshData, generate, write_ply

from ._common import cache_path, is_fresh

CELLS = 708                 # 2 CELLS^2 = 1 002 528 triangles
FILE = "mesh_1m.ply"


def terrain(cells: int = CELLS) -> MeshData:
    grid = generate.displaced_grid(cells, amplitude=0.005, seed=1)
    x, y = grid.positions[:, 0], grid.positions[:, 1]
    positions = grid.positions.copy()
    positions[:, 2] += 0.15 * np.sin(3 * x) * np.cos(2 * y)
    return MeshData(positions=positions, faces=grid.faces, normals=None, uvs=grid.uvs,
                    name="mesh_1m terrain").validate()


def ensure() -> Path:
    """The PLY file, generated if missing or older than this script."""
    path = cache_path(FILE)
    if not is_fresh(path, Path(__file__).name):
        write_ply(path, terrain())
    return path


if __name__ == "__main__":
    print(ensure())
