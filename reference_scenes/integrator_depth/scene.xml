<?xml version="1.0" encoding="utf-8"?>
<!-- depth integrator: distance from the near clip plane (near_clip 0.5) to the first hit, 0 where the ray escapes; perspective view of a floor disk, a rotated cube, a sphere placed by to_world and a tilted rectangle against the sky, with the default (Gaussian) reconstruction filter; the sky behind is 0. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="depth"/>

    <sensor type="perspective">
        <float name="fov" value="50"/>
        <float name="near_clip" value="0.5"/>
        <transform name="to_world">
            <lookat origin="3.5, 2.2, 4.5" target="0, 0.4, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="96"/>
            <integer name="height" value="72"/>
            <string name="pixel_format" value="rgb"/>
        </film>
    </sensor>

    <shape type="disk" id="floor">
        <transform name="to_world">
            <scale value="2.5"/>
            <rotate x="1" angle="-90"/>
        </transform>
    </shape>

    <shape type="cube" id="box">
        <transform name="to_world">
            <scale value="0.4"/>
            <rotate y="1" angle="35"/>
            <translate value="-0.7, 0.4, 0.3"/>
        </transform>
    </shape>

    <shape type="sphere" id="ball">
        <transform name="to_world">
            <scale value="0.6"/>
            <translate value="0.9, 0.6, -0.6"/>
        </transform>
    </shape>

    <shape type="rectangle" id="card">
        <transform name="to_world">
            <scale x="0.6" y="0.5"/>
            <rotate y="1" angle="60"/>
            <translate value="-1.2, 1.3, -1.0"/>
        </transform>
    </shape>
</scene>
