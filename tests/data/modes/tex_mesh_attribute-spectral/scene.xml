<?xml version="1.0" encoding="utf-8"?>
<!-- reference_scenes/tex_mesh_attribute in Mitsuba's scalar_spectral variant (llvm_ad_spectral aborts on it): the reference of pbr's spectral mode. -->
<scene version="3.0.0">
    <include filename="../../../../reference_scenes/tex_mesh_attribute/scene.xml"/>
</scene>
