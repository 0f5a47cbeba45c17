<?xml version="1.0" encoding="utf-8"?>
<!-- Area emitters seen directly over black: a rectangle, a sphere and a tilted disk with
     different RGB radiance. max_depth 1 keeps only directly visible emission, so a pixel is
     the radiance times the fraction of it that the shape covers. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="1"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="96"/>
            <integer name="height" value="96"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle" id="rectangle_light">
        <transform name="to_world">
            <scale value="0.5, 0.4, 1"/>
            <rotate z="1" angle="15"/>
            <translate value="-0.85, 0.6, 0"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="1.0, 2.0, 4.0"/>
        </emitter>
    </shape>

    <shape type="sphere" id="sphere_light">
        <point name="center" value="0.85, 0.55, -0.3"/>
        <float name="radius" value="0.45"/>
        <emitter type="area">
            <rgb name="radiance" value="6.0, 1.5, 0.5"/>
        </emitter>
    </shape>

    <shape type="disk" id="disk_light">
        <transform name="to_world">
            <scale value="0.55"/>
            <rotate x="1" angle="-50"/>
            <translate value="0, -0.8, 0.2"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="0.3, 0.9, 0.2"/>
        </emitter>
    </shape>
</scene>
