<?xml version="1.0" encoding="utf-8"?>
<!-- A small (0.2 x 0.2) bright rectangular light facing down: BSDF sampling rarely hits it. -->
<scene version="3.0.0">
    <shape type="rectangle" id="small_light">
        <transform name="to_world">
            <scale value="0.1"/>
            <rotate x="1" angle="90"/>
            <translate value="0.5, 2.5, 1.0"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="220, 200, 170"/>
        </emitter>
    </shape>
</scene>
