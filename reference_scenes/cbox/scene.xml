<?xml version="1.0" encoding="utf-8"?>
<!-- Mitsuba's mi.cornell_box() at 128x128 with a box filter; path tracer with
     max_depth -1 (unbounded path length). -->
<scene version="3.0.0">
    <integrator type="path">
        <integer name="max_depth" value="-1"/>
    </integrator>

    <include filename="../common/cbox_sensor.xml"/>
    <include filename="../common/cbox_geometry.xml"/>
</scene>
