<?xml version="1.0" encoding="utf-8"?>
<!-- The same object as bsdf_v0_6_0.xml, as Mitsuba 3 writes it. -->
<bsdf version="3.0.0" type="twosided">
    <bsdf type="diffuse">
        <rgb name="reflectance" value="0.3, 0.5, 0.2"/>
    </bsdf>
</bsdf>
