<?xml version="1.0" encoding="utf-8"?>
<!-- Cubic B-spline curves (make_curves.py): a helical spring of constant radius, open at both ends (rough copper); 14 hair strands tapering to radius 0.006 (diffuse) placed by a to_world that rotates, scales and moves the points but not the radii; a checkered floor, a rectangle light and a constant background; path, max_depth 5. The camera's up is +z. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="5"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="3.2, -2.6, 1.9" target="0, 0, 0.55" up="0, 0, 1"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="96"/>
            <integer name="height" value="72"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <emitter type="constant">
        <rgb name="radiance" value="0.15, 0.15, 0.2"/>
    </emitter>

    <shape type="rectangle" id="light">
        <transform name="to_world">
            <scale value="0.6"/>
            <rotate y="1" angle="-150"/>
            <translate value="1.2, 0.8, 2.4"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="9, 8, 7"/>
        </emitter>
    </shape>

    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <scale value="3"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.7, 0.7, 0.65"/>
                <rgb name="color1" value="0.3, 0.3, 0.35"/>
                <transform name="to_uv">
                    <scale value="10"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="bsplinecurve" id="spring">
        <string name="filename" value="spring.txt"/>
        <bsdf type="roughconductor">
            <string name="material" value="Cu"/>
            <float name="alpha" value="0.25"/>
        </bsdf>
    </shape>

    <shape type="bsplinecurve" id="hair">
        <string name="filename" value="hair.txt"/>
        <transform name="to_world">
            <scale value="1.2"/>
            <rotate z="1" angle="25"/>
            <translate value="-0.9, 0.9, 0"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.75, 0.45, 0.2"/>
        </bsdf>
    </shape>
</scene>
