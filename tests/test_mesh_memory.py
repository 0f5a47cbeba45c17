"""One copy of a mesh: the vertices and faces that Embree reads are the memory that the mesh
group's kernels map and that the meshes' own arrays view (pbr.shapes.mesh.MeshGroup), and
building the group leaves no further copy resident."""
import ctypes
import os
import subprocess
import sys

import numpy as np
import pytest

import pbr
from pbr.shapes import mesh as mesh_module
from pbr.shapes.base import native_array, readable_in_place
from pbr.accel import embree_abi as abi

from small_scene import ROOT, pbr_env, write_cbox


def _data_pointer(array) -> int:
    """Address of a Dr.Jit array's memory."""
    from pbr.accel import embree
    jit = embree._libs.jit
    ptr = ctypes.c_void_p()
    jit.dec_ref(jit.var_data(array.index, ctypes.byref(ptr)))
    return ptr.value


def _embree_buffer(scene, geometry: int, buffer: int) -> int:
    """Address of the buffer Embree reads for one geometry of an EmbreeScene."""
    from pbr.accel import embree
    lib = embree._libs.embree.lib
    lib.rtcGetGeometry.restype, lib.rtcGetGeometry.argtypes = ctypes.c_void_p, [ctypes.c_void_p, ctypes.c_uint]
    lib.rtcGetGeometryBufferData.restype = ctypes.c_void_p
    lib.rtcGetGeometryBufferData.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_uint]
    geom = lib.rtcGetGeometry(scene._scene, geometry)
    return lib.rtcGetGeometryBufferData(geom, buffer, 0)


def test_embree_reads_the_groups_vertices_and_faces_in_place():
    from pbr.accel import embree
    ok, why = embree.available()
    if not ok:
        pytest.skip(why)
    scene = pbr.load_dict({"type": "scene", "a": {"type": "cube"}, "b": {"type": "rectangle"}},
                          accel="embree")
    group = scene.groups[0]
    assert isinstance(group, mesh_module.MeshGroup) and group.size == 12 + 2
    vertices, faces = group.positions.ctypes.data, group.faces.ctypes.data
    assert _data_pointer(group._vtx_p) == vertices
    assert _data_pointer(group._tri_v) == faces
    assert _embree_buffer(scene.accel._embree, 0, abi.BUFFER_TYPE_VERTEX) == vertices
    assert _embree_buffer(scene.accel._embree, 0, abi.BUFFER_TYPE_INDEX) == faces
    # each mesh's arrays view the group's (the first mesh's faces too: its indices are not offset)
    cube, rect = scene.shapes
    assert cube.positions.ctypes.data == vertices and np.shares_memory(rect.positions, group.positions)
    assert cube.faces.ctypes.data == faces and not np.shares_memory(rect.faces, group.faces)


def test_buffers_read_in_place_outlive_their_owners():
    """A query traced before the scene and the arrays it reads in place are dropped runs
    against them when evaluated after (the Embree scene's holder keeps them)."""
    import gc
    import weakref
    from pbr.accel import embree
    ok, why = embree.available()
    if not ok:
        pytest.skip(why)
    import drjit as dr
    from pbr import jit as jt
    rng = np.random.default_rng(5)
    pos = native_array((30_000, 3), np.float32)
    pos[...] = rng.uniform(-1, 1, pos.shape)
    faces = native_array((10_000, 3), np.uint32)
    faces[...] = np.arange(30_000).reshape(-1, 3)
    tri = embree.EmbreeTriangles(pos, faces)
    assert _embree_buffer(tri, 0, abi.BUFFER_TYPE_VERTEX) == pos.ctypes.data
    assert _embree_buffer(tri, 0, abi.BUFFER_TYPE_INDEX) == faces.ctypes.data
    o = jt.Array3f(*rng.uniform(-2, 2, (3, 20_000)).astype(np.float32))
    d = jt.Array3f(*rng.normal(size=(3, 20_000)).astype(np.float32))
    dr.eval(o, d)
    expected = tri.intersect(o, d, np.inf).t.numpy()
    pending = tri.intersect(o, d, np.inf).t                 # traced, not evaluated
    buffers = [weakref.ref(pos.base), weakref.ref(faces.base)]
    del tri, pos, faces
    gc.collect()
    dr.sync_thread()
    assert all(b() is not None for b in buffers)            # a query may still read them
    assert np.array_equal(pending.numpy(), expected) and np.isfinite(expected).any()
    del pending
    gc.collect()
    dr.sync_thread()
    assert all(b() is None for b in buffers)                # freed with the Embree scene


