<?xml version="1.0" encoding="utf-8"?>
<!-- pbrt-v4's coateddiffuse (not in Mitsuba: the reference is pbr's own, settings.json "renderer": "pbr"): a red Lambertian base under a smooth coat (eta 1.5, thickness 0.01), the same under a rough coat (roughness 0.1, remapped to alpha 0.32) with a scattering slab (albedo 0.8, g 0.3, thickness 0.3), on a diffuse floor; area light + constant background, max_depth 6. -->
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

    <shape type="sphere" id="smooth_coat">
        <point name="center" value="-0.6, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="coateddiffuse">
            <rgb name="reflectance" value="0.7, 0.15, 0.1"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="rough_coat_medium">
        <point name="center" value="0.6, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="coateddiffuse">
            <rgb name="reflectance" value="0.7, 0.15, 0.1"/>
            <float name="roughness" value="0.1"/>
            <float name="thickness" value="0.3"/>
            <rgb name="albedo" value="0.8, 0.8, 0.8"/>
            <float name="g" value="0.3"/>
        </bsdf>
    </shape>
</scene>
