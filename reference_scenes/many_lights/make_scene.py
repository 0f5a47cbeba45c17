"""Write scene.xml of the many-lights reference scene (numpy only): ``python make_scene.py``.

The sphere-and-blob world (common/spheres_world.xml) lit by 20 small emissive spheres in a
jittered grid, 4 rectangles facing down, 3 point lights, 2 spot lights, a small emissive
copy of the blob (5120 triangles with vertex normals) and a dim constant environment:
31 emitters, so that pbr's default emitter sampler is the light BVH (Mitsuba: uniform).
"""
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def rgb(c):
    return ", ".join(f"{v:.3f}" for v in c)


def main():
    rng = np.random.default_rng(20)
    parts = []
    for i in range(20):
        x = -3.0 + 6.0 * ((i % 5) + rng.uniform(0.2, 0.8)) / 5       # jittered 5 x 4 grid
        z = -2.5 + 4.5 * ((i // 5) + rng.uniform(0.2, 0.8)) / 4
        y = rng.uniform(0.8, 2.0)
        parts.append(f"""    <shape type="sphere">
        <point name="center" value="{x:.3f}, {y:.3f}, {z:.3f}"/>
        <float name="radius" value="{rng.uniform(0.03, 0.08):.3f}"/>
        <emitter type="area"><rgb name="radiance" value="{rgb(rng.uniform(2, 25, 3))}"/></emitter>
    </shape>""")
    for i in range(4):
        x, z = -2.4 + 1.6 * i, rng.uniform(-2.0, 0.5)
        parts.append(f"""    <shape type="rectangle">
        <transform name="to_world">
            <scale value="{rng.uniform(0.1, 0.25):.3f}, {rng.uniform(0.1, 0.25):.3f}, 1"/>
            <rotate x="1" angle="{rng.uniform(60, 120):.1f}"/>
            <translate value="{x:.3f}, 2.6, {z:.3f}"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="{rgb(rng.uniform(1, 6, 3))}"/></emitter>
    </shape>""")
    for i in range(3):
        p = (rng.uniform(-3, 3), rng.uniform(0.3, 1.5), rng.uniform(-2.5, 1.5))
        parts.append(f"""    <emitter type="point">
        <point name="position" value="{rgb(p)}"/>
        <rgb name="intensity" value="{rgb(rng.uniform(0.2, 1.5, 3))}"/>
    </emitter>""")
    for i in range(2):
        o = (-1.5 + 3.0 * i, 3.0, 1.0)
        t = (-1.0 + 2.0 * i, 0.0, -0.5)
        parts.append(f"""    <emitter type="spot">
        <transform name="to_world"><lookat origin="{rgb(o)}" target="{rgb(t)}" up="0, 1, 0"/></transform>
        <float name="cutoff_angle" value="{rng.uniform(15, 35):.1f}"/>
        <rgb name="intensity" value="{rgb(rng.uniform(3, 10, 3))}"/>
    </emitter>""")
    parts.append("""    <shape type="ply">
        <string name="filename" value="../common/blob.ply"/>
        <transform name="to_world">
            <scale value="0.22"/>
            <translate value="-2.0, 0.25, -1.4"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="2.5, 1.2, 0.4"/></emitter>
    </shape>
    <emitter type="constant"><rgb name="radiance" value="0.03, 0.035, 0.05"/></emitter>""")
    body = "\n\n".join(parts)
    (HERE / "scene.xml").write_text(f"""<?xml version="1.0" encoding="utf-8"?>
<!-- Written by make_scene.py: the sphere-and-blob world under 31 emitters of every bounded
     kind (area spheres and rectangles, points, spots, an emissive 5120-triangle mesh) and a
     constant environment; path tracer, max_depth 3. -->
<scene version="3.0.0">
    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, 3.5, 5.5" target="0, 0.4, -0.5" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="96"/>
            <integer name="height" value="72"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <include filename="../common/spheres_world.xml"/>

{body}
</scene>
""")


if __name__ == "__main__":
    main()