def test_native_array_is_readable_in_place_and_others_are_not():
    a = native_array((5, 3), np.float32)
    assert readable_in_place(a) and a.ctypes.data % 16 == 0
    assert not readable_in_place(np.zeros(12, np.float32)[1:])         # unaligned
    assert not readable_in_place(np.zeros((4, 3), np.float32).T)       # not contiguous
    whole = np.zeros(64, np.uint32)
    assert not readable_in_place(whole[-4:])                            # nothing after it
    assert readable_in_place(whole[:8]) == (whole.ctypes.data % 16 == 0)


def test_large_group_computes_face_normals_as_the_table_holds_them(monkeypatch, tmp_path):
    """Hits of a group above FACE_NORMAL_TABLE_MAX compute the face normal: the same image."""
    path = write_cbox(tmp_path)
    table = pbr.render(pbr.load_file(path), spp=4, seed=1, progress=False).array
    monkeypatch.setattr(mesh_module, "FACE_NORMAL_TABLE_MAX", 0)
    scene = pbr.load_file(path)
    assert scene.groups[0]._tri_n is None
    computed = pbr.render(scene, spp=4, seed=1, progress=False).array
    assert np.array_equal(table, computed) and table.max() > 0


GROUP_GROWTH = """
import sys
import pbr
import drjit as dr
from peak_memory import peak_rss, reset_peak_rss
from pbr.io import generate, write_ply
from pbr.shapes.mesh import MeshGroup
write_ply(sys.argv[1], generate.displaced_grid(int(sys.argv[2]), amplitude=0.01, seed=2))
mesh = pbr.load_dict({"type": "ply", "filename": sys.argv[1]})
mesh.index = 0
data = sum(a.nbytes for a in (mesh.positions, mesh.faces, mesh.normals, mesh.uvs))
dr.sync_thread()
rss = lambda: int(open("/proc/self/statm").read().split()[1]) * 4096
from pbr.heap import release_free_memory as trim
trim()                  # pages freed so far (the file's bytes) would take the copies unseen
reset_peak_rss()
before = rss()
group = MeshGroup.of([mesh])
dr.sync_thread()
peak = peak_rss() - before
trim()
print(data, peak, rss() - before)
"""


def test_building_a_mesh_group_keeps_one_copy(tmp_path):
    """Building the group of a 500 000-triangle mesh (14 MB of positions, faces, normals and
    uvs) in a fresh process peaks at about one copy more (the group's buffers, filled while the
    mesh's arrays still exist; 1.3x measured) and leaves the per-triangle shape table (0.17x).
    Before, it peaked at 4.0x and left 2.8x: concatenated copies, int64 faces and the
    kernels' column arrays."""
    r = subprocess.run([sys.executable, "-c", GROUP_GROWTH, str(tmp_path / "grid.ply"), "500"],
                       capture_output=True, text=True, cwd=ROOT, timeout=300,
                       env=pbr_env(PYTHONPATH=os.pathsep.join([str(ROOT), str(ROOT / "tests")])))
    assert r.returncode == 0, r.stderr
    data, peak, kept = (int(v) for v in r.stdout.split()[-3:])
    assert data > 12 << 20
    assert peak < 1.6 * data, (data, peak)
    assert kept < 0.5 * data, (data, kept)
