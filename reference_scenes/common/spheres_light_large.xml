<?xml version="1.0" encoding="utf-8"?>
<!-- A large (3 x 3) dim rectangular light facing down, tilted 20 degrees about z. -->
<scene version="3.0.0">
    <shape type="rectangle" id="large_light">
        <transform name="to_world">
            <scale value="1.5"/>
            <rotate x="1" angle="90"/>
            <rotate z="1" angle="20"/>
            <translate value="-0.3, 3.0, 0.2"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="1.6, 1.8, 2.0"/>
        </emitter>
    </shape>
</scene>
