<?xml version="1.0" encoding="utf-8"?>
<!-- A caustic: a small spherical light shines through a glass ball (ior 1.5) onto a diffuse
     floor; the camera looks at the floor and the caustic, with the ball and the light out of
     its view (a particle tracer cannot see a specular surface through the camera, as in
     Mitsuba). Rendered by ptracer; its expectation equals path's. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="ptracer">
        <integer name="max_depth" value="6"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="30"/>
        <transform name="to_world">
            <lookat origin="3.0, 0, 2.6" target="1.3, 0, 0" up="0, 0, 1"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="96"/>
            <integer name="height" value="72"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="sphere">
        <point name="center" x="-3" y="0" z="3"/>
        <float name="radius" value="0.06"/>
        <emitter type="area">
            <rgb name="radiance" value="400, 380, 340"/>
        </emitter>
    </shape>

    <shape type="sphere">
        <point name="center" x="0" y="0" z="0.8"/>
        <float name="radius" value="0.5"/>
        <bsdf type="dielectric">
            <float name="int_ior" value="1.5"/>
        </bsdf>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="2"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7, 0.7, 0.7"/>
        </bsdf>
    </shape>
</scene>
