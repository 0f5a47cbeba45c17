<?xml version="1.0" encoding="utf-8"?>
<!-- A heterogeneous cloud (a 64³ procedural density grid made by
     benchmarks/scenes/medium_cloud.py into benchmarks/results/cache/; sigma_t = 12 · density,
     albedo 0.9, Henyey-Greenstein g = 0.4) in a null-bounded cube above a diffuse floor,
     lit by an area light and a constant sky; volpath. -->
<scene version="3.0.0">
    <default name="res" value="256"/>
    <default name="spp" value="16"/>
    <default name="sampler" value="independent"/>
    <default name="max_depth" value="16"/>

    <integrator type="volpath">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 1.4, 4.2" target="0, 0.8, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="$sampler">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <emitter type="constant">
        <rgb name="radiance" value="0.25, 0.3, 0.4"/>
    </emitter>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="3"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.5, 0.5, 0.5"/>
        </bsdf>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.7"/>
            <rotate x="1" angle="90"/>
            <translate value="1.0, 3.2, 0.8"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="12, 11.5, 11"/>
        </emitter>
    </shape>

    <shape type="cube">
        <transform name="to_world">
            <scale value="0.8"/>
            <translate y="0.9"/>
        </transform>
        <bsdf type="null"/>
        <medium type="heterogeneous" name="interior">
            <volume type="gridvolume" name="sigma_t">
                <string name="filename" value="../results/cache/medium_cloud.vol"/>
                <transform name="to_world">
                    <translate value="-0.8, 0.1, -0.8"/>
                    <scale value="1.6"/>
                </transform>
            </volume>
            <rgb name="albedo" value="0.9, 0.9, 0.9"/>
            <float name="scale" value="12"/>
            <phase type="hg">
                <float name="g" value="0.4"/>
            </phase>
        </medium>
    </shape>
</scene>
