<?xml version="1.0" encoding="utf-8"?>
<!-- Furnace: the camera inside a closed cube whose inward-facing walls (flip_normals) are
     twosided diffuse of albedo a = 0.5 and emit Le = 1 inward. Radiance is the same
     everywhere: L = Le + a L, so L = Le / (1 - a) = 2 in every pixel (unbounded path length). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="-1"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <float name="fov" value="100"/>
        <transform name="to_world">
            <lookat origin="0.2, 0.1, 0.3" target="0.7, -0.4, -1" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="32"/>
            <integer name="height" value="32"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="cube" id="enclosure">
        <boolean name="flip_normals" value="true"/>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <rgb name="reflectance" value="0.5, 0.5, 0.5"/>
            </bsdf>
        </bsdf>
        <emitter type="area">
            <rgb name="radiance" value="1, 1, 1"/>
        </emitter>
    </shape>
</scene>
