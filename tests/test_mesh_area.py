"""A mesh that no light or sensor samples sums its area at first use, not at load: the same
A and 1/A, and the same kind key, as a mesh that sums them at load."""
import pbr
from pbr import kinds
from pbr.core.transform import Transform
from pbr.shapes.mesh import _triangle_areas


def _cube(x: float, emitter: bool = False) -> dict:
    cube = {"type": "cube", "to_world": Transform.translate([x, 0.0, 0.0]) @ Transform.scale([0.3, 0.5, 0.7])}
    if emitter:
        cube["emitter"] = {"type": "area", "radiance": 1.0}
    return cube


def _scene(*shapes) -> list:
    return pbr.load_dict({"type": "scene", **{f"s{k}": s for k, s in enumerate(shapes)}}).shapes


def _summed(mesh) -> float:
    return float(_triangle_areas(mesh.positions, mesh.faces).sum())


def test_area_at_first_use_is_the_sum_of_the_triangles():
    mesh, = _scene(_cube(0.0))
    assert "area" not in vars(mesh) and "inv_area" not in vars(mesh)
    assert mesh.surface_area() == _summed(mesh)
    assert mesh.inv_area == 1.0 / _summed(mesh)
    assert abs(mesh.surface_area() - 2 * (0.6 * 1.0 + 0.6 * 1.4 + 1.0 * 1.4)) < 1e-6


def test_a_sampled_mesh_sums_its_area_at_load():
    mesh, = _scene(_cube(0.0, emitter=True))
    assert vars(mesh)["area"] == _summed(mesh)
    assert vars(mesh)["inv_area"] == 1.0 / _summed(mesh)


def test_kind_key_does_not_depend_on_when_the_area_was_summed():
    first, second = _scene(_cube(0.0), _cube(2.0))
    first.surface_area()                       # summed before its key, the other one by it
    assert "area" not in vars(second)
    assert kinds.kind_key(first) == kinds.kind_key(second)
    assert sorted(vars(first)) == sorted(vars(second))


def test_moved_vertices_give_the_new_area():
    mesh, = _scene(_cube(0.0))
    before = mesh.surface_area()
    mesh.positions = mesh.positions * 2.0      # exact in float32: the area scales by exactly 4
    mesh._build_sampling()
    assert mesh.surface_area() == 4.0 * before
