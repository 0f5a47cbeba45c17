<?xml version="1.0" encoding="utf-8"?>
<!-- Catmull-Rom filter (radius 2, negative lobes on 1 < |x| < 2) on high-contrast edges: an orthographic view straight down on a checkerboard (0.95 / 0.02) rotated by 20 degrees, squares of ~7 pixels, with a white disk and a dark sphere whose silhouette and soft shadow cross it; constant background + small area light, max_depth 2. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="2"/>
    </integrator>

    <sensor type="orthographic">
        <transform name="to_world">
            <scale x="1.6" y="1.6"/>
            <lookat origin="0, 5, 0" target="0, 0, 0" up="0, 0, -1"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="96"/>
            <integer name="height" value="72"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="catmullrom"/>
        </film>
    </sensor>

    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <scale value="3"/>
            <rotate x="1" angle="-90"/>
            <rotate y="1" angle="20"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.95, 0.95, 0.95"/>
                <rgb name="color1" value="0.02, 0.02, 0.02"/>
                <transform name="to_uv">
                    <scale value="13"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="disk" id="patch">
        <transform name="to_world">
            <scale value="0.35"/>
            <rotate x="1" angle="-90"/>
            <translate value="-0.8, 0.01, 0.5"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.9, 0.6, 0.1"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="ball">
        <point name="center" value="0.6, 0.35, -0.2"/>
        <float name="radius" value="0.35"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.05, 0.1, 0.3"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="light">
        <point name="center" value="1.5, 2.5, 1.0"/>
        <float name="radius" value="0.2"/>
        <emitter type="area">
            <rgb name="radiance" value="40, 40, 40"/>
        </emitter>
    </shape>

    <emitter type="constant">
        <rgb name="radiance" value="0.5, 0.5, 0.5"/>
    </emitter>
</scene>
