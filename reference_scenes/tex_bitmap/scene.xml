<?xml version="1.0" encoding="utf-8"?>
<!-- bitmap textures (files made by make_textures.py here) as diffuse reflectance, lit by a uniform constant background only (max_depth 2). Top left: PNG, bilinear, repeat, to_uv scale 2. Top right: PNG, nearest, mirror, to_uv scale 3 and rotate 20 degrees. Bottom left: EXR, bilinear, clamp, to_uv translate -0.25 then scale 1.5. Bottom right: EXR, nearest, repeat, to_uv translate (0.3, 0.1). Front: a sphere with a raw grey PNG. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="2"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/>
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

    <emitter type="constant">
        <rgb name="radiance" value="1.0, 1.0, 1.0"/>
    </emitter>

    <shape type="rectangle" id="png_bilinear_repeat">
        <transform name="to_world">
            <scale value="0.75"/>
            <rotate y="1" angle="15"/>
            <translate value="-0.85, 0.85, 0"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="pattern.png"/>
                <string name="filter_type" value="bilinear"/>
                <string name="wrap_mode" value="repeat"/>
                <transform name="to_uv">
                    <scale value="2"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="rectangle" id="png_nearest_mirror">
        <transform name="to_world">
            <scale value="0.75"/>
            <rotate y="1" angle="-15"/>
            <translate value="0.85, 0.85, 0"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="pattern.png"/>
                <string name="filter_type" value="nearest"/>
                <string name="wrap_mode" value="mirror"/>
                <transform name="to_uv">
                    <scale value="3"/>
                    <rotate z="1" angle="20"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="rectangle" id="exr_bilinear_clamp">
        <transform name="to_world">
            <scale value="0.75"/>
            <rotate y="1" angle="15"/>
            <translate value="-0.85, -0.85, 0"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="pattern.exr"/>
                <string name="filter_type" value="bilinear"/>
                <string name="wrap_mode" value="clamp"/>
                <transform name="to_uv">
                    <translate x="-0.25" y="-0.25"/>
                    <scale value="1.5"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="rectangle" id="exr_nearest_repeat">
        <transform name="to_world">
            <scale value="0.75"/>
            <rotate y="1" angle="-15"/>
            <translate value="0.85, -0.85, 0"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="pattern.exr"/>
                <string name="filter_type" value="nearest"/>
                <string name="wrap_mode" value="repeat"/>
                <transform name="to_uv">
                    <translate x="0.3" y="0.1"/>
                </transform>
            </texture>
        </bsdf>
    </shape>

    <shape type="sphere" id="grey_raw">
        <point name="center" value="0, 0, 1.0"/>
        <float name="radius" value="0.35"/>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="grey.png"/>
                <boolean name="raw" value="true"/>
            </texture>
        </bsdf>
    </shape>
</scene>
