<?xml version="1.0" encoding="utf-8"?>
<!-- A Mitsuba 0.6-style scene (camelCase names, diffuseReflectance on diffuse,
     uoffset/uscale on a texture). Mitsuba 3 upgrades it on load; v3_0_0.xml is the
     same scene as Mitsuba 3 writes it. The includes keep their own versions. -->
<scene version="0.6.0">
    <integrator type="path">
        <integer name="maxDepth" value="4"/>
        <integer name="rrDepth" value="3"/>
        <boolean name="hideEmitters" value="true"/>
    </integrator>

    <sensor type="perspective">
        <string name="fovAxis" value="smaller"/>
        <float name="fov" value="40"/>
        <float name="nearClip" value="0.01"/>
        <float name="farClip" value="50"/>
        <transform name="toWorld">
            <lookat origin="0, 1, 4" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sampleCount" value="8"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="32"/>
            <integer name="height" value="24"/>
            <string name="pixelFormat" value="rgb"/>
            <rfilter type="gaussian">
                <float name="stddev" value="0.4"/>
            </rfilter>
        </film>
    </sensor>

    <bsdf type="diffuse" id="checks">
        <texture type="checkerboard" name="diffuseReflectance">
            <rgb name="color0" value="0.8, 0.7, 0.6"/>
            <rgb name="color1" value="0.1"/>
            <float name="uoffset" value="0.25"/>
            <float name="voffset" value="-0.5"/>
            <integer name="uscale" value="4"/>
            <float name="vscale" value="2.5"/>
        </texture>
    </bsdf>
    <bsdf type="plastic" id="plastic">
        <!-- plastic's diffuse_reflectance keeps its name: only diffuse renames it -->
        <rgb name="diffuseReflectance" value="0.2, 0.4, 0.6"/>
        <float name="intIOR" value="1.6"/>
        <float name="extIOR" value="1.1"/>
    </bsdf>
    <bsdf type="dielectric" id="glass">
        <float name="intIOR" value="1.45"/>
    </bsdf>

    <include filename="sub_v3.xml"/>

    <shape type="rectangle">
        <transform name="toWorld">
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
        <transform name="toWorld">
            <scale value="0.4"/>
            <translate x="0.8"/>
        </transform>
        <include filename="bsdf_v0_6_0.xml"/>
    </shape>
    <shape type="cube">
        <transform name="toWorld">
            <scale value="0.3"/>
            <translate z="-1"/>
        </transform>
        <ref id="gold"/>
    </shape>
    <shape type="rectangle">
        <boolean name="flipNormals" value="true"/>
        <transform name="toWorld">
            <rotate x="1" angle="-90"/>
            <translate y="3"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="5, 4, 3"/>
        </emitter>
    </shape>
</scene>
