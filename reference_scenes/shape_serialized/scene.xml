<?xml version="1.0" encoding="utf-8"?>
<!-- Serialized meshes (files made by make_meshes.py in this folder): from meshes.serialized (version 4, single precision, three meshes), a torus knot with file normals and texture coordinates under a checkerboard (shape_index 0, rotated and shifted by to_world); a bumpy rock without normals, so both renderers compute them, in rough plastic (shape_index 1; its vertex colors are read past); and a square panel as the area light, scaled and lifted by to_world, whose flip_normals turns the emitting side down (shape_index 2). From gem_v3.serialized (version 3, double precision): a bipyramid with face_normals, which discards its file normals, in rough gold. A diffuse rectangle floor; dim constant background; path, max_depth 5. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="5"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 1.9, 3.6" target="0, 0.3, 0" up="0, 1, 0"/>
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
        <rgb name="radiance" value="0.15, 0.15, 0.18"/>
    </emitter>

    <!-- The panel faces +y in the file; flip_normals makes it shine down. -->
    <shape type="serialized" id="light">
        <string name="filename" value="meshes.serialized"/>
        <integer name="shape_index" value="2"/>
        <boolean name="flip_normals" value="true"/>
        <transform name="to_world">
            <scale value="1.4"/>
            <translate value="-0.5, 2.4, 0.8"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="4, 4, 4"/>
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

    <shape type="serialized" id="knot">
        <string name="filename" value="meshes.serialized"/>
        <transform name="to_world">
            <rotate x="1" angle="20"/>
            <translate value="-0.75, 0.45, 0"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.85, 0.55, 0.1"/>
                <rgb name="color1" value="0.1, 0.25, 0.7"/>
                <transform name="to_uv">
                    <scale x="24" y="2"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="serialized" id="rock">
        <string name="filename" value="meshes.serialized"/>
        <integer name="shape_index" value="1"/>
        <transform name="to_world">
            <rotate y="1" angle="30"/>
            <translate value="0.75, 0.38, 0.1"/>
        </transform>
        <bsdf type="roughplastic">
            <rgb name="diffuse_reflectance" value="0.2, 0.55, 0.25"/>
            <float name="alpha" value="0.2"/>
        </bsdf>
    </shape>

    <shape type="serialized" id="gem">
        <string name="filename" value="gem_v3.serialized"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <rotate y="1" angle="10"/>
            <translate value="0.05, 0.25, 1.05"/>
        </transform>
        <bsdf type="roughconductor">
            <string name="material" value="Au"/>
            <float name="alpha" value="0.12"/>
        </bsdf>
    </shape>
</scene>
