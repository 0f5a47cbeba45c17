"""Mesh files (OBJ, PLY) and procedural meshes, checked against Mitsuba's loaders and shapes.

Tolerances: positions, faces and uvs are compared exactly (both sides parse the same
decimals to float32 and flip v as 1 - v in float32). Normals are compared to 5e-7
(~4 float32 ulps at 1): Mitsuba normalizes in float32, we in float64.
"""
from __future__ import annotations

import struct
import time

import numpy as np
import pytest

from pbr.io import MeshData, angle_weighted_normals, read_mesh, read_obj, read_ply, write_obj, write_ply
from pbr.io import generate

NORMAL_ATOL = 5e-7


@pytest.fixture(scope="module")
def mi():
    import mitsuba
    mitsuba.set_variant("llvm_ad_rgb")
    return mitsuba


def mitsuba_mesh(mi, path, plugin=None) -> dict[str, np.ndarray]:
    plugin = plugin or str(path).rsplit(".", 1)[1]
    shape = mi.load_dict({"type": plugin, "filename": str(path)})
    return _mitsuba_arrays(mi, shape)


def _mitsuba_arrays(mi, shape) -> dict[str, np.ndarray]:
    p = mi.traverse(shape)
    out = {"positions": np.array(p["vertex_positions"]).reshape(-1, 3),
           "faces": np.array(p["faces"]).reshape(-1, 3),
           "normals": np.array(p["vertex_normals"]).reshape(-1, 3)}
    if "vertex_texcoords" in p.keys() and len(p["vertex_texcoords"]):
        out["uvs"] = np.array(p["vertex_texcoords"]).reshape(-1, 2)
    return out


def assert_same_as_mitsuba(mesh: MeshData, ref: dict, normals_from_file: bool):
    np.testing.assert_array_equal(mesh.positions, ref["positions"])
    np.testing.assert_array_equal(mesh.faces, ref["faces"])
    if mesh.uvs is None:
        assert "uvs" not in ref
    else:
        np.testing.assert_array_equal(mesh.uvs, ref["uvs"])
    if normals_from_file:
        np.testing.assert_allclose(mesh.normals, ref["normals"], rtol=0, atol=NORMAL_ATOL)
    else:
        # Mitsuba computes angle-weighted normals when the file has none; so do we, on request.
        assert mesh.normals is None
        np.testing.assert_allclose(angle_weighted_normals(mesh.positions, mesh.faces), ref["normals"],
                                   rtol=0, atol=1e-5)  # float32 sums in another order


# A cube-corner patch: 6 positions, quads and a triangle; positions are shared between
# corners with different texture coordinates / normals, so vertices must be split.
OBJ_V = """v 0 0 0
v 1 0 0
v 1 1 0.25
v 0 1 0
v 0.5 -0.125 1
v 2 0.5 0.75
"""
OBJ_VT = "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.25 0.75\n"
OBJ_VN = "vn 0 0 1\nvn 0 0.5 2\nvn 1 1 1\n"
# corners as (v, vt, vn), 1-based
OBJ_FACES = [[(1, 1, 1), (2, 2, 1), (3, 3, 2), (4, 4, 2)],
             [(2, 5, 3), (6, 3, 3), (3, 2, 2)],
             [(1, 4, 1), (5, 1, 3), (6, 2, 3), (2, 3, 1), (4, 5, 2)]]


def obj_text(form: str, negative: bool = False) -> str:
    """The patch with corners written as `form` in 'v', 'v/vt', 'v//vn', 'v/vt/vn'."""
    n_v, n_vt, n_vn = 6, 5, 3
    text = "# test patch\no patch\n" + OBJ_V + ("\n" + OBJ_VT if "vt" in form else "")
    text += OBJ_VN if "vn" in form else ""
    for face in OBJ_FACES:
        corners = []
        for v, t, n in face:
            if negative:   # counting back from the last element defined before the face
                v, t, n = v - n_v - 1, t - n_vt - 1, n - n_vn - 1
            corners.append(form.replace("vt", str(t)).replace("vn", str(n)).replace("v", str(v), 1))
        text += "f " + " ".join(corners) + "\n"
    return text


