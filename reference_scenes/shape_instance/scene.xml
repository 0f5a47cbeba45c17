<?xml version="1.0" encoding="utf-8"?>
<!-- Instancing: two shapegroups placed by instances with their own to_world. Group "blob_on_ball": the PLY blob (../common/blob.ply, smooth normals, rough aluminium) and a checkered sphere above it, moved by its own to_world; group "torus": the OBJ torus of ../shape_meshes (uvs and normals) under a checkerboard. Three instances of the first (one uniformly scaled and turned, one squashed and sheared: its sphere becomes an ellipsoid, its normals go by the inverse transpose), two of the torus (one mirrored, det < 0). Disk floor and disk light outside the groups (emitters cannot be instanced); constant background; path, max_depth 5. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="5"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, 2.8, 5.2" target="0, 0.4, 0" up="0, 1, 0"/>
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
        <rgb name="radiance" value="0.2, 0.2, 0.25"/>
    </emitter>

    <shape type="disk" id="light">
        <boolean name="flip_normals" value="true"/>
        <transform name="to_world">
            <scale value="1.2"/>
            <rotate x="1" angle="-90"/>
            <translate value="-0.6, 3.4, 1.4"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="3.5, 3.5, 3.5"/>
        </emitter>
    </shape>

    <shape type="disk" id="floor">
        <transform name="to_world">
            <scale value="3.5"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.6, 0.6, 0.55"/>
        </bsdf>
    </shape>

    <shape type="shapegroup" id="blob_on_ball">
        <shape type="ply">
            <string name="filename" value="../common/blob.ply"/>
            <transform name="to_world">
                <scale value="0.5"/>
                <translate value="0, 0.5, 0"/>
            </transform>
            <bsdf type="roughconductor">
                <string name="material" value="Al"/>
                <float name="alpha" value="0.15"/>
            </bsdf>
        </shape>
        <shape type="sphere">
            <float name="radius" value="0.25"/>
            <transform name="to_world">
                <rotate x="1" angle="60"/>
                <translate value="0, 1.25, 0"/>
            </transform>
            <bsdf type="diffuse">
                <texture type="checkerboard" name="reflectance">
                    <rgb name="color0" value="0.2, 0.7, 0.3"/>
                    <rgb name="color1" value="0.9, 0.9, 0.85"/>
                    <transform name="to_uv">
                        <scale x="8" y="4"/>
                    </transform>
                </texture>
            </bsdf>
        </shape>
    </shape>

    <shape type="shapegroup" id="torus">
        <shape type="obj">
            <string name="filename" value="../shape_meshes/torus.obj"/>
            <bsdf type="diffuse">
                <texture type="checkerboard" name="reflectance">
                    <rgb name="color0" value="0.85, 0.6, 0.1"/>
                    <rgb name="color1" value="0.1, 0.2, 0.6"/>
                    <transform name="to_uv">
                        <scale x="8" y="4"/>
                    </transform>
                </texture>
            </bsdf>
        </shape>
    </shape>

    <shape type="instance" id="blob_a">
        <ref id="blob_on_ball"/>
    </shape>

    <shape type="instance" id="blob_b">
        <ref id="blob_on_ball"/>
        <transform name="to_world">
            <rotate y="1" angle="40"/>
            <scale value="0.8"/>
            <translate value="-1.5, 0, -0.3"/>
        </transform>
    </shape>

    <!-- squashed and sheared: not a similarity -->
    <shape type="instance" id="blob_c">
        <ref id="blob_on_ball"/>
        <transform name="to_world">
            <matrix value="1.1 0.35 0 1.5  0 0.7 0 0  0 0 0.9 -0.4  0 0 0 1"/>
        </transform>
    </shape>

    <shape type="instance" id="torus_a">
        <ref id="torus"/>
        <transform name="to_world">
            <rotate x="1" angle="35"/>
            <scale value="0.8"/>
            <translate value="-0.8, 0.4, 1.4"/>
        </transform>
    </shape>

    <!-- mirrored (det < 0) -->
    <shape type="instance" id="torus_b">
        <ref id="torus"/>
        <transform name="to_world">
            <rotate z="1" angle="20"/>
            <scale x="-0.7" y="0.7" z="0.7"/>
            <translate value="1.0, 0.35, 1.3"/>
        </transform>
    </shape>
</scene>
