"""Dispatch by plugin kind (pbr.kinds): the kernel grows with the number of code paths, not of
objects, and an image is the same bit for bit as with one dispatch target per instance."""
from __future__ import annotations

import drjit as dr
import numpy as np
import pytest

import pbr
import pbr.scene.scene as scene_module
from pbr import jit as jt
from pbr.kinds import HostArray, KindTable, group_by_kind, kind_key
from pbr.core import Transform, load_dict


def diffuse(r):
    return {"type": "diffuse", "reflectance": {"type": "rgb", "value": [r, 0.5 * r, 1.0 - r]}}


def material(i: int, n: int) -> dict:
    """Four kinds of BSDF, their parameters different in every instance."""
    t = (i + 0.5) / n
    return [diffuse(t),
            {"type": "twosided", "bsdf": diffuse(1.0 - t)},
            {"type": "roughconductor", "alpha": 0.2, "specular_reflectance": t, "material": "Au"},
            {"type": "blendbsdf", "weight": t, "a": diffuse(t), "b": {"type": "conductor"}}][i % 4]


def grid_scene(n_objects: int, n_lights: int, mixed: bool = False) -> dict:
    """n_objects small rectangles at z = 0 facing the camera, each with its own BSDF, under
    n_lights small downward area lights, each with its own radiance and area (no parameter
    the same in all instances, which would stay a literal). mixed: four kinds of BSDF
    (``material``), and every other light a sphere."""
    scene = {"type": "scene",
             "integrator": {"type": "path", "max_depth": 3},
             "sensor": {"type": "perspective", "fov": 40,
                        "to_world": Transform.lookat([0, 0, 5], [0, 0, 0], [0, 1, 0]),
                        "sampler": {"type": "independent", "sample_count": 2},
                        "film": {"type": "hdrfilm", "width": 16, "height": 16, "pixel_format": "rgb"}}}
    side = int(np.ceil(np.sqrt(n_objects)))
    for i in range(n_objects):
        x, y = -1.5 + 3.0 * (i % side + 0.5) / side, -1.5 + 3.0 * (i // side + 0.5) / side
        scene[f"obj{i}"] = {"type": "rectangle",
                            "to_world": Transform.translate([x, y, 0]) @ Transform.scale(0.6 / side),
                            "bsdf": material(i, n_objects) if mixed else diffuse((i + 0.5) / n_objects)}
    side = int(np.ceil(np.sqrt(n_lights)))
    for i in range(n_lights):
        x, y = -2.0 + 4.0 * (i % side + 0.5) / side, -2.0 + 4.0 * (i // side + 0.5) / side
        t = (i + 0.5) / n_lights
        radiance = {"type": "area", "radiance": {"type": "rgb", "value": [10 * t, 5.0, 10 * (1 - t)]}}
        if mixed and i % 2:
            scene[f"light{i}"] = {"type": "sphere", "center": [x, y, 2], "radius": (0.2 + 0.05 * t) / side,
                                  "emitter": radiance}
        else:
            scene[f"light{i}"] = {"type": "rectangle",
                                  "to_world": (Transform.translate([x, y, 2]) @ Transform.rotate([1, 0, 0], 180)
                                               @ Transform.scale((0.4 + 0.1 * t) / side)),
                                  "emitter": radiance}
    return scene


SEARCH_STEP_OPS = 10      # one step of a binary search: shift, add, gather, compare, min, selects


def largest_kernel(scene) -> tuple[int, np.ndarray]:
    """Operation count of the largest kernel of a render, and the image."""
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        dr.kernel_history()
        image = np.asarray(pbr.render(scene, spp=2, seed=3))
        ops = max(k.get("operation_count", 0) for k in dr.kernel_history())
    finally:
        dr.set_flag(dr.JitFlag.KernelHistory, False)
    return ops, image


def per_instance(objs, opaque=False, ad=None):
    """The grouping before kinds: every instance a dispatch target of its own."""
    return [KindTable([o], opaque, ad) for o in objs], list(range(len(objs))), [0] * len(objs)


@pytest.mark.slow
def test_kernel_size_does_not_grow_with_bsdf_instances():
    ops_small, _ = largest_kernel(load_dict(grid_scene(10, 10)))
    large = load_dict(grid_scene(1000, 10))
    assert len(large.bsdf_kinds) == 1
    ops_large, image = largest_kernel(large)
    assert ops_small == ops_large
    assert np.all(np.isfinite(image)) and image.max() > 0


@pytest.mark.slow
def test_kernel_size_grows_with_emitters_only_by_the_choice_of_one():
    """One emitter kind: only the binary search of the emitter choice grows, by
    ceil(log2 n) steps of SEARCH_STEP_OPS at most (as in Mitsuba); no growth where the
    number of steps is the same (513 .. 1024 emitters: 10 steps)."""
    ops_10, _ = largest_kernel(load_dict(grid_scene(10, 10)))
    ops_520, _ = largest_kernel(load_dict(grid_scene(10, 520)))
    large = load_dict(grid_scene(10, 1000))
    assert len(large.emitter_kinds) == 1
    ops_1000, image = largest_kernel(large)
    assert ops_520 == ops_1000
    assert 0 <= ops_1000 - ops_10 <= SEARCH_STEP_OPS * (999).bit_length() - (9).bit_length()
    assert np.all(np.isfinite(image)) and image.max() > 0


@pytest.mark.slow
def test_kernel_grows_with_instances_when_dispatched_per_instance(monkeypatch):
    """The measurement above can fail: one target per instance makes the kernel grow."""
    monkeypatch.setattr(scene_module, "group_by_kind", per_instance)
    ops_small, _ = largest_kernel(load_dict(grid_scene(4, 4)))
    ops_large, _ = largest_kernel(load_dict(grid_scene(40, 40)))
    assert ops_large > 2 * ops_small


@pytest.mark.slow
def test_image_equals_per_instance_dispatch_bit_for_bit(monkeypatch):
    by_kind = load_dict(grid_scene(40, 30, mixed=True))
    assert len(by_kind.bsdf_kinds) == 4 and len(by_kind.emitter_kinds) == 2
    _, image = largest_kernel(by_kind)
    monkeypatch.setattr(scene_module, "group_by_kind", per_instance)
    by_instance = load_dict(grid_scene(40, 30, mixed=True))
    assert len(by_instance.bsdf_kinds) == 41 and len(by_instance.emitter_kinds) == 30   # 41: the lights' black diffuse
    _, reference = largest_kernel(by_instance)
    assert image.max() > 0
    np.testing.assert_array_equal(image, reference)


def test_kind_is_the_plugin_tree_without_its_parameter_values():
    def key(d):
        return kind_key(load_dict(d))
    two = {"type": "twosided", "bsdf": diffuse(0.2)}
    assert key(two) == key({"type": "twosided", "bsdf": diffuse(0.7)})
    assert key(two) != key({"type": "twosided", "bsdf": {"type": "conductor"}})
    assert key(two) != key(diffuse(0.2))
    assert key(diffuse(0.2)) == key({"type": "diffuse", "reflectance": 0.9})
    # dielectric's eta is a kind parameter; roughdielectric's (and 1/eta) are Python floats
    # of its code, compared by value
    assert key({"type": "dielectric", "int_ior": 1.5}) == key({"type": "dielectric", "int_ior": 1.33})
    assert key({"type": "roughdielectric", "int_ior": 1.5}) != key({"type": "roughdielectric", "int_ior": 1.33})
    # the plastics' lobe weight follows their colours (and plastic's coefficients its IOR):
    # gathered, not compared
    for t in ("plastic", "roughplastic", "pplastic"):
        assert key({"type": t, "diffuse_reflectance": 0.2}) == key({"type": t, "diffuse_reflectance": 0.7}), t
    assert key({"type": "plastic", "int_ior": 1.5}) == key({"type": "plastic", "int_ior": 1.33})


def test_roughness_per_instance_within_rounding_of_per_instance_dispatch(monkeypatch):
    """alpha divides: x / a of a literal a compiles to x·(1/a), last-bit different from x / a
    of the gathered a (pbr.kinds); the images agree to rounding."""
    def scene():
        d = grid_scene(12, 4)
        for i in range(12):
            d[f"obj{i}"]["bsdf"] = {"type": "roughconductor", "alpha": 0.05 + 0.03 * i, "material": "Cu"}
        return load_dict(d)
    by_kind = scene()
    assert len(by_kind.bsdf_kinds) == 2          # roughconductor, the lights' black diffuse
    _, image = largest_kernel(by_kind)
    monkeypatch.setattr(scene_module, "group_by_kind", per_instance)
    _, reference = largest_kernel(scene())
    assert image.max() > 0
    np.testing.assert_allclose(image, reference, rtol=1e-5, atol=1e-7)


def test_roughplastics_of_other_colours_and_roughness_are_one_kind(monkeypatch):
    """roughplastic's roughness, IOR, lobe weight (from its colours) and coating table are
    gathered per lane: twelve different ones are one kind (they were twelve), and the image
    is per-instance dispatch's to rounding (alpha divides, as above)."""
    def scene():
        d = grid_scene(12, 4)
        for i in range(12):
            d[f"obj{i}"]["bsdf"] = {"type": "roughplastic", "alpha": 0.05 + 0.02 * (i % 4),
                                   "int_ior": 1.4 + 0.05 * (i % 3),
                                   "diffuse_reflectance": {"type": "rgb", "value": [0.1 * (i % 5) + 0.1, 0.3, 0.5]},
                                   "distribution": "ggx"}
        return load_dict(d)
    by_kind = scene()
    assert len(by_kind.bsdf_kinds) == 2          # roughplastic, the lights' black diffuse
    _, image = largest_kernel(by_kind)
    monkeypatch.setattr(scene_module, "group_by_kind", per_instance)
    _, reference = largest_kernel(scene())
    assert image.max() > 0
    np.testing.assert_allclose(image, reference, rtol=1e-5, atol=1e-7)


def light_geometry(shape: str, i: int) -> dict:
    """The i-th of five lights of one kind and different placements and sizes."""
    x = 3.0 * i
    if shape == "cube":
        return {"type": "cube", "to_world": Transform.translate([x, 0, 0])
                @ Transform.scale([1.0 + i, 1.0 + 0.3 * i, 0.5 + 0.7 * i])}
    if shape == "sphere":
        return {"type": "sphere", "center": [x, 0, 0], "radius": 0.5 + 0.2 * i}
    if shape == "disk":
        return {"type": "disk", "to_world": Transform.translate([x, 1, 0]) @ Transform.rotate([1, 0, 0], 30 * i)
                @ Transform.scale([1.0 + 0.1 * i, 0.5 + 0.2 * i, 1.0])}
    return {"type": "cylinder", "p0": [x, 0, 0], "p1": [x + 0.2 * i, 1.0 + i, 0.5], "radius": 0.3 + 0.1 * i}


def test_ior_per_instance_equals_per_instance_dispatch(monkeypatch):
    """dielectric and thindielectric read eta through fresnel() only (rcp, products, fused
    multiply-adds): gathered, it gives the literal's values bit for bit."""
    def scene():
        d = grid_scene(12, 4)
        for i in range(12):
            d[f"obj{i}"]["bsdf"] = {"type": "dielectric" if i % 2 else "thindielectric",
                                   "int_ior": 1.2 + 0.05 * i}
        d["env"] = {"type": "constant", "radiance": 0.5}     # seen through them and reflected
        return load_dict(d)
    by_kind = scene()
    assert len(by_kind.bsdf_kinds) == 3          # two dielectric kinds, the lights' black diffuse
    _, image = largest_kernel(by_kind)
    monkeypatch.setattr(scene_module, "group_by_kind", per_instance)
    _, reference = largest_kernel(scene())
    assert image.max() > 0
    np.testing.assert_array_equal(image, reference)


@pytest.mark.parametrize("integrator", ["path", "ptracer"])
def test_point_and_spot_lights_of_one_kind_equal_per_instance_dispatch(monkeypatch, integrator):
    def scene():
        d = grid_scene(12, 0)
        d["integrator"] = {"type": integrator, "max_depth": 3}
        for i in range(10):
            t = (i + 0.5) / 10
            d[f"point{i}"] = {"type": "point", "position": [-2 + 4 * t, np.sin(7 * t), 1 + t],
                              "intensity": {"type": "rgb", "value": [3 * t, 1.0, 3 - 2 * t]}}
            d[f"spot{i}"] = {"type": "spot", "cutoff_angle": 30,
                             "to_world": Transform.lookat([2 - 4 * t, np.cos(5 * t), 2], [-1 + 2 * t, 0.5 * t, 0],
                                                          [0, 1, 0]),
                             "intensity": {"type": "rgb", "value": [20 - 10 * t, 10.0, 20 * t]}}
        return load_dict(d)
    by_kind = scene()
    assert len(by_kind.emitter_kinds) == 2
    _, image = largest_kernel(by_kind)
    monkeypatch.setattr(scene_module, "group_by_kind", per_instance)
    _, reference = largest_kernel(scene())
    assert image.max() > 0
    np.testing.assert_array_equal(image, reference)


@pytest.mark.slow
@pytest.mark.parametrize("shape", ["cube", "sphere", "disk", "cylinder"])
def test_sampling_through_a_kind_equals_each_emitter(shape):
    """Area lights of one kind: sample_position and sample_direction of the proxy at local
    index i equal emitter i's bit for bit. Boxes of different proportions have different
    triangle-area distributions (12 triangles: 4 search steps in each mesh's part of the atlas)."""
    scene = {"type": "scene"}
    for i in range(5):
        scene[f"light{i}"] = {**light_geometry(shape, i), "emitter": {"type": "area", "radiance": 1.0 + i}}
    scene = load_dict(scene)
    (table,) = scene.emitter_kinds
    rng = np.random.default_rng(5)
    n = 4096
    u = jt.Array2f(*rng.random((2, n)).astype(np.float32))
    ref = pbr.interaction.Interaction(jt.Array3f(*(rng.normal(size=(3, n)) * 4).astype(np.float32)),
                                      dr.zeros(jt.Array3f, n))
    for i, emitter in enumerate(scene.emitters):
        proxy = table.bind(dr.full(jt.UInt32, i, n))
        for got, want in ((proxy.sample_position(u), emitter.sample_position(u)),
                          (proxy.sample_direction(ref, u), emitter.sample_direction(ref, u))):
            (s_got, w_got), (s_want, w_want) = got, want
            for field in vars(s_want):
                np.testing.assert_array_equal(np.asarray(getattr(s_got, field)),
                                              np.asarray(getattr(s_want, field)), err_msg=field)
            np.testing.assert_array_equal(np.asarray(w_got), np.asarray(w_want))


def test_mesh_lights_of_one_kind_make_arrays_only_to_sample_themselves():
    """A kind of mesh lights builds its atlases from the meshes' host values: no light holds
    Dr.Jit arrays of its own (kinds.HostArray) until it samples itself outside the kind's
    proxy, which then makes its own, and samples as the proxy does, also in a kind regrouped
    with some lights' arrays made."""
    scene = {"type": "scene"}
    for i in range(3):
        scene[f"light{i}"] = {**light_geometry("cube", i), "emitter": {"type": "area", "radiance": 1.0 + i}}
    scene = load_dict(scene)
    (table,) = scene.emitter_kinds
    meshes = [e.shape for e in scene.emitters]
    assert all(isinstance(m._jt_pos, HostArray) and isinstance(m._area_distr._cdf, HostArray)
               for m in meshes)
    n = 64
    u = jt.Array2f(*np.random.default_rng(2).random((2, n)).astype(np.float32))
    got, _ = table.bind(dr.full(jt.UInt32, 1, n)).sample_position(u)
    assert isinstance(meshes[1]._jt_pos, HostArray)
    want, _ = scene.emitters[1].sample_position(u)
    assert dr.is_array_v(meshes[1]._jt_pos) and dr.is_array_v(meshes[1]._area_distr._cdf)
    assert isinstance(meshes[0]._jt_pos, HostArray)
    np.testing.assert_array_equal(np.asarray(got.p), np.asarray(want.p))
    # a kind of lights some of which made their arrays (pbr.traverse regroups a scene)
    (table,), _, _ = group_by_kind(scene.emitters)
    for i, emitter in enumerate(scene.emitters):
        got, _ = table.bind(dr.full(jt.UInt32, i, n)).sample_position(u)
        want, _ = emitter.sample_position(u)
        np.testing.assert_array_equal(np.asarray(got.p), np.asarray(want.p))


@pytest.mark.slow
@pytest.mark.parametrize("integrator", ["ptracer", "direct"])
def test_other_integrators_equal_per_instance_dispatch(monkeypatch, integrator):
    def scene():
        d = grid_scene(12, 8, mixed=True)
        d["integrator"] = {"type": integrator, "max_depth": 3} if integrator == "ptracer" else {"type": integrator}
        return load_dict(d)
    _, image = largest_kernel(scene())
    monkeypatch.setattr(scene_module, "group_by_kind", per_instance)
    _, reference = largest_kernel(scene())
    assert image.max() > 0
    np.testing.assert_array_equal(image, reference)


def media_scene(n: int) -> dict:
    """n boxes of homogeneous media, each its own sigma_t, albedo and scale, in a constant
    environment (triangles: with Embree the kernel does not hold the traversal, whose size
    depends on the tree); two corner boxes fix the scene's bounds (and so the literals of
    the environment's sampling), whatever n."""
    scene = {"type": "scene", "integrator": {"type": "volpath", "max_depth": 4},
             "sensor": {"type": "perspective", "fov": 60,
                        "to_world": Transform.lookat([0, 0, 6], [0, 0, 0], [0, 1, 0]),
                        "sampler": {"type": "independent", "sample_count": 2},
                        "film": {"type": "hdrfilm", "width": 16, "height": 16, "pixel_format": "rgb"}},
             "env": {"type": "constant", "radiance": 1.0},
             "corner0": {"type": "cube", "to_world": Transform.translate([-3, -3, -3]) @ Transform.scale(0.1)},
             "corner1": {"type": "cube", "to_world": Transform.translate([3, 3, 3]) @ Transform.scale(0.1)}}
    for i in range(n):
        t = (i + 0.5) / n
        medium = {"type": "homogeneous", "sigma_t": {"type": "rgb", "value": [0.5 + t, 1.0, 2.0 - t]},
                  "albedo": 0.3 + 0.6 * t, "scale": 1.0 + t}
        scene[f"box{i}"] = {"type": "cube", "to_world": Transform.translate([-2.0 + 4.0 * t, 0.3 * (i % 3), 0])
                            @ Transform.scale(1.5 / n), "bsdf": {"type": "null"}, "interior": medium}
    return scene


@pytest.mark.slow
def test_media_of_one_kind_share_a_kernel_and_equal_per_instance_dispatch(monkeypatch):
    """(The number of media is a literal in the kernel, index < n: with n = 3 or 4 it is one
    constant fewer, shared with other 3s and 4s of the kernel; 6 and 12 are not.)"""
    import pbr.media.table as table_module
    ops_small, _ = largest_kernel(load_dict(media_scene(6)))
    large = load_dict(media_scene(12))
    assert len(large.media.kinds) == 1
    ops_large, image = largest_kernel(large)
    assert ops_small == ops_large
    monkeypatch.setattr(table_module, "group_by_kind", per_instance)
    by_instance = load_dict(media_scene(12))
    assert len(by_instance.media.kinds) == 12
    ops_per_instance, reference = largest_kernel(by_instance)
    assert ops_per_instance > ops_large
    assert image.max() > 0
    np.testing.assert_array_equal(image, reference)


def test_meshes_of_other_triangle_counts_are_one_kind(tmp_path):
    """A mesh's triangle choice is a binary search of ⌊log₂(n − 1)⌋ + 1 steps; meshes of 3 and
    300 triangles (2 and 9 steps) are one emitter kind that runs 9 (``kind_max``), and sampling
    through it equals each emitter bit for bit."""
    from pbr.io import MeshData, write_ply
    rng = np.random.default_rng(11)
    scene = {"type": "scene"}
    for i, count in enumerate((3, 300)):
        positions = rng.normal(size=(3 * count, 3)).astype(np.float32)
        path = tmp_path / f"mesh{i}.ply"
        write_ply(path, MeshData(positions, np.arange(3 * count, dtype=np.uint32).reshape(-1, 3),
                                 None, None, path.name))
        scene[f"light{i}"] = {"type": "ply", "filename": str(path),
                              "emitter": {"type": "area", "radiance": 1.0 + i}}
    scene = load_dict(scene)
    (table,) = scene.emitter_kinds
    n = 4096
    u = jt.Array2f(*rng.random((2, n)).astype(np.float32))
    for i, emitter in enumerate(scene.emitters):
        (s_got, w_got), (s_want, w_want) = (table.bind(dr.full(jt.UInt32, i, n)).sample_position(u),
                                            emitter.sample_position(u))
        for field in vars(s_want):
            np.testing.assert_array_equal(np.asarray(getattr(s_got, field)),
                                          np.asarray(getattr(s_want, field)), err_msg=field)
        np.testing.assert_array_equal(np.asarray(w_got), np.asarray(w_want))
