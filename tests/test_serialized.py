"""Mitsuba's serialized meshes: pbr's reader and writer, the `serialized` shape against
Mitsuba's loader and intersections, and corrupt or truncated files.

Files are written by pbr.io.write_serialized and loaded by both renderers. Positions,
faces and uvs are compared exactly (float32 on both sides, or float64 cast to float32 by
both); normals to 5e-7 (Mitsuba normalizes in float32, pbr in float64); normals that both
compute (meshes without normals) to 1e-5, as in test_io_mesh.
"""
from __future__ import annotations

import struct
import zlib

import mitsuba as mi
import numpy as np
import pytest

import pbr
from mitsuba_compare import assert_interactions_match, common_hits, for_mitsuba, intersect_both, sphere_rays
from pbr.errors import SceneError
from pbr.io import MeshData, angle_weighted_normals, generate
from pbr.io.serialized import MAGIC, read_serialized, write_serialized
from pbr.core.transform import Transform

mi.set_variant("llvm_ad_rgb")

NORMAL_ATOL = 5e-7
AXIS = np.array([1.0, 2.0, 0.5]) / np.linalg.norm([1.0, 2.0, 0.5])
TILTED = Transform.translate([0.3, -0.2, 0.1]) @ Transform.rotate(AXIS, 40) @ Transform.scale([1.3, 0.8, 1.1])


def meshes() -> list[MeshData]:
    """Three meshes: normals and uvs; neither; uvs and (discarded) vertex colors."""
    sphere = generate.uv_sphere(10, 14, radius=1.0)
    sphere.name = "sphere"
    ico = generate.icosphere(1, radius=0.9)
    ico.normals, ico.uvs, ico.name = None, None, "ico"
    grid = generate.displaced_grid(6, 0.2, seed=4)
    grid.normals, grid.name = None, "grid"
    grid.attributes = {"vertex_color": np.random.default_rng(1).uniform(0, 1, (grid.vertex_count, 3))
                       .astype(np.float32)}
    return [sphere, ico, grid]


def mitsuba_arrays(shape: dict) -> dict[str, np.ndarray]:
    s = mi.load_dict(for_mitsuba(shape))
    return {"positions": np.array(s.vertex_positions_buffer()).reshape(-1, 3),
            "faces": np.array(s.faces_buffer()).reshape(-1, 3),
            "normals": np.array(s.vertex_normals_buffer()).reshape(-1, 3),
            "uvs": np.array(s.vertex_texcoords_buffer()).reshape(-1, 2)}


# --------------------------------------------------------------------------- round trip

@pytest.mark.parametrize("version", [3, 4])
@pytest.mark.parametrize("double", [False, True])
def test_round_trip(tmp_path, version, double):
    path = tmp_path / "m.serialized"
    written = meshes()
    write_serialized(path, written, version, double_precision=double)
    for i, m in enumerate(written):
        r = read_serialized(path, i)
        np.testing.assert_array_equal(r.positions, m.positions)
        np.testing.assert_array_equal(r.faces, m.faces)
        for a, b in ((r.uvs, m.uvs), (r.normals, m.normals)):
            assert (a is None) == (b is None)
            if a is not None:
                np.testing.assert_allclose(a, b, rtol=0, atol=NORMAL_ATOL)
        assert r.attributes == {}                        # vertex colors are read past, as in Mitsuba
        assert str(path) in r.name and f"mesh {i}" in r.name
        assert (f"'{m.name}'" in r.name) == (version == 4)   # version 3 has no names


def test_one_mesh_without_dictionary(tmp_path):
    path = tmp_path / "m.serialized"
    m = meshes()[0]
    write_serialized(path, m, dictionary=False)
    np.testing.assert_array_equal(read_serialized(path).positions, m.positions)
    with pytest.raises(SceneError, match="dictionary"):
        read_serialized(path, 1)                         # the checksum read as a mesh count


# --------------------------------------------------------------------------- against Mitsuba

@pytest.mark.parametrize("version", [3, 4])
@pytest.mark.parametrize("double", [False, True])
@pytest.mark.parametrize("shape_index", [0, 1, 2])
def test_matches_mitsuba(tmp_path, version, double, shape_index):
    path = tmp_path / "m.serialized"
    # the "face normals" flag is set: Mitsuba 3.9.1 ignores it, and so do we
    write_serialized(path, meshes(), version, double_precision=double, face_normals_flag=True)
    shape = {"type": "serialized", "filename": str(path), "shape_index": shape_index, "to_world": TILTED}
    ref, ours = mitsuba_arrays(shape), pbr.load_dict(shape)
    # Mitsuba transforms in float32, pbr in float64
    np.testing.assert_allclose(ours.positions, ref["positions"], rtol=0, atol=2e-7)
    np.testing.assert_array_equal(ours.faces, ref["faces"])
    if ours.uvs is None:
        assert ref["uvs"].size == 0
    else:
        np.testing.assert_array_equal(ours.uvs, ref["uvs"])
    has_file_normals = meshes()[shape_index].normals is not None
    np.testing.assert_allclose(ours.normals, ref["normals"], rtol=0,
                               atol=NORMAL_ATOL if has_file_normals else 1e-5)
    assert ours.attributes == {}


