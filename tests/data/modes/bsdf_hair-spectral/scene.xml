<?xml version="1.0" encoding="utf-8"?>
<!-- reference_scenes/bsdf_hair in Mitsuba's llvm_ad_spectral variant: the reference of pbr's spectral mode (no mono one: Mitsuba's mono variants cannot evaluate the pigments). -->
<scene version="3.0.0">
    <include filename="../../../../reference_scenes/bsdf_hair/scene.xml"/>
</scene>
