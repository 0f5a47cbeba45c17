"""The density grid of medium_cloud.xml: a 64³ procedural cloud (pbr.volumes.procedural.cloud,
seed 11) over the unit cube, as a Mitsuba .vol file. Seeded, so the file is the same on every
machine.

    python -m benchmarks.scenes.medium_cloud    # -> benchmarks/results/cache/medium_cloud.vol
"""
from __future__ import annotations

from pathlib import Path

from pbr.io.vol import write_vol
from pbr.volumes.procedural import cloud

from ._common import cache_path, is_fresh

RES = 64
FILE = "medium_cloud.vol"


def ensure() -> Path:
    """The .vol file, written if missing or older than this script."""
    path = cache_path(FILE)
    if not is_fresh(path, Path(__file__).name):
        write_vol(path, cloud((RES, RES, RES), seed=11, octaves=4))
    return path


if __name__ == "__main__":
    print(ensure())
