<?xml version="1.0" encoding="utf-8"?>
<!-- Mitsuba's time-averaged sun and sky over a year: the sensor's shutter is open over the
     emitter's [0, 1], so each camera ray has its own time, uniform in it, and with it a day
     and hour of a year from 1 January 2025 in Tokyo with daily windows of 8:00 to 16:00 (the
     sun from 4° to 78° up). Otherwise the scene of
     emitter_timed_sunsky: turbidity 5, a tinted ground albedo, the emitter's Z-up frame
     rotated to Y-up, a diffuse sphere on a finite diffuse plane, the sky behind. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="45"/>
        <float name="shutter_open" value="0"/>
        <float name="shutter_close" value="1"/>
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

    <emitter type="timed_sunsky" id="light">
        <float name="window_start_time" value="8"/>
        <float name="window_end_time" value="16"/>
        <float name="turbidity" value="5"/>
        <rgb name="albedo" value="0.3, 0.25, 0.15"/>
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
            <rgb name="reflectance" value="0.8, 0.5, 0.3"/>
        </bsdf>
    </shape>
</scene>
