<?xml version="1.0" encoding="utf-8"?>
<!-- A spectrally varying homogeneous medium (sigma_t = 2 · (1, 0.5, 0.25): dense red,
     thin blue; albedo 0.8) in a null-bounded sphere on a diffuse plane, lit by a point
     light and a constant environment, as medium_spectral, rendered by volpathmis: the three
     channels' free-flight strategies combined by spectral MIS. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="integrator" value="volpathmis"/>

    <integrator type="$integrator">
        <integer name="max_depth" value="12"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="35"/>
        <transform name="to_world">
            <lookat origin="0, 1.2, 4" target="0, 0.55, 0" up="0, 1, 0"/>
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
        <rgb name="radiance" value="0.4, 0.4, 0.4"/>
    </emitter>

    <emitter type="point">
        <point name="position" value="1.5, 2.5, 1.5"/>
        <rgb name="intensity" value="8, 8, 8"/>
    </emitter>

    <shape type="rectangle" id="ground">
        <transform name="to_world">
            <scale value="2"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.5, 0.5, 0.5"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="sphere">
        <point name="center" value="0, 0.6, 0"/>
        <float name="radius" value="0.6"/>
        <bsdf type="null"/>
        <medium type="homogeneous" name="interior">
            <rgb name="sigma_t" value="1, 0.5, 0.25"/>
            <float name="scale" value="2"/>
            <rgb name="albedo" value="0.8, 0.8, 0.8"/>
        </medium>
    </shape>
</scene>
