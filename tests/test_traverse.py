"""pbr.traverse: Mitsuba's keys, types and flags; an edit renders as the edited scene loaded
from scratch, without compiling a kernel; bad values are refused and leave the scene as it was.

One scene holds every covered plugin (a bitmap-textured diffuse floor, a diffuse wall whose
BSDF is declared at the top, an OBJ mesh in rough metal, spheres in rough plastic, glass,
gold, plastic and rough glass, an area light, a point light and an envmap); each edit case
renders it at 16 × 16 pixels, 4 spp, edited through the parameters and loaded with the edit.
"""
from __future__ import annotations

import numpy as np
import pytest

import pbr
import drjit as dr
from pbr import jit as jt
from pbr.core.transform import Transform
from pbr.errors import ParameterError, UnknownParameterError
from pbr.image import write_exr
from pbr.io import MeshData
from pbr.io.generate import icosphere
from pbr.io.obj import write_obj
from pbr.parameters import ParamFlags

FLOOR_TEXELS = np.linspace(0.1, 0.9, 4 * 8 * 3, dtype=np.float32).reshape(4, 8, 3)
ENV_TEXELS = (0.25 + 0.5 * np.abs(np.sin(np.arange(8 * 16 * 3, dtype=np.float32)))).reshape(8, 16, 3)


def _in_reading_order(mesh: MeshData) -> MeshData:
    """mesh with its vertices numbered by first use in the faces, the order an OBJ reads in."""
    flat = mesh.faces.reshape(-1)
    _, first = np.unique(flat, return_index=True)
    order = flat[np.sort(first)]
    number = np.empty(len(mesh.positions), np.uint32)
    number[order] = np.arange(len(order), dtype=np.uint32)
    return MeshData(mesh.positions[order], number[mesh.faces], None, None, "blob")


BLOB = _in_reading_order(icosphere(1, radius=0.35, center=(0.5, -0.2, 0.3)))
DEFAULTS = dict(fov=45.0, origin=(0.0, 0.5, 4.0), red=[0.75, 0.25, 0.125], alpha=0.25,
                rp_alpha=0.125, eta=1.5, glass_eta=1.5, radiance=[6.0, 5.0, 4.0],
                intensity=[2.0, 2.0, 2.0], position=[-0.5, 1.0, 1.0], scale=0.5, pt_weight=1.0,
                floor=FLOOR_TEXELS, env=ENV_TEXELS, blob=BLOB.positions, to_world=None,
                env_to_world=Transform.rotate([0, 1, 0], 30), glass=None, gold={"type": "conductor", "material": "Au"}, frosted_alpha=0.25, shiny=0.5,
                wall=Transform.translate([0, 0, -1.5]) @ Transform.scale([3, 3, 3]),
                light=Transform.translate([0, 1.8, 0.5]) @ Transform.rotate([1, 0, 0], 90)
                @ Transform.scale([0.5, 0.5, 0.5]))


def _files(folder, v, tag):
    tex, env, blob = (folder / f"{name}_{tag}{ext}" for name, ext in
                      (("tex", ".exr"), ("env", ".exr"), ("blob", ".obj")))
    write_exr(tex, v["floor"])
    write_exr(env, v["env"])
    write_obj(blob, MeshData(np.asarray(v["blob"], np.float32).reshape(-1, 3), BLOB.faces, None, None, "blob"))
    return tex, env, blob


