<?xml version="1.0" encoding="utf-8"?>
<!-- A bitmap-textured floor and back wall (bilinear, nearest) and a red sphere under a coloured
     area light, 32x32, box filter: the reference of pbr's spectral mode with bitmap textures
     (Mitsuba's llvm_ad_spectral). -->
<scene version="3.0.0">
    <integrator type="path">
        <integer name="max_depth" value="4"/>
    </integrator>

    <include filename="../cbox_small_sensor.xml"/>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.5"/>
            <rotate x="1" angle="90"/>
            <translate value="0, 0.99, 0"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="12, 9, 5"/>
        </emitter>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <translate value="0, -1, 0"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="../textured_floor.exr"/>
                <string name="filter_type" value="bilinear"/>
            </texture>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <translate value="0, 0, -1"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="../textured_floor.exr"/>
                <string name="filter_type" value="nearest"/>
            </texture>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" value="0.2, -0.6, 0.1"/>
        <float name="radius" value="0.4"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7, 0.2, 0.1"/>
        </bsdf>
    </shape>
</scene>
