<?xml version="1.0" encoding="utf-8"?>
<!-- Mitsuba's mi.cornell_box() at 24x24 with a box filter and a specfilm of three bands (a
     blue, a green-red and a wide, uneven one), path tracer with unbounded depth: the
     reference of pbr's specfilm (tools/make_specfilm_reference.py, llvm_ad_spectral). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>

    <integrator type="path">
        <integer name="max_depth" value="-1"/>
    </integrator>

    <sensor type="perspective" id="sensor">
        <string name="fov_axis" value="smaller"/>
        <float name="near_clip" value="0.001"/>
        <float name="far_clip" value="100"/>
        <float name="focus_distance" value="1000"/>
        <float name="fov" value="39.3077"/>
        <transform name="to_world">
            <lookat origin="0, 0, 3.9" target="0, 0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="specfilm">
            <integer name="width" value="24"/>
            <integer name="height" value="24"/>
            <string name="component_format" value="float32"/>
            <spectrum name="blue" value="400:0.2, 430:1.0, 470:0.9, 500:0.1"/>
            <spectrum name="yellow" value="520:0.0, 570:1.0, 620:0.6, 660:0.0"/>
            <spectrum name="wide" value="380:0.1, 450:0.4, 540:0.3, 700:0.8, 780:0.2"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <include filename="../../../reference_scenes/common/cbox_geometry.xml"/>
</scene>
