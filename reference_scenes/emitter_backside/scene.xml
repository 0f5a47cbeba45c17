<?xml version="1.0" encoding="utf-8"?>
<!-- Two identical one-sided rectangular emitters before a diffuse floor and back wall: the
     left one faces the camera, the right one (turned 180 degrees about y) faces away, so the
     camera sees its back, which must be exactly black: an area emitter emits only on its
     front side, and a shape with an emitter but no BSDF gets a black diffuse BSDF (Mitsuba's
     rule; the front emitter's pixels are therefore exactly its radiance). The right one
     lights the back wall around its black silhouette. The camera is centred in x, so the two
     rectangles project to mirror-image pixel regions. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, 1.0, 4" target="0, -0.3, 0" up="0, 1, 0"/>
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

    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <scale value="4"/>
            <rotate x="1" angle="-90"/>
            <translate value="0, -1, 0"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.5, 0.5, 0.5"/>
        </bsdf>
    </shape>

    <shape type="rectangle" id="back_wall">
        <transform name="to_world">
            <scale value="4, 2.5, 1"/>
            <translate value="0, 1.5, -1.5"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.5, 0.5, 0.5"/>
        </bsdf>
    </shape>

    <shape type="rectangle" id="light_front">
        <transform name="to_world">
            <scale value="0.5"/>
            <translate value="-0.8, 0, 0"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="3.0, 2.5, 2.0"/>
        </emitter>
    </shape>

    <shape type="rectangle" id="light_back">
        <transform name="to_world">
            <scale value="0.5"/>
            <rotate y="1" angle="180"/>
            <translate value="0.8, 0, 0"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="3.0, 2.5, 2.0"/>
        </emitter>
    </shape>
</scene>
