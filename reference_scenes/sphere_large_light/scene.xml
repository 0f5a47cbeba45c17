<?xml version="1.0" encoding="utf-8"?>
<!-- Sphere and mesh blob on a ground plane under the large light; path tracer, max_depth 4. -->
<scene version="3.0.0">
    <integrator type="path">
        <integer name="max_depth" value="4"/>
    </integrator>

    <include filename="../common/spheres_sensor.xml"/>
    <include filename="../common/spheres_world.xml"/>
    <include filename="../common/spheres_light_large.xml"/>
</scene>