def scene_dict(folder, tag="base", **edit):
    """The test scene, with the parameters of DEFAULTS that ``edit`` gives changed."""
    v = dict(DEFAULTS, **edit)
    tex, env, blob = _files(folder, v, tag)
    to_world = v["to_world"] or Transform.lookat(v["origin"], [0, 0, 0], [0, 1, 0])

    def sphere(center, bsdf, to_world=None):
        if to_world is not None:
            return {"type": "sphere", "to_world": to_world, "bsdf": bsdf}
        return {"type": "sphere", "center": center, "radius": 0.3, "bsdf": bsdf}
    return {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 4},
        "sensor": {"type": "perspective", "fov": v["fov"], "to_world": to_world,
                   "film": {"type": "hdrfilm", "width": 16, "height": 16},
                   "sampler": {"type": "independent", "sample_count": 4}},
        "red": {"type": "diffuse", "reflectance": {"type": "rgb", "value": v["red"]}},
        "floor": {"type": "rectangle",
                  "to_world": Transform.translate([0, -1, 0]) @ Transform.rotate([1, 0, 0], -90)
                  @ Transform.scale([3, 3, 3]),
                  "bsdf": {"type": "twosided",
                           "bsdf": {"type": "diffuse", "reflectance": {"type": "bitmap", "filename": str(tex)}}}},
        "wall": {"type": "rectangle", "to_world": v["wall"], "bsdf": {"type": "ref", "id": "red"}},
        "blob": {"type": "obj", "filename": str(blob), "bsdf": {"type": "roughconductor", "alpha": v["alpha"]}},
        "ball": sphere([-0.6, -0.3, 0.2], {"type": "roughplastic", "alpha": v["rp_alpha"], "int_ior": v["eta"], "ext_ior": 1.0,
                                           "diffuse_reflectance": {"type": "rgb", "value": [0.25, 0.5, 0.75]}}),
        "glass": sphere([0.0, 0.4, 0.5], {"type": "dielectric", "int_ior": v["glass_eta"], "ext_ior": 1.0},
                        v["glass"]),
        "gold": sphere([0.9, 0.5, -0.3], v["gold"]),
        "shiny": sphere([-0.9, 0.6, -0.4], {"type": "plastic", "diffuse_reflectance": v["shiny"]}),
        "frosted": sphere([0.0, -0.6, -0.5], {"type": "roughdielectric", "alpha": v["frosted_alpha"]}),
        "light": {"type": "rectangle", "to_world": v["light"],
                  "emitter": {"type": "area", "radiance": {"type": "rgb", "value": v["radiance"]}}},
        "pt": {"type": "point", "position": v["position"], "sampling_weight": v["pt_weight"],
               "intensity": {"type": "rgb", "value": v["intensity"]}},
        "envmap": {"type": "envmap", "filename": str(env), "scale": v["scale"], "to_world": v["env_to_world"]},
    }


def render(scene):
    return np.asarray(pbr.render(scene, spp=4, seed=5, progress=False))


def render_kernels(scene):
    """(image, the JIT kernels its render launched). (Compare kernels by hash: one found in
    Dr.Jit's disk cache from an earlier run is a "cache hit" too.)"""
    with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
        dr.kernel_history_clear()
        image = render(scene)
        dr.sync_thread()
        kernels = [k for k in dr.kernel_history() if k["type"] == dr.KernelType.JIT]
    return image, kernels


def new_kernels(first, kernels) -> set:
    """The hashes of kernels that were not among first."""
    return {k["hash"] for k in kernels} - {k["hash"] for k in first}


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("traverse")


@pytest.fixture(scope="module")
def base_image(folder):
    """The unedited scene, traversed (its kernel compiled once for every case)."""
    scene = pbr.load_dict(scene_dict(folder))
    pbr.traverse(scene)
    return render(scene)


def loaded(folder, tag="base", accel="auto", **edit):
    scene = pbr.load_dict(scene_dict(folder, tag, **edit), accel=accel)
    return scene, pbr.traverse(scene)


def f32(values):
    return np.asarray(values, np.float32).astype(np.float64).tolist()


def _look(origin):
    """A to_world rounded to float32, as the parameter holds it."""
    return Transform.from_matrix(np.float32(Transform.lookat(origin, [0, 0, 0], [0, 1, 0]).matrix))


def _f32(t: Transform) -> Transform:
    return Transform.from_matrix(np.float32(t.matrix))


GLASS_MOVED = _f32(Transform.translate([0.25, 0.5, 0.375]) @ Transform.scale([0.375] * 3))
LIGHT_MOVED = _f32(Transform.translate([0.25, 1.5, 0.75]) @ Transform.rotate([1, 0, 0], 100)
                   @ Transform.scale([0.75, 0.25, 0.5]))
WALL_MOVED = _f32(Transform.translate([0.5, 0.25, -1.25]) @ Transform.rotate([0, 1, 0], 20)
                  @ Transform.scale([2, 3, 3]))


ENV_TURNED = _f32(Transform.rotate([0, 1, 0], 75) @ Transform.rotate([1, 0, 0], 20))


