"""pbr.traverse for the plugins of pbr.plugin_parameters: per plugin, Mitsuba's keys, types
and flags (mi.traverse of the same scene dict), and for each key kind an edit that renders
as the edited scene loaded from scratch, bit for bit, without compiling a kernel.

Each case is one small scene (a sphere in the plugin, or the plugin on a sphere, under a
constant sky and a point light), rendered at 12 × 12 pixels, 4 spp.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import drjit as dr
import numpy as np
import pytest

import pbr
from pbr.core.transform import Transform
from pbr.errors import ParameterError
from pbr.image import write_exr
from pbr.parameters import ParamFlags

TEXELS = np.random.default_rng(7).uniform(0.2, 0.8, (4, 8, 3)).astype(np.float32)
NORMALS = np.clip(np.float32([0.5, 0.5, 1.0]) + np.random.default_rng(8).uniform(-0.3, 0.3, (4, 8, 3)),
                  0, 1).astype(np.float32)
UV_SCALED = Transform.translate([0.25, 0.5, 0]) @ Transform.scale([2, 3, 1])


def _f32(t: Transform) -> Transform:
    """t rounded to float32, as a to_world parameter holds it."""
    return Transform.from_matrix(np.float32(t.matrix))


def _uv3(t: Transform) -> np.ndarray:
    return t.matrix[np.ix_([0, 1, 3], [0, 1, 3])]


@dataclass
class Case:
    """A plugin made by ``make(file writer, **values)`` and, for each key below ``prefix``,
    (value written, values loaded). ``make`` gives the sphere's BSDF, or (``prefix`` not
    "s.bsdf") the scene's entries that it adds or replaces."""
    name: str
    make: Callable
    edits: list = field(default_factory=list)
    prefix: str = "s.bsdf"
    integrator: str = "path"


def _rgb(v):
    return {"type": "rgb", "value": list(v)}


def _bitmap(path, **kw):
    return {"type": "bitmap", "filename": str(path), **kw}


