<?xml version="1.0" encoding="utf-8"?>
<!-- Mesh attributes as textures: a height-field terrain whose diffuse reflectance is its
     interpolated vertex colour (uchar red/green/blue, scaled by 1/255) and, on it, an
     octahedron whose reflectance is a per-face colour (float r/g/b on the face element),
     under a directional light and a dim constant environment; path, max_depth 3.
     The meshes come from make_meshes.py. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, 2.1, 2.6" target="0, 0.1, 0" up="0, 1, 0"/>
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

    <emitter type="directional" id="sun">
        <vector name="direction" value="-0.4, -1, -0.3"/>
        <rgb name="irradiance" value="2.5, 2.4, 2.2"/>
    </emitter>

    <emitter type="constant" id="sky">
        <rgb name="radiance" value="0.25, 0.3, 0.4"/>
    </emitter>

    <shape type="ply" id="terrain">
        <string name="filename" value="terrain.ply"/>
        <bsdf type="diffuse">
            <texture type="mesh_attribute" name="reflectance">
                <string name="name" value="vertex_color"/>
                <float name="scale" value="0.00392156862745098"/>
            </texture>
        </bsdf>
    </shape>

    <shape type="ply" id="gem">
        <string name="filename" value="gem.ply"/>
        <bsdf type="diffuse">
            <texture type="mesh_attribute" name="reflectance">
                <string name="name" value="face_color"/>
            </texture>
        </bsdf>
    </shape>
</scene>
