<?xml version="1.0" encoding="utf-8"?>
<!-- Mitsuba's sun and sky (Hosek-Wilkie): Tokyo, 20 April 2010, 8:00 local time (the sun 35°
     up, behind the camera, to the right), turbidity 4, a green-tinted ground albedo, the
     emitter's Z-up frame rotated to Y-up. It lights a diffuse sphere on a finite diffuse
     plane; the background shows the sky. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, 0.9, 4" target="0, 0.7, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="96"/>
            <integer name="height" value="72"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <emitter type="sunsky" id="light">
        <integer name="month" value="4"/>
        <integer name="day" value="20"/>
        <float name="hour" value="8"/>
        <float name="turbidity" value="4"/>
        <rgb name="albedo" value="0.2, 0.35, 0.15"/>
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
        </transform>
    </emitter>

    <shape type="rectangle" id="ground">
        <transform name="to_world">
            <scale value="2"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.6, 0.6, 0.6"/>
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
