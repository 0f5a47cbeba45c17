<?xml version="1.0" encoding="utf-8"?>
<!-- thinlens camera (aperture_radius 0.25, focus_distance 6) with hdrfilm's default reconstruction filter (gaussian, stddev 0.5, radius 2: no rfilter given). A fine, high-contrast checkered floor recedes from distance 3.5 to 12, so that its checks are sharp near the focal plane and blurred, by a growing circle of confusion, in front of and behind it; a checkered sphere sits on the focal plane, another one in front of it and a third behind it. Lit by a uniform constant background only, direct lighting (max_depth 2), so that pixel noise is mostly the defocus and pixel-footprint spread and the test is sensitive to the aperture radius and the focus distance. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="2"/>
    </integrator>

    <sensor type="thinlens" id="sensor">
        <float name="fov" value="40"/>
        <float name="aperture_radius" value="0.25"/>
        <float name="focus_distance" value="6"/>
        <transform name="to_world">
            <lookat origin="0, 4, 4.5" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="96"/>
            <integer name="height" value="72"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>

    <emitter type="constant">
        <rgb name="radiance" value="1, 1, 1"/>
    </emitter>

    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <scale value="6"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.9, 0.85, 0.8"/>
                <rgb name="color1" value="0.03, 0.03, 0.05"/>
                <transform name="to_uv">
                    <scale value="32"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <!-- On the focal plane (distance 6 along the view axis). -->
    <shape type="sphere" id="sharp">
        <point name="center" value="0.9, 0.4, 0.3"/>
        <float name="radius" value="0.4"/>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.9, 0.8, 0.1"/>
                <rgb name="color1" value="0.05, 0.05, 0.3"/>
                <transform name="to_uv">
                    <scale x="10" y="5"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <!-- In front of the focal plane. -->
    <shape type="sphere" id="near">
        <point name="center" value="-0.9, 0.3, 1.7"/>
        <float name="radius" value="0.3"/>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.1, 0.8, 0.2"/>
                <rgb name="color1" value="0.9, 0.9, 0.9"/>
                <transform name="to_uv">
                    <scale x="8" y="4"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <!-- Behind the focal plane. -->
    <shape type="sphere" id="far">
        <point name="center" value="-1.2, 0.5, -2.5"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.8, 0.2, 0.2"/>
                <rgb name="color1" value="0.9, 0.9, 0.9"/>
                <transform name="to_uv">
                    <scale x="10" y="5"/>
                </transform>
            </texture>
        </bsdf>
    </shape>
</scene>
