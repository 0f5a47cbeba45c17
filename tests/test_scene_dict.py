"""``load_dict`` scenes: the same tree as XML, Mitsuba's dict conventions, and bad dicts."""
from __future__ import annotations

import math
import os

import numpy as np
import pytest

import mitsuba as mi
from pbr.core import SceneError, Transform, load_dict, load_file
from test_scene_xml import DATA, dummy_plugins, snapshot  # noqa: F401  (fixture)

mi.set_variant("llvm_ad_rgb")


def features_dict() -> dict:
    """tests/data/scenes/features.xml, written as a dict."""
    spec = [(400, 0.1), (500, 0.5), (600, 0.9), (700, 0.2)]
    return {
        "type": "scene",
        "textures": {"type": "resources", "path": os.path.join(DATA, "textures")},
        "integrator": {"type": "path", "max_depth": 32, "hide_emitters": True},
        "sensor": {
            "type": "perspective", "fov": 39.3077,
            "to_world": Transform.lookat([0, 1, 6.8], [0, 1, 0], [0, 1, 0]),
            "sampler": {"type": "independent", "sample_count": 16},
            "film": {"type": "hdrfilm", "width": 32, "height": 24, "pixel_format": "rgb"},
        },
        "wood": {"type": "bitmap", "filename": "wood.txt"},
        "red": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.8, 0.1, 0.1]}},
        "two": {"type": "twosided",
                "bsdf": {"type": "diffuse", "reflectance": {"type": "ref", "id": "wood"}}},
        "ball": {"type": "sphere", "center": [1, 2, 3], "radius": 0.5, "bsdf": {"type": "ref", "id": "red"}},
        "lamp": {"type": "sphere", "center": np.array([-1.0, 0, 0]),
                 "to_world": Transform.translate([1, 0, 0]) @ Transform.rotate([1, 0, 0], 90) @ Transform.scale(2),
                 "bsdf": {"type": "ref", "id": "red"},
                 "emitter": {"type": "area", "radiance": {"type": "spectrum", "value": 2.5}}},
        "kinds": {"type": "allkinds", "f": -0.15, "i": -7, "b": False, "s": "a $literal dollar",
                  "p": (1, 2, 3), "v": [0.5, 0.5, 0.5], "c": {"type": "rgb", "value": 0.25},
                  "spec": {"type": "spectrum", "value": spec},
                  "t": np.array([[1, 0, 0, 1], [0, 1, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1.0]]),
                  "child": {"type": "diffuse"}, "two": {"type": "ref", "id": "two"}},
    }


def test_same_values_as_xml(dummy_plugins):
    from_xml = snapshot(load_file(os.path.join(DATA, "features.xml")))
    from_dict = snapshot(load_dict(features_dict()))
    assert from_dict == from_xml


def test_refs_shared_and_ids_are_keys(dummy_plugins):
    scene = load_dict(features_dict())
    ball, lamp, kinds = scene.children["shape"]
    assert ball.children["bsdf"][0] is lamp.children["bsdf"][0]
    assert ball.id == "ball" and ball.children["bsdf"][0].id == "red"
    assert kinds.values["child"].id == "child"           # nested objects: their key too
    assert dummy_plugins["twosided"].built == 1


def test_mitsuba_transform_accepted(dummy_plugins):
    t4f = mi.ScalarTransform4f().translate([1, 2, 3]) @ mi.ScalarTransform4f().rotate([0, 1, 1], 30)
    sphere = load_dict({"type": "sphere", "to_world": t4f})
    np.testing.assert_array_equal(sphere.values["to_world"].matrix, np.array(t4f.matrix, dtype=np.float64))
    t4d = mi.ScalarTransform4d().look_at([1, 1, 1], [0, 0, 0], [0, 0, 1])
    sensor = load_dict({"type": "perspective", "to_world": t4d})
    np.testing.assert_allclose(sensor.values["to_world"].matrix,
                               Transform.lookat([1, 1, 1], [0, 0, 0], [0, 0, 1]).matrix, atol=1e-15)
    nested = load_dict({"type": "sphere", "to_world": [[2, 0, 0, 0], [0, 2, 0, 0], [0, 0, 2, 0], [0, 0, 0, 1]]})
    assert nested.values["to_world"].has_uniform_scale()


