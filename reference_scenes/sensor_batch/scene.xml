<?xml version="1.0" encoding="utf-8"?>
<!-- batch sensor: three views side by side in one 96 x 48 film (Gaussian filter, whose samples splat across the seams): a perspective camera with fov along y of its own 64 x 48 film (the x fov it implies is kept when its film becomes 32 x 48), an orthographic camera scaled 1.6 x, and a thin-lens camera focused on the sphere. A checkered floor, a rotated cube, a diffuse and a rough gold sphere, lit by a rectangular area light and a constant background; max_depth 4. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="4"/>
    </integrator>

    <sensor type="batch" id="sensor">
        <sensor type="perspective">
            <float name="fov" value="35"/>
            <string name="fov_axis" value="y"/>
            <transform name="to_world">
                <lookat origin="0, 2, 6" target="0, 0.4, 0" up="0, 1, 0"/>
            </transform>
            <film type="hdrfilm">
                <integer name="width" value="64"/>
                <integer name="height" value="48"/>
            </film>
        </sensor>
        <sensor type="orthographic">
            <transform name="to_world">
                <scale x="1.6" y="1.6"/>
                <lookat origin="5, 4, 1" target="0, 0.4, 0" up="0, 1, 0"/>
            </transform>
        </sensor>
        <sensor type="thinlens">
            <float name="fov" value="30"/>
            <float name="aperture_radius" value="0.15"/>
            <float name="focus_distance" value="5.2"/>
            <transform name="to_world">
                <lookat origin="-3, 3.5, 3.5" target="0.8, 0.5, -0.4" up="0, 1, 0"/>
            </transform>
        </sensor>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="96"/>
            <integer name="height" value="48"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>

    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <scale value="4"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.75, 0.75, 0.7"/>
                <rgb name="color1" value="0.15, 0.15, 0.2"/>
                <transform name="to_uv">
                    <scale value="10"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="rectangle" id="light">
        <transform name="to_world">
            <scale value="1.0"/>
            <lookat origin="-2, 4, 2" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="10, 10, 10"/>
        </emitter>
    </shape>

    <emitter type="constant">
        <rgb name="radiance" value="0.3, 0.3, 0.35"/>
    </emitter>

    <shape type="cube" id="box">
        <transform name="to_world">
            <scale value="0.45"/>
            <rotate y="1" angle="30"/>
            <translate value="-0.9, 0.45, 0.2"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7, 0.25, 0.15"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="ball">
        <point name="center" value="0.8, 0.5, -0.4"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.2, 0.5, 0.8"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="metal">
        <point name="center" value="0.5, 0.3, 1.1"/>
        <float name="radius" value="0.3"/>
        <bsdf type="roughconductor">
            <string name="material" value="Au"/>
            <float name="alpha" value="0.15"/>
        </bsdf>
    </shape>
</scene>
