<?xml version="1.0" encoding="utf-8"?>
<!-- A generated terrain of 1 002 528 triangles (benchmarks/scenes/mesh_1m.py writes $mesh)
     under one rectangular area light. Path tracer, max_depth $max_depth. -->
<scene version="3.0.0">
    <default name="res" value="256"/>
    <default name="spp" value="16"/>
    <default name="sampler" value="independent"/>
    <default name="max_depth" value="8"/>
    <default name="mesh" value="../results/cache/mesh_1m.ply"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, 1.6, 2.4" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="$sampler">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <!-- The terrain is generated in the z-up plane [-1, 1]^2; rotate it to y-up. -->
    <shape type="ply">
        <string name="filename" value="$mesh"/>
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <scale value="1.2"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.6, 0.55, 0.45"/>
        </bsdf>
    </shape>

    <!-- Facing down (rotate x 90 maps the normal +z to -y), tilted towards the camera. -->
    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.4"/>
            <rotate x="1" angle="90"/>
            <rotate z="1" angle="20"/>
            <translate value="-0.6, 1.5, 0.3"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="12, 11, 9"/>
        </emitter>
    </shape>
</scene>
