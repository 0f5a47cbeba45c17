<?xml version="1.0" encoding="utf-8"?>
<!-- Included by every versions/*.xml: a 3.0.0 file, read as written whatever the
     version of the file that includes it. -->
<scene version="3.0.0">
    <bsdf type="roughconductor" id="gold">
        <string name="material" value="Au"/>
        <float name="alpha" value="0.2"/>
        <string name="distribution" value="ggx"/>
        <boolean name="sample_visible" value="false"/>
    </bsdf>
</scene>
