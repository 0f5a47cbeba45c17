"""Generate this scene's patch files and, from them, the meshes Mitsuba renders:
``python make_meshes.py`` (from the repository root or this folder).

``dome.txt``: four cubic octants of the unit sphere, z up (each the tensor product of two
cubic quarter arcs, P[i, j] = (cᵢ Rⱼ, sᵢ Rⱼ, Zⱼ), k = 4(√2 − 1)/3), rotated by 90° about z
from one to the next; the scene's to_world makes it a dome of radius 0.45 on the floor.

``sheet.txt``: 2 x 2 patches cut from one 7 x 7 control net over [-1, 1]², heights
0.3 sin(2x) cos(3y), neighbours sharing their boundary rows (a C⁰ surface without cracks).

``pbr_scene.xml`` is the scene with these (and an inline light patch) as ``bezierpatch``
shapes, which pbr renders; each one's tessellation, in world space with its exact vertex
normals and (u, v), is written to ``<id>.ply`` for ``scene.xml``, the same scene as meshes,
which Mitsuba renders for the reference.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
K = 4.0 / 3.0 * (np.sqrt(2.0) - 1.0)


def octant() -> np.ndarray:
    arc = np.array([[1, 0], [1, K], [K, 1], [0, 1]], np.float64)
    return np.array([[(arc[i, 0] * arc[j, 0], arc[i, 1] * arc[j, 0], arc[j, 1]) for j in range(4)]
                     for i in range(4)])


def dome() -> np.ndarray:
    patches = []
    for k in range(4):
        c, s = np.cos(k * np.pi / 2), np.sin(k * np.pi / 2)
        rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        patches.append(octant() @ rz.T)
    return np.array(patches)


def sheet() -> np.ndarray:
    t = np.linspace(-1, 1, 7)
    x, y = np.meshgrid(t, t, indexing="ij")
    net = np.stack([x, y, 0.3 * np.sin(2 * x) * np.cos(3 * y)], -1)
    return np.array([net[3 * a: 3 * a + 4, 3 * b: 3 * b + 4] for a in range(2) for b in range(2)])


def write_patches(path: Path, patches: np.ndarray, comment: str) -> None:
    lines = [f"# {comment}: {len(patches)} patches of 16 control points (x y z), P00 P01 .. P33"]
    for k, control in enumerate(patches):
        lines.append(f"# patch {k}")
        lines += ["%.17g %.17g %.17g" % tuple(p) for p in control.reshape(16, 3)]
    path.write_text("\n".join(lines) + "\n")


def main() -> None:
    sys.path.insert(0, str(HERE.parent.parent))
    import pbr
    from pbr.io import MeshData, write_ply
    write_patches(HERE / "dome.txt", dome(), "dome: four cubic sphere octants, z up")
    write_patches(HERE / "sheet.txt", sheet(), "sheet: 2 x 2 patches of a 7 x 7 net")
    scene = pbr.load_file(str(HERE / "pbr_scene.xml"))
    for s in scene.shapes:
        if s.plugin_name == "bezierpatch":
            write_ply(HERE / f"{s.id}.ply", MeshData(s.positions, s.faces, s.normals, s.uvs, s.id))
            print(f"{s.id}.ply: n = {s.resolution}, {len(s.faces)} triangles, within {s.max_error:.3g}")


if __name__ == "__main__":
    main()