@pytest.mark.parametrize("form", ["v", "v/vt", "v//vn", "v/vt/vn"])
def test_obj_matches_mitsuba(mi, tmp_path, form):
    path = tmp_path / "patch.obj"
    path.write_text(obj_text(form))
    mesh = read_obj(path)
    assert_same_as_mitsuba(mesh, mitsuba_mesh(mi, path), normals_from_file="vn" in form)
    # 12 corners; the vertices are the distinct (v, vt, vn) triples among them
    distinct = {tuple(c[i] for i in [0] + [1] * ("vt" in form) + [2] * ("vn" in form))
                for face in OBJ_FACES for c in face}
    assert mesh.vertex_count == len(distinct)
    assert mesh.face_count == sum(len(f) - 2 for f in OBJ_FACES)


def test_obj_flips_v_and_splits_vertices(tmp_path):
    path = tmp_path / "t.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.25 0.125\nvt 0.5 1\nvt 0 0\n"
                    "f 1/1 2/2 3/3\nf 1/2 3/3 2/1\n")
    mesh = read_obj(path)
    # (1, 1), (2, 2), (3, 3), then (1, 2) and (2, 1) are new; (3, 3) is reused
    np.testing.assert_array_equal(mesh.faces, [[0, 1, 2], [3, 2, 4]])
    np.testing.assert_array_equal(mesh.uvs, [[0.25, 0.875], [0.5, 0], [0, 1], [0.5, 0], [0.25, 0.875]])
    np.testing.assert_array_equal(mesh.positions[[3, 4]], [[0, 0, 0], [1, 0, 0]])


def test_obj_fan_triangulation(tmp_path):
    path = tmp_path / "pentagon.obj"
    angles = 2 * np.pi * np.arange(5) / 5
    path.write_text("".join(f"v {np.cos(a)} {np.sin(a)} 0\n" for a in angles) + "f 1 2 3 4 5\n")
    np.testing.assert_array_equal(read_obj(path).faces, [[0, 1, 2], [0, 2, 3], [0, 3, 4]])


def test_obj_negative_indices(tmp_path):
    (tmp_path / "pos.obj").write_text(obj_text("v/vt/vn"))
    (tmp_path / "neg.obj").write_text(obj_text("v/vt/vn", negative=True))
    a, b = read_obj(tmp_path / "pos.obj"), read_obj(tmp_path / "neg.obj")
    for field in ("positions", "faces", "normals", "uvs"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


def test_obj_negative_index_is_relative_to_its_line(tmp_path):
    path = tmp_path / "rel.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 5 5 5\nv 6 5 5\nv 5 6 5\nf -3 -2 -1\n")
    mesh = read_obj(path)
    np.testing.assert_array_equal(mesh.positions[mesh.faces[1]], [[5, 5, 5], [6, 5, 5], [5, 6, 5]])


def test_obj_ignores_other_statements_and_extra_components(mi, tmp_path):
    path = tmp_path / "misc.obj"
    path.write_text("mtllib x.mtl\n# comment\ng group\n  v 0 0 0 1\nv\t1 0 0\nv 0 1 0 1\r\n"
                    "vt 0.5 0.5 0\nvt 1 0\nvt 0 1\nusemtl m\ns off\nf 1/1 2/2 3/3\n\n")
    mesh = read_obj(path)
    assert_same_as_mitsuba(mesh, mitsuba_mesh(mi, path), normals_from_file=False)


def test_obj_round_trip(tmp_path):
    for mesh in (generate.uv_sphere(6, 9), generate.icosphere(1), generate.displaced_grid(3)):
        write_obj(tmp_path / "m.obj", mesh)
        back = read_obj(tmp_path / "m.obj")
        # Vertices are renumbered by first use; compare attributes per face corner.
        np.testing.assert_array_equal(back.positions[back.faces], mesh.positions[mesh.faces])
        if mesh.uvs is not None:   # v flipped on write and on read: 1 - (1 - v) in float32
            np.testing.assert_allclose(back.uvs[back.faces], mesh.uvs[mesh.faces], rtol=0, atol=2 ** -24)
        else:
            assert back.uvs is None
        if mesh.normals is not None:
            np.testing.assert_allclose(back.normals[back.faces], mesh.normals[mesh.faces], rtol=0, atol=2e-7)
        else:
            assert back.normals is None


