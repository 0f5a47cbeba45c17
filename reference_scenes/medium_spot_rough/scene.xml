<?xml version="1.0" encoding="utf-8"?>
<!-- A spot light shining through a rough dielectric window (roughdielectric, GGX alpha 1,
     IOR 1.33: the top face of a box) into the scattering medium the box holds (sigma_t 2,
     albedo (0.95, 0.9, 0.8), hg g = 0.6); the other five faces are null (index-matched), so
     the spot's light enters through the rough window only (it is reached by emitter
     sampling at window vertices), and the camera looks straight in. A dim constant
     environment. volpathmis. (With the whole box rough and a floor beneath, the caustic
     paths floor -> rough box -> spot made the image heavy-tailed: at 64 spp even Mitsuba's
     own render failed its 16384-spp reference's per-pixel test.) -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="alpha" value="1.0"/>
    <integrator type="volpathmis">
        <integer name="max_depth" value="12"/>
    </integrator>
    <sensor type="perspective" id="sensor">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 1.3, 3.4" target="0, 0.0, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="64"/>
            <integer name="height" value="48"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <emitter type="constant">
        <rgb name="radiance" value="0.05, 0.05, 0.06"/>
    </emitter>
    <emitter type="spot">
        <transform name="to_world">
            <lookat origin="0.4, 2.5, 0.2" target="0, 0, 0" up="0, 0, 1"/>
        </transform>
        <float name="cutoff_angle" value="28"/>
        <float name="beam_width" value="22"/>
        <rgb name="intensity" value="30, 28, 25"/>
    </emitter>
    <medium type="homogeneous" id="water">
        <float name="sigma_t" value="2"/>
        <rgb name="albedo" value="0.95, 0.9, 0.8"/>
        <phase type="hg">
            <float name="g" value="0.6"/>
        </phase>
    </medium>
    <shape type="rectangle" id="window">
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <scale x="0.6" y="1" z="0.6"/>
            <translate y="0.15"/>
        </transform>
        <bsdf type="roughdielectric">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="$alpha"/>
            <float name="int_ior" value="1.33"/>
        </bsdf>
        <ref name="interior" id="water"/>
    </shape>
    <shape type="rectangle" id="bottom">
        <transform name="to_world">
            <rotate x="1" angle="90"/>
            <scale x="0.6" y="1" z="0.6"/>
            <translate y="-0.15"/>
        </transform>
        <bsdf type="null"/>
        <ref name="interior" id="water"/>
    </shape>
    <shape type="rectangle" id="front">
        <transform name="to_world">
            <scale x="0.6" y="0.15" z="1"/>
            <translate z="0.6"/>
        </transform>
        <bsdf type="null"/>
        <ref name="interior" id="water"/>
    </shape>
    <shape type="rectangle" id="back">
        <transform name="to_world">
            <rotate y="1" angle="180"/>
            <scale x="0.6" y="0.15" z="1"/>
            <translate z="-0.6"/>
        </transform>
        <bsdf type="null"/>
        <ref name="interior" id="water"/>
    </shape>
    <shape type="rectangle" id="right">
        <transform name="to_world">
            <rotate y="1" angle="90"/>
            <scale x="1" y="0.15" z="0.6"/>
            <translate x="0.6"/>
        </transform>
        <bsdf type="null"/>
        <ref name="interior" id="water"/>
    </shape>
    <shape type="rectangle" id="left">
        <transform name="to_world">
            <rotate y="1" angle="-90"/>
            <scale x="1" y="0.15" z="0.6"/>
            <translate x="-0.6"/>
        </transform>
        <bsdf type="null"/>
        <ref name="interior" id="water"/>
    </shape>
</scene>
