<?xml version="1.0" encoding="utf-8"?>
<!-- pbrt-v4's coatedconductor (not in Mitsuba: the reference is pbr's own, settings.json "renderer": "pbr"): smooth gold under a rough coat (interface_roughness 0.05, eta 1.5), and rough copper (conductor_roughness 0.1) under a smooth coat over a scattering slab of albedo (0.2, 0.4, 0.9) (thickness 0.2), on a diffuse floor; area light + constant background, max_depth 6. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="6"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="30"/>
        <transform name="to_world">
            <lookat origin="0, 1.4, 5" target="0, 0.45, 0" up="0, 1, 0"/>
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

    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <scale value="3"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.5, 0.5, 0.5"/>
        </bsdf>
    </shape>

    <shape type="rectangle" id="light">
        <transform name="to_world">
            <scale value="1.0"/>
            <lookat origin="1.5, 3.5, 2.5" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="8, 8, 8"/>
        </emitter>
    </shape>

    <emitter type="constant">
        <rgb name="radiance" value="0.3, 0.3, 0.3"/>
    </emitter>

    <shape type="sphere" id="gold_rough_coat">
        <point name="center" value="-0.6, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="coatedconductor">
            <string name="material" value="Au"/>
            <float name="interface_roughness" value="0.05"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="copper_tinted_coat">
        <point name="center" value="0.6, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="coatedconductor">
            <float name="conductor_roughness" value="0.1"/>
            <float name="thickness" value="0.2"/>
            <rgb name="albedo" value="0.2, 0.4, 0.9"/>
        </bsdf>
    </shape>
</scene>