CASES = [
    Case("blendbsdf", lambda f, weight=0.25, red=(0.75, 0.25, 0.125): {
        "type": "blendbsdf", "weight": weight, "a": {"type": "diffuse", "reflectance": _rgb(red)},
        "b": {"type": "roughconductor", "alpha": 0.25}},
        [("weight.value", 0.625, dict(weight=0.625)),
         ("bsdf_0.reflectance.value", [0.25, 0.5, 0.75], dict(red=(0.25, 0.5, 0.75)))]),
    Case("mask", lambda f, opacity=0.25: {"type": "mask", "opacity": opacity, "b": {"type": "diffuse"}},
         [("opacity.value", 0.75, dict(opacity=0.75))]),
    Case("bumpmap", lambda f, scale=0.5, height=TEXELS, uv=None: {
        "type": "bumpmap", "scale": scale, "b": {"type": "diffuse"},
        "t": _bitmap(f("height", height), raw=True, **({"to_uv": uv} if uv else {}))},
        [("scale", 2.0, dict(scale=2.0)),
         ("nested_texture.data", TEXELS[::-1].copy(), dict(height=TEXELS[::-1].copy())),
         ("nested_texture.to_uv", _uv3(UV_SCALED), dict(uv=UV_SCALED))]),
    Case("normalmap", lambda f, normals=NORMALS: {
        "type": "normalmap", "normalmap": _bitmap(f("normals", normals), raw=True),
        "b": {"type": "roughconductor", "alpha": 0.25}},
        [("normalmap.data", NORMALS[:, ::-1].copy(), dict(normals=NORMALS[:, ::-1].copy()))]),
    Case("thindielectric", lambda f, eta=1.5: {"type": "thindielectric", "int_ior": eta, "ext_ior": 1.0},
         [("eta", 1.25, dict(eta=1.25))]),
    Case("pplastic", lambda f, red=(0.75, 0.25, 0.125), eta=1.5, alpha=0.125: {
        "type": "pplastic", "diffuse_reflectance": _rgb(red), "int_ior": eta, "ext_ior": 1.0, "alpha": alpha},
        [("diffuse_reflectance.value", [0.125, 0.25, 0.875], dict(red=(0.125, 0.25, 0.875))),
         ("eta.value", 1.75, dict(eta=1.75)), ("alpha.value", 0.375, dict(alpha=0.375))]),
    Case("circular", lambda f, t=0.5: {"type": "circular", "transmittance": t},
         [("transmittance.value", 0.875, dict(t=0.875))]),
    Case("retarder", lambda f, t=0.5: {"type": "retarder", "transmittance": t}, []),
    Case("polarizer", lambda f, t=0.5: {"type": "polarizer", "transmittance": t}, []),
    Case("principled", lambda f, color=(0.75, 0.25, 0.125), roughness=0.25, specular=0.5, metallic=0.25,
         clearcoat=0.5, rate=1.0: {
             "type": "principled", "base_color": _rgb(color), "roughness": roughness, "specular": specular,
             "metallic": metallic, "clearcoat": clearcoat, "main_specular_sampling_rate": rate},
         [("base_color.value", [0.25, 0.5, 0.75], dict(color=(0.25, 0.5, 0.75))),
          ("roughness.value", 0.5, dict(roughness=0.5)), ("specular", 0.875, dict(specular=0.875)),
          ("metallic.value", 0.75, dict(metallic=0.75)), ("clearcoat.value", 0.25, dict(clearcoat=0.25)),
          ("main_specular_sampling_rate", 0.5, dict(rate=0.5))]),
    Case("principled_eta", lambda f, eta=1.5: {"type": "principled", "eta": eta, "spec_trans": 0.5},
         [("eta", 1.25, dict(eta=1.25))]),
    Case("principledthin", lambda f, eta=1.5, diff_trans=0.5, roughness=0.25: {
        "type": "principledthin", "eta": eta, "diff_trans": diff_trans, "roughness": roughness, "spec_trans": 0.5},
        [("eta.value", 1.25, dict(eta=1.25)), ("diff_trans.value", 1.5, dict(diff_trans=1.5)),
         ("roughness.value", 0.625, dict(roughness=0.625))]),
    Case("checkerboard", lambda f, c0=(0.75, 0.25, 0.125), c1=0.25, uv=None: {
        "type": "diffuse", "reflectance": {"type": "checkerboard", "color0": _rgb(c0), "color1": c1,
                                           **({"to_uv": uv} if uv else {})}},
        [("reflectance.color0.value", [0.125, 0.5, 0.875], dict(c0=(0.125, 0.5, 0.875))),
         ("reflectance.color1.value", 0.625, dict(c1=0.625)),
         ("reflectance.to_uv", _uv3(UV_SCALED), dict(uv=UV_SCALED))]),
    Case("bitmap", lambda f, uv=None: {
        "type": "diffuse", "reflectance": _bitmap(f("albedo", TEXELS), **({"to_uv": uv} if uv else {}))},
        [("reflectance.to_uv", _uv3(UV_SCALED), dict(uv=UV_SCALED))]),
]
SUN = Transform.lookat([0, 0, 0], [0.25, -1, -0.5], [0, 0, 1])
SUN_MOVED = Transform.lookat([0, 0, 0], [-0.5, -1, -0.25], [0, 0, 1])
SPOT = Transform.lookat([0.5, 1.5, 2.5], [0, 0, 0], [0, 1, 0])
SPOT_MOVED = Transform.lookat([-0.75, 1.0, 2.5], [0, 0.25, 0], [0, 1, 0])
PANEL = {"type": "rectangle", "to_world": Transform.translate([0, 1.5, 0]) @ Transform.rotate([1, 0, 0], 90),
         "bsdf": {"type": "diffuse", "reflectance": 0.0}}