def test_ref_by_key_path_and_explicit_id(dummy_plugins):
    scene = load_dict({
        "a": {"type": "sphere", "bsdf": {"type": "diffuse", "id": "mat"}},
        "b": {"type": "sphere", "bsdf": {"type": "ref", "id": "a.bsdf"}},
        "c": {"type": "sphere", "bsdf": {"type": "ref", "id": "mat"}},
    })
    a, b, c = scene.children["shape"]
    assert a.children["bsdf"][0] is b.children["bsdf"][0] is c.children["bsdf"][0]
    assert a.children["bsdf"][0].id == "mat"


def test_given_plugin_object_is_used_as_is(dummy_plugins):
    diffuse = dummy_plugins["diffuse"]
    made = load_dict({"type": "diffuse"})
    sphere = load_dict({"type": "sphere", "bsdf": made})
    assert sphere.children["bsdf"] == [made] and diffuse.built == 1


def test_numpy_scalars_and_paths(dummy_plugins):
    film = load_dict({"type": "hdrfilm", "width": np.int64(8), "height": np.int32(4)})
    assert film.values["width"] == 8 and film.values["height"] == 4
    sphere = load_dict({"type": "sphere", "radius": np.float32(0.5)})
    assert sphere.values["radius"] == 0.5


# -- bad dicts -------------------------------------------------------------------------------

BAD = [
    ({"box": {"type": "spere"}}, ["dict['box']", "unknown plugin type 'spere'", "'sphere'"]),
    ({"box": {"type": "sphere", "radiuss": 2.0}},
     ["dict['box'] (shape 'sphere')", "unknown parameter 'radiuss'", "dict['box']['radiuss']"]),
    ({"box": {"type": "sphere", "radius": -2.0}}, ["dict['box']['radius']", "shape 'sphere'", "> 0", "-2.0"]),
    ({"box": {"type": "sphere", "radius": math.nan}}, ["dict['box']['radius']", "finite", "nan"]),
    ({"box": {"type": "sphere", "radius": True}}, ["dict['box']['radius']", "expected float", "got boolean"]),
    ({"box": {"type": "sphere", "radius": "2"}}, ["dict['box']['radius']", "expected float", "got string"]),
    ({"box": {"type": "sphere", "center": [1, 2]}}, ["dict['box']['center']", "shape (2,)", "[1, 2]"]),
    ({"box": {"type": "sphere", "center": object()}}, ["dict['box']['center']", "cannot use a object"]),
    ({"box": {"type": "sphere", "bsdf": {"type": "ref", "id": "nope"}}}, ["dict['box']['bsdf']", "unknown id 'nope'"]),
    ({"box": {"type": "sphere", "bsdf": {"reflectance": 0.5}}}, ["dict['box']['bsdf']", "'type'", "None"]),
    ({"box": {"type": "sphere", "to_world": np.full((4, 4), np.nan)}}, ["dict['box']['to_world']", "not finite"]),
    ({"m.x": {"type": "diffuse"}}, ["dict['m.x']", "'.'"]),
    ({"a": {"type": "diffuse", "id": "z"}, "b": {"type": "diffuse", "id": "z"}},
     ["dict['b']", "duplicate id 'z'", "dict['a']"]),
    ({"m": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.1, 0.2]}}},
     ["dict['m']['reflectance']", "1 or 3", "[0.1, 0.2]"]),
    ({"m": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [1.5, 0.2, 0.2]}}},
     ["dict['m']['reflectance']", "diffuse", "[0, 1]", "1.5"]),
    ({"m": {"type": "diffuse", "reflectance": {"type": "spectrum", "value": [(500, 0.1), (400, 0.2)]}}},
     ["dict['m']['reflectance']", "increasing", "500"]),
    ({"m": {"type": "diffuse", "reflectance": {"type": "spectrum", "filename": "none.spd"}}},
     ["dict['m']['reflectance']", "none.spd", "not found"]),
    ({"t": {"type": "bitmap", "filename": "missing.png"}}, ["dict['t']['filename']", "missing.png", "not found"]),
    ({"m": {"type": "diffuse", "x": {"type": "resources", "path": "."}}}, ["dict['m']['x']", "top of the scene"]),
    ({"m": {"type": "diffuse", "nested": {"type": "diffuse"}}}, ["dict['m'] (bsdf 'diffuse')", "unknown parameter 'nested'",
                                                                 "dict['m']['nested']"]),
]


@pytest.mark.parametrize("d, fragments", BAD, ids=[f"bad{i}" for i in range(len(BAD))])
def test_bad_dict_messages(dummy_plugins, d, fragments):
    with pytest.raises(SceneError) as info:
        load_dict({"type": "scene", **d})
    msg = str(info.value)
    for fragment in fragments:
        assert fragment in msg, f"{fragment!r} not in {msg!r}"
