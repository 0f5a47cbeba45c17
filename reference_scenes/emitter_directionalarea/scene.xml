<?xml version="1.0" encoding="utf-8"?>
<!-- A directionalarea light (a rectangle emitting E = 5 W/m² only along its normal, here
     towards the sphere and the camera) beside a point light. Each point of it emits along a
     single direction, which no camera or shadow ray can meet: in a path tracer (Mitsuba's
     path integrator, pbr's path integrator) it adds no light, and its rectangle is seen only
     by its diffuse BSDF under the point light. The scene checks that pbr, like Mitsuba,
     neither sees it nor samples it. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 1.6, 4" target="0, 0.35, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="64"/>
            <integer name="height" value="64"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <emitter type="point" id="light">
        <point name="position" value="0.9, 1.8, 0.7"/>
        <rgb name="intensity" value="6.0, 5.0, 3.5"/>
    </emitter>

    <shape type="rectangle" id="panel">
        <transform name="to_world">
            <scale x="0.35" y="0.5"/>
            <lookat origin="0.85, 0.55, -0.4" target="-0.1, 0.5, 2.0" up="0, 1, 0"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.8, 0.4, 0.3"/>
        </bsdf>
        <emitter type="directionalarea">
            <rgb name="radiance" value="5.0, 5.0, 5.0"/>
        </emitter>
    </shape>

    <shape type="rectangle" id="ground">
        <transform name="to_world">
            <scale value="1.5"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7, 0.7, 0.7"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="sphere">
        <point name="center" value="-0.1, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.3, 0.5, 0.8"/>
        </bsdf>
    </shape>
</scene>