EMITTERS = [
    Case("directional", lambda f, e=(2.0, 1.5, 1.0), to_world=SUN: {
        "l": {"type": "directional", "irradiance": _rgb(e), "to_world": to_world}},
        [("irradiance.value", [1.0, 3.0, 0.5], dict(e=(1.0, 3.0, 0.5))),
         ("to_world", _f32(SUN_MOVED).matrix, dict(to_world=_f32(SUN_MOVED)))], prefix="l"),
    Case("projector", lambda f, scale=2.0, texels=TEXELS, to_world=SPOT: {
        "l": {"type": "projector", "scale": scale, "fov": 40.0, "to_world": to_world,
              "irradiance": _bitmap(f("slide", texels))}},
        [("scale", 3.0, dict(scale=3.0)), ("irradiance.data", TEXELS[::-1].copy(), dict(texels=TEXELS[::-1].copy())),
         ("to_world", _f32(SPOT_MOVED).matrix, dict(to_world=_f32(SPOT_MOVED)))], prefix="l"),
    Case("directionalarea", lambda f, e=(2.0, 1.5, 1.0): {
        "panel": PANEL | {"emitter": {"type": "directionalarea", "radiance": _rgb(e)}}},
        [("radiance.value", [1.0, 3.0, 0.5], dict(e=(1.0, 3.0, 0.5)))], prefix="panel.emitter",
        integrator="ptracer"),        # (a delta direction: only light tracing reaches it)
    Case("area_bitmap", lambda f, texels=TEXELS, uv=None: {
        "panel": PANEL | {"emitter": {"type": "area", "radiance": _bitmap(f("radiance", texels),
                                                                          **({"to_uv": uv} if uv else {}))}}},
        [("radiance.data", 1.25 * TEXELS, dict(texels=1.25 * TEXELS)),
         ("radiance.to_uv", _uv3(UV_SCALED), dict(uv=UV_SCALED))], prefix="panel.emitter"),
]
EYE = Transform.lookat([0, 0.5, 3.5], [0, 0, 0], [0, 1, 0])
EYE_MOVED = _f32(Transform.lookat([0.5, 0.25, 3.0], [0, 0, 0], [0, 1, 0]) @ Transform.scale([1.5, 1.5, 1.0]))
FILM = {"type": "hdrfilm", "width": 12, "height": 12}
SENSORS = [
    Case("orthographic", lambda f, near=0.01, far=1e4, to_world=EYE @ Transform.scale([1.25, 1.25, 1.0]): {
        "sensor": {"type": "orthographic", "near_clip": near, "far_clip": far, "to_world": to_world, "film": FILM}},
        [("near_clip", 3.0, dict(near=3.0)), ("far_clip", 3.25, dict(far=3.25)),
         ("to_world", EYE_MOVED.matrix, dict(to_world=EYE_MOVED))], prefix="sensor"),
    Case("perspective", lambda f, near=0.01, far=1e4, px=0.0, py=0.0: {
        "sensor": {"type": "perspective", "fov": 40.0, "near_clip": near, "far_clip": far, "to_world": EYE,
                   "principal_point_offset_x": px, "principal_point_offset_y": py, "film": FILM}},
        [("near_clip", 3.0, dict(near=3.0)), ("far_clip", 2.75, dict(far=2.75)),
         ("principal_point_offset_x", 0.125, dict(px=0.125)), ("principal_point_offset_y", -0.25, dict(py=-0.25))],
        prefix="sensor"),
    Case("thinlens", lambda f, near=0.01, far=1e4: {
        "sensor": {"type": "thinlens", "fov": 40.0, "near_clip": near, "far_clip": far, "to_world": EYE,
                   "aperture_radius": 0.05, "focus_distance": 3.5, "film": FILM}},
        [("near_clip", 3.0, dict(near=3.0)), ("far_clip", 2.75, dict(far=2.75))], prefix="sensor"),
    Case("batch", lambda f, fov=40.0: {
        "sensor": {"type": "batch", "a": {"type": "perspective", "fov": fov, "to_world": EYE},
                   "b": {"type": "orthographic", "to_world": EYE}, "film": FILM | {"width": 24}}},
        [("a.x_fov", 30.0, dict(fov=30.0))], prefix="sensor"),
]
DISK = Transform.rotate([1, 0, 0], -30) @ Transform.scale([1.0, 0.75, 1.0])
DISK_MOVED = _f32(Transform.translate([0.25, 0.125, 0]) @ Transform.rotate([0, 1, 0], 30) @ Transform.scale([0.75, 1.0, 1.0]))
TUBE = Transform.rotate([1, 0, 0], 60) @ Transform.translate([0, 0, -0.5]) @ Transform.scale([0.5, 0.5, 1.0])
TUBE_MOVED = _f32(Transform.rotate([0, 1, 0], 45) @ Transform.translate([0, 0.25, -0.75]) @ Transform.scale([0.25, 0.25, 1.5]))
def _ply_writer(f):
    def write(name, colours):
        from pbr.io import MeshData
        from pbr.io.generate import icosphere
        from pbr.io.ply import write_ply
        ball = icosphere(1, radius=1.0)
        path = f(name, np.zeros((1, 1, 3), np.float32)).with_suffix(".ply")
        write_ply(path, MeshData(ball.positions, ball.faces, None, None, "ball",
                                 attributes={"vertex_color": colours.reshape(-1, 3)}))
        return str(path)
    return write


