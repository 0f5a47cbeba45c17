<?xml version="1.0" encoding="utf-8"?>
<!-- An emitter inside a medium: a small spherical area light (its exterior is the fog)
     in a null-bounded cube of homogeneous fog (sigma_t 1.2, albedo 0.85, hg g = 0.3)
     standing on a diffuse plane outside the fog, with a dim constant environment. The
     glow around the light is single and multiple scattering; the plane is lit through
     the fog. volpathmis. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="volpathmis">
        <integer name="max_depth" value="12"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 1.6, 4" target="0, 0.6, 0" up="0, 1, 0"/>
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
        <rgb name="radiance" value="0.05, 0.05, 0.08"/>
    </emitter>

    <medium type="homogeneous" id="fog">
        <float name="sigma_t" value="1.2"/>
        <rgb name="albedo" value="0.85, 0.85, 0.85"/>
        <phase type="hg">
            <float name="g" value="0.3"/>
        </phase>
    </medium>

    <shape type="rectangle" id="ground">
        <transform name="to_world">
            <scale value="2.5"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.5, 0.5, 0.5"/>
        </bsdf>
    </shape>

    <shape type="cube" id="box">
        <transform name="to_world">
            <scale value="0.6"/>
            <translate y="0.61"/>
        </transform>
        <bsdf type="null"/>
        <ref name="interior" id="fog"/>
    </shape>

    <shape type="sphere" id="light">
        <point name="center" value="0.1, 0.7, 0"/>
        <float name="radius" value="0.25"/>
        <emitter type="area">
            <rgb name="radiance" value="7, 5.6, 3.7"/>
        </emitter>
        <ref name="exterior" id="fog"/>
    </shape>
</scene>
