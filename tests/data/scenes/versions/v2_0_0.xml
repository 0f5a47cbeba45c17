<?xml version="1.0" encoding="utf-8"?>
<!-- v0_6_0.xml as a Mitsuba 3 file of version 2.0.0: snake_case names, to_uv; read unchanged. -->
<scene version="2.0.0">
    <integrator type="path">
        <integer name="max_depth" value="4"/>
        <integer name="rr_depth" value="3"/>
        <boolean name="hide_emitters" value="true"/>
    </integrator>

    <sensor type="perspective">
        <string name="fov_axis" value="smaller"/>
        <float name="fov" value="40"/>
        <float name="near_clip" value="0.01"/>
        <float name="far_clip" value="50"/>
        <transform name="to_world">
            <lookat origin="0, 1, 4" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="8"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="32"/>
            <integer name="height" value="24"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="gaussian">
                <float name="stddev" value="0.4"/>
            </rfilter>
        </film>
    </sensor>

    <bsdf type="diffuse" id="checks">
        <texture type="checkerboard" name="reflectance">
            <rgb name="color0" value="0.8, 0.7, 0.6"/>
            <rgb name="color1" value="0.1"/>
            <transform name="to_uv">
                <translate x="0.25" y="-0.5"/>
                <scale x="4" y="2.5"/>
            </transform>
        </texture>
    </bsdf>
    <bsdf type="plastic" id="plastic">
        <rgb name="diffuse_reflectance" value="0.2, 0.4, 0.6"/>
        <float name="int_ior" value="1.6"/>
        <float name="ext_ior" value="1.1"/>
    </bsdf>
    <bsdf type="dielectric" id="glass">
        <float name="int_ior" value="1.45"/>
    </bsdf>

    <include filename="sub_v3.xml"/>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="3"/>
            <rotate x="1" angle="-90"/>
            <translate y="-1"/>
        </transform>
        <ref id="checks"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="-0.8" y="0" z="0"/>
        <float name="radius" value="0.5"/>
        <ref name="bsdf" id="plastic"/>
    </shape>
    <shape type="sphere">
        <transform name="to_world">
            <scale value="0.4"/>
            <translate x="0.8"/>
        </transform>
        <include filename="bsdf_v3_0_0.xml"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale value="0.3"/>
            <translate z="-1"/>
        </transform>
        <ref id="gold"/>
    </shape>
    <shape type="rectangle">
        <boolean name="flip_normals" value="true"/>
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <translate y="3"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="5, 4, 3"/>
        </emitter>
    </shape>
</scene>
