<?xml version="1.0" encoding="utf-8"?>
<!-- Measured polarized BSDFs (a synthetic pBRDF in Baek et al. 2020's layout, make_pbsdf.py), rendered unpolarized as Mitsuba's RGB variants do: at 470 nm (darker diffuse, alpha_sample far sharper than the lobe) and at 620 nm (interpolated between 600 and 650 nm, alpha_sample the lobe's). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="8"/>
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

    <shape type="sphere" id="blue_light">
        <point name="center" value="-0.6, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="measured_polarized">
            <string name="filename" value="glossy.pbsdf"/>
            <float name="wavelength" value="470"/>
            <float name="alpha_sample" value="0.05"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="red_light">
        <point name="center" value="0.6, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="measured_polarized">
            <string name="filename" value="glossy.pbsdf"/>
            <float name="wavelength" value="620"/>
            <float name="alpha_sample" value="0.2"/>
        </bsdf>
    </shape>
</scene>