BALL_COLOURS = np.random.default_rng(11).uniform(0.1, 0.9, (42, 3)).astype(np.float32)
WALL = {"type": "rectangle", "to_world": Transform.translate([0, 0, -1.5]) @ Transform.scale([3, 3, 3]),
        "bsdf": {"type": "diffuse", "reflectance": 0.25}}    # (not Mitsuba's default: its parser merges equal BSDFs)
INST = Transform.translate([0.25, 0, 0]) @ Transform.scale([0.75, 0.75, 0.75])
INST_MOVED = _f32(Transform.translate([-0.25, 0.125, 0.25]) @ Transform.rotate([0, 0, 1], 30)
                  @ Transform.scale([0.5, 1.0, 0.75]))
BALL_MOVED = _f32(Transform.translate([0.5, 0.25, 0]) @ Transform.scale([0.625, 0.625, 0.625]))
_AXIS = np.linspace(-1, 1, 6)
_Z, _Y, _X = np.meshgrid(_AXIS, _AXIS, _AXIS, indexing="ij")
SDF = (np.sqrt(_X ** 2 + _Y ** 2 + _Z ** 2) - 0.7).astype(np.float32)[..., None]
# (the same occupied voxels: pbr's BVH over them keeps its depth, so the kernel its stack size)
SDF_MOVED = (np.sqrt(_X ** 2 + _Y ** 2 + _Z ** 2) - 0.75).astype(np.float32)[..., None]
CURVES = np.float32([[0, 0, 0, 0.1], [0.5, 0.5, 0, 0.1], [1, 0, 0, 0.1], [1.5, 0.5, 0, 0.1], [2, 0, 0, 0.1],
                     [0, 1, 0, 0.05], [0.5, 1.5, 0, 0.05], [1, 1, 0, 0.05], [1.5, 1.2, 0, 0.05]]) - [1, 0.5, 0, 0]


def _curve_writer(f):
    def write(name, points):
        path = f(name, np.zeros((1, 1, 3), np.float32)).with_suffix(".txt")
        rows = [" ".join(map(str, p)) for p in points[:5]] + [""] + [" ".join(map(str, p)) for p in points[5:]]
        path.write_text("\n".join(rows) + "\n")
        return str(path)
    return write


def _thicker(points):
    out = points.copy()
    out[:, 3] *= 1.5
    out[:, 1] += 0.125
    return out


