<?xml version="1.0" encoding="utf-8"?>
<!-- The multijitter sampler on a scene where stratification shows: antialiased checker edges, soft
     shadows of a rectangular light, glossy highlights. Path tracer, max_depth 3. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="35"/>
        <transform name="to_world">
            <lookat origin="0, 1.6, 4.6" target="0, 0.45, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="multijitter">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="64"/>
            <integer name="height" value="48"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <emitter type="constant" id="sky">
        <rgb name="radiance" value="0.08, 0.09, 0.11"/>
    </emitter>

    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <scale value="3"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.75, 0.75, 0.75"/>
                <rgb name="color1" value="0.2, 0.2, 0.2"/>
                <transform name="to_uv">
                    <scale value="8"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="sphere" id="diffuse_sphere">
        <point name="center" value="-0.6, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.8, 0.45, 0.25"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="metal_sphere">
        <point name="center" value="0.65, 0.4, 0.3"/>
        <float name="radius" value="0.4"/>
        <bsdf type="roughconductor">
            <string name="material" value="Au"/>
            <float name="alpha" value="0.15"/>
        </bsdf>
    </shape>

    <!-- Rectangular area light above and to the left, facing the spheres: soft shadows. -->
    <shape type="rectangle" id="light">
        <transform name="to_world">
            <scale value="0.5"/>
            <lookat origin="-1.2, 2.8, 1.5" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="14, 13, 12"/>
        </emitter>
    </shape>
</scene>
