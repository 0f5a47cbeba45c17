"""Writes lock0.txt, lock1.txt and lock2.txt (run from anywhere): three locks of four cubic
B-spline strands (brown, blond and red in scene.xml), each strand a gentle wave of 8
control points hanging in z with a radius tapering from 0.045 to 0.02, seeded. Every
radius stays below the centre line's radius of curvature (checked here)."""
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
    rng = np.random.default_rng(24)
    z = np.linspace(1.25, -0.1, 8)
    strands = []
    for lock, x0 in enumerate((-0.55, 0.0, 0.55)):
        for k in range(4):
            x = x0 + 0.11 * (k - 1.5) + rng.uniform(-0.02, 0.02)
            y = rng.uniform(-0.1, 0.1)
            phase = rng.uniform(0, 2 * np.pi)
            wave = 0.06 * np.sin(2.2 * z + phase)
            pts = np.stack([x + wave, y + 0.5 * wave[::-1], z], 1)
            strands.append(np.concatenate([pts, np.linspace(0.045, 0.02, len(z))[:, None]], 1))
    assert max(max_r_kappa(c) for c in strands) < 0.5
    for lock in range(3):
        write(HERE / f"lock{lock}.txt", strands[4 * lock: 4 * lock + 4])


if __name__ == "__main__":
    main()
