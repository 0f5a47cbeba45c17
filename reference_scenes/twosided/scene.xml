<?xml version="1.0" encoding="utf-8"?>
<!-- Four tilted planes before a grey wall, lit from behind the camera. Top row: plain
     (one-sided) diffuse; bottom row: twosided diffuse of the same albedo. Left column faces
     the camera; right column is turned 180 degrees about y, so the camera sees its back side.
     The plain diffuse back side must be exactly black; the twosided one shades like a front. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="3"/>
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

    <bsdf type="diffuse" id="plain">
        <rgb name="reflectance" value="0.75, 0.6, 0.3"/>
    </bsdf>
    <bsdf type="twosided" id="both">
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.75, 0.6, 0.3"/>
        </bsdf>
    </bsdf>

    <!-- Rectangles span [-1, 1]^2 in z = 0 with normal +z before their transform. -->
    <shape type="rectangle" id="plain_front">
        <transform name="to_world">
            <scale value="0.6"/>
            <rotate x="1" angle="-20"/>
            <translate value="-0.75, 0.75, 0"/>
        </transform>
        <ref id="plain"/>
    </shape>
    <shape type="rectangle" id="plain_back">
        <transform name="to_world">
            <scale value="0.6"/>
            <rotate x="1" angle="-20"/>
            <rotate y="1" angle="180"/>
            <translate value="0.75, 0.75, 0"/>
        </transform>
        <ref id="plain"/>
    </shape>
    <shape type="rectangle" id="twosided_front">
        <transform name="to_world">
            <scale value="0.6"/>
            <rotate x="1" angle="-20"/>
            <translate value="-0.75, -0.75, 0"/>
        </transform>
        <ref id="both"/>
    </shape>
    <shape type="rectangle" id="twosided_back">
        <transform name="to_world">
            <scale value="0.6"/>
            <rotate x="1" angle="-20"/>
            <rotate y="1" angle="180"/>
            <translate value="0.75, -0.75, 0"/>
        </transform>
        <ref id="both"/>
    </shape>

    <shape type="rectangle" id="back_wall">
        <transform name="to_world">
            <scale value="4"/>
            <translate value="0, 0, -1.5"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.4, 0.4, 0.4"/>
        </bsdf>
    </shape>

    <!-- Behind and above the camera, facing the planes. -->
    <shape type="rectangle" id="light">
        <transform name="to_world">
            <scale value="1.5"/>
            <lookat origin="0, 3, 5" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="10, 10, 10"/>
        </emitter>
    </shape>
</scene>
