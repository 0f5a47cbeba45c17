"""Write the ellipsoids of this scene (numpy only): ``python make_ellipsoids.py``.

``ellipsoids.ply``: one binary little-endian PLY vertex element in the layout of Mitsuba's
ellipsoid shapes: x y z, nx ny nz (zero), face_mix_0 (the attribute ``face_mix``, read by
a mesh_attribute texture), scale_0..2 (log semi-axes) and rot_0..3 (quaternion w x y z),
all float32. Six ellipsoids of a fixed random draw resting above a floor at y = 0.
"""
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
NAMES = ("x", "y", "z", "nx", "ny", "nz", "face_mix_0", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3")


def ellipsoids(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 14) float32 rows in NAMES order."""
    angle = 2 * np.pi * (np.arange(n) + rng.uniform(0, 0.5, n)) / n
    radius = rng.uniform(0.35, 0.6, n)
    scales = rng.uniform(0.12, 0.3, (n, 3))
    centers = np.stack([radius * np.cos(angle), scales.max(axis=1) + 0.02, radius * np.sin(angle)], axis=1)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    mix = (np.arange(n) + 0.5)[:, None] / n
    rows = np.concatenate([centers, np.zeros((n, 3)), mix, np.log(scales), q], axis=1)
    return rows.astype(np.float32)


def write(path: Path, rows: np.ndarray) -> None:
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {len(rows)}"]
    header += [f"property float {name}" for name in NAMES] + ["end_header"]
    path.write_bytes(("\n".join(header) + "\n").encode("ascii") + rows.astype("<f4").tobytes())


if __name__ == "__main__":
    write(HERE / "ellipsoids.ply", ellipsoids(np.random.default_rng(24), 6))
