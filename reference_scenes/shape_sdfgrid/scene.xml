<?xml version="1.0" encoding="utf-8"?>
<!-- SDF grids (written by make_sdf.py in this folder): a torus fused with a sphere, with the default smooth shading normals, under a diffuse BSDF; a wavy blob with analytic normals under rough aluminium, placed by a non-uniformly scaling to_world; a diffuse floor; a rectangle area light and a constant background; path, max_depth 5. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="5"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0.5, 2.2, 3.6" target="0.5, 0.45, 0.3" up="0, 1, 0"/>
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

    <shape type="rectangle" id="light">
        <transform name="to_world">
            <scale value="0.6"/>
            <rotate x="1" angle="90"/>
            <translate value="0.3, 2.6, 0.8"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="6, 6, 5"/>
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

    <shape type="sdfgrid" id="torus">
        <string name="filename" value="torus.vol"/>
        <transform name="to_world">
            <translate value="-0.5, -0.5, -0.5"/>
            <scale value="1.1"/>
            <translate value="-0.1, 0.45, 0.3"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.8, 0.35, 0.15"/>
        </bsdf>
    </shape>

    <shape type="sdfgrid" id="blob">
        <string name="filename" value="blob.vol"/>
        <string name="normals" value="analytic"/>
        <transform name="to_world">
            <translate value="-0.5, -0.5, -0.5"/>
            <scale x="0.9" y="1.2" z="0.9"/>
            <translate value="1.05, 0.55, -0.2"/>
        </transform>
        <bsdf type="roughconductor">
            <string name="material" value="Al"/>
            <float name="alpha" value="0.2"/>
        </bsdf>
    </shape>
</scene>
