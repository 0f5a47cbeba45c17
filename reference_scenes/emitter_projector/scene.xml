<?xml version="1.0" encoding="utf-8"?>
<!-- A projector (constant irradiance, 30° field of view) casting a square of light across a
     diffuse sphere and plane, over black. -->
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

    <emitter type="projector" id="light">
        <transform name="to_world">
            <lookat origin="-1.2, 2.6, 1.4" target="0.1, 0.2, 0" up="0, 1, 0"/>
        </transform>
        <float name="fov" value="30"/>
        <float name="scale" value="2.0"/>
        <rgb name="irradiance" value="1.0, 0.8, 0.6"/>
    </emitter>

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
