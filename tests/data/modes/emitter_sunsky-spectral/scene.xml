<?xml version="1.0" encoding="utf-8"?>
<!-- reference_scenes/emitter_sunsky in Mitsuba's scalar_spectral variant (its LLVM sunsky aborts: Cannot select: fmaximum): the reference of pbr's spectral mode. -->
<scene version="3.0.0">
    <include filename="../../../../reference_scenes/emitter_sunsky/scene.xml"/>
</scene>
