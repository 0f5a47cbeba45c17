"""The emitters of many_emitters.xml: a 32 x 32 grid of small downward-facing area lights.

1024 rectangles of half-size 0.05 at height 2 over [-3, 3]^2, with radiance of total
luminous weight 1 per light and a hue that turns with the position on the grid, so that
each light's colour is visible in the floor's shading.

    python -m benchmarks.scenes.many_emitters  # -> benchmarks/results/cache/many_emitters_lights.xml
"""
from __future__ import annotations

import colorsys
from pathlib import Path

from ._common import cache_path, fmt, is_fresh, write_xml

GRID = 32                   # GRID^2 = 1024 emitters
HALF_SIZE = 0.05
HEIGHT = 2.0
EXTENT = 3.0
RADIANCE = 40.0             # per light; 1024 lights of area 0.01 light the floor to about 1
FILE = "many_emitters_lights.xml"


def lights(grid: int = GRID) -> list[str]:
    lines = []
    for i in range(grid):
        for j in range(grid):
            x = -EXTENT + 2 * EXTENT * (i + 0.5) / grid
            z = -EXTENT + 2 * EXTENT * (j + 0.5) / grid
            rgb = [RADIANCE * c for c in colorsys.hsv_to_rgb((i + j) / (2 * grid), 0.6, 1.0)]
            lines += ['<shape type="rectangle">',
                      '    <transform name="to_world">',
                      f'        <scale value="{HALF_SIZE}"/>',
                      '        <rotate x="1" angle="90"/>',            # normal +z -> -y: facing down
                      f'        <translate value="{fmt((x, HEIGHT, z))}"/>',
                      '    </transform>',
                      '    <emitter type="area">',
                      f'        <rgb name="radiance" value="{fmt(rgb)}"/>',
                      '    </emitter>',
                      '</shape>']
    return lines


def ensure() -> Path:
    """The generated XML, written if missing or older than this script."""
    path = cache_path(FILE)
    if not is_fresh(path, Path(__file__).name):
        write_xml(path, f"{GRID * GRID} area lights, written by benchmarks/scenes/many_emitters.py", lights())
    return path


if __name__ == "__main__":
    print(ensure())
