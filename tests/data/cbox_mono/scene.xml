<?xml version="1.0" encoding="utf-8"?>
<!-- Mitsuba's mi.cornell_box() at 32x32 with a box filter, path tracer with unbounded
     depth: the reference of pbr's mono mode (Mitsuba's llvm_ad_mono). -->
<scene version="3.0.0">
    <integrator type="path">
        <integer name="max_depth" value="-1"/>
    </integrator>

    <include filename="../cbox_small_sensor.xml"/>
    <include filename="../../../reference_scenes/common/cbox_geometry.xml"/>
</scene>
