<?xml version="1.0" encoding="utf-8"?>
<!-- Mesh loaders and analytic shapes (meshes made by make_meshes.py in this folder): an OBJ torus with vertex normals and texture coordinates (quads, separate v/vt/vn indices) under a checkerboard; an ASCII PLY blob with smooth normals (rough aluminium); a binary PLY ellipsoid with smooth normals (plastic); a checkered cube (its per-face uvs); a sphere placed by to_world (scale 0.35, rotated, so its uv frame turns) with a checkerboard; a disk as the floor with a polar (r, phi) checkerboard; and a disk light with flip_normals, turned up by to_world so that only the flipped normal makes it shine down. Constant background; path, max_depth 5. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="5"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="42"/>
        <transform name="to_world">
            <lookat origin="0, 2.6, 4.8" target="0, 0.3, 0" up="0, 1, 0"/>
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

    <!-- Facing up after to_world; flip_normals turns its emitting side down. -->
    <shape type="disk" id="light">
        <boolean name="flip_normals" value="true"/>
        <transform name="to_world">
            <scale value="1.2"/>
            <rotate x="1" angle="-90"/>
            <translate value="0.8, 3.2, 1.6"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="3.5, 3.5, 3.5"/>
        </emitter>
    </shape>

    <shape type="disk" id="floor">
        <transform name="to_world">
            <scale value="3"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.7, 0.7, 0.65"/>
                <rgb name="color1" value="0.25, 0.25, 0.3"/>
                <transform name="to_uv">
                    <scale x="8" y="12"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="obj" id="torus">
        <string name="filename" value="torus.obj"/>
        <transform name="to_world">
            <rotate x="1" angle="35"/>
            <translate value="-1.15, 0.45, 0.2"/>
        </transform>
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

    <shape type="ply" id="blob">
        <string name="filename" value="blob_ascii.ply"/>
        <transform name="to_world">
            <translate value="0, 0.42, 0"/>
        </transform>
        <bsdf type="roughconductor">
            <string name="material" value="Al"/>
            <float name="alpha" value="0.15"/>
        </bsdf>
    </shape>

    <shape type="ply" id="ellipsoid">
        <string name="filename" value="ellipsoid_binary.ply"/>
        <transform name="to_world">
            <rotate y="1" angle="30"/>
            <translate value="1.15, 0.28, 0.45"/>
        </transform>
        <bsdf type="plastic">
            <rgb name="diffuse_reflectance" value="0.1, 0.3, 0.8"/>
        </bsdf>
    </shape>

    <shape type="cube" id="cube">
        <transform name="to_world">
            <scale value="0.3"/>
            <rotate y="1" angle="25"/>
            <translate value="0.55, 0.3, -0.9"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.8, 0.2, 0.2"/>
                <rgb name="color1" value="0.9, 0.9, 0.9"/>
                <transform name="to_uv">
                    <scale value="4"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="sphere" id="ball">
        <transform name="to_world">
            <scale value="0.35"/>
            <rotate x="1" angle="60"/>
            <rotate y="1" angle="20"/>
            <translate value="-0.45, 0.35, 1.25"/>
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
</scene>
