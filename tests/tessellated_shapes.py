"""Checks shared by the shapes whose Mitsuba reference renders their tessellation
(bezierpatch, loopsubdiv): each reference folder holds pbr_scene.xml (the shapes, for pbr)
and scene.xml (the same triangles as PLY meshes, for Mitsuba; make_meshes.py writes them).
"""
import numpy as np
import pytest

import pbr
from pbr.reference import REFERENCE_SCENES


def assert_rasterizes_as_traced(scene_name, kind):
    """pbr.raster sees, at each pixel centre of pbr_scene.xml, the shape that a primary ray
    hits (all but pixels on silhouettes, < 2 %), and every shape of `kind` that does not emit."""
    from pbr.raster import rasterize
    from test_raster import centre_rays
    scene = pbr.load_file(str(REFERENCE_SCENES / scene_name / "pbr_scene.xml"))
    frame = rasterize(scene, msaa=1)
    shape = np.asarray(frame.shape_and_prim()[0])
    traced = np.asarray(scene.ray_intersect(centre_rays(scene)).shape)
    assert np.mean(shape == traced) > 0.98
    visible = set(np.unique(shape).tolist())
    assert {s.index for s in scene.shapes if s.plugin_name == kind and s.emitter is None} <= visible


def assert_reference_meshes_are_tessellations(scene_name, kind, count, attrs):
    """scene.xml's meshes hold exactly the `attrs` of each of the `count` shapes of `kind` in
    pbr_scene.xml as pbr makes them now, and their normals to 1e-7 (the PLY reader
    renormalises the float32 normals: an ulp apart)."""
    folder = REFERENCE_SCENES / scene_name
    shapes = {s.id: s for s in pbr.load_file(str(folder / "pbr_scene.xml")).shapes}
    meshes = {s.id: s for s in pbr.load_file(str(folder / "scene.xml")).shapes}
    assert set(shapes) == set(meshes)
    ids = [i for i in shapes if shapes[i].plugin_name == kind]
    assert len(ids) == count
    for i in ids:
        for attr in attrs:
            np.testing.assert_array_equal(getattr(meshes[i], attr), getattr(shapes[i], attr), err_msg=f"{i}.{attr}")
        np.testing.assert_allclose(meshes[i].normals, shapes[i].normals, atol=1e-7, err_msg=f"{i}.normals")


def assert_matches_mitsuba_on_its_mesh(scene_name, accel):
    """pbr's render of pbr_scene.xml with `accel` against Mitsuba's reference of scene.xml:
    the per-pixel Z-test and the block test of tests/test_reference_scenes.py."""
    from pbr.accel import embree
    from test_reference_scenes import check, render_with_variance, spp_for
    if accel == "embree" and not embree.available()[0]:
        pytest.skip(f"Embree unavailable: {embree.available()[1]}")
    scene = pbr.load_file(str(REFERENCE_SCENES / scene_name / "pbr_scene.xml"), accel=accel)
    r = render_with_variance(scene, spp_for(scene_name), seed=7)
    assert np.all(np.isfinite(r.raw))
    result = check(scene_name, r.mean, r.spp, r.var, label="_pbr_scene")
    print(result)
    assert result.passed, str(result)
