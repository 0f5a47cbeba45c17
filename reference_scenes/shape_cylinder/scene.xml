<?xml version="1.0" encoding="utf-8"?>
<!-- Open cylinders (no caps): a checkered post along z from p0 to p1 (its uv map: u around, v along); a tilted pipe from p0/p1 seen partly from inside through its open end (two-sided diffuse, so the inside shows); a rough-gold cylinder placed by a rotating and uniformly scaling to_world; a thin emissive tube light standing along z (its axis unrotated); a checkered rectangle floor; constant background; path, max_depth 5. The camera's up is +z. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="5"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="4.2, -3.4, 2.4" target="0, 0, 0.6" up="0, 0, 1"/>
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

    <shape type="cylinder" id="tube_light">
        <point name="p0" x="-1.2" y="1.0" z="0.0"/>
        <point name="p1" x="-1.2" y="1.0" z="2.2"/>
        <float name="radius" value="0.08"/>
        <emitter type="area">
            <rgb name="radiance" value="9, 8, 6"/>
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

    <shape type="cylinder" id="post">
        <point name="p0" x="0.4" y="-0.6" z="0"/>
        <point name="p1" x="0.4" y="-0.6" z="1.3"/>
        <float name="radius" value="0.3"/>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.85, 0.55, 0.1"/>
                <rgb name="color1" value="0.1, 0.25, 0.6"/>
                <transform name="to_uv">
                    <scale x="8" y="4"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="cylinder" id="pipe">
        <point name="p0" x="-0.2" y="0.9" z="0.35"/>
        <point name="p1" x="1.4" y="0.2" z="0.6"/>
        <float name="radius" value="0.32"/>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.2, 0.7, 0.3"/>
            </bsdf>
        </bsdf>
    </shape>

    <shape type="cylinder" id="gold">
        <float name="radius" value="0.5"/>
        <transform name="to_world">
            <scale value="0.6"/>
            <rotate x="1" angle="-65"/>
            <rotate z="1" angle="30"/>
            <translate value="-0.6, -1.2, 0.35"/>
        </transform>
        <bsdf type="roughconductor">
            <string name="material" value="Au"/>
            <float name="alpha" value="0.2"/>
        </bsdf>
    </shape>
</scene>