@pytest.mark.parametrize("text, message", [
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", r"bad\.obj:4: reference to invalid vertex 4"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", r"bad\.obj:4: reference to invalid vertex -4"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n", r":5: reference to invalid texture coordinate 2"),
    ("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", r"bad\.obj:2: non-finite vertex position \[1\.0, nan, 0\.0\]"),
    ("v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n", r"bad\.obj:2: 'v' needs 3 numbers, got '1 0'"),
    ("v 0 0 0\nv 1 x 0\nv 0 1 0\nf 1 2 3\n", r"bad\.obj:2: cannot parse 'v 1 x 0'"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", r"bad\.obj:4: a face needs at least 3 corners"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3/a\n", r"bad\.obj:4: cannot parse face corner '3/a'"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3\n", r"bad\.obj:5: face corner without a texture"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", r"bad\.obj:4: .*vertex index 0"),
    ("v 0 0 0\n", r"bad\.obj: OBJ file has no faces"),
])
def test_obj_errors_name_file_line_and_value(tmp_path, text, message):
    path = tmp_path / "bad.obj"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        read_obj(path)


def test_missing_files(tmp_path):
    for reader in (read_obj, read_ply):
        with pytest.raises(ValueError, match=r"nothere\.\w+: cannot read"):
            reader(tmp_path / f"nothere.{reader.__name__[-3:]}")


# ------------------------------------------------------------------------------- PLY

def ply_file(fmt: str, props: list[tuple[str, str]], rows: np.ndarray, polygons: list[list[int]],
             count_type="uchar", index_type="int", index_name="vertex_indices", extra_element=False) -> bytes:
    """A PLY file written independently of pbr's writer (struct for binary, str for ascii)."""
    codes = {"char": "b", "uchar": "B", "short": "h", "ushort": "H", "int": "i", "uint": "I",
             "float": "f", "double": "d", "int32": "i", "float32": "f", "uint8": "B"}
    header = ["ply", f"format {fmt} 1.0", "comment test file", f"element vertex {len(rows)}"]
    header += [f"property {t} {n}" for n, t in props]
    if extra_element:   # an element between vertex and face, to be skipped
        header += ["element material 2", "property float shininess", "property list uchar uchar name"]
    header += [f"element face {len(polygons)}", f"property list {count_type} {index_type} {index_name}",
               "property float quality", "end_header"]
    body = b""
    if fmt == "ascii":
        lines = [" ".join(repr(float(x)) if props[k][1] in ("float", "double") else str(int(x))
                          for k, x in enumerate(row)) for row in rows]
        if extra_element:
            lines += ["0.5 3 97 98 99", "2 2 120 121"]
        lines += [" ".join(map(str, [len(p)] + list(p) + [0.5])) for p in polygons]
        body = ("\n".join(lines) + "\n").encode()
    else:
        order = "<" if fmt == "binary_little_endian" else ">"
        row_fmt = order + "".join(codes[t] for _, t in props)
        body = b"".join(struct.pack(row_fmt, *[int(x) if codes[props[k][1]] not in "fd" else x
                                               for k, x in enumerate(row)]) for row in rows)
        if extra_element:
            body += struct.pack(order + "fB3B", 0.5, 3, 97, 98, 99) + struct.pack(order + "fB2B", 2, 2, 120, 121)
        for p in polygons:
            body += struct.pack(f"{order}{codes[count_type]}{len(p)}{codes[index_type]}f", len(p), *p, 0.5)
    return ("\n".join(header) + "\n").encode() + body


