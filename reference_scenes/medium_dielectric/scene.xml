<?xml version="1.0" encoding="utf-8"?>
<!-- A smooth dielectric sphere (IOR 1.5) filled with a homogeneous orange medium
     (sigma_t 2, albedo (0.9, 0.6, 0.3), Henyey-Greenstein g = 0.5) on a grey diffuse
     plane, lit by a rectangular area light and a dim constant environment. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="volpath">
        <integer name="max_depth" value="12"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="35"/>
        <transform name="to_world">
            <lookat origin="0, 1.4, 4" target="0, 0.5, 0" up="0, 1, 0"/>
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

    <emitter type="constant">
        <rgb name="radiance" value="0.2, 0.25, 0.3"/>
    </emitter>

    <shape type="rectangle" id="light">
        <transform name="to_world">
            <scale value="0.5"/>
            <rotate x="1" angle="90"/>
            <translate x="-0.6" y="2.5" z="0.5"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="12, 11, 10"/>
        </emitter>
    </shape>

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
        <point name="center" value="0, 0.6, 0"/>
        <float name="radius" value="0.6"/>
        <bsdf type="dielectric">
            <float name="int_ior" value="1.5"/>
        </bsdf>
        <medium type="homogeneous" name="interior">
            <float name="sigma_t" value="2"/>
            <rgb name="albedo" value="0.9, 0.6, 0.3"/>
            <phase type="hg">
                <float name="g" value="0.5"/>
            </phase>
        </medium>
    </shape>
</scene>
