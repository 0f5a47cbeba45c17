<?xml version="1.0" encoding="utf-8"?>
<!-- Loop subdivision surfaces as Mitsuba renders them: the scene of pbr_scene.xml with each
     loopsubdiv shape replaced by its limit mesh (world space, limit normals), which
     make_meshes.py writes to light_limit.ply, tetrahedron_limit.ply, cloth_limit.ply and
     cube_limit.ply. Mitsuba has no subdivision surfaces; tests/test_loopsubdiv.py renders
     pbr_scene.xml with pbr against this reference. -->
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

    <shape type="ply" id="light">
        <string name="filename" value="light_limit.ply"/>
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

    <shape type="ply" id="tetrahedron">
        <string name="filename" value="tetrahedron_limit.ply"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.8, 0.45, 0.1"/>
        </bsdf>
    </shape>

    <shape type="ply" id="cloth">
        <string name="filename" value="cloth_limit.ply"/>
        <bsdf type="twosided">
            <bsdf type="roughplastic">
                <rgb name="diffuse_reflectance" value="0.2, 0.55, 0.25"/>
                <float name="alpha" value="0.2"/>
            </bsdf>
        </bsdf>
    </shape>

    <shape type="ply" id="cube">
        <string name="filename" value="cube_limit.ply"/>
        <bsdf type="roughconductor">
            <string name="material" value="Au"/>
            <float name="alpha" value="0.15"/>
        </bsdf>
    </shape>
</scene>