RNG = np.random.default_rng(7)
PLY_POS = RNG.uniform(-2, 2, (6, 3)).astype(np.float32)
PLY_NORMALS = RNG.normal(size=(6, 3)).astype(np.float32)           # not unit: readers normalize
PLY_UV = RNG.uniform(0, 1, (6, 2)).astype(np.float32)
PLY_TRIS = [[0, 1, 2], [2, 1, 3], [3, 4, 5], [5, 0, 3]]


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
@pytest.mark.parametrize("attributes", ["p", "pn", "puv", "pnst", "pn_texture_uv"])
def test_ply_matches_mitsuba(mi, tmp_path, fmt, attributes):
    props, columns = [("x", "float"), ("y", "float"), ("z", "float")], [PLY_POS]
    if "n" in attributes:
        props += [("nx", "float"), ("ny", "float"), ("nz", "float")]
        columns.append(PLY_NORMALS)
    uv_names = {"uv": ("u", "v"), "st": ("s", "t"), "texture_uv": ("texture_u", "texture_v")}
    for key, names in uv_names.items():
        if attributes.endswith(key):
            props += [(names[0], "float"), (names[1], "float")]
            columns.append(PLY_UV)
    path = tmp_path / "m.ply"
    path.write_bytes(ply_file(fmt, props, np.concatenate(columns, axis=1), PLY_TRIS))
    mesh = read_ply(path)
    assert_same_as_mitsuba(mesh, mitsuba_mesh(mi, path), normals_from_file="n" in attributes)
    assert (mesh.uvs is not None) == (attributes not in ("p", "pn"))


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
def test_ply_scalar_types_quads_and_skipped_elements(tmp_path, fmt):
    props = [("x", "double"), ("y", "double"), ("z", "double"), ("flags", "ushort"), ("s", "float"),
             ("t", "float"), ("id", "char")]
    rows = np.concatenate([PLY_POS, np.arange(6)[:, None], PLY_UV, -np.arange(6)[:, None]], axis=1)
    polygons = [[0, 1, 2, 3], [3, 4, 5], [5, 4, 3, 2, 1]]
    path = tmp_path / "q.ply"
    for count_type, index_type in (("uchar", "uint"), ("int", "ushort"), ("uint8", "int32")):
        path.write_bytes(ply_file(fmt, props, rows, polygons, count_type, index_type,
                                  index_name="vertex_index", extra_element=True))
        mesh = read_ply(path)
        np.testing.assert_array_equal(mesh.positions, PLY_POS)   # float32 -> double -> float32 is exact
        np.testing.assert_array_equal(mesh.uvs, PLY_UV)
        assert mesh.normals is None
        np.testing.assert_array_equal(mesh.faces, [[0, 1, 2], [0, 2, 3], [3, 4, 5],
                                                   [5, 4, 3], [5, 3, 2], [5, 2, 1]])


def test_ply_mixed_polygon_sizes_binary(tmp_path):
    # Lists of different lengths take the record-by-record path; it must agree with the fast one.
    props = [("x", "float"), ("y", "float"), ("z", "float")]
    path = tmp_path / "mixed.ply"
    path.write_bytes(ply_file("binary_little_endian", props, PLY_POS, [[0, 1, 2], [2, 1, 3, 4], [3, 4, 5]]))
    np.testing.assert_array_equal(read_ply(path).faces, [[0, 1, 2], [2, 1, 3], [2, 3, 4], [3, 4, 5]])


@pytest.mark.parametrize("with_normals, with_uvs", [(False, False), (True, False), (False, True), (True, True)])
def test_ply_round_trip(mi, tmp_path, with_normals, with_uvs):
    mesh = generate.uv_sphere(5, 7)
    mesh = MeshData(mesh.positions, mesh.faces, mesh.normals if with_normals else None,
                    mesh.uvs if with_uvs else None, "sphere")
    write_ply(tmp_path / "s.ply", mesh)
    back = read_ply(tmp_path / "s.ply")
    np.testing.assert_array_equal(back.positions, mesh.positions)
    np.testing.assert_array_equal(back.faces, mesh.faces)
    for field in ("uvs", "normals"):
        if getattr(mesh, field) is None:
            assert getattr(back, field) is None
    if with_uvs:
        np.testing.assert_array_equal(back.uvs, mesh.uvs)
    if with_normals:   # re-normalized on read
        np.testing.assert_allclose(back.normals, mesh.normals, rtol=0, atol=2e-7)
    ref = mitsuba_mesh(mi, tmp_path / "s.ply")   # and Mitsuba reads our file the same way
    np.testing.assert_array_equal(ref["positions"], mesh.positions)
    np.testing.assert_array_equal(ref["faces"], mesh.faces)


def _ply_xyz(tmp_path, body: str, faces: str = "element face 1\nproperty list uchar int vertex_indices\n"):
    path = tmp_path / "bad.ply"
    path.write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                    "property float z\n" + faces + "end_header\n" + body)
    return path


@pytest.mark.parametrize("body, message", [
    ("0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", r"bad\.ply: face 0 refers to vertex 3, but the file has 3 vertices"),
    ("0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n", r"bad\.ply: face 0 refers to vertex -1"),
    ("0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n", r"bad\.ply: vertex 1 has a non-finite position \[1\.0, inf, 0\.0\]"),
    ("0 0 0\n1 0 0\n0 1 0\n", r"bad\.ply: file ends at face 0 of 1"),
    ("0 0 0\n1 0 0\n0 1 0\n2 0 1\n", r"bad\.ply: face 0 has 2 vertices"),
    ("0 0 0\n1 0 0 7\n0 1 0\n3 0 1 2\n", r"bad\.ply:11: vertex 1 does not match"),
    ("0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n1 2 3\n", r"bad\.ply:14: trailing content"),
])
def test_ply_ascii_errors(tmp_path, body, message):
    with pytest.raises(ValueError, match=message):
        read_ply(_ply_xyz(tmp_path, body))


