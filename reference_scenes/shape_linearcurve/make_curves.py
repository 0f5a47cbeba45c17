"""Writes the curve files of this scene (run from anywhere): spiral.txt, one conical spiral of
40 points whose radius grows from 0.02 to 0.09, and strands.txt, 12 hair-like strands of 6
points each, random walks upwards with radii tapering from 0.035 to 0.008 (seeded)."""
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def write(path, curves):
    path.write_text("\n\n".join("\n".join(" ".join(f"{x:.6f}" for x in row) for row in c)
                                for c in curves) + "\n")


def main():
    s = np.linspace(0.0, 1.0, 40)
    spiral = np.stack([(0.15 + 0.45 * s) * np.cos(9 * s), (0.15 + 0.45 * s) * np.sin(9 * s),
                       0.1 + 1.1 * s, 0.02 + 0.07 * s], 1)
    write(HERE / "spiral.txt", [spiral])
    rng = np.random.default_rng(4)
    strands = []
    for _ in range(12):
        root = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-0.3, 0.3), 0.0])
        steps = np.array([0.0, 0.0, 0.22]) + rng.normal(0, 0.07, (5, 3))
        pts = np.vstack([root, root + np.cumsum(steps, 0)])
        strands.append(np.concatenate([pts, np.linspace(0.035, 0.008, 6)[:, None]], 1))
    write(HERE / "strands.txt", strands)


if __name__ == "__main__":
    main()
