<?xml version="1.0" encoding="utf-8"?>
<!-- Veach's multiple-importance test (Veach 1997, fig. 9.8), rebuilt for the benchmarks: four
     glossy plates of decreasing roughness, each tilted to reflect a row of four spherical
     lights of radius 0.03 to 0.9 (radiance ∝ 1/r², equal power), and a fifth, dim sphere
     behind the camera as ambient light. Analytic spheres: the scene that measures tracing a
     few analytic shapes (pbr tests them one by one, pbr/accel/unrolled.py). path, max_depth 3,
     192x128. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="sampler" value="independent"/>
    <default name="max_depth" value="3"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 2, 15" target="0, -2, 2.5" up="0, 1, 0"/>
        </transform>
        <sampler type="$sampler">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="192"/>
            <integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <bsdf type="roughconductor" id="plate1"><float name="alpha" value="0.005"/><string name="material" value="Cu"/></bsdf>
    <bsdf type="roughconductor" id="plate2"><float name="alpha" value="0.02"/><string name="material" value="Cu"/></bsdf>
    <bsdf type="roughconductor" id="plate3"><float name="alpha" value="0.05"/><string name="material" value="Cu"/></bsdf>
    <bsdf type="roughconductor" id="plate4"><float name="alpha" value="0.1"/><string name="material" value="Cu"/></bsdf>
    <bsdf type="diffuse" id="floor"><rgb name="reflectance" value="0.4"/></bsdf>

    <shape type="rectangle">
        <transform name="to_world"><scale x="4" y="0.5"/><rotate x="1" angle="-62.4"/><translate y="-2.7" z="0.8"/></transform>
        <ref id="plate1"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="4" y="0.5"/><rotate x="1" angle="-75.1"/><translate y="-2.2" z="2.0"/></transform>
        <ref id="plate2"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="4" y="0.5"/><rotate x="1" angle="-85.2"/><translate y="-1.6" z="3.2"/></transform>
        <ref id="plate3"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale x="4" y="0.5"/><rotate x="1" angle="-91.5"/><translate y="-1.0" z="4.4"/></transform>
        <ref id="plate4"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="20"/><rotate x="1" angle="-90"/><translate y="-4.2"/></transform>
        <ref id="floor"/>
    </shape>

    <shape type="sphere">
        <point name="center" x="-3.75" y="0" z="0"/><float name="radius" value="0.03"/>
        <emitter type="area"><rgb name="radiance" value="901.8"/></emitter>
    </shape>
    <shape type="sphere">
        <point name="center" x="-1.25" y="0" z="0"/><float name="radius" value="0.1"/>
        <emitter type="area"><rgb name="radiance" value="81.16"/></emitter>
    </shape>
    <shape type="sphere">
        <point name="center" x="1.25" y="0" z="0"/><float name="radius" value="0.3"/>
        <emitter type="area"><rgb name="radiance" value="9.018"/></emitter>
    </shape>
    <shape type="sphere">
        <point name="center" x="3.75" y="0" z="0"/><float name="radius" value="0.9"/>
        <emitter type="area"><rgb name="radiance" value="1.002"/></emitter>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="10" z="25"/><float name="radius" value="1"/>
        <emitter type="area"><rgb name="radiance" value="0.8"/></emitter>
    </shape>
</scene>