def test_ply_binary_errors(tmp_path):
    props = [("x", "float"), ("y", "float"), ("z", "float")]
    data = ply_file("binary_little_endian", props, PLY_POS, PLY_TRIS)
    path = tmp_path / "cut.ply"
    header_end = data.index(b"end_header\n") + len(b"end_header\n")
    path.write_bytes(data[:header_end + 12 * 4 + 5])   # 4 vertices and a bit
    with pytest.raises(ValueError, match=r"cut\.ply: file ends inside vertex 4 of 6"):
        read_ply(path)
    path.write_bytes(data[:-3])
    with pytest.raises(ValueError, match=r"cut\.ply: file ends inside face 3 of 4"):
        read_ply(path)
    path.write_bytes(data + b"\0\0")
    with pytest.raises(ValueError, match=r"cut\.ply: 2 bytes of trailing content"):
        read_ply(path)
    path.write_bytes(data.replace(b"format binary_little_endian", b"format binary_middle_endian"))
    with pytest.raises(ValueError, match=r"cut\.ply: header line 2 .*unknown format"):
        read_ply(path)
    path.write_bytes(data.replace(b"element face 4", b"element edge 4"))
    with pytest.raises(ValueError, match=r"cut\.ply: PLY file has no 'face' element"):
        read_ply(path)


def test_read_mesh_dispatches_by_extension(tmp_path):
    write_ply(tmp_path / "c.ply", generate.cube())
    write_obj(tmp_path / "c.obj", generate.cube())
    assert read_mesh(tmp_path / "c.ply").face_count == read_mesh(tmp_path / "c.obj").face_count == 12
    with pytest.raises(ValueError, match=r"c\.stl: unknown mesh format"):
        read_mesh(tmp_path / "c.stl")


def test_big_binary_ply_read_time(tmp_path):
    mesh = generate.displaced_grid(708)                  # 1,002,528 triangles
    write_ply(tmp_path / "big.ply", mesh)
    start = time.perf_counter()
    back = read_ply(tmp_path / "big.ply")
    elapsed = time.perf_counter() - start
    print(f"\nread_ply: {back.face_count} triangles, {back.vertex_count} vertices in {elapsed:.3f} s")
    np.testing.assert_array_equal(back.faces, mesh.faces)
    np.testing.assert_array_equal(back.positions, mesh.positions)


# --------------------------------------------------------------------- generated meshes

def corner_rows(positions, normals, uvs, faces):
    """Each triangle as a tuple of its corners' (position, normal, uv), rotated to start at its
    smallest corner: comparable across vertex orders, orientation kept."""
    rows = np.concatenate([positions, normals, uvs], axis=1)[faces]       # (F, 3, 8)
    out = set()
    for tri in rows:
        corners = [tuple(np.round(c, 6)) for c in tri]
        k = corners.index(min(corners))
        out.add(tuple(corners[k:] + corners[:k]))
    return out


def test_cube_matches_mitsuba(mi):
    ours = generate.cube()
    ref = _mitsuba_arrays(mi, mi.load_dict({"type": "cube"}))
    assert ours.vertex_count == len(ref["positions"]) == 24
    assert corner_rows(ours.positions, ours.normals, ours.uvs, ours.faces) == \
        corner_rows(ref["positions"], ref["normals"], ref["uvs"], ref["faces"])


