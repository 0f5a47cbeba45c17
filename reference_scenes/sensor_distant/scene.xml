<?xml version="1.0" encoding="utf-8"?>
<!-- Distant sensor: the radiance leaving a disk on a checkered floor along one oblique direction, averaged over the disk (its target shape), with a sphere's shadow across part of the disk; rectangle area light and a constant background; path, max_depth 4. The film is one pixel. -->
<scene version="3.0.0">
    <default name="spp" value="256"/>

    <integrator type="path">
        <integer name="max_depth" value="4"/>
    </integrator>

    <sensor type="distant">
        <vector name="direction" x="0.35" y="-1" z="0.25"/>
        <shape type="disk" name="target">
            <transform name="to_world">
                <scale value="0.8"/>
                <rotate x="1" angle="-90"/>
                <translate value="0.2, 0.001, 0.1"/>
            </transform>
        </shape>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="1"/>
            <integer name="height" value="1"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <emitter type="constant">
        <rgb name="radiance" value="0.3, 0.3, 0.4"/>
    </emitter>

    <shape type="rectangle" id="light">
        <transform name="to_world">
            <scale value="0.5"/>
            <rotate x="1" angle="90"/>
            <translate value="-0.6, 2.0, 0.3"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="8, 7, 6"/>
        </emitter>
    </shape>

    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <scale value="3"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.8, 0.3, 0.2"/>
                <rgb name="color1" value="0.2, 0.5, 0.8"/>
                <transform name="to_uv">
                    <scale value="6"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="sphere" id="ball">
        <point name="center" x="-0.2" y="0.55" z="0.2"/>
        <float name="radius" value="0.3"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7, 0.7, 0.7"/>
        </bsdf>
    </shape>
</scene>
