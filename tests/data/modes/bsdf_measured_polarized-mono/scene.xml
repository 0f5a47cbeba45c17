<?xml version="1.0" encoding="utf-8"?>
<!-- reference_scenes/bsdf_measured_polarized in Mitsuba's llvm_ad_mono variant: the reference of pbr's mono mode. -->
<scene version="3.0.0">
    <include filename="../../../../reference_scenes/bsdf_measured_polarized/scene.xml"/>
</scene>