def test_rectangle_matches_mitsuba(mi):
    """Mitsuba's rectangle is analytic: compare ray hits with our mesh's interpolated uv and normal."""
    ours = generate.rectangle()
    rect = mi.load_dict({"type": "rectangle"})
    xy = np.random.default_rng(3).uniform(-0.99, 0.99, (64, 2))
    ray = mi.Ray3f(mi.Point3f(xy[:, 0], xy[:, 1], np.full(64, 2.0)), mi.Vector3f(0, 0, -1))
    si = rect.ray_intersect(ray)
    hit_uv = np.array(si.uv).T
    hit_n = np.array(si.n).T
    # barycentric interpolation on our two triangles
    p = ours.positions[ours.faces][:, :, :2].astype(np.float64)           # (2, 3, 2)
    for point, uv, n in zip(xy, hit_uv, hit_n):
        for tri, face in zip(p, ours.faces):
            m = np.column_stack([tri[1] - tri[0], tri[2] - tri[0]])
            b1, b2 = np.linalg.solve(m, point - tri[0])
            if b1 >= -1e-9 and b2 >= -1e-9 and b1 + b2 <= 1 + 1e-9:
                w = np.array([1 - b1 - b2, b1, b2])
                np.testing.assert_allclose(w @ ours.uvs[face], uv, atol=1e-6)
                np.testing.assert_allclose(w @ ours.normals[face], n, atol=1e-6)
                break
        else:
            pytest.fail(f"point {point} not covered by the rectangle mesh")
    tri = ours.positions[ours.faces]
    assert (np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])[:, 2] > 0).all()   # front is +z


def test_uv_sphere_matches_mitsuba_sphere_parameterization(mi):
    mesh = generate.uv_sphere(8, 12, radius=2.0, center=(1.0, -1.0, 0.5))
    center = np.array([1.0, -1.0, 0.5], dtype=np.float32)
    np.testing.assert_allclose(np.linalg.norm(mesh.positions - center, axis=1), 2.0, rtol=1e-6)
    np.testing.assert_allclose(mesh.normals, (mesh.positions - center) / 2.0, atol=1e-6)
    # Rays from outside towards interior vertices (not poles, not the u = 1 seam column)
    interior = (mesh.uvs[:, 1] > 0) & (mesh.uvs[:, 1] < 1) & (mesh.uvs[:, 0] < 1)
    target = mesh.positions[interior]
    sphere = mi.load_dict({"type": "sphere", "radius": 2.0, "center": center.tolist()})
    origin = center + 3.0 * mesh.normals[interior]
    d = target - origin
    ray = mi.Ray3f(mi.Point3f(*origin.T), mi.Vector3f(*(d / np.linalg.norm(d, axis=1, keepdims=True)).T))
    uv = np.array(sphere.ray_intersect(ray).uv).T
    np.testing.assert_allclose(uv, mesh.uvs[interior], atol=1e-5)
    tri = mesh.positions[mesh.faces] - center
    outward = np.einsum("ij,ij->i", np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), tri.mean(axis=1))
    assert (outward > 0).all()


def test_icosphere_is_closed_and_outward():
    for subdiv in range(3):
        mesh = generate.icosphere(subdiv, radius=0.5)
        assert mesh.face_count == 20 * 4 ** subdiv
        assert mesh.vertex_count == 10 * 4 ** subdiv + 2                     # Euler: V - E + F = 2
        np.testing.assert_allclose(np.linalg.norm(mesh.positions, axis=1), 0.5, rtol=1e-6)
        # every directed edge appears once and its reverse once: closed and consistently oriented
        edges = np.concatenate([mesh.faces[:, [0, 1]], mesh.faces[:, [1, 2]], mesh.faces[:, [2, 0]]])
        directed = {tuple(e) for e in edges.tolist()}
        assert len(directed) == len(edges) and all((b, a) in directed for a, b in directed)
        tri = mesh.positions[mesh.faces]
        assert (np.einsum("ij,ij->i", np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]),
                          tri.mean(axis=1)) > 0).all()


def test_displaced_grid_and_mitsuba_vertex_normals(mi, tmp_path):
    a, b, c = generate.displaced_grid(6, 0.2, seed=1), generate.displaced_grid(6, 0.2, seed=1), \
        generate.displaced_grid(6, 0.2, seed=2)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert not np.array_equal(a.positions, c.positions)
    assert np.abs(a.positions[:, 2]).max() <= 0.2 and a.face_count == 72 and a.vertex_count == 49
    np.testing.assert_allclose(a.uvs, (a.positions[:, :2] + 1) / 2, atol=1e-7)
    write_ply(tmp_path / "g.ply", a)
    assert_same_as_mitsuba(read_ply(tmp_path / "g.ply"), mitsuba_mesh(mi, tmp_path / "g.ply"),
                           normals_from_file=False)


def test_errors_are_scene_errors_with_location(tmp_path):
    from pbr import errors
    path = tmp_path / "bad.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    with pytest.raises(errors.SceneError) as info:
        read_obj(path)
    assert info.value.location == f"{path}:4"
    assert info.value.detail == "reference to invalid vertex 9 (the file defines 3)"
