"""Writes lock0.txt, lock1.txt and lock2.txt (run from anywhere): three locks of four cubic
B-spline strands (brown, blond and red in scene.xml), each strand a gentle wave of 8
control points hanging in z with a radius tapering from 0.045 to 0.02, seeded. Every
radius stays below the centre line's radius of curvature (checked here)."""
import importlib.util
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
# the curve writer and the r·κ check of the B-spline curve scene's generator
_spec = importlib.util.spec_from_file_location(
    "bspline_make_curves", HERE.parent / "shape_bsplinecurve" / "make_curves.py")
_bspline = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_bspline)
write, max_r_kappa = _bspline.write, _bspline.max_r_kappa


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
