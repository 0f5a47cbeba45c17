<?xml version="1.0" encoding="utf-8"?>
<!-- reference_scenes/sphere_large_light in Mitsuba's llvm_ad_spectral variant: the reference of pbr's spectral mode. -->
<scene version="3.0.0">
    <include filename="../../../../reference_scenes/sphere_large_light/scene.xml"/>
</scene>