SHAPES = [
    *[Case(kind, lambda f, points=CURVES, kind=kind: {
        "s": {"type": kind, "filename": _curve_writer(f)("curves", points), "bsdf": {"type": "diffuse", "reflectance": 0.25}}},
        [("control_points", _thicker(CURVES).reshape(-1), dict(points=_thicker(CURVES)))], prefix="s")
      for kind in ("bsplinecurve", "linearcurve")],
    Case("sdfgrid", lambda f, grid=SDF, to_world=Transform.translate([-0.5, -0.5, -0.5]): {
        "s": {"type": "sdfgrid", "filename": _vol_writer(f)("sdf", grid), "to_world": to_world,
              "bsdf": {"type": "diffuse", "reflectance": 0.25}}},
        [("grid", SDF_MOVED, dict(grid=SDF_MOVED)),
         ("to_world", INST_MOVED.matrix, dict(to_world=INST_MOVED))], prefix="s"),
    Case("instance", lambda f, to_world=INST: {
        "s": WALL,
        "group": {"type": "shapegroup", "ball": {"type": "sphere", "bsdf": {"type": "diffuse"}}},
        "inst": {"type": "instance", "to_world": to_world, "group": {"type": "ref", "id": "group"}}},
        [("to_world", INST_MOVED.matrix, dict(to_world=INST_MOVED))], prefix="inst"),
    Case("shapegroup", lambda f, to_world=None, red=(0.75, 0.25, 0.125): {
        "s": WALL,
        "group": {"type": "shapegroup", "ball": {"type": "sphere", "bsdf": {"type": "diffuse", "reflectance": _rgb(red)},
                                                 **({"to_world": to_world} if to_world else {})}},
        "inst": {"type": "instance", "to_world": INST, "group": {"type": "ref", "id": "group"}}},
        [("ball.to_world", BALL_MOVED.matrix, dict(to_world=BALL_MOVED)),
         ("ball.bsdf.reflectance.value", [0.25, 0.5, 0.75], dict(red=(0.25, 0.5, 0.75)))], prefix="group"),
    Case("mesh_attribute", lambda f, colours=BALL_COLOURS, scale=1.0: {
        "s": {"type": "ply", "filename": _ply_writer(f)("ball", colours),
              "bsdf": {"type": "diffuse", "reflectance": {"type": "mesh_attribute", "name": "vertex_color",
                                                          "scale": scale}}}},
        [("vertex_color", BALL_COLOURS[::-1].reshape(-1).copy(), dict(colours=BALL_COLOURS[::-1].copy())),
         ("bsdf.reflectance.scale", 0.5, dict(scale=0.5))], prefix="s"),
    Case("disk", lambda f, to_world=DISK: {"s": {"type": "disk", "to_world": to_world, "bsdf": {"type": "diffuse"}}},
         [("to_world", DISK_MOVED.matrix, dict(to_world=DISK_MOVED))], prefix="s"),
    Case("cylinder", lambda f, to_world=TUBE: {"s": {"type": "cylinder", "to_world": to_world,
                                                     "bsdf": {"type": "diffuse"}}},
         [("to_world", TUBE_MOVED.matrix, dict(to_world=TUBE_MOVED))], prefix="s"),
]
MEDIA = [
    Case("homogeneous", lambda f, albedo=0.75, sigma_t=(0.5, 0.75, 1.0), scale=1.0, g=0.25: {
        "s": {"type": "sphere", "bsdf": {"type": "null"},
              "interior": {"type": "homogeneous", "albedo": albedo, "sigma_t": _rgb(sigma_t), "scale": scale,
                           "phase": {"type": "hg", "g": g}}}},
        [("albedo.value.value", 0.5, dict(albedo=0.5)),
         ("sigma_t.value.value", [1.0, 0.5, 0.25], dict(sigma_t=(1.0, 0.5, 0.25))),
         ("scale", 2.0, dict(scale=2.0)), ("phase_function.g", -0.5, dict(g=-0.5))],
        prefix="s.interior_medium", integrator="volpath"),
]
DENSITY = np.random.default_rng(9).uniform(0.25, 2.0, (4, 4, 4, 1)).astype(np.float32)


def _vol_writer(f):
    def write(name, data):
        from pbr.io.vol import write_vol
        path = f(name, np.zeros((1, 1, 3), np.float32)).with_suffix(".vol")
        write_vol(path, data, (-1, -1, -1), (1, 1, 1))
        return str(path)
    return write


