<?xml version="1.0" encoding="utf-8"?>
<!-- Objects inside a medium: the camera, a diffuse sphere, a glossy sphere and the floor
     all sit in unbounded homogeneous fog (sigma_t 0.25, albedo 0.9, isotropic): the sensor
     and every shape's exterior refer to it. A spherical area light, also in the fog (its exterior),
     and a dim constant environment (seen through the fog) light the scene. (A point light
     inside a scattering medium gives single scattering of infinite variance: 1/r² near it.) volpath. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="volpath">
        <integer name="max_depth" value="10"/>
    </integrator>

    <medium type="homogeneous" id="fog">
        <float name="sigma_t" value="0.25"/>
        <rgb name="albedo" value="0.9, 0.9, 0.9"/>
    </medium>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, 1.2, 4" target="0, 0.5, 0" up="0, 1, 0"/>
        </transform>
        <ref id="fog"/>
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
        <rgb name="radiance" value="0.3, 0.35, 0.4"/>
    </emitter>

    <shape type="sphere" id="lamp">
        <point name="center" value="-1.0, 2.0, 1.0"/>
        <float name="radius" value="0.3"/>
        <emitter type="area">
            <rgb name="radiance" value="3.5, 3.2, 2.8"/>
        </emitter>
        <ref name="exterior" id="fog"/>
    </shape>

    <shape type="rectangle" id="ground">
        <transform name="to_world">
            <scale value="3"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.5, 0.5, 0.5"/>
        </bsdf>
        <ref name="exterior" id="fog"/>
        <ref name="interior" id="fog"/>
    </shape>

    <shape type="sphere" id="diffuse_ball">
        <point name="center" value="-0.6, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7, 0.3, 0.2"/>
        </bsdf>
        <ref name="exterior" id="fog"/>
    </shape>

    <shape type="sphere" id="glossy_ball">
        <point name="center" value="0.6, 0.45, 0.3"/>
        <float name="radius" value="0.45"/>
        <bsdf type="roughconductor">
            <float name="alpha" value="0.2"/>
        </bsdf>
        <ref name="exterior" id="fog"/>
    </shape>
</scene>
