<?xml version="1.0" encoding="utf-8"?>
<!-- A diffuse analytic sphere and a diffuse mesh blob (common/blob.ply, made by
     make_meshes.py) on a diffuse ground plane; no light (see spheres_light_*.xml). -->
<scene version="3.0.0">
    <shape type="rectangle" id="ground">
        <transform name="to_world">
            <scale value="4"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.6, 0.6, 0.6"/>
        </bsdf>
    </shape>

    <shape type="sphere" id="sphere">
        <point name="center" value="-0.65, 0.5, 0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.8, 0.3, 0.2"/>
        </bsdf>
    </shape>

    <!-- Path relative to the scene folder (Mitsuba's file resolver); every scene folder is a
         sibling of common/, so it also reads as relative to this file. -->
    <shape type="ply" id="blob">
        <string name="filename" value="../common/blob.ply"/>
        <transform name="to_world">
            <scale value="0.45"/>
            <rotate y="1" angle="30"/>
            <translate value="0.65, 0.46, 0.1"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.2, 0.5, 0.8"/>
        </bsdf>
    </shape>
</scene>
