<?xml version="1.0" encoding="utf-8"?>
<!-- The hair BSDF on cubic B-spline strands (make_curves.py): three locks of four wavy strands, brown (the default pigments), blond (low eumelanin, smoother along the fiber, rougher around it, steeper scales) and red (an explicit sigma_a with a scale, a denser fiber in water-like surroundings); a diffuse back wall and floor, a rectangle light and a constant background; path, max_depth 8. The camera's up is +z. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="8"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="30"/>
        <transform name="to_world">
            <lookat origin="0.4, -3.2, 0.9" target="0, 0, 0.55" up="0, 0, 1"/>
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
        <rgb name="radiance" value="0.2, 0.2, 0.25"/>
    </emitter>

    <shape type="rectangle" id="light">
        <transform name="to_world">
            <scale value="0.5"/>
            <lookat origin="1.4, -1.8, 2.2" target="0, 0, 0.5" up="0, 0, 1"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="14, 13, 12"/>
        </emitter>
    </shape>

    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <scale value="3"/>
            <translate value="0, 0, -0.1"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.4, 0.4, 0.4"/>
        </bsdf>
    </shape>

    <shape type="rectangle" id="wall">
        <transform name="to_world">
            <scale value="3"/>
            <rotate x="1" angle="90"/>
            <translate value="0, 0.7, 0"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.6, 0.6, 0.55"/>
        </bsdf>
    </shape>

    <shape type="bsplinecurve" id="brown">
        <string name="filename" value="lock0.txt"/>
        <bsdf type="hair"/>
    </shape>

    <shape type="bsplinecurve" id="blond">
        <string name="filename" value="lock1.txt"/>
        <bsdf type="hair">
            <float name="eumelanin" value="0.2"/>
            <float name="pheomelanin" value="0.4"/>
            <float name="longitudinal_roughness" value="0.2"/>
            <float name="azimuthal_roughness" value="0.6"/>
            <float name="scale_tilt" value="4"/>
        </bsdf>
    </shape>

    <shape type="bsplinecurve" id="red">
        <string name="filename" value="lock2.txt"/>
        <bsdf type="hair">
            <rgb name="sigma_a" value="0.15, 0.9, 1.6"/>
            <float name="scale" value="1.5"/>
            <float name="longitudinal_roughness" value="0.4"/>
            <float name="int_ior" value="1.7"/>
            <string name="ext_ior" value="water"/>
        </bsdf>
    </shape>
</scene>