MEDIA += [
    Case("heterogeneous", lambda f, density=DENSITY, scale=1.0, albedo=0.75, weight=0.5: {
        "s": {"type": "cube", "bsdf": {"type": "null"},
              "interior": {"type": "heterogeneous", "scale": scale, "albedo": albedo,
                           "sigma_t": {"type": "gridvolume", "filename": _vol_writer(f)("density", density),
                                       "use_grid_bbox": True},
                           "phase": {"type": "blendphase", "weight": weight, "a": {"type": "isotropic"},
                                     "b": {"type": "hg", "g": 0.5}}}}},
        [("sigma_t.data", DENSITY[::-1].copy(), dict(density=DENSITY[::-1].copy())),
         ("scale", 2.0, dict(scale=2.0)), ("albedo.value.value", 0.5, dict(albedo=0.5)),
         ("phase_function.weight.value.value", 0.25, dict(weight=0.25))],
        prefix="s.interior_medium", integrator="volpath"),
]
HAIR_KEYS = ("longitudinal_roughness", "azimuthal_roughness", "scale_tilt", "eumelanin", "pheomelanin")
CASES += [
    Case("hair", lambda f, eta=1.55, **v: {"type": "hair", "int_ior": eta, "ext_ior": 1.0, **v},
         [("longitudinal_roughness", 0.5, dict(longitudinal_roughness=0.5)),
          ("azimuthal_roughness", 0.125, dict(azimuthal_roughness=0.125)),
          ("scale_tilt", 5.0, dict(scale_tilt=5.0)), ("eta", 1.25, dict(eta=1.25)),
          ("eumelanin", 0.25, dict(eumelanin=0.25)), ("pheomelanin", 0.75, dict(pheomelanin=0.75))]),
    Case("hair_sigma_a", lambda f, sigma_a=(0.5, 0.25, 0.125), scale=1.0: {
        "type": "hair", "sigma_a": _rgb(sigma_a), "scale": scale},
        [("sigma_a.value", [0.125, 0.5, 0.25], dict(sigma_a=(0.125, 0.5, 0.25))), ("scale", 2.0, dict(scale=2.0))]),
]
COLOURS = np.random.default_rng(10).uniform(0.1, 0.9, (4, 4, 4, 3)).astype(np.float32)
CASES += [
    Case("volume_texture", lambda f, colours=COLOURS: {
        "type": "diffuse", "reflectance": {"type": "volume", "volume": {
            "type": "gridvolume", "filename": _vol_writer(f)("colours", colours),
            "to_world": Transform.translate([-1, -1, -1]) @ Transform.scale([2, 2, 2])}}},
        [("reflectance.volume.data", COLOURS[:, ::-1].copy(), dict(colours=COLOURS[:, ::-1].copy()))]),
]
S_GRID = np.concatenate([np.random.default_rng(12).uniform(0.5, 1.0, (4, 4, 4, 3)),
                         np.random.default_rng(13).uniform(-0.2, 0.2, (4, 4, 4, 3))], axis=-1).astype(np.float32)
MEDIA += [
    Case("sggx", lambda f, s_grid=S_GRID: {
        "s": {"type": "cube", "bsdf": {"type": "null"},
              "interior": {"type": "heterogeneous", "albedo": 0.75,
                           "sigma_t": {"type": "gridvolume", "filename": _vol_writer(f)("density", DENSITY),
                                       "use_grid_bbox": True},
                           "phase": {"type": "sggx", "S": {"type": "gridvolume", "use_grid_bbox": True,
                                                           "filename": _vol_writer(f)("S", s_grid)}}}}},
        [("phase_function.S.data", S_GRID[::-1].copy(), dict(s_grid=S_GRID[::-1].copy()))],
        prefix="s.interior_medium", integrator="volpath"),
]
CASES += EMITTERS + SENSORS + SHAPES + MEDIA
BY_NAME = {c.name: c for c in CASES}


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("traverse_plugins")


def _writer(folder, tag):
    def write(name, texels):
        path = folder / f"{name}_{tag}.exr"
        write_exr(path, texels)
        return path
    return write


def scene_dict(folder, case: Case, tag="base", **values):
    plugin = case.make(_writer(folder, tag), **values)
    scene = {
        "type": "scene",
        "integrator": {"type": case.integrator, "max_depth": 4},
        "sensor": {"type": "perspective", "fov": 40.0, "to_world": Transform.lookat([0, 0.5, 3.5], [0, 0, 0], [0, 1, 0]),
                   "film": {"type": "hdrfilm", "width": 12, "height": 12}},
        "s": {"type": "sphere", "bsdf": plugin if case.prefix == "s.bsdf" else {"type": "diffuse"}},
        "sky": {"type": "constant", "radiance": 0.5},
        "pt": {"type": "point", "position": [1.0, 2.0, 2.0], "intensity": 8.0},
    }
    if case.prefix != "s.bsdf":
        scene.update(plugin)
    return scene


def loaded(folder, case, tag="base", **values):
    scene = pbr.load_dict(scene_dict(folder, case, tag, **values))
    return scene, pbr.traverse(scene)


def render(scene):
    return np.asarray(pbr.render(scene, spp=4, seed=5, progress=False))


def render_kernels(scene):
    with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
        dr.kernel_history_clear()
        image = render(scene)
        dr.sync_thread()
        kernels = [k for k in dr.kernel_history() if k["type"] == dr.KernelType.JIT]
    return image, kernels


EDITS = [(c.name, key, value, values) for c in CASES for key, value, values in c.edits]


