<?xml version="1.0" encoding="utf-8"?>
<!-- BSDF combinators. Left: twosided with two BSDFs on two small panels, the upper facing the camera (front: red diffuse), the lower turned away (back: rough gold). Middle left: blendbsdf of diffuse and conductor, weighted by a checkerboard. Middle right: a sphere with the null BSDF (invisible to camera rays, but it still blocks shadow rays, as in Mitsuba's path integrator). Right: a mask with a checkerboard opacity over green diffuse. -->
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

    <shape type="rectangle" id="twosided_front">
        <transform name="to_world">
            <scale value="0.3"/>
            <rotate y="1" angle="25"/>
            <translate value="-1.25, 1.05, 0"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.8, 0.1, 0.1"/>
            </bsdf>
            <bsdf type="roughconductor">
                <string name="material" value="Au"/>
                <float name="alpha" value="0.2"/>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="rectangle" id="twosided_back">
        <transform name="to_world">
            <scale value="0.3"/>
            <rotate y="1" angle="205"/>
            <translate value="-1.25, 0.35, 0"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.8, 0.1, 0.1"/>
            </bsdf>
            <bsdf type="roughconductor">
                <string name="material" value="Au"/>
                <float name="alpha" value="0.2"/>
            </bsdf>
        </bsdf>
    </shape>

    <shape type="sphere" id="blend">
        <point name="center" value="-0.4, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="blendbsdf">
            <texture type="checkerboard" name="weight">
                <float name="color0" value="0.15"/>
                <float name="color1" value="0.85"/>
                <transform name="to_uv">
                    <scale x="8" y="4"/>
                </transform>
            </texture>
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.2, 0.3, 0.8"/>
            </bsdf>
            <bsdf type="conductor">
                <string name="material" value="Ag"/>
            </bsdf>
        </bsdf>
    </shape>

    <shape type="sphere" id="null">
        <point name="center" value="0.5, 0.4, 0.2"/>
        <float name="radius" value="0.4"/>
        <bsdf type="null"/>
    </shape>

    <shape type="rectangle" id="mask">
        <transform name="to_world">
            <scale x="0.4" y="0.55"/>
            <rotate y="1" angle="-20"/>
            <translate value="1.2, 0.6, -0.3"/>
        </transform>
        <bsdf type="mask">
            <texture type="checkerboard" name="opacity">
                <float name="color0" value="0.1"/>
                <float name="color1" value="1.0"/>
                <transform name="to_uv">
                    <scale value="4"/>
                </transform>
            </texture>
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.2, 0.7, 0.2"/>
            </bsdf>
        </bsdf>
    </shape>
</scene>
