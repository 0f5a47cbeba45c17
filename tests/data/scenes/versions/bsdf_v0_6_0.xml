<?xml version="1.0" encoding="utf-8"?>
<!-- A 0.6.0 file holding one object; upgraded wherever it is included. -->
<bsdf version="0.6.0" type="twosided">
    <bsdf type="diffuse">
        <rgb name="diffuseReflectance" value="0.3, 0.5, 0.2"/>
    </bsdf>
</bsdf>
