<?xml version="1.0" encoding="utf-8"?>
<!-- pplastic as Mitsuba's unpolarized llvm_ad_spectral variant renders it: a Beckmann sphere and an anisotropic GGX one
     with a tinted coating, on a checkered floor under a rectangle light and a dim environment; 48x48, max_depth 4.
     The reference of pbr's spectral mode (tests/test_spectral_mode.py); no reference_scenes/ scene has pplastic. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <integrator type="path">
        <integer name="max_depth" value="4"/>
    </integrator>
    <sensor type="perspective" id="sensor">
        <float name="fov" value="34"/>
        <transform name="to_world">
            <lookat origin="0, 1.6, 4.5" target="0, 0.45, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="48"/>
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
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.7, 0.65, 0.6"/>
                <rgb name="color1" value="0.25, 0.3, 0.35"/>
                <transform name="to_uv">
                    <scale value="6"/>
                </transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="rectangle" id="light">
        <transform name="to_world">
            <scale value="1.0"/>
            <lookat origin="1.5, 3.2, 2.2" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="9, 8, 7"/>
        </emitter>
    </shape>
    <emitter type="constant">
        <rgb name="radiance" value="0.2, 0.25, 0.3"/>
    </emitter>
    <shape type="sphere" id="beckmann">
        <point name="center" value="-0.55, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="pplastic">
            <rgb name="diffuse_reflectance" value="0.1, 0.45, 0.8"/>
            <float name="alpha" value="0.15"/>
        </bsdf>
    </shape>
    <shape type="sphere" id="ggx">
        <point name="center" value="0.55, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="pplastic">
            <string name="distribution" value="ggx"/>
            <float name="alpha_u" value="0.08"/>
            <float name="alpha_v" value="0.3"/>
            <float name="eta" value="1.7"/>
            <rgb name="diffuse_reflectance" value="0.75, 0.3, 0.15"/>
            <rgb name="specular_reflectance" value="0.9, 0.8, 0.55"/>
        </bsdf>
    </shape>
</scene>