@pytest.mark.parametrize("name, key, value, values", EDITS, ids=[f"{e[0]}-{e[1]}" for e in EDITS])
def test_edit_renders_as_the_edited_scene_loaded(folder, name, key, value, values):
    case = BY_NAME[name]
    scene, params = loaded(folder, case)
    before, first = render_kernels(scene)
    params[f"{case.prefix}.{key}"] = value
    params.update()
    image, kernels = render_kernels(scene)
    # (by hash: a kernel found in Dr.Jit's disk cache from an earlier run is a cache hit too)
    new = {k["hash"] for k in kernels} - {k["hash"] for k in first}
    assert kernels and not new, (f"{key}: the render after the edit ran {len(new)} new kernel(s)",
                                 [(k["hash"], k["size"], k["input_count"]) for k in first + kernels])
    fresh, _ = loaded(folder, case, tag=f"{name}_{key}".replace(".", "_"), **values)
    expected = render(fresh)
    assert not np.array_equal(expected, before), f"{key}: the edit changes nothing"
    np.testing.assert_array_equal(image, expected, err_msg=key)


# ------------------------------------------------------------------- keys, types, flags
#: Mitsuba's keys that pbr does not list (shapes' silhouette weights, the shutter, the film)
NOT_COVERED = ("silhouette_sampling_weight", "shutter_open", "film.", "allow_thread_reordering")
TYPE_NAMES = {"Array3f": ("Color3f", "Point3f"), "Matrix4f": ("AffineTransform4f",), "UInt32": ("UInt",),
              "Matrix3f": ("ScalarAffineTransform3f",)}


def _mitsuba_view(folder, case):
    import mitsuba as mi
    from mitsuba_compare import for_mitsuba
    mi.set_variant("llvm_ad_rgb")
    params = mi.traverse(mi.load_dict(for_mitsuba(scene_dict(folder, case, "mitsuba"))))

    def value(v):
        if "Transform" in type(v).__name__:   # (a Color3f has a "matrix" too)
            return np.asarray(v.matrix, np.float64)
        return np.asarray(dr.ravel(v) if dr.is_array_v(v) else v, np.float64)
    view = {}
    for k in params.keys():
        try:
            v = params[k]
        except TypeError:     # a null texture (hair's sigma_a without one): Mitsuba cannot read it
            continue
        view[k] = (type(v).__name__, dr.shape(v) if dr.is_array_v(v) else None, int(params.flags(k)), value(v))
    return view


@pytest.mark.parametrize("name", [c.name for c in CASES])
def test_keys_types_flags_and_values_match_mitsuba(folder, name):
    case = BY_NAME[name]
    _, params = loaded(folder, case, "mitsuba")
    theirs = _mitsuba_view(folder, case)
    ours = set(params.keys())
    missing = [k for k in theirs if k not in ours and not any(n in k for n in NOT_COVERED)]
    assert not missing, f"Mitsuba's keys that pbr lacks: {missing}"
    assert ours <= set(theirs), f"keys Mitsuba does not have: {sorted(ours - set(theirs))}"
    assert any(k.startswith(case.prefix + ".") for k in ours)
    for k in ours:
        their_type, shape, flags, their_value = theirs[k]
        value = params[k]
        our_type = type(value).__name__
        assert their_type == our_type or their_type in TYPE_NAMES.get(our_type, ()), (k, our_type, their_type)
        if shape is not None and their_type != "AffineTransform4f":
            assert dr.shape(value) == shape, (k, dr.shape(value), shape)
        assert int(params.flags(k)) == flags, (k, params.flags(k), flags)
        if k.startswith(case.prefix + "."):   # (the plugin's own; the others are pbr.parameters')
            np.testing.assert_allclose(np.asarray(value, np.float64).reshape(-1), their_value.reshape(-1),
                                       rtol=1e-6, atol=1e-6, err_msg=k)


