<?xml version="1.0" encoding="utf-8"?>
<!-- Sphere and mesh blob under both the small and the large light; direct illumination with
     2 emitter and 2 BSDF samples per camera ray, combined by MIS. -->
<scene version="3.0.0">
    <integrator type="direct">
        <integer name="emitter_samples" value="2"/>
        <integer name="bsdf_samples" value="2"/>
    </integrator>

    <include filename="../common/spheres_sensor.xml"/>
    <include filename="../common/spheres_world.xml"/>
    <include filename="../common/spheres_light_small.xml"/>
    <include filename="../common/spheres_light_large.xml"/>
</scene>
