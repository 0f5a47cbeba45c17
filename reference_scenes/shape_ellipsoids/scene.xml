<?xml version="1.0" encoding="utf-8"?>
<!-- Ellipsoids (written by make_ellipsoids.py in this folder) as surfaces: six analytic ellipsoids (extent 1) under a blend of two diffuse BSDFs weighted by their face_mix attribute (a mesh_attribute texture, read with eval_1); the same six as an ellipsoidsmesh (uv_sphere shells) placed by a rotating, uniformly scaling to_world under rough copper; a diffuse floor, a rectangle area light and a dim constant background; path, max_depth 4. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="4"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0.6, 1.9, 2.6" target="0.6, 0.2, 0" up="0, 1, 0"/>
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

    <emitter type="constant">
        <rgb name="radiance" value="0.15, 0.15, 0.18"/>
    </emitter>

    <shape type="rectangle" id="light">
        <transform name="to_world">
            <scale value="0.5"/>
            <rotate x="1" angle="90"/>
            <translate value="0.3, 2.4, 0.6"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="8, 8, 7"/>
        </emitter>
    </shape>

    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <scale value="3"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.5, 0.5, 0.45"/>
        </bsdf>
    </shape>

    <shape type="ellipsoids" id="analytic">
        <string name="filename" value="ellipsoids.ply"/>
        <float name="extent" value="1"/>
        <bsdf type="blendbsdf">
            <texture type="mesh_attribute" name="weight">
                <string name="name" value="face_mix"/>
            </texture>
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.8, 0.25, 0.1"/>
            </bsdf>
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.1, 0.35, 0.8"/>
            </bsdf>
        </bsdf>
    </shape>

    <shape type="ellipsoidsmesh" id="shells">
        <string name="filename" value="ellipsoids.ply"/>
        <float name="extent" value="1"/>
        <string name="shell" value="uv_sphere"/>
        <transform name="to_world">
            <rotate y="1" angle="40"/>
            <scale value="0.8"/>
            <translate value="1.35, 0, -0.2"/>
        </transform>
        <bsdf type="roughconductor">
            <string name="material" value="Cu"/>
            <float name="alpha" value="0.25"/>
        </bsdf>
    </shape>
</scene>