def test_face_normals_and_flip_normals_match_mitsuba(tmp_path):
    path = tmp_path / "m.serialized"
    write_serialized(path, meshes())
    shape = {"type": "serialized", "filename": str(path), "face_normals": True, "flip_normals": True}
    ref, ours = mitsuba_arrays(shape), pbr.load_dict(shape)
    assert ours.normals is None and ref["normals"].size == 0
    assert ours.flip_normals
    no_normals = {"type": "serialized", "filename": str(path), "shape_index": 1}
    ref, ours = mitsuba_arrays(no_normals), pbr.load_dict(no_normals)
    np.testing.assert_allclose(ours.normals, angle_weighted_normals(ours.positions, ours.faces), atol=1e-7)
    np.testing.assert_allclose(ours.normals, ref["normals"], rtol=0, atol=1e-5)


@pytest.mark.parametrize("params", [{"to_world": TILTED},
                                    {"to_world": TILTED, "flip_normals": True},
                                    {"shape_index": 1, "face_normals": True},
                                    {"shape_index": 2, "flip_normals": True}])
def test_interaction_matches_mitsuba(tmp_path, params):
    """Position, normals, uv, ∂p/∂u, ∂p/∂v and the shading frame at the same hits (as test_interaction)."""
    path = tmp_path / "m.serialized"
    write_serialized(path, meshes(), 4, double_precision=True)
    shape = {"type": "serialized", "filename": str(path), **params}
    ours = pbr.load_dict({"type": "scene", "s": shape})
    theirs = mi.load_dict({"type": "scene", "s": for_mitsuba(shape)})
    n = 4000
    si, msi = intersect_both(ours, theirs, *sphere_rays(n))
    both = common_hits(si, msi, agree=0.999, least=n // 10)
    assert_interactions_match(si, msi, both, tol=2e-4, max_bad=1e-3)


# --------------------------------------------------------------------------- bad files

def one_mesh_file(version=4, double=False) -> bytes:
    m = generate.icosphere(0)
    m.name = "ico"
    return stream_file(mesh_payload(m, version, double), version)


def mesh_payload(m: MeshData, version=4, double=False, counts=None) -> bytes:
    dtype = "<f8" if double else "<f4"
    flags = (0x2000 if double else 0x1000) | 0x1 * (m.normals is not None) | 0x2 * (m.uvs is not None)
    body = struct.pack("<I", flags) + (m.name.encode() + b"\0" if version == 4 else b"")
    body += struct.pack("<QQ", *(counts or (m.vertex_count, m.face_count)))
    for a in (m.positions, m.normals, m.uvs):
        if a is not None:
            body += np.ascontiguousarray(a, dtype).tobytes()
    return body + m.faces.astype("<u4").tobytes()


def stream_file(payload: bytes, version=4, magic=MAGIC, dictionary=True) -> bytes:
    data = struct.pack("<HH", magic, version) + zlib.compress(payload)
    return data + (struct.pack("<QI" if version == 4 else "<II", 0, 1) if dictionary else b"")


def expect_error(tmp_path, data: bytes, match: str, shape_index=0):
    path = tmp_path / "bad.serialized"
    path.write_bytes(data)
    with pytest.raises(SceneError, match=match) as info:
        read_serialized(path, shape_index)
    assert str(path) in str(info.value)
    return info.value


def test_valid_helpers(tmp_path):
    """The hand-made files below differ from this valid one only in what each test breaks."""
    path = tmp_path / "ok.serialized"
    for version in (3, 4):
        path.write_bytes(one_mesh_file(version))
        assert read_serialized(path).face_count == 20
        assert mi.load_dict({"type": "serialized", "filename": str(path)}).face_count() == 20


def test_bad_header(tmp_path):
    expect_error(tmp_path, b"\x1c", "too short")
    expect_error(tmp_path, struct.pack("<HH", 0x041D, 4) + b"\0" * 40, "format id 0x041D, expected 0x041C")
    expect_error(tmp_path, struct.pack("<HH", MAGIC, 5) + b"\0" * 40, "unsupported serialized format version 5")
    expect_error(tmp_path, struct.pack("<HH", MAGIC, 2) + b"\0" * 40, "version 2")


def test_corrupt_and_truncated_streams(tmp_path):
    good = one_mesh_file()
    expect_error(tmp_path, good[:4] + b"\xff" * 40, "corrupt compressed data at the flags")
    e = expect_error(tmp_path, good[:40], "file ends inside the compressed stream")
    assert "mesh 0" in e.detail
    expect_error(tmp_path, good[:4], "while reading the flags")
    body = mesh_payload(generate.icosphere(0))
    expect_error(tmp_path, stream_file(body[:-5]), "compressed stream ends after .* triangle indices")
    expect_error(tmp_path, stream_file(body[:10]), "compressed stream ends .* mesh name")
    # a flipped byte in the Adler-32 checksum: Mitsuba never reads it, we do
    data = bytearray(good)
    data[-13] ^= 0x40
    expect_error(tmp_path, bytes(data), "corrupt compressed data .*checksum")


def test_counts_that_do_not_fit(tmp_path):
    m = generate.icosphere(0)
    m.name = "ico"
    e = expect_error(tmp_path, stream_file(mesh_payload(m, counts=(2 ** 40, 20))), "exceed the 32-bit")
    assert "mesh 0 'ico'" in e.detail
    expect_error(tmp_path, stream_file(mesh_payload(m, counts=(2 ** 31, 2 ** 31))),
                 f"need {2 ** 31 * (6 * 4 + 12)} bytes, more than the 69 compressed bytes")
    # within the deflate bound, but the data ends first
    expect_error(tmp_path, stream_file(mesh_payload(m, counts=(12, 400))), "ends after .* triangle indices")
    expect_error(tmp_path, stream_file(mesh_payload(m, counts=(200, 20))),
                 r"ends after 552 bytes, while reading the vertex positions \(needs 2424")
    # more vertices than the faces use: the triangles are read from the wrong place
    expect_error(tmp_path, stream_file(mesh_payload(m, counts=(6, 20))), "face .* refers to vertex|normal")


def test_bad_values(tmp_path):
    m = generate.icosphere(0)
    m.name = "ico"
    bad = MeshData(m.positions, m.faces.copy(), m.normals, None, "ico")
    bad.faces[3, 1] = 12
    expect_error(tmp_path, stream_file(mesh_payload(bad)), "mesh 0 'ico'.*face 3 refers to vertex 12")
    bad = MeshData(m.positions.copy(), m.faces, None, None, "ico")
    bad.positions[7, 2] = np.nan
    expect_error(tmp_path, stream_file(mesh_payload(bad)), "vertex 7 has a non-finite position")
    expect_error(tmp_path, stream_file(struct.pack("<I", 0x1000) + b"x" * 70000), "no terminating NUL")


def test_shape_index_and_dictionary(tmp_path):
    path = tmp_path / "m.serialized"
    write_serialized(path, meshes()[:2])
    good = path.read_bytes()
    with pytest.raises(SceneError, match=r"shape_index 2 is out of range: the dictionary lists 2 mesh\(es\)"):
        read_serialized(path, 2)
    with pytest.raises(SceneError, match="nonnegative"):
        read_serialized(path, -1)
    body = good[:-20]
    expect_error(tmp_path, body + struct.pack("<QQI", 0, 10 ** 9, 2), "offset 1000000000 lies outside", 1)
    expect_error(tmp_path, body + struct.pack("<QQI", 0, 10, 2), "no mesh header at dictionary offset 10", 1)
    expect_error(tmp_path, body + struct.pack("<I", 2 ** 31), "dictionary of 2147483648 meshes", 1)
    expect_error(tmp_path, good[:6], "no end-of-file dictionary", 1)
    # through the shape plugin: a negative index is refused like Mitsuba's
    with pytest.raises(SceneError, match="shape_index"):
        pbr.load_dict({"type": "serialized", "filename": str(path), "shape_index": -1})


def test_scene_errors_name_the_file(tmp_path):
    path = tmp_path / "bad.serialized"
    path.write_bytes(one_mesh_file()[:30])
    xml = tmp_path / "scene.xml"
    xml.write_text('<scene version="3.0.0"><shape type="serialized">'
                   '<string name="filename" value="bad.serialized"/></shape></scene>')
    with pytest.raises(SceneError, match="bad.serialized.*truncated file"):
        pbr.load_file(str(xml))
    with pytest.raises(SceneError, match="not found"):
        pbr.load_dict({"type": "serialized", "filename": str(tmp_path / "missing.serialized")})


@pytest.mark.slow
@pytest.mark.parametrize("version", [3, 4])
def test_every_truncation_and_byte_flip_is_a_scene_error(tmp_path, version):
    """No prefix or single corrupted byte of a two-mesh file gives any other exception."""
    path = tmp_path / "m.serialized"
    two = [generate.icosphere(0), generate.cube()]
    write_serialized(path, two, version)
    good = path.read_bytes()
    rng = np.random.default_rng(version)
    cases = [good[:k] for k in range(len(good))]
    for k in rng.integers(0, len(good), 300):
        data = bytearray(good)
        data[k] ^= 1 << int(rng.integers(8))
        cases.append(bytes(data))
    outcomes = {"error": 0, "loaded": 0}
    for data in cases:
        path.write_bytes(data)
        for index in (0, 1):
            try:
                m = read_serialized(path, index)
            except SceneError as e:
                assert str(path) in str(e)
                outcomes["error"] += 1
            else:
                assert m.face_count in (20, 12)
                outcomes["loaded"] += 1
    assert outcomes["error"] > len(cases)       # most cases break at least one of the two meshes
