"""Zero and non-finite vertex normals in OBJ and PLY files (issue 12, degenerate geometry).

Such normals are common in exported meshes. The readers keep them as (0, 0, 0) in the
MeshData, the shape's cue to use the face normal there, and warn once per file with the
count. (Mitsuba 3.9.1 refuses such OBJ files, "mesh contains invalid vertex normal
data", and keeps NaN normals from PLY files.)
"""
from __future__ import annotations

import struct
import warnings

import numpy as np
import pytest

from pbr.errors import SceneError
from pbr.io import MeshData, read_obj, read_ply, write_obj, write_ply

QUAD = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"


def _load(reader, path):
    """The mesh and the warnings the reader gave."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mesh = reader(path)
    return mesh, [str(w.message) for w in caught]


def test_obj_zero_and_nan_normals_load_as_zero_with_one_warning(tmp_path):
    path = tmp_path / "zero.obj"
    path.write_text(QUAD + "vn 0 0 0\nvn 0 0 2\nvn nan 0 1\nvn inf 0 0\nvn 0 0 0\n"
                    "f 1//1 2//2 3//3\nf 2//2 4//4 3//3\n")          # the last vn is unused
    mesh, messages = _load(read_obj, path)
    assert messages == [f"{path}:5: 3 vertex normals are zero or not finite (the first on this "
                        f"line); the face normal is used there"]
    by_position = {tuple(p): n.tolist() for p, n in zip(mesh.positions.tolist(), mesh.normals)}
    assert by_position[(0.0, 0.0, 0.0)] == [0, 0, 0]
    assert by_position[(1.0, 0.0, 0.0)] == [0, 0, 1]
    assert by_position[(0.0, 1.0, 0.0)] == [0, 0, 0]
    assert by_position[(1.0, 1.0, 0.0)] == [0, 0, 0]
    assert mesh.normals.dtype == np.float32 and np.isfinite(mesh.normals).all()


def test_obj_without_bad_normals_in_use_does_not_warn(tmp_path):
    path = tmp_path / "fine.obj"
    path.write_text(QUAD + "vn 0 0 1\nvn 0 0 0\nf 1//1 2//1 3//1\n")
    mesh, messages = _load(read_obj, path)
    assert messages == [] and (mesh.normals == [0, 0, 1]).all()


def _ply(fmt: str, normals: np.ndarray, dtype: str = "float") -> bytes:
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=np.float64)
    header = ["ply", f"format {fmt} 1.0", "element vertex 4"]
    header += [f"property float {c}" for c in "xyz"] + [f"property {dtype} {c}" for c in ("nx", "ny", "nz")]
    header += ["element face 2", "property list uchar int vertex_indices", "end_header"]
    faces = [(0, 1, 2), (1, 3, 2)]
    if fmt == "ascii":
        rows = [" ".join(map(repr, [*p, *n])) for p, n in zip(positions.tolist(), normals.tolist())]
        body = "\n".join(rows + [f"3 {a} {b} {c}" for a, b, c in faces]) + "\n"
        return ("\n".join(header) + "\n" + body).encode()
    code = "f" if dtype == "float" else "d"
    body = b"".join(struct.pack(f"<3f3{code}", *p, *n) for p, n in zip(positions, normals))
    body += b"".join(struct.pack("<B3i", 3, *f) for f in faces)
    return ("\n".join(header) + "\n").encode() + body


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian"])
def test_ply_zero_and_nan_normals_load_as_zero_with_one_warning(tmp_path, fmt):
    normals = np.array([[0, 0, 0], [0, 0, 3], [np.nan, 0, 1], [0, -np.inf, 0]])
    path = tmp_path / "zero.ply"
    path.write_bytes(_ply(fmt, normals))
    mesh, messages = _load(read_ply, path)
    assert messages == [f"{path}: 3 vertex normals are zero or not finite (the first: vertex 0); "
                        f"the face normal is used there"]
    assert mesh.normals.tolist() == [[0, 0, 0], [0, 0, 1], [0, 0, 0], [0, 0, 0]]


def test_one_bad_normal_is_singular(tmp_path):
    path = tmp_path / "one.ply"
    path.write_bytes(_ply("ascii", np.array([[0, 0, 1], [0, 0, 1], [0, 0, 0], [0, 0, 1]])))
    _, messages = _load(read_ply, path)
    assert messages == [f"{path}: 1 vertex normal is zero or not finite (the first: vertex 2); "
                        f"the face normal is used there"]


def test_huge_and_tiny_normals_normalize_without_overflow(tmp_path):
    """float64 normals of length 1e300 or 1e-310 have a direction: they are not 'zero'."""
    normals = np.array([[1e300, 1e300, 0], [0, 0, 5e-324], [3e-310, 0, 4e-310], [0, 0, 1]])
    path = tmp_path / "scale.ply"
    path.write_bytes(_ply("binary_little_endian", normals, dtype="double"))
    mesh, messages = _load(read_ply, path)
    assert messages == []
    s = np.float32(np.sqrt(0.5))
    np.testing.assert_array_equal(mesh.normals, np.array([[s, s, 0], [0, 0, 1], [0.6, 0, 0.8], [0, 0, 1]],
                                                         dtype=np.float32))


def test_zero_normals_round_trip(tmp_path):
    path = tmp_path / "zero.obj"
    path.write_text(QUAD + "vn 0 0 0\nvn 0 0 1\nf 1//1 2//2 3//2\nf 2//2 4//2 3//2\n")
    mesh, _ = _load(read_obj, path)
    for writer, reader, name in ((write_obj, read_obj, "back.obj"), (write_ply, read_ply, "back.ply")):
        writer(tmp_path / name, mesh)
        back, messages = _load(reader, tmp_path / name)
        assert len(messages) == 1 and "1 vertex normal is zero" in messages[0]
        np.testing.assert_array_equal(back.normals[back.faces], mesh.normals[mesh.faces])


def test_meshdata_takes_zero_but_not_other_non_unit_normals():
    positions = np.eye(3, dtype=np.float32)
    faces = np.array([[0, 1, 2]], dtype=np.uint32)
    normals = np.array([[0, 0, 0], [0, 0, 1], [0, 0, 1]], dtype=np.float32)
    MeshData(positions, faces, normals, None, "ok").validate()
    normals[1] = (0, 0, 0.5)
    with pytest.raises(SceneError, match=r"vertex 1 has normal \[0\.0, 0\.0, 0\.5\] of length 0\.5"):
        MeshData(positions, faces, normals, None, "short").validate()
    normals[1] = (0, 0, np.nan)
    with pytest.raises(SceneError, match="vertex 1 has a non-finite normal"):
        MeshData(positions, faces, normals, None, "nan").validate()