def _blob_moved():
    return (BLOB.positions * np.float32(1.25) + np.float32([0.0, 0.125, 0.0])).reshape(-1)


def _texels_edited(t):
    out = t.copy()
    out[1:3, 2:5] = [0.875, 0.125, 0.5]
    return out


def _env_data(texels):
    return np.concatenate([texels[:, -1:], texels, texels[:, :1]], axis=1)


AU_ETA = [0.14303597807884216, 0.3753070831298828, 1.4420453310012817]   # Au, as pbr reads it (float32)
GOLD_K = [3.5, 2.5, 1.5]

# (key, value written, the DEFAULTS edit that loads the same scene)
EDITS = [
    ("red.reflectance.value", jt.Color3f(0.25, 0.625, 0.375), dict(red=[0.25, 0.625, 0.375])),
    ("blob.bsdf.alpha.value", jt.Float(0.5), dict(alpha=0.5)),
    ("ball.bsdf.alpha", jt.Float(0.375), dict(rp_alpha=0.375)),
    ("frosted.bsdf.alpha.value", 0.5, dict(frosted_alpha=0.5)),
    ("shiny.bsdf.diffuse_reflectance.value", 0.75, dict(shiny=0.75)),
    ("gold.bsdf.k.value", GOLD_K, dict(gold={"type": "conductor", "eta": {"type": "rgb", "value": AU_ETA},
                                             "k": {"type": "rgb", "value": GOLD_K}})),
    ("ball.bsdf.eta", jt.Float(1.75), dict(eta=1.75)),
    ("glass.bsdf.eta", 1.25, dict(glass_eta=1.25)),
    ("light.emitter.radiance.value", jt.Color3f(2.0, 8.0, 3.0), dict(radiance=[2.0, 8.0, 3.0])),
    ("pt.intensity.value", jt.Color3f(4.0, 1.0, 0.5), dict(intensity=[4.0, 1.0, 0.5])),
    ("pt.position", jt.Array3f(0.5, 1.25, 0.75), dict(position=[0.5, 1.25, 0.75])),
    ("pt.sampling_weight", 3.0, dict(pt_weight=3.0)),
    ("envmap.scale", jt.Float(1.5), dict(scale=1.5)),
    ("envmap.to_world", ENV_TURNED, dict(env_to_world=ENV_TURNED)),
    ("envmap.data", jt.TensorXf(_env_data(ENV_TEXELS[::-1].copy())), dict(env=ENV_TEXELS[::-1].copy())),
    ("floor.bsdf.brdf_0.reflectance.data", jt.TensorXf(_texels_edited(FLOOR_TEXELS)),
     dict(floor=_texels_edited(FLOOR_TEXELS))),
    ("blob.vertex_positions", jt.Float(_blob_moved()), dict(blob=_blob_moved())),
    ("glass.to_world", jt.Matrix4f(np.float32(GLASS_MOVED.matrix)), dict(glass=GLASS_MOVED)),
    ("wall.to_world", WALL_MOVED, dict(wall=WALL_MOVED)),
    ("light.to_world", LIGHT_MOVED, dict(light=LIGHT_MOVED)),      # an emitter's shape: its sampling
    ("sensor.x_fov", jt.Float(30.0), dict(fov=30.0)),
    ("sensor.to_world", jt.Matrix4f(np.float32(_look([0.5, 0.75, 3.5]).matrix)),
     dict(to_world=_look([0.5, 0.75, 3.5]))),
]


@pytest.mark.parametrize("key, value, edit", EDITS, ids=[e[0] for e in EDITS])
def test_edit_renders_as_the_edited_scene_loaded(folder, base_image, key, value, edit):
    scene, params = loaded(folder)
    _, first = render_kernels(scene)
    params[key] = value
    params.update()
    image, kernels = render_kernels(scene)
    assert kernels and not new_kernels(first, kernels), f"{key}: the render after the edit ran a new kernel"
    fresh, _ = loaded(folder, tag=key.replace(".", "_"), **edit)
    expected = render(fresh)
    assert not np.array_equal(expected, base_image), f"{key}: the edit changes nothing"
    np.testing.assert_array_equal(image, expected, err_msg=key)


