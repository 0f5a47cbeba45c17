<?xml version="1.0" encoding="utf-8"?>
<!-- Written by make_scene.py: the sphere-and-blob world under 31 emitters of every bounded
     kind (area spheres and rectangles, points, spots, an emissive 5120-triangle mesh) and a
     constant environment; path tracer, max_depth 3. -->
<scene version="3.0.0">
    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, 3.5, 5.5" target="0, 0.4, -0.5" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="96"/>
            <integer name="height" value="72"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <include filename="../common/spheres_world.xml"/>

    <shape type="sphere">
        <point name="center" value="-2.558, 0.946, -1.964"/>
        <float name="radius" value="0.056"/>
        <emitter type="area"><rgb name="radiance" value="11.411, 3.648, 4.276"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="-0.850, 1.338, -1.807"/>
        <float name="radius" value="0.062"/>
        <emitter type="area"><rgb name="radiance" value="8.221, 8.943, 3.687"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="-0.322, 1.776, -1.730"/>
        <float name="radius" value="0.030"/>
        <emitter type="area"><rgb name="radiance" value="9.591, 4.049, 12.763"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="1.285, 0.961, -1.903"/>
        <float name="radius" value="0.065"/>
        <emitter type="area"><rgb name="radiance" value="16.098, 12.751, 8.834"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="2.701, 0.974, -2.219"/>
        <float name="radius" value="0.049"/>
        <emitter type="area"><rgb name="radiance" value="7.962, 16.173, 17.975"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="-2.253, 1.010, -0.628"/>
        <float name="radius" value="0.067"/>
        <emitter type="area"><rgb name="radiance" value="7.659, 14.328, 7.087"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="-0.975, 1.317, -1.077"/>
        <float name="radius" value="0.062"/>
        <emitter type="area"><rgb name="radiance" value="18.041, 4.193, 24.635"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="-0.151, 1.165, -0.849"/>
        <float name="radius" value="0.032"/>
        <emitter type="area"><rgb name="radiance" value="7.624, 9.521, 15.229"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="0.890, 1.039, -0.522"/>
        <float name="radius" value="0.056"/>
        <emitter type="area"><rgb name="radiance" value="10.194, 10.266, 22.956"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="2.680, 1.136, -0.738"/>
        <float name="radius" value="0.038"/>
        <emitter type="area"><rgb name="radiance" value="12.703, 5.903, 13.432"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="-2.709, 1.438, -0.014"/>
        <float name="radius" value="0.050"/>
        <emitter type="area"><rgb name="radiance" value="24.917, 10.614, 14.250"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="-1.279, 1.253, 0.497"/>
        <float name="radius" value="0.043"/>
        <emitter type="area"><rgb name="radiance" value="12.512, 20.477, 14.007"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="0.129, 1.082, 0.381"/>
        <float name="radius" value="0.054"/>
        <emitter type="area"><rgb name="radiance" value="10.947, 20.330, 8.187"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="1.425, 1.198, 0.216"/>
        <float name="radius" value="0.076"/>
        <emitter type="area"><rgb name="radiance" value="22.012, 14.429, 20.984"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="2.664, 1.503, 0.494"/>
        <float name="radius" value="0.067"/>
        <emitter type="area"><rgb name="radiance" value="3.268, 9.526, 13.994"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="-2.671, 1.017, 1.240"/>
        <float name="radius" value="0.042"/>
        <emitter type="area"><rgb name="radiance" value="10.540, 8.662, 23.293"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="-1.542, 1.559, 1.482"/>
        <float name="radius" value="0.065"/>
        <emitter type="area"><rgb name="radiance" value="9.300, 24.697, 15.835"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="0.146, 1.259, 1.143"/>
        <float name="radius" value="0.042"/>
        <emitter type="area"><rgb name="radiance" value="22.235, 10.257, 7.412"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="1.448, 1.273, 1.224"/>
        <float name="radius" value="0.076"/>
        <emitter type="area"><rgb name="radiance" value="2.565, 5.555, 13.463"/></emitter>
    </shape>

    <shape type="sphere">
        <point name="center" value="2.367, 1.873, 1.757"/>
        <float name="radius" value="0.062"/>
        <emitter type="area"><rgb name="radiance" value="2.715, 6.270, 14.792"/></emitter>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.245, 0.169, 1"/>
            <rotate x="1" angle="117.1"/>
            <translate value="-2.400, 2.6, -0.925"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="1.934, 5.259, 4.219"/></emitter>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.206, 0.194, 1"/>
            <rotate x="1" angle="71.0"/>
            <translate value="-0.800, 2.6, 0.154"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="1.453, 1.312, 1.737"/></emitter>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.136, 0.132, 1"/>
            <rotate x="1" angle="86.9"/>
            <translate value="0.800, 2.6, -1.427"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="4.249, 5.338, 5.516"/></emitter>
    </shape>

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="0.244, 0.197, 1"/>
            <rotate x="1" angle="78.4"/>
            <translate value="2.400, 2.6, -1.554"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="4.839, 2.291, 4.371"/></emitter>
    </shape>

    <emitter type="point">
        <point name="position" value="-1.229, 0.961, -2.149"/>
        <rgb name="intensity" value="1.381, 0.308, 1.182"/>
    </emitter>

    <emitter type="point">
        <point name="position" value="-1.449, 0.572, 1.395"/>
        <rgb name="intensity" value="0.411, 1.216, 0.902"/>
    </emitter>

    <emitter type="point">
        <point name="position" value="-1.206, 0.468, 1.285"/>
        <rgb name="intensity" value="0.963, 1.345, 0.798"/>
    </emitter>

    <emitter type="spot">
        <transform name="to_world"><lookat origin="-1.500, 3.000, 1.000" target="-1.000, 0.000, -0.500" up="0, 1, 0"/></transform>
        <float name="cutoff_angle" value="20.9"/>
        <rgb name="intensity" value="7.916, 8.003, 5.823"/>
    </emitter>

    <emitter type="spot">
        <transform name="to_world"><lookat origin="1.500, 3.000, 1.000" target="1.000, 0.000, -0.500" up="0, 1, 0"/></transform>
        <float name="cutoff_angle" value="24.5"/>
        <rgb name="intensity" value="6.389, 9.626, 3.735"/>
    </emitter>

    <shape type="ply">
        <string name="filename" value="../common/blob.ply"/>
        <transform name="to_world">
            <scale value="0.22"/>
            <translate value="-2.0, 0.25, -1.4"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="2.5, 1.2, 0.4"/></emitter>
    </shape>
    <emitter type="constant"><rgb name="radiance" value="0.03, 0.035, 0.05"/></emitter>
</scene>
