<?xml version="1.0" encoding="utf-8"?>
<!-- checkerboard textures: the floor (scale 6); a panel with a to_uv of scale 5 and rotate 45 degrees; a sphere with a coloured checkerboard (scale 8 x 4); a roughconductor sphere whose alpha is a scalar checkerboard (0.03 / 0.4); a panel with Mitsuba's default colours and to_uv. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="4"/>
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

    <shape type="rectangle" id="rotated_panel">
        <transform name="to_world">
            <scale value="0.45"/>
            <rotate y="1" angle="25"/>
            <translate value="-1.15, 0.55, -0.4"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.9, 0.8, 0.1"/>
                <rgb name="color1" value="0.1, 0.2, 0.6"/>
                <transform name="to_uv">
                    <scale value="5"/>
                    <rotate z="1" angle="45"/>
                </transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="rectangle" id="default_panel">
        <transform name="to_world">
            <scale value="0.4"/>
            <rotate y="1" angle="-25"/>
            <translate value="1.2, 0.5, -0.6"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="checker_sphere">
        <point name="center" value="-0.35, 0.4, 0.3"/>
        <float name="radius" value="0.4"/>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.8, 0.2, 0.1"/>
                <rgb name="color1" value="0.9, 0.9, 0.9"/>
                <transform name="to_uv">
                    <scale x="8" y="4"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="sphere" id="checker_alpha">
        <point name="center" value="0.6, 0.4, 0.2"/>
        <float name="radius" value="0.4"/>
        <bsdf type="roughconductor">
            <string name="material" value="Cr"/>
            <string name="distribution" value="ggx"/>
            <texture type="checkerboard" name="alpha">
                <float name="color0" value="0.03"/>
                <float name="color1" value="0.4"/>
                <transform name="to_uv">
                    <scale x="6" y="3"/>
                </transform>
            </texture>
        </bsdf>
    </shape>
</scene>