# --------------------------------------------------------------------------- bad input
BAD = [
    ("blendbsdf", "weight.value", 1.5, "weight must lie in"),
    ("mask", "opacity.value", -0.25, "opacity must lie in"),
    ("principled", "roughness.value", 2.0, "roughness must lie in"),
    ("principled", "specular", 13.0, "specular must lie in"),
    ("pplastic", "eta.value", 0.0, "eta must be > 0"),
    ("principledthin", "diff_trans.value", 2.5, "diff_trans must lie in"),
    ("directional", "to_world", np.diag([2.0, 2.0, 2.0, 1.0]), "must not scale"),
    ("directional", "irradiance.value", [1.0, -1.0, 1.0], "irradiance must be >= 0"),
    ("orthographic", "near_clip", 2e4, "must be greater than near_clip"),
    ("perspective", "far_clip", 0.0, "must be > 0"),
    ("disk", "to_world", np.diag([1.0, 0.0, 1.0, 1.0]), "singular"),
    ("cylinder", "to_world", np.diag([1.0, 0.0, 1.0, 1.0]), "collapses the cylinder"),
    ("homogeneous", "albedo.value.value", 1.5, "albedo must be <= 1"),
    ("homogeneous", "phase_function.g", 1.0, r"g must lie in \(-1, 1\)"),
    ("heterogeneous", "sigma_t.data", -DENSITY, r"volume data must be >= 0, got 64 negative of 64 \("),
]


@pytest.mark.parametrize("name, key, value, message", BAD, ids=[f"{b[0]}-{b[1]}" for b in BAD])
def test_refused_value_leaves_the_scene_as_it_was(folder, name, key, value, message):
    scene, params = loaded(folder, BY_NAME[name])
    before = render(scene)
    key = f"{BY_NAME[name].prefix}.{key}"
    params[key] = value
    with pytest.raises(ParameterError, match=message) as info:
        params.update()
    assert info.value.key == key
    np.testing.assert_array_equal(render(scene), before)


def test_to_uv_takes_a_transform_and_refuses_a_wrong_shape(folder):
    _, params = loaded(folder, BY_NAME["bitmap"])
    with pytest.raises(ParameterError, match="shape"):
        params["s.bsdf.reflectance.to_uv"] = np.eye(4)
    assert params.flags("s.bsdf.reflectance.to_uv") == ParamFlags.NonDifferentiable


def test_writing_a_lobe_the_scene_left_out_switches_it_on(folder):
    """As Mitsuba's principled: spec_trans written is on, as if the scene had given it."""
    case = Case("p", lambda f, st=None: {"type": "principled", **({"spec_trans": st} if st else {})})
    scene, params = loaded(folder, case)
    params["s.bsdf.spec_trans.value"] = 0.75
    params.update()
    fresh, _ = loaded(folder, case, "lobe", st=0.75)
    np.testing.assert_array_equal(render(scene), render(fresh))


def test_a_failed_update_restores_what_refreshes_changed(folder):
    """A lobe switched on and a grid rewritten are put back when a later refresh (a spot's
    cone) refuses its value in the same update."""
    case = Case("p", lambda f, st=None: {
        "s": {"type": "sphere", "bsdf": {"type": "principled", **({"spec_trans": st} if st else {})}},
        "l": {"type": "spot", "cutoff_angle": 30.0, "beam_width": 20.0, "intensity": 4.0,
              "to_world": Transform.lookat([0, 2, 2], [0, 0, 0], [0, 1, 0])},
        "box": BY_NAME["heterogeneous"].make(f)["s"]}, prefix="s")
    scene, params = loaded(folder, case)
    before = render(scene)
    bsdf = next(b for b in scene.bsdfs if type(b).__name__ == "Principled")
    grid = scene.media.media[0].sigma_t
    data = grid.grid.data
    params.update({"s.bsdf.spec_trans.value": 0.75, "box.interior_medium.sigma_t.data": DENSITY * 2})
    assert bsdf.has["spec_trans"] and grid.grid.data is not data
    params["s.bsdf.sheen.value"] = 0.5                  # a lobe still off
    params["box.interior_medium.sigma_t.data"] = DENSITY[::-1].copy()
    params["l.beam_width"] = 40.0
    edited = bsdf.has, grid.grid.data
    with pytest.raises(ParameterError, match="exceeds cutoff_angle"):
        params.update()
    assert not bsdf.has["sheen"] and bsdf.has is edited[0] and grid.grid.data is edited[1]
    fresh, _ = loaded(folder, case, "restored", st=0.75)
    fresh_params = pbr.traverse(fresh)
    fresh_params["box.interior_medium.sigma_t.data"] = DENSITY * 2
    fresh_params.update()
    np.testing.assert_array_equal(render(scene), render(fresh))
    assert not np.array_equal(render(scene), before)