def test_gold_eta_is_read_as_the_test_assumes(folder):
    _, params = loaded(folder)
    assert params["gold.bsdf.eta.value"].numpy().ravel().tolist() == f32(AU_ETA)


def test_a_kind_of_several_keeps_its_kernel_when_its_values_become_equal(tmp_path):
    """The Cornell box's diffuse BSDFs are one kind, their colours a gathered column: making
    two of them equal keeps the column, and the kernel."""
    from small_scene import write_cbox
    scene = pbr.load_file(str(write_cbox(tmp_path, 16, 16)))
    params = pbr.traverse(scene)
    before, first = render_kernels(scene)
    params["red.reflectance.value"] = params["white.reflectance.value"]
    params.update()
    image, kernels = render_kernels(scene)
    assert kernels and not new_kernels(first, kernels)
    assert not np.array_equal(image, before)


def test_vertex_edit_with_pbrs_bvh(folder):
    """pbr's own BVH (not Embree) is rebuilt over the moved vertices, with no kernel compiled."""
    scene, params = loaded(folder, accel="bvh")
    _, first = render_kernels(scene)
    params["blob.vertex_positions"] = _blob_moved()
    params["glass.to_world"] = GLASS_MOVED
    params.update()
    image, kernels = render_kernels(scene)
    assert kernels and not new_kernels(first, kernels)
    fresh, _ = loaded(folder, "bvh", accel="bvh", blob=_blob_moved(), glass=GLASS_MOVED)
    np.testing.assert_array_equal(image, render(fresh))


def test_thinlens(folder):
    def scene(fov=40.0, aperture=0.125, focus=3.5, origin=(0.0, 0.0, 4.0)):
        return pbr.load_dict({
            "type": "scene", "ball": {"type": "sphere", "bsdf": {"type": "diffuse"}},
            "floor": {"type": "rectangle", "to_world": Transform.translate([0, 0, -2]) @ Transform.scale([4, 4, 4])},
            "light": {"type": "point", "position": [1, 2, 3], "intensity": 20.0},
            "cam": {"type": "thinlens", "fov": fov, "aperture_radius": aperture, "focus_distance": focus,
                    "to_world": _look(origin), "film": {"type": "hdrfilm", "width": 12, "height": 12}}})
    s = scene()
    params = pbr.traverse(s)
    assert {k for k in params.keys() if k.startswith("cam.")} == {"cam.aperture_radius", "cam.focus_distance",
                                                                 "cam.x_fov", "cam.to_world", "cam.near_clip",
                                                                 "cam.far_clip"}
    _, first = render_kernels(s)
    params.update({"cam.x_fov": 30.0, "cam.aperture_radius": 0.25, "cam.focus_distance": 2.5,
                   "cam.to_world": _look([0.5, 0.25, 4.0])})
    image, kernels = render_kernels(s)
    assert kernels and not new_kernels(first, kernels)
    fresh = scene(30.0, 0.25, 2.5, (0.5, 0.25, 4.0))
    pbr.traverse(fresh)
    np.testing.assert_array_equal(image, render(fresh))


def test_spot_light(folder):
    def scene(intensity=(4.0, 3.0, 2.0), origin=(0.0, 2.0, 3.0), cutoff=30.0, beam=20.0):
        return pbr.load_dict({
            "type": "scene", "ball": {"type": "sphere", "bsdf": {"type": "diffuse"}},
            "floor": {"type": "rectangle", "to_world": Transform.translate([0, 0, -1]) @ Transform.scale([4, 4, 4])},
            "spot": {"type": "spot", "to_world": _look(origin), "cutoff_angle": cutoff, "beam_width": beam,
                     "intensity": {"type": "rgb", "value": list(intensity)}},
            "cam": {"type": "perspective", "to_world": _look((0.0, 0.0, 4.0)),
                    "film": {"type": "hdrfilm", "width": 12, "height": 12}}})
    s = scene()
    params = pbr.traverse(s)
    assert params.flags("spot.to_world") == ParamFlags.NonDifferentiable
    assert params.flags("spot.cutoff_angle") == ParamFlags.Differentiable
    _, first = render_kernels(s)
    params.update({"spot.intensity.value": [1.0, 5.0, 2.5], "spot.to_world": _look([1.0, 1.5, 3.0])})
    image, kernels = render_kernels(s)
    assert kernels and not new_kernels(first, kernels)
    fresh = scene((1.0, 5.0, 2.5), (1.0, 1.5, 3.0))
    pbr.traverse(fresh)
    np.testing.assert_array_equal(image, render(fresh))
    params.update({"spot.cutoff_angle": 25.0, "spot.beam_width": 10.0})     # the cone's terms follow
    image, kernels = render_kernels(s)
    assert kernels and not new_kernels(first, kernels)
    fresh = scene((1.0, 5.0, 2.5), (1.0, 1.5, 3.0), 25.0, 10.0)
    pbr.traverse(fresh)
    np.testing.assert_array_equal(image, render(fresh))
    params["spot.beam_width"] = 40.0
    with pytest.raises(ParameterError, match="exceeds cutoff_angle") as info:
        params.update()
    assert info.value.key == "spot.beam_width"
    np.testing.assert_array_equal(render(s), image)


