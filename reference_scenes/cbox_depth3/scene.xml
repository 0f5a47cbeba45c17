<?xml version="1.0" encoding="utf-8"?>
<!-- Mitsuba's mi.cornell_box() at 128x128 with a box filter; path tracer with
     max_depth 3 (up to one indirect bounce). -->
<scene version="3.0.0">
    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>

    <include filename="../common/cbox_sensor.xml"/>
    <include filename="../common/cbox_geometry.xml"/>
</scene>
