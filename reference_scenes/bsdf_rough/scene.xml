<?xml version="1.0" encoding="utf-8"?>
<!-- Rough microfacet BSDFs: an anisotropic GGX copper roughconductor (alpha_u 0.05 along the sphere's dp/du, alpha_v 0.35), a Beckmann roughdielectric (alpha 0.15, bk7), a GGX roughplastic (alpha 0.2), and a Beckmann roughconductor without visible-normal sampling. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="12"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="32"/>
        <transform name="to_world">
            <lookat origin="0, 1.7, 5.5" target="0, 0.45, 0" up="0, 1, 0"/>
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

    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <scale value="3"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.7, 0.7, 0.7"/>
                <rgb name="color1" value="0.3, 0.3, 0.3"/>
                <transform name="to_uv">
                    <scale value="6"/>
                </transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="rectangle" id="back_wall">
        <transform name="to_world">
            <scale value="3"/>
            <translate value="0, 2, -1.5"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.55, 0.5, 0.45"/>
        </bsdf>
    </shape>

    <!-- Rectangular area light above, in front and to the right, facing the scene. -->
    <shape type="rectangle" id="light">
        <transform name="to_world">
            <scale value="1.2"/>
            <lookat origin="1.5, 3.5, 2.5" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="8, 8, 8"/>
        </emitter>
    </shape>

    <emitter type="constant">
        <rgb name="radiance" value="0.25, 0.25, 0.25"/>
    </emitter>

    <shape type="sphere" id="aniso_cu">
        <point name="center" value="-1.1, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="roughconductor">
            <string name="distribution" value="ggx"/>
            <float name="alpha_u" value="0.05"/>
            <float name="alpha_v" value="0.35"/>
            <string name="material" value="Cu"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="rough_glass">
        <point name="center" value="0, 0.5, 0.2"/>
        <float name="radius" value="0.5"/>
        <bsdf type="roughdielectric">
            <string name="distribution" value="beckmann"/>
            <float name="alpha" value="0.15"/>
            <string name="int_ior" value="bk7"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="rough_plastic">
        <point name="center" value="1.1, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="roughplastic">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.2"/>
            <rgb name="diffuse_reflectance" value="0.15, 0.5, 0.2"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="rough_al">
        <point name="center" value="-0.2, 0.35, -1.0"/>
        <float name="radius" value="0.35"/>
        <bsdf type="roughconductor">
            <string name="distribution" value="beckmann"/>
            <float name="alpha" value="0.3"/>
            <string name="material" value="Al"/>
            <boolean name="sample_visible" value="false"/>
        </bsdf>
    </shape>
</scene>
