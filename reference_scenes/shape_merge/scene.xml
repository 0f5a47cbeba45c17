<?xml version="1.0" encoding="utf-8"?>
<!-- merge: one merge holding the OBJ torus of ../shape_meshes, two cubes and a rectangle that share the BSDF "checks" and all have uvs and normals (they become one mesh of 602 triangles: vertices and faces concatenated), the PLY blob of ../common with the same BSDF but no uvs (a group of its own, kept), a cube with its own BSDF and a sphere (both passed on as they are), as Mitsuba groups them. Disk floor and disk light outside it; constant background; path, max_depth 5. -->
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
            <rgb name="reflectance" value="0.6, 0.6, 0.55"/>
        </bsdf>
    </shape>

    <bsdf type="diffuse" id="checks">
        <texture type="checkerboard" name="reflectance">
            <rgb name="color0" value="0.85, 0.6, 0.1"/>
            <rgb name="color1" value="0.1, 0.2, 0.6"/>
            <transform name="to_uv">
                <scale x="8" y="4"/>
            </transform>
        </texture>
    </bsdf>

    <shape type="merge" id="merged">
        <shape type="obj">
            <string name="filename" value="../shape_meshes/torus.obj"/>
            <transform name="to_world">
                <rotate x="1" angle="35"/>
                <translate value="-1.15, 0.45, 0.2"/>
            </transform>
            <ref id="checks"/>
        </shape>
        <shape type="ply">
            <string name="filename" value="../common/blob.ply"/>
            <transform name="to_world">
                <scale value="0.45"/>
                <translate value="0.1, 0.45, 0"/>
            </transform>
            <ref id="checks"/>
        </shape>
        <shape type="cube">
            <transform name="to_world">
                <scale value="0.3"/>
                <rotate y="1" angle="25"/>
                <translate value="0.55, 0.3, -0.9"/>
            </transform>
            <ref id="checks"/>
        </shape>
        <shape type="cube">
            <transform name="to_world">
                <scale value="0.25"/>
                <rotate y="1" angle="-15"/>
                <translate value="1.3, 0.25, 0.6"/>
            </transform>
            <ref id="checks"/>
        </shape>
        <shape type="rectangle">
            <transform name="to_world">
                <scale value="0.5"/>
                <rotate y="1" angle="-30"/>
                <translate value="-0.3, 0.55, -1.3"/>
            </transform>
            <ref id="checks"/>
        </shape>
        <shape type="cube">
            <transform name="to_world">
                <scale value="0.2"/>
                <translate value="-0.45, 0.2, 1.25"/>
            </transform>
            <bsdf type="roughconductor">
                <string name="material" value="Al"/>
                <float name="alpha" value="0.15"/>
            </bsdf>
        </shape>
        <shape type="sphere">
            <float name="radius" value="0.3"/>
            <transform name="to_world">
                <translate value="0.5, 0.3, 1.3"/>
            </transform>
            <bsdf type="plastic">
                <rgb name="diffuse_reflectance" value="0.1, 0.3, 0.8"/>
            </bsdf>
        </shape>
    </shape>
</scene>
