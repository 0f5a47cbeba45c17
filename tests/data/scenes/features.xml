<?xml version="1.0" encoding="utf-8"?>
<!-- Every XML feature the parser supports, read by tests/test_scene_xml.py. -->
<scene version="3.0.0">
    <default name="spp" value="16"/>
    <default name="res" value="32"/>
    <path value="textures"/>

    <integrator type="path">
        <integer name="max_depth" value="$res"/>
        <boolean name="hide_emitters" value="True"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="39.3077"/>
        <transform name="to_world">
            <lookat origin="0, 1, 6.8" target="0 1 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="24"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>

    <texture type="bitmap" id="wood">
        <string name="filename" value="wood.txt"/>
    </texture>

    <bsdf type="diffuse" id="red">
        <rgb name="reflectance" value="0.8, 0.1 0.1"/>
    </bsdf>

    <bsdf type="twosided" id="two">
        <bsdf type="diffuse">
            <ref name="reflectance" id="wood"/>
        </bsdf>
    </bsdf>

    <shape type="sphere" id="ball">
        <point name="center" x="1" y="2" z="3"/>
        <float name="radius" value="0.5"/>
        <ref id="red"/>
    </shape>

    <shape type="sphere">
        <point name="center" value="-1 0 0"/>
        <transform name="to_world">
            <scale value="2"/>
            <rotate x="1" angle="90"/>
            <translate x="1" y="0" z="0"/>
        </transform>
        <ref id="red"/>
        <emitter type="area">
            <spectrum name="radiance" value="2.5"/>
        </emitter>
    </shape>

    <shape type="allkinds">
        <float name="f" value="-1.5e-1"/>
        <integer name="i" value="-7"/>
        <boolean name="b" value="false"/>
        <string name="s" value="a \$literal dollar"/>
        <point name="p" value="1, 2, 3"/>
        <vector name="v" value="0.5"/>
        <rgb name="c" value="0.25"/>
        <spectrum name="spec" value="400:0.1, 500:0.5, 600:0.9, 700:0.2"/>
        <transform name="t">
            <matrix value="1 0 0 1  0 1 0 2  0 0 1 3  0 0 0 1"/>
        </transform>
        <bsdf type="diffuse" name="child"/>
        <ref id="two"/>
    </shape>
</scene>
