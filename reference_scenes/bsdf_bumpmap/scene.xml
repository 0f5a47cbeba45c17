<?xml version="1.0" encoding="utf-8"?>
<!-- bumpmap with a height map made by make_textures.py in this folder (height.png, raw grey). Left: scale 0.05 over rough aluminium (GGX) on a panel; middle: scale 0.08 over diffuse on a sphere (the map tiled 2 x 1 by to_uv); right: scale 0.12 over rough gold (Beckmann) on a panel; the floor: scale 0.03 over the checkered diffuse. Area light + constant background. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="6"/>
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
        <bsdf type="bumpmap">
            <texture type="bitmap">
                <string name="filename" value="height.png"/>
                <boolean name="raw" value="true"/>
                <transform name="to_uv">
                    <scale value="3"/>
                </transform>
            </texture>
            <float name="scale" value="0.03"/>
            <bsdf type="diffuse">
                <texture type="checkerboard" name="reflectance">
                    <rgb name="color0" value="0.7, 0.7, 0.7"/>
                    <rgb name="color1" value="0.3, 0.3, 0.3"/>
                    <transform name="to_uv">
                        <scale value="6"/>
                    </transform>
                </texture>
            </bsdf>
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

    <shape type="rectangle" id="bump_panel_al">
        <transform name="to_world">
            <scale value="0.45"/>
            <rotate y="1" angle="25"/>
            <translate value="-1.15, 0.55, -0.3"/>
        </transform>
        <bsdf type="bumpmap">
            <texture type="bitmap">
                <string name="filename" value="height.png"/>
                <boolean name="raw" value="true"/>
            </texture>
            <float name="scale" value="0.05"/>
            <bsdf type="roughconductor">
                <string name="material" value="Al"/>
                <string name="distribution" value="ggx"/>
                <float name="alpha" value="0.15"/>
            </bsdf>
        </bsdf>
    </shape>

    <shape type="sphere" id="bump_sphere">
        <point name="center" value="0, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="bumpmap">
            <texture type="bitmap">
                <string name="filename" value="height.png"/>
                <boolean name="raw" value="true"/>
                <transform name="to_uv">
                    <scale x="2" y="1"/>
                </transform>
            </texture>
            <float name="scale" value="0.08"/>
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.2, 0.45, 0.75"/>
            </bsdf>
        </bsdf>
    </shape>

    <shape type="rectangle" id="bump_panel_au">
        <transform name="to_world">
            <scale value="0.45"/>
            <rotate y="1" angle="-25"/>
            <translate value="1.15, 0.55, -0.3"/>
        </transform>
        <bsdf type="bumpmap">
            <texture type="bitmap">
                <string name="filename" value="height.png"/>
                <boolean name="raw" value="true"/>
            </texture>
            <float name="scale" value="0.12"/>
            <bsdf type="roughconductor">
                <string name="material" value="Au"/>
                <string name="distribution" value="beckmann"/>
                <float name="alpha" value="0.25"/>
            </bsdf>
        </bsdf>
    </shape>
</scene>
