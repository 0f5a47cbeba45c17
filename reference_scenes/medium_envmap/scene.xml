<?xml version="1.0" encoding="utf-8"?>
<!-- A heterogeneous cloud (cloud.vol, a procedural 32³ density grid, sigma_t = 8 · density,
     albedo 0.9, isotropic) in a null-bounded cube, lit by an environment map with a sun
     (sky.exr); both made by make_assets.py. The background shows the sky. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="volpath">
        <integer name="max_depth" value="16"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 0.6, 3.4" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="64"/>
            <integer name="height" value="48"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <emitter type="envmap">
        <string name="filename" value="sky.exr"/>
        <transform name="to_world">
            <rotate y="1" angle="-60"/>
        </transform>
    </emitter>

    <shape type="cube" id="bounds">
        <transform name="to_world">
            <scale value="0.8"/>
        </transform>
        <bsdf type="null"/>
        <medium type="heterogeneous" name="interior">
            <volume type="gridvolume" name="sigma_t">
                <string name="filename" value="cloud.vol"/>
                <transform name="to_world">
                    <translate value="-0.8, -0.8, -0.8"/>
                    <scale value="1.6"/>
                </transform>
            </volume>
            <rgb name="albedo" value="0.9, 0.9, 0.9"/>
            <float name="scale" value="8"/>
        </medium>
    </shape>
</scene>
