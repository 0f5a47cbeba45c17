<?xml version="1.0" encoding="utf-8"?>
<!-- pbr's scene of shape_loopsubdiv: the same as scene.xml, with the subdivision surfaces as
     loopsubdiv shapes (make_meshes.py writes their limit meshes to the PLY files that
     scene.xml, rendered by Mitsuba for the reference, holds). A tetrahedron (inline P and
     indices, 4 levels) in diffuse orange; an open cloth grid from an OBJ whose vertices are
     split per face (welded, boundary crease, 3 levels) in two-sided rough plastic; a cube
     from a PLY (3 levels) in rough gold; an inline octahedron (2 levels) as the area light;
     a diffuse rectangle floor; dim constant background; path, max_depth 5. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="5"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 1.5, 3.3" target="0, 0.35, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="80"/>
            <integer name="height" value="60"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <emitter type="constant">
        <rgb name="radiance" value="0.15, 0.15, 0.18"/>
    </emitter>

    <shape type="loopsubdiv" id="light">
        <integer name="levels" value="2"/>
        <string name="P" value="1 0 0, -1 0 0, 0 1 0, 0 -1 0, 0 0 1, 0 0 -1"/>
        <string name="indices" value="0 2 4, 2 1 4, 1 3 4, 3 0 4, 2 0 5, 1 2 5, 3 1 5, 0 3 5"/>
        <transform name="to_world">
            <scale value="0.25"/>
            <translate value="0.3, 2.0, 0.7"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="6, 6, 6"/>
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

    <shape type="loopsubdiv" id="tetrahedron">
        <integer name="levels" value="4"/>
        <string name="P" value="1 1 1, 1 -1 -1, -1 1 -1, -1 -1 1"/>
        <string name="indices" value="0 1 2, 0 3 1, 0 2 3, 1 3 2"/>
        <transform name="to_world">
            <rotate y="1" angle="20"/>
            <scale value="1.3"/>
            <translate value="-0.75, 0.45, 0.2"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.8, 0.45, 0.1"/>
        </bsdf>
    </shape>

    <shape type="loopsubdiv" id="cloth">
        <integer name="levels" value="3"/>
        <string name="filename" value="cloth.obj"/>
        <transform name="to_world">
            <rotate y="1" angle="-30"/>
            <rotate x="1" angle="-75"/>
            <scale value="0.45"/>
            <translate value="0.65, 0.5, -0.25"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="roughplastic">
                <rgb name="diffuse_reflectance" value="0.2, 0.55, 0.25"/>
                <float name="alpha" value="0.2"/>
            </bsdf>
        </bsdf>
    </shape>

    <shape type="loopsubdiv" id="cube">
        <integer name="levels" value="3"/>
        <string name="filename" value="cube.ply"/>
        <transform name="to_world">
            <rotate y="1" angle="35"/>
            <scale value="0.3"/>
            <translate value="0.1, 0.18, 0.75"/>
        </transform>
        <bsdf type="roughconductor">
            <string name="material" value="Au"/>
            <float name="alpha" value="0.15"/>
        </bsdf>
    </shape>
</scene>