def test_anisotropic_roughness(folder):
    def scene(alpha_v=0.125):
        return pbr.load_dict({
            "type": "scene", "sky": {"type": "constant", "radiance": 1.0},
            "ball": {"type": "sphere", "bsdf": {"type": "roughconductor", "distribution": "ggx",
                                                "alpha_u": 0.375, "alpha_v": alpha_v}},
            "cam": {"type": "perspective", "to_world": _look((0.0, 0.0, 4.0)),
                    "film": {"type": "hdrfilm", "width": 12, "height": 12}}})
    s = scene()
    params = pbr.traverse(s)
    assert {"ball.bsdf.alpha_u.value", "ball.bsdf.alpha_v.value"} <= set(params.keys())
    assert "ball.bsdf.alpha.value" not in params
    _, first = render_kernels(s)
    params["ball.bsdf.alpha_v.value"] = 0.5
    params.update()
    image, kernels = render_kernels(s)
    assert kernels and not new_kernels(first, kernels)
    fresh = scene(0.5)
    pbr.traverse(fresh)
    np.testing.assert_array_equal(image, render(fresh))


def test_constant_emitter_radiance(folder):
    def scene(radiance):
        return pbr.load_dict({"type": "scene", "sky": {"type": "constant", "radiance": {"type": "rgb", "value": radiance}},
                              "ball": {"type": "sphere", "bsdf": {"type": "diffuse"}},
                              "sensor": {"type": "perspective", "to_world": Transform.lookat([0, 0, 4], [0, 0, 0], [0, 1, 0]),
                                         "film": {"type": "hdrfilm", "width": 8, "height": 8}}})
    s = scene([0.5, 0.5, 0.5])
    params = pbr.traverse(s)
    assert type(params["sky.radiance.value"]) is jt.Color3f
    params["sky.radiance.value"] = [1.0, 0.25, 0.5]
    params.update()
    fresh = scene([1.0, 0.25, 0.5])
    pbr.traverse(fresh)
    np.testing.assert_array_equal(render(s), render(fresh))


def test_one_update_of_several_keys(folder):
    """Edits of a BSDF, an emitter and the geometry at once, as one load of all three."""
    scene, params = loaded(folder)
    params.update({"red.reflectance.value": [0.25, 0.625, 0.375], "blob.vertex_positions": _blob_moved(),
                   "light.emitter.radiance.value": [2.0, 8.0, 3.0], "not.a.key": 1.0})
    fresh, _ = loaded(folder, "several", red=[0.25, 0.625, 0.375], blob=_blob_moved(), radiance=[2.0, 8.0, 3.0])
    np.testing.assert_array_equal(render(scene), render(fresh))


def test_an_edited_scene_is_not_its_file_for_checkpoints(folder, tmp_path):
    from pbr.checkpoint import CheckpointError
    scene, params = loaded(folder)
    params.update()                                  # nothing changed: still the loaded scene
    assert scene.load_source is not None
    params["envmap.scale"] = 2.0
    params.update()
    with pytest.raises(CheckpointError, match="not loaded"):
        pbr.render(scene, spp=1, checkpoint=tmp_path / "edited.ckpt", progress=False)


