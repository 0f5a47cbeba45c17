<?xml version="1.0" encoding="utf-8"?>
<!-- pbr's scene of shape_bezierpatch: the same as scene.xml, with the Bézier patches as
     bezierpatch shapes (make_meshes.py writes their tessellations to the PLY files that
     scene.xml, rendered by Mitsuba for the reference, holds). A dome of four cubic sphere
     octants (dome.txt, placed by to_world) under a checkerboard on its (u, v); a wavy 2 x 2
     patch sheet (sheet.txt) in two-sided rough plastic; a shallow inline patch facing down
     as the area light; a diffuse rectangle floor; dim constant background; path, max_depth 5. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="5"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 1.5, 3.3" target="0, 0.35, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="80"/>
            <integer name="height" value="60"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <emitter type="constant">
        <rgb name="radiance" value="0.15, 0.15, 0.18"/>
    </emitter>

    <shape type="bezierpatch" id="light">
        <string name="control_points" value="-0.3 -0.3 0.12, -0.3 -0.1 0.0666667, -0.3 0.1 0.0666667, -0.3 0.3 0.12, -0.1 -0.3 0.0666667, -0.1 -0.1 0.0133333, -0.1 0.1 0.0133333, -0.1 0.3 0.0666667, 0.1 -0.3 0.0666667, 0.1 -0.1 0.0133333, 0.1 0.1 0.0133333, 0.1 0.3 0.0666667, 0.3 -0.3 0.12, 0.3 -0.1 0.0666667, 0.3 0.1 0.0666667, 0.3 0.3 0.12"/>
        <transform name="to_world">
            <rotate x="1" angle="90"/>
            <scale value="1.6"/>
            <translate value="0.2, 2.0, 0.6"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="6, 6, 6"/>
        </emitter>
    </shape>

    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <scale value="3"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.6, 0.6, 0.55"/>
        </bsdf>
    </shape>

    <shape type="bezierpatch" id="dome">
        <string name="filename" value="dome.txt"/>
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <scale value="0.45"/>
            <translate value="-0.6, 0, 0.1"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.85, 0.55, 0.1"/>
                <rgb name="color1" value="0.1, 0.25, 0.7"/>
                <transform name="to_uv">
                    <scale x="8" y="4"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="bezierpatch" id="sheet">
        <string name="filename" value="sheet.txt"/>
        <transform name="to_world">
            <rotate y="1" angle="-35"/>
            <rotate x="1" angle="-70"/>
            <scale value="0.45"/>
            <translate value="0.6, 0.45, -0.1"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="roughplastic">
                <rgb name="diffuse_reflectance" value="0.2, 0.55, 0.25"/>
                <float name="alpha" value="0.2"/>
            </bsdf>
        </bsdf>
    </shape>
</scene>
