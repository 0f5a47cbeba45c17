"""Writes the curve files of this scene (run from anywhere): spring.txt, one helix of 24
control points (radius 0.07, ending open), and hair.txt, 14 strands of 7 control points
each, smooth random walks upwards whose radius tapers from 0.03 to 0.006 at the tip
(seeded). Every radius stays below the centre line's radius of curvature (checked here).
Not down to radius 0: Mitsuba 3.9.1 crashed (segfault in its Embree) rendering this scene
with strands tapering to 0."""
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def write(path, curves):
    path.write_text("\n\n".join("\n".join(" ".join(f"{x:.6f}" for x in row) for row in c)
                                for c in curves) + "\n")


def max_r_kappa(c):
    """max r κ over the B-spline segments of curve c (k, 4)."""
    worst = 0.0
    basis = np.array([[-1, 3, -3, 1], [3, -6, 0, 4], [-3, 3, 3, 1], [1, 0, 0, 0]]) / 6
    v = np.linspace(0, 1, 101)
    V = np.stack([v ** 3, v ** 2, v, np.ones_like(v)], 1) @ basis.T
    V1 = np.stack([3 * v ** 2, 2 * v, np.ones_like(v), 0 * v], 1) @ basis.T
    V2 = np.stack([6 * v, 2 + 0 * v, 0 * v, 0 * v], 1) @ basis.T
    for i in range(len(c) - 3):
        q = c[i: i + 4]
        p, p1, p2 = V @ q, V1 @ q, V2 @ q
        kappa = np.linalg.norm(np.cross(p1[:, :3], p2[:, :3]), axis=1) / np.linalg.norm(p1[:, :3], axis=1) ** 3
        worst = max(worst, float((kappa * p[:, 3]).max()))
    return worst


def main():
    s = np.linspace(0.0, 1.0, 24)
    spring = np.stack([0.32 * np.cos(14 * s), 0.32 * np.sin(14 * s), 0.15 + 0.9 * s,
                       np.full_like(s, 0.07)], 1)
    rng = np.random.default_rng(5)
    hair = []
    for _ in range(14):
        root = np.array([rng.uniform(-0.45, 0.45), rng.uniform(-0.3, 0.3), -0.05])
        steps = np.array([0.0, 0.0, 0.2]) + rng.normal(0, 0.06, (6, 3))
        pts = np.vstack([root, root + np.cumsum(steps, 0)])
        hair.append(np.concatenate([pts, np.linspace(0.03, 0.006, 7)[:, None]], 1))
    assert max(max_r_kappa(c) for c in [spring] + hair) < 0.8
    write(HERE / "spring.txt", [spring])
    write(HERE / "hair.txt", hair)


if __name__ == "__main__":
    main()