def test_vertex_edit_recomputes_normals(folder):
    scene, params = loaded(folder)
    before = params["blob.vertex_normals"].numpy().copy()
    params["blob.vertex_positions"] = _blob_moved() * np.float32([1, 2, 1] * (len(_blob_moved()) // 3))
    params.update()
    after = params["blob.vertex_normals"].numpy()
    assert after.shape == before.shape and np.abs(after - before).max() > 0.05
    np.testing.assert_allclose(np.linalg.norm(after.reshape(-1, 3), axis=1), 1.0, rtol=1e-5)


def test_in_place_edit_is_seen(folder):
    """A value changed in place (dr.scatter) after reading it is pushed by update()."""
    scene, params = loaded(folder)
    v = params["red.reflectance.value"]
    v.x = jt.Float(0.25)
    changed = params.update()
    assert any("reflectance" in keys for _, keys in changed)
    assert scene.bsdfs[[b.id for b in scene.bsdfs].index("red")].reflectance.value[0] == 0.25


# ------------------------------------------------------------------- keys, types, flags
def _mitsuba_view(folder):
    """{key: (type name, shape, flags, value as numpy)} of Mitsuba's mi.traverse of the scene."""
    import mitsuba as mi
    from mitsuba_compare import for_mitsuba
    mi.set_variant("llvm_ad_rgb")
    d = {k: ({kk: for_mitsuba(vv) for kk, vv in v.items()} if isinstance(v, dict) else v)
         for k, v in scene_dict(folder).items()}
    params = mi.traverse(mi.load_dict(d))
    def value(v):
        return np.asarray(v.matrix if hasattr(v, "matrix") else v, np.float64)
    return {k: (type(params[k]).__name__, dr.shape(params[k]) if dr.is_array_v(params[k]) else None,
                int(params.flags(k)), value(params[k])) for k in params.keys()}


#: Mitsuba's keys that pbr does not list yet (the plugin's other parameters)
NOT_COVERED = ("silhouette_sampling_weight", "shutter_open", "film.", "allow_thread_reordering",
               "light.bsdf.")     # the default BSDF of a shape without one: pbr shares one
TYPE_NAMES = {"Array3f": ("Color3f", "Point3f"), "Matrix4f": ("AffineTransform4f",), "UInt32": ("UInt",),
              "Matrix3f": ("ScalarAffineTransform3f",)}


def test_keys_types_and_flags_match_mitsuba(folder):
    _, params = loaded(folder)
    theirs = _mitsuba_view(folder)
    ours = set(params.keys())
    missing = [k for k in theirs if k not in ours and not any(n in k for n in NOT_COVERED)]
    assert not missing, f"Mitsuba's keys that pbr lacks: {missing}"
    assert ours <= set(theirs), f"keys Mitsuba does not have: {sorted(ours - set(theirs))}"
    for k in ours:
        name, shape, flags, mitsuba_value = theirs[k]
        value = params[k]
        ours_name = type(value).__name__
        assert name == ours_name or name in TYPE_NAMES.get(ours_name, ()), (k, ours_name, name)
        if shape is not None and name != "AffineTransform4f":
            assert dr.shape(value) == shape, (k, dr.shape(value), shape)
        assert int(params.flags(k)) == flags, (k, params.flags(k), flags)
        if name == "AffineTransform4f":
            np.testing.assert_allclose(np.asarray(value, np.float64).reshape(-1), mitsuba_value.reshape(-1),
                                       rtol=1e-6, atol=1e-6, err_msg=k)


def test_mapping_interface(folder):
    _, params = loaded(folder)
    assert "red.reflectance.value" in params and "red.nothing" not in params
    assert len(params) == len(list(params.keys()))
    assert dict(params.items())["pt.position"] is params["pt.position"]
    assert params.flags("sensor.x_fov") == ParamFlags.NonDifferentiable
    assert params.flags("envmap.data") == ParamFlags.Discontinuous
    assert "red.reflectance.value" in repr(params)
    params.keep([r".*\.reflectance\..*", "sensor.x_fov"])
    assert sorted(params.keys()) == ["floor.bsdf.brdf_0.reflectance.data", "floor.bsdf.brdf_0.reflectance.to_uv",
                                     "red.reflectance.value", "sensor.x_fov"]
    assert params.update() == []
    value = params["red.reflectance.value"]
    dr.enable_grad(value)                 # AD arrays: differentiable rendering can start here
    assert dr.grad_enabled(value)


# --------------------------------------------------------------------------- bad input
BAD_WRITES = [
    ("red.reflectance.value", "red", "expected a Color3f"),
    ("red.reflectance.value", [0.1, 0.2], "shape"),
    ("red.reflectance.value", [0.1, float("nan"), 0.2], "finite"),
    ("blob.vertex_positions", np.zeros(6, np.float32), "shape"),
    ("envmap.data", np.zeros((2, 2, 3), np.float32), "shape"),
    ("sensor.to_world", np.eye(3), "shape"),
]


@pytest.mark.parametrize("key, value, message", BAD_WRITES, ids=[f"{k}-{m}" for k, _, m in BAD_WRITES])
def test_bad_write_is_refused_naming_the_key(folder, key, value, message):
    _, params = loaded(folder)
    before = params[key]
    with pytest.raises(ParameterError, match=message) as info:
        params[key] = value
    assert info.value.key == key and key in str(info.value)
    assert params[key] is before


def test_unknown_key(folder):
    _, params = loaded(folder)
    with pytest.raises(UnknownParameterError, match="red.reflectance.valu'.*did you mean") as info:
        params["red.reflectance.valu"]
    assert isinstance(info.value, KeyError)
    with pytest.raises(KeyError, match="nothing"):
        params["nothing"] = 1.0


BAD_UPDATES = [
    ("blob.bsdf.alpha.value", -0.5, "alpha must be >= 0"),
    ("sensor.x_fov", 200.0, r"x_fov must lie in \(0, 180\)"),
    ("sensor.to_world", np.diag([2.0, 2.0, 2.0, 1.0]), "rotation and translation"),
    ("ball.bsdf.eta", 1.0, "must differ"),
    ("shiny.bsdf.eta", 4.5, "outside the internal diffuse reflectance fit"),
    ("blob.faces", np.full(len(BLOB.faces) * 3, 10 ** 6, np.uint32), "out of range"),
]


@pytest.mark.parametrize("key, value, message", BAD_UPDATES, ids=[k for k, _, _ in BAD_UPDATES])
def test_failed_update_leaves_the_scene_as_it_was(folder, base_image, key, value, message):
    scene, params = loaded(folder)
    params["red.reflectance.value"] = [0.25, 0.625, 0.375]     # a good edit in the same update
    before = params[key]
    params[key] = value
    with pytest.raises(ParameterError, match=message) as info:
        params.update()
    assert key in info.value.key
    np.testing.assert_array_equal(render(scene), base_image)
    np.testing.assert_array_equal(np.asarray(params[key]), np.asarray(before))
    params.update()                              # nothing pending: the refused edit is gone
    np.testing.assert_array_equal(render(scene), base_image)


def test_gradients_on_a_non_differentiable_parameter_are_refused(folder, base_image):
    """Mitsuba marks x_fov NonDifferentiable: enabling its gradient is an error naming it, at
    the write or (enabled in place) at update(), which then changes nothing."""
    scene, params = loaded(folder)
    fov = jt.Float(30.0)
    dr.enable_grad(fov)
    with pytest.raises(ParameterError, match="sensor.x_fov.*not differentiable") as info:
        params["sensor.x_fov"] = fov
    assert info.value.key == "sensor.x_fov"
    params["red.reflectance.value"] = [0.25, 0.625, 0.375]
    dr.enable_grad(params["sensor.x_fov"])
    with pytest.raises(ParameterError, match="NonDifferentiable") as info:
        params.update()
    assert info.value.key == "sensor.x_fov"
    np.testing.assert_array_equal(render(scene), base_image)
    dr.enable_grad(params["red.reflectance.value"])     # a differentiable one: fine
    dr.disable_grad(params["sensor.x_fov"])
    params.update()
    assert not np.array_equal(render(scene), base_image)


def test_traversal_copies_no_value_until_read(folder):
    """A mesh's or texture's arrays are read (copied) only when their key is."""
    _, params = loaded(folder)
    assert len(params._values) == 0
    params["blob.vertex_positions"]
    assert list(params._values) == ["blob.vertex_positions"]
