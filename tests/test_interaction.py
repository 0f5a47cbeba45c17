"""Surface interactions against Mitsuba's for the same shapes and rays: position, normals, uv,
the uv parameterisation (∂p/∂u, ∂p/∂v, which anisotropic BSDFs and bumpmap read) and the
shading frame.

Each shape is loaded by both renderers from the same dict; rays from a sphere of radius 6 aim
at points inside the shape's bounds. Lanes where both hit, at the same distance, are compared;
on spheres, lanes within 1e-3 of the uv seam or a pole are left out (there u or ∂p/∂v jumps).
"""
import mitsuba as mi
import numpy as np
import pytest

import pbr
from mitsuba_compare import (assert_interactions_match, common_hits, for_mitsuba, intersect_both, np3,
                             off_sphere_seams, sphere_rays)
from pbr.io import generate, write_obj, write_ply
from pbr.core.transform import Transform

mi.set_variant("llvm_ad_rgb")

N_RAYS = 4000
AXIS = np.array([1.0, 2.0, 0.5]) / np.linalg.norm([1.0, 2.0, 0.5])
TILTED = Transform.translate([0.3, -0.2, 0.1]) @ Transform.rotate(AXIS, 40) @ Transform.scale([1.3, 0.8, 1.1])
SIMILAR = Transform.translate([0.3, -0.2, 0.1]) @ Transform.rotate(AXIS, 40) @ Transform.scale(1.1)   # spheres


def mesh_files(tmp_path):
    sphere = generate.uv_sphere(12, 16, radius=1.0)            # normals and uvs
    write_obj(tmp_path / "uv_sphere.obj", sphere)
    ico = generate.icosphere(1, radius=1.0)
    ico.normals = None
    ico.uvs = None                                               # barycentric parameterisation
    write_ply(tmp_path / "ico.ply", ico)
    return tmp_path / "uv_sphere.obj", tmp_path / "ico.ply"


def cases(tmp_path):
    obj, ply = mesh_files(tmp_path)
    return {
        "sphere": {"type": "sphere", "center": [0.2, 0.1, -0.3], "radius": 1.2},
        "sphere_to_world": {"type": "sphere", "to_world": SIMILAR},
        "disk": {"type": "disk", "to_world": TILTED},
        "rectangle": {"type": "rectangle", "to_world": TILTED},
        "cube": {"type": "cube", "to_world": TILTED},
        "obj_uv_normals": {"type": "obj", "filename": str(obj), "to_world": TILTED},
        "ply_barycentric": {"type": "ply", "filename": str(ply), "to_world": TILTED, "face_normals": True},
        "cylinder": {"type": "cylinder", "p0": [0.1, -0.8, 0.2], "p1": [-0.3, 0.9, -0.1], "radius": 0.7},
        "cylinder_to_world": {"type": "cylinder", "radius": 0.6, "to_world": SIMILAR, "flip_normals": True},
    }


@pytest.mark.slow
@pytest.mark.parametrize("name", ["sphere", "sphere_to_world", "disk", "rectangle", "cube",
                                  "obj_uv_normals", "ply_barycentric", "cylinder", "cylinder_to_world"])
def test_interaction_matches_mitsuba(tmp_path, name):
    shape = cases(tmp_path)[name]
    ours = pbr.load_dict({"type": "scene", "s": shape})
    theirs = mi.load_dict({"type": "scene", "s": for_mitsuba(shape)})
    si, msi = intersect_both(ours, theirs, *sphere_rays(N_RAYS))
    both = common_hits(si, msi, agree=0.999, least=N_RAYS // 10, what=name)
    if name.startswith("sphere"):
        both = off_sphere_seams(both, np3(msi.uv))
    assert_interactions_match(si, msi, both, tol=2e-4, max_bad=1e-3, what=name)


def test_mixed_groups_match_mitsuba():
    """A rectangle, two small spheres and a disk in one scene: each group's interaction is a
    branch that packets without a lane on the group skip (Scene._surface_interaction); every
    lane still gets its own group's surface data, and misses none."""
    shapes = {"rect": {"type": "rectangle", "to_world": TILTED},
              "s1": {"type": "sphere", "center": [0.6, 0.5, 0.4], "radius": 0.15},
              "s2": {"type": "sphere", "center": [-0.7, -0.4, 0.6], "radius": 0.3},
              "disk": {"type": "disk", "to_world": Transform.translate([0.2, 0.8, -0.5]) @ Transform.scale(0.4)}}
    ours = pbr.load_dict({"type": "scene", **shapes})
    theirs = mi.load_dict({"type": "scene", **{k: for_mitsuba(v) for k, v in shapes.items()}})
    si, msi = intersect_both(ours, theirs, *sphere_rays(N_RAYS))
    both = common_hits(si, msi, agree=0.999, least=N_RAYS // 10, what="mixed")
    shape = np.array(si.shape)
    for k in range(4):          # every group hit by some lanes, most packets of 16 without spheres
        assert (both & (shape == k)).sum() > 20
    packets = (np.isin(shape, [1, 2]) & both)[: N_RAYS // 16 * 16].reshape(-1, 16).any(axis=1)
    assert 0.1 < packets.mean() < 0.9
    assert np.all(shape[~np.isfinite(np.array(si.t))] == 0xFFFFFFFF)
    both = off_sphere_seams(both, np3(msi.uv))
    assert_interactions_match(si, msi, both, tol=2e-4, max_bad=1e-3, what="mixed")
