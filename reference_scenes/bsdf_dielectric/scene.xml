<?xml version="1.0" encoding="utf-8"?>
<!-- Smooth dielectrics: a bk7 glass sphere (named int_ior preset), a tinted water sphere (int_ior 'water', ext_ior 'air' by name) and a thindielectric pane (diamond) standing in front of the wall; caustics come from BSDF-sampled hits of the light only. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="16"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="32"/>
        <transform name="to_world">
            <lookat origin="0, 1.7, 5.5" target="0, 0.45, 0" up="0, 1, 0"/>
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

    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <scale value="3"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.7, 0.7, 0.7"/>
                <rgb name="color1" value="0.3, 0.3, 0.3"/>
                <transform name="to_uv">
                    <scale value="6"/>
                </transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="rectangle" id="back_wall">
        <transform name="to_world">
            <scale value="3"/>
            <translate value="0, 2, -1.5"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.55, 0.5, 0.45"/>
        </bsdf>
    </shape>

    <!-- Rectangular area light above, in front and to the right, facing the scene. -->
    <shape type="rectangle" id="light">
        <transform name="to_world">
            <scale value="1.2"/>
            <lookat origin="1.5, 3.5, 2.5" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="8, 8, 8"/>
        </emitter>
    </shape>

    <emitter type="constant">
        <rgb name="radiance" value="0.25, 0.25, 0.25"/>
    </emitter>

    <shape type="sphere" id="glass">
        <point name="center" value="-0.8, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="dielectric">
            <string name="int_ior" value="bk7"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="water">
        <point name="center" value="0.8, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="dielectric">
            <string name="int_ior" value="water"/>
            <string name="ext_ior" value="air"/>
            <rgb name="specular_transmittance" value="0.6, 0.85, 1.0"/>
        </bsdf>
    </shape>

    <!-- A pane of 0.5 x 0.7, turned 30 degrees about y, between the spheres and the wall. -->
    <shape type="rectangle" id="pane">
        <transform name="to_world">
            <scale x="0.5" y="0.7"/>
            <rotate y="1" angle="30"/>
            <translate value="0, 0.7, -0.8"/>
        </transform>
        <bsdf type="thindielectric">
            <string name="int_ior" value="diamond"/>
        </bsdf>
    </shape>
</scene>
