<?xml version="1.0" encoding="utf-8"?>
<!-- Material preview (also the issue #4 benchmark scene; plain Mitsuba XML, no includes or files): eight spheres on a checkered floor before a wall, under a rectangular area light and a constant background. Front row: diffuse, plastic, roughplastic, principled. Back row: conductor (Au), anisotropic roughconductor (Cu), dielectric (bk7), roughdielectric. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="12"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 3.0, 6.2" target="0, 0.3, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/>
            <integer name="height" value="96"/>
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
            <scale value="1.4"/>
            <lookat origin="1.5, 3.5, 2.5" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="8, 8, 8"/>
        </emitter>
    </shape>

    <emitter type="constant">
        <rgb name="radiance" value="0.25, 0.25, 0.25"/>
    </emitter>

    <shape type="sphere" id="diffuse">
        <point name="center" value="-1.5, 0.4, 0.7"/>
        <float name="radius" value="0.4"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.75, 0.55, 0.3"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="plastic">
        <point name="center" value="-0.5, 0.4, 0.7"/>
        <float name="radius" value="0.4"/>
        <bsdf type="plastic">
            <rgb name="diffuse_reflectance" value="0.8, 0.12, 0.1"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="roughplastic">
        <point name="center" value="0.5, 0.4, 0.7"/>
        <float name="radius" value="0.4"/>
        <bsdf type="roughplastic">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.25"/>
            <rgb name="diffuse_reflectance" value="0.1, 0.45, 0.15"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="principled">
        <point name="center" value="1.5, 0.4, 0.7"/>
        <float name="radius" value="0.4"/>
        <bsdf type="principled">
            <rgb name="base_color" value="0.15, 0.3, 0.85"/>
            <float name="roughness" value="0.3"/>
            <float name="metallic" value="0.2"/>
            <float name="clearcoat" value="0.5"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="conductor">
        <point name="center" value="-1.5, 0.4, -0.5"/>
        <float name="radius" value="0.4"/>
        <bsdf type="conductor">
            <string name="material" value="Au"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="roughconductor">
        <point name="center" value="-0.5, 0.4, -0.5"/>
        <float name="radius" value="0.4"/>
        <bsdf type="roughconductor">
            <string name="material" value="Cu"/>
            <string name="distribution" value="ggx"/>
            <float name="alpha_u" value="0.05"/>
            <float name="alpha_v" value="0.3"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="dielectric">
        <point name="center" value="0.5, 0.4, -0.5"/>
        <float name="radius" value="0.4"/>
        <bsdf type="dielectric">
            <string name="int_ior" value="bk7"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="roughdielectric">
        <point name="center" value="1.5, 0.4, -0.5"/>
        <float name="radius" value="0.4"/>
        <bsdf type="roughdielectric">
            <string name="distribution" value="beckmann"/>
            <float name="alpha" value="0.2"/>
            <string name="int_ior" value="bk7"/>
        </bsdf>
    </shape>
</scene>
