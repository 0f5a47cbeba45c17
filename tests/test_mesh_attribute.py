"""Mesh attributes and the mesh_attribute texture, against Mitsuba 3.9.1.

- PLY properties become the same attributes, with the same values, as Mitsuba's `ply` loader
  makes (`mesh.attribute_buffer`): colours of every integer/float type and spelling, the
  prefix grouping rules, every scalar type's conversion, face properties, in ascii and both
  binary byte orders. Float values must be equal; integers converted by v / max(type) and
  sRGB decoding within 4e-6 relative: Mitsuba decodes with Dr.Jit's rational fit of the
  sRGB curve, off the exact curve (pbr's) by up to 2.8e-6 relative over all 65536 ushort
  values (measured in test_scalar_types_convert_as_mitsuba).
- The texture at ray hits (rays cast straight down at chosen barycentrics of chosen
  triangles of two height-field meshes, plus a sphere and misses) against Mitsuba's texture
  evaluated at Mitsuba's own intersection of the same rays: same shape and triangle, values
  within 2e-6 (Mitsuba recomputes the barycentrics from the hit point by least squares;
  pbr keeps the intersector's).
- Load-time and evaluation errors where Mitsuba's JIT variants read 0.
"""
from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.errors import SceneError
from pbr.frame import Frame
from pbr.interaction import SurfaceInteraction
from pbr.io import MeshData, read_ply, write_ply
from pbr.ray import Ray
from pbr.core import Transform

mi.set_variant("llvm_ad_rgb")

_DTYPE = {"char": "i1", "uchar": "u1", "short": "i2", "ushort": "u2", "int": "i4", "uint": "u4",
          "float": "f4", "double": "f8"}
_STANDARD = {"vertex_positions", "vertex_normals", "vertex_texcoords", "vertex_count", "face_count"}


def write_raw_ply(path, fmt, vertex, faces, face_props=()):
    """A PLY file written independently of pbr's writer.

    vertex, face_props: [(type, name, values)], one value per vertex / face; faces: lists of
    vertex indices (any length, for ascii); fmt: ascii, binary_little_endian or _big_endian.
    """
    n_v = len(vertex[0][2])
    header = ["ply", f"format {fmt} 1.0", f"element vertex {n_v}"]
    header += [f"property {t} {n}" for t, n, _ in vertex]
    header += [f"element face {len(faces)}", "property list uchar int vertex_indices"]
    header += [f"property {t} {n}" for t, n, _ in face_props]
    header = ("\n".join(header) + "\nend_header\n").encode()
    if fmt == "ascii":
        def fmt_value(t, x):
            return repr(float(x)) if t in ("float", "double") else str(int(x))
        lines = [" ".join(fmt_value(t, v[i]) for t, _, v in vertex) for i in range(n_v)]
        lines += [" ".join([str(len(f))] + [str(int(k)) for k in f] +
                           [fmt_value(t, v[j]) for t, _, v in face_props]) for j, f in enumerate(faces)]
        body = ("\n".join(lines) + "\n").encode()
    else:
        order = "<" if fmt == "binary_little_endian" else ">"
        rec = np.empty(n_v, np.dtype([(n, order + _DTYPE[t]) for t, n, _ in vertex]))
        for t, n, v in vertex:
            rec[n] = v
        body = rec.tobytes()
        for j, f in enumerate(faces):
            body += np.uint8(len(f)).tobytes() + np.asarray(f, order + "i4").tobytes()
            body += b"".join(np.asarray(v[j], order + _DTYPE[t]).tobytes() for t, _, v in face_props)
    with open(path, "wb") as out:
        out.write(header + body)


def height_field(n, seed):
    """An n x n grid over [0, 1]^2 at z = 0.1 sin(3x + 2y) (single-valued: a ray straight
    down meets it once), two counter-clockwise triangles per cell."""
    x, y = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n), indexing="xy")
    p = np.stack([x.ravel(), y.ravel(), 0.1 * np.sin(3 * x.ravel() + 2 * y.ravel())], axis=1)
    i = np.arange(n * n).reshape(n, n)
    a, b, c, d = i[:-1, :-1].ravel(), i[:-1, 1:].ravel(), i[1:, :-1].ravel(), i[1:, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)])
    faces = faces[np.random.default_rng(seed).permutation(len(faces))]
    return p, faces


def mitsuba_attributes(path) -> dict[str, np.ndarray]:
    """Mitsuba's mesh attributes of a PLY file, as (rows, components) arrays."""
    mesh = mi.load_dict({"type": "ply", "filename": str(path)})
    out = {}
    for key in mi.traverse(mesh).keys():
        if key.startswith(("vertex_", "face_")) and key not in _STANDARD:
            rows = mesh.vertex_count() if key.startswith("vertex_") else mesh.face_count()
            out[key] = np.array(mesh.attribute_buffer(key)).reshape(rows, -1)
    return out


SRGB_FIT_RTOL = 4e-6    # Mitsuba's sRGB fit vs the exact decode (module docstring)


def assert_same_attributes(path, expected_names, converted=()):
    """pbr's and Mitsuba's attributes of `path` are `expected_names`, with equal values
    (within SRGB_FIT_RTOL for the `converted` ones, from integer properties but uchar)."""
    ours = read_ply(path).attributes
    theirs = mitsuba_attributes(path)
    assert sorted(ours) == sorted(theirs) == sorted(expected_names)
    for key in theirs:
        assert ours[key].shape == theirs[key].shape, key
        rtol = SRGB_FIT_RTOL if key in converted else 0
        np.testing.assert_allclose(ours[key], theirs[key], rtol=rtol, atol=0, err_msg=key)
    return ours


def random_values(rng, t, n):
    if t in ("float", "double"):
        return rng.uniform(-2, 2, n)
    info = np.iinfo(_DTYPE[t])
    return rng.integers(info.min, info.max, n, endpoint=True)


# ------------------------------------------------------------------------ reading

@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
@pytest.mark.parametrize("ctype", ["uchar", "ushort", "float"])
@pytest.mark.parametrize("names", [("r", "g", "b"), ("red", "green", "blue"), ("red", "green", "blue", "alpha")])
def test_colours_and_face_attributes_read_as_mitsuba(tmp_path, fmt, ctype, names):
    rng = np.random.default_rng(len(fmt) + len(ctype) + len(names))
    p, faces = height_field(5, 1)
    colour = np.stack([rng.uniform(0, 1, len(p)) if ctype == "float" else random_values(rng, ctype, len(p))
                       for _ in names], axis=1)
    vertex = [("float", c, p[:, k]) for k, c in enumerate("xyz")]
    vertex += [(ctype, name, colour[:, k]) for k, name in enumerate(names)]
    vertex += [("float", "quality", rng.uniform(0, 1, len(p))), ("short", "w_x", random_values(rng, "short", len(p)))]
    face_props = [("float", "id_x", rng.uniform(0, 1, len(faces)))]
    face_props += [("uchar", f"k_{c}", random_values(rng, "uchar", len(faces))) for c in "rgb"]
    write_raw_ply(tmp_path / "m.ply", fmt, vertex, faces, face_props)
    ours = assert_same_attributes(tmp_path / "m.ply", ["vertex_color", "vertex_w", "face_id", "face_k_color"],
                                  converted={"vertex_w"} | ({"vertex_color"} if ctype == "ushort" else set()))
    assert ours["vertex_color"].shape == (len(p), len(names))
    if ctype != "ushort":     # floats as they are; uchar unscaled, as Mitsuba 3.9.1 reads it
        np.testing.assert_array_equal(ours["vertex_color"], colour.astype(np.float32))


def test_property_grouping_as_mitsuba(tmp_path):
    """Mitsuba's rules: one-letter suffixes x y z w / r g b a / 0 1 2 3 / 1 2 3 4 from the
    start, groups of 1 or 3, `_color` for r g b a, and what is ignored."""
    rng = np.random.default_rng(3)
    p, faces = height_field(3, 2)
    names = ["quality",              # no suffix: ignored
             "a_x", "a_y", "a_z",    # vertex_a (3)
             "b_0",                  # vertex_b (1)
             "my_value",             # long suffix: ignored
             "c_1", "c_2",           # two components: ignored
             "d_r", "d_g", "d_b",    # vertex_d_color (3)
             "e_y",                  # cannot start a group: ignored
             "f_1",                  # vertex_f (1)
             "a_w"]                  # prefix seen before: ignored
    vertex = [("float", c, p[:, k]) for k, c in enumerate("xyz")]
    vertex += [("float", n, rng.uniform(0, 1, len(p))) for n in names]
    face_props = [("float", "g_x", rng.uniform(0, 1, len(faces))), ("int", "h_0", random_values(rng, "int", len(faces))),
                  ("int", "h_1", random_values(rng, "int", len(faces))), ("int", "h_2", random_values(rng, "int", len(faces)))]
    write_raw_ply(tmp_path / "g.ply", "ascii", vertex, faces, face_props)
    assert_same_attributes(tmp_path / "g.ply", ["vertex_a", "vertex_b", "vertex_d_color", "vertex_f",
                                                "face_g", "face_h"], converted={"face_h"})
    # a broken sequence drops its group (last in the file: Mitsuba also drops the property after it)
    vertex = [("float", c, p[:, k]) for k, c in enumerate("xyz")]
    vertex += [("float", n, rng.uniform(0, 1, len(p))) for n in ("s_r", "s_g", "s_b", "t_x", "t_z")]
    write_raw_ply(tmp_path / "b.ply", "binary_little_endian", vertex, faces)
    assert_same_attributes(tmp_path / "b.ply", ["vertex_s_color"])


def test_scalar_types_convert_as_mitsuba(tmp_path):
    """float/double as they are, uchar unscaled, other integers v / max(type) then sRGB-decoded."""
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float)
    extremes = {"char": [-128, -127, 5, 127], "uchar": [0, 1, 200, 255], "short": [-32768, -1, 20000, 32767],
                "ushort": [0, 1000, 40000, 65535], "int": [-2**31, -5, 1_500_000_000, 2**31 - 1],
                "uint": [0, 1, 3_000_000_000, 2**32 - 1], "float": [0.25, -3, 1e10, 7], "double": [0.5, -1e-3, 2, 1e30]}
    vertex = [("float", c, p[:, k]) for k, c in enumerate("xyz")]
    vertex += [(t, f"{t}_x", np.array(v)) for t, v in extremes.items()]
    for fmt in ("ascii", "binary_big_endian"):
        write_raw_ply(tmp_path / "t.ply", fmt, vertex, [[0, 1, 2], [1, 3, 2]])
        ours = assert_same_attributes(tmp_path / "t.ply", [f"vertex_{t}" for t in extremes],
                                      converted={f"vertex_{t}" for t in ("char", "short", "ushort", "int", "uint")})
        np.testing.assert_allclose(ours["vertex_ushort"][:, 0],
                                   [0, 1000 / 65535 / 12.92, ((40000 / 65535 + 0.055) / 1.055) ** 2.4, 1], rtol=1e-7)
        np.testing.assert_allclose(ours["vertex_char"][:, 0], [-128 / 127 / 12.92, -1 / 12.92,
                                                               5 / 127 / 12.92, 1], rtol=1e-7)
        np.testing.assert_array_equal(ours["vertex_uchar"][:, 0], [0, 1, 200, 255])
    # every ushort value: the bound SRGB_FIT_RTOL rests on
    v = np.arange(65536)
    vertex = [("float", "x", v * 1.0), ("float", "y", v * 0.0), ("float", "z", v * 0.0), ("ushort", "w_x", v)]
    write_raw_ply(tmp_path / "u.ply", "binary_little_endian", vertex, [[0, 1, 2]])
    ours = assert_same_attributes(tmp_path / "u.ply", ["vertex_w"], converted={"vertex_w"})["vertex_w"][:, 0]
    theirs = mitsuba_attributes(tmp_path / "u.ply")["vertex_w"][:, 0]
    assert 1e-6 < np.max(np.abs(ours - theirs) / np.maximum(theirs, 1e-30)) < SRGB_FIT_RTOL


def test_polygon_face_attribute_goes_to_each_triangle(tmp_path):
    p = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0]], float)
    vertex = [("float", c, p[:, k]) for k, c in enumerate("xyz")]
    write_raw_ply(tmp_path / "q.ply", "ascii", vertex, [[0, 1, 2, 3], [1, 4, 2]],
                  [("float", "id_x", np.array([0.25, 0.75]))])
    mesh = read_ply(tmp_path / "q.ply")
    np.testing.assert_array_equal(mesh.faces, [[0, 1, 2], [0, 2, 3], [1, 4, 2]])
    np.testing.assert_array_equal(mesh.attributes["face_id"][:, 0], [0.25, 0.25, 0.75])


def test_write_ply_round_trip(tmp_path):
    rng = np.random.default_rng(4)
    p, faces = height_field(4, 3)
    attributes = {"vertex_color": rng.uniform(0, 1, (len(p), 3)), "vertex_w": rng.uniform(0, 1, (len(p), 1)),
                  "vertex_albedo_color": rng.uniform(0, 1, (len(p), 3)), "vertex_rgba_color": None,
                  "face_id": rng.uniform(0, 1, (len(faces), 1)), "face_n": rng.normal(size=(len(faces), 3))}
    attributes["vertex_rgba_color"] = rng.uniform(0, 1, (len(p), 1))
    attributes = {k: v.astype(np.float32) for k, v in attributes.items()}
    mesh = MeshData(p.astype(np.float32), faces.astype(np.uint32), None, None, "grid", attributes)
    write_ply(tmp_path / "w.ply", mesh)
    back = assert_same_attributes(tmp_path / "w.ply", list(attributes))
    for key, values in attributes.items():
        np.testing.assert_array_equal(back[key], values)


@pytest.mark.parametrize("key, dim", [("vertex_uv", 2), ("vertex_t_color", 4), ("face_q", 4)])
def test_write_ply_rejects_attributes_mitsuba_cannot_read_back(tmp_path, key, dim):
    p, faces = height_field(2, 0)
    rows = len(p) if key.startswith("vertex_") else len(faces)
    mesh = MeshData(p.astype(np.float32), faces.astype(np.uint32), None, None, "grid",
                    {key: np.zeros((rows, dim), np.float32)})
    with pytest.raises(SceneError, match=f"{key}.*{dim} components"):
        write_ply(tmp_path / "x.ply", mesh)


@pytest.mark.parametrize("key, shape, message", [
    ("color", (4, 3), "must start with 'vertex_' or 'face_'"),
    ("vertex_color", (3, 3), "has 3 rows but there are 4 vertices"),
    ("face_id", (4, 1), "has 4 rows but there are 2 faces"),
    ("vertex_big", (4, 5), "5 components"),
])
def test_meshdata_checks_attributes(key, shape, message):
    p = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    mesh = MeshData(p, np.array([[0, 1, 2], [0, 2, 3]], np.uint32), None, None, "quad",
                    {key: np.zeros(shape, np.float32)})
    with pytest.raises(SceneError, match=message):
        mesh.validate()


# ------------------------------------------------------------------- the texture

def attribute_meshes(tmp_path):
    """Two height-field PLY meshes (5x5 and 7x7 vertices) with vertex_color, vertex_w,
    face_id and face_k_color (uchar, unscaled as in Mitsuba)."""
    paths = []
    for n, seed in ((5, 10), (7, 11)):
        rng = np.random.default_rng(seed)
        p, faces = height_field(n, seed)
        vertex = [("float", c, p[:, k]) for k, c in enumerate("xyz")]
        vertex += [("float", c, rng.uniform(0, 1, len(p))) for c in "rgb"]
        vertex += [("float", "w_x", rng.uniform(0, 1, len(p)))]
        face_props = [("float", "id_x", rng.uniform(0, 1, len(faces)))]
        face_props += [("uchar", f"k_{c}", random_values(rng, "uchar", len(faces))) for c in "rgb"]
        paths.append(tmp_path / f"m{n}.ply")
        write_raw_ply(paths[-1], "binary_little_endian", vertex, faces, face_props)
    return paths


def tex(name, scale=1.0):
    return {"type": "mesh_attribute", "name": name, "scale": scale}


# Shared by both meshes (a ref): reads all four attributes, nested two levels deep.
READER = {"type": "blendbsdf", "weight": tex("face_id"),
          "bsdf0": {"type": "diffuse", "reflectance": tex("vertex_color")},
          "bsdf1": {"type": "blendbsdf", "weight": tex("vertex_w"),
                    "bsdf0": {"type": "diffuse", "reflectance": tex("face_k_color", 1 / 255)},
                    "bsdf1": {"type": "twosided", "bsdf": {"type": "diffuse"}}}}
OFFSETS = ([0, 0, 0], [2, 0, 0.3])


def scenes(paths):
    """The same geometry in pbr (mesh_attribute BSDFs) and Mitsuba (plain diffuse)."""
    def shapes(lib, bsdf):
        def translate(v):
            return mi.ScalarTransform4f().translate(v) if lib is mi else Transform.translate(v)
        d = {f"mesh{i}": {"type": "ply", "filename": str(path), "to_world": translate(OFFSETS[i]),
                          "bsdf": bsdf(i)} for i, path in enumerate(paths)}
        d["ball"] = {"type": "sphere", "center": [5, 0.5, 0], "radius": 0.5}
        return d
    ours = pbr.load_dict({"type": "scene", "reader": READER,
                          **shapes(pbr, lambda i: {"type": "ref", "id": "reader"})})
    theirs = mi.load_dict({"type": "scene", **shapes(mi, lambda i: {"type": "diffuse"})})
    return ours, theirs


def hit_rays(paths, n_per_mesh=400, seed=7):
    """Rays straight down onto chosen triangles at chosen barycentrics (b0, b1, b2 >= 0.02),
    then onto the sphere and past everything; returns (o, expected shape, triangle)."""
    rng = np.random.default_rng(seed)
    origins, shapes, prims = [], [], []
    for i, path in enumerate(paths):
        mesh = read_ply(path)
        f = rng.integers(0, mesh.face_count, n_per_mesh)
        b = rng.dirichlet([2, 2, 2], n_per_mesh) * 0.94 + 0.02
        corners = mesh.positions.astype(np.float64)[mesh.faces[f]]           # (n, 3, 3)
        p = np.einsum("nk,nkj->nj", b, corners) + OFFSETS[i]
        origins.append(p + [0, 0, 2])
        shapes.append(np.full(n_per_mesh, i))
        prims.append(f)
    origins.append(np.array([[5, 0.5, 2], [5.1, 0.4, 2], [8, 8, 2]]))
    shapes.append([2, 2, -1])
    prims.append([0, 0, -1])
    return np.concatenate(origins), np.concatenate(shapes), np.concatenate(prims)


def test_texture_matches_mitsuba_at_hits(tmp_path):
    paths = attribute_meshes(tmp_path)
    ours, theirs = scenes(paths)
    o, shape, prim = hit_rays(paths)
    n = len(o)
    o32 = o.astype(np.float32)
    si = ours.ray_intersect(Ray(jt.Array3f(*o32.T), jt.Array3f(0, 0, -1) + dr.zeros(jt.Array3f, n),
                                dr.full(jt.Float, dr.largest(jt.Float), n)))
    mi_si = theirs.ray_intersect(mi.Ray3f(mi.Point3f(*o32.T), mi.Vector3f(0, 0, -1)))

    ours_shape = si.shape.numpy().astype(np.int64)
    ours_shape[ours_shape == 0xFFFFFFFF] = -1
    np.testing.assert_array_equal(ours_shape, shape)
    on_mesh = shape >= 0
    on_mesh[shape == 2] = False
    np.testing.assert_array_equal(si.prim.numpy()[on_mesh], prim[on_mesh])      # within its mesh
    np.testing.assert_array_equal(np.array(mi_si.prim_index)[on_mesh], prim[on_mesh])
    np.testing.assert_array_equal(np.array(mi_si.is_valid()), shape >= 0)

    cases = [("vertex_color", 1.0, "eval"), ("vertex_color", 0.5, "eval_3"), ("vertex_w", 2.0, "eval"),
             ("vertex_w", 1.0, "eval_1"), ("face_id", 1.0, "eval_1"), ("face_id", 3.0, "eval"),
             ("face_k_color", 1 / 255, "eval"), ("face_k_color", 1.0, "eval_3")]
    for name, scale, method in cases:
        a = getattr(pbr.load_dict(tex(name, scale)), method)(si)
        b = getattr(mi.load_dict(tex(name, scale)), method)(mi_si)
        a = np.array(a.numpy() if method == "eval_1" else [c.numpy() for c in a]).reshape(-1, n)
        b = np.array(b).reshape(-1, n)
        assert np.abs(b[:, on_mesh]).max() > 0.1 * scale, (name, method)   # the values are real data
        np.testing.assert_allclose(a, b, rtol=2e-6, atol=2e-6 * scale, err_msg=f"{name} {method}")
        assert not a[:, ~on_mesh].any()                                    # sphere and miss: 0, as Mitsuba


def test_rendered_interaction_values(tmp_path):
    """The BSDF sees the interpolated colour: diffuse albedo = vertex colour at the hit."""
    paths = attribute_meshes(tmp_path)
    ours, theirs = scenes(paths)
    o, shape, _ = hit_rays(paths, n_per_mesh=50)
    keep = shape == 0
    o32 = o[keep].astype(np.float32)
    n = len(o32)
    plain = pbr.load_dict({"type": "scene", "m": {"type": "ply", "filename": str(paths[0]),
                                                  "bsdf": {"type": "diffuse", "reflectance": tex("vertex_color")}}})
    ray = Ray(jt.Array3f(*o32.T), jt.Array3f(0, 0, -1) + dr.zeros(jt.Array3f, n), dr.full(jt.Float, 10.0, n))
    si = plain.ray_intersect(ray)
    albedo = np.array([c.numpy() for c in plain.bsdf_albedo(si, si.is_valid())])
    mi_si = theirs.ray_intersect(mi.Ray3f(mi.Point3f(*o32.T), mi.Vector3f(0, 0, -1)))
    expected = np.array(mi.load_dict(tex("vertex_color")).eval(mi_si))
    np.testing.assert_allclose(albedo, expected, rtol=2e-6, atol=2e-6)


# ------------------------------------------------------------------------- errors

def one_mesh(path, bsdf, **extra):
    return {"type": "scene", "m": {"type": "ply", "filename": str(path), "bsdf": bsdf}, **extra}


def test_shape_without_the_attribute_is_an_error(tmp_path):
    path = attribute_meshes(tmp_path)[0]
    with pytest.raises(SceneError, match=r"no attribute 'vertex_normal'.*its attributes: face_id, "
                                         r"face_k_color, vertex_color, vertex_w"):
        pbr.load_dict(one_mesh(path, {"type": "diffuse", "reflectance": tex("vertex_normal")}))
    nested = {"type": "twosided", "bsdf": {"type": "roughconductor", "alpha": tex("face_alpha")}}
    with pytest.raises(SceneError, match="no attribute 'face_alpha'"):
        pbr.load_dict(one_mesh(path, nested))
    with pytest.raises(SceneError, match="a sphere, which has no mesh attributes"):
        pbr.load_dict({"type": "scene", "s": {"type": "sphere", "bsdf": {"type": "diffuse",
                                                                          "reflectance": tex("vertex_color")}}})
    with pytest.raises(SceneError, match="its attributes: none"):
        pbr.load_dict({"type": "scene", "r": {"type": "rectangle", "bsdf": {"type": "diffuse",
                                                                             "reflectance": tex("face_id")}}})


def test_unusable_attributes_are_errors(tmp_path):
    p, faces = height_field(3, 0)
    vertex = [("float", c, p[:, k]) for k, c in enumerate("xyz")]
    rgba = vertex + [("float", c, np.full(len(p), 0.5)) for c in ("r", "g", "b", "a")]
    write_raw_ply(tmp_path / "rgba.ply", "ascii", rgba, faces)
    with pytest.raises(SceneError, match="'vertex_color' must have 1 or 3 components.*rgba.ply': 4"):
        pbr.load_dict(one_mesh(tmp_path / "rgba.ply", {"type": "diffuse", "reflectance": tex("vertex_color")}))

    grey = vertex + [("float", "color_x", np.full(len(p), 0.5))]
    write_raw_ply(tmp_path / "grey.ply", "ascii", grey, faces)
    rgb = vertex + [("float", c, np.full(len(p), 0.5)) for c in "rgb"]
    write_raw_ply(tmp_path / "rgb.ply", "ascii", rgb, faces)
    bsdf = {"type": "diffuse", "reflectance": tex("vertex_color")}
    with pytest.raises(SceneError, match="the same on every mesh"):
        pbr.load_dict({"type": "scene", "bsdf": {**bsdf, "id": "b"},
                       "a": {"type": "ply", "filename": str(tmp_path / "grey.ply"), "bsdf": {"type": "ref", "id": "b"}},
                       "c": {"type": "ply", "filename": str(tmp_path / "rgb.ply"), "bsdf": {"type": "ref", "id": "b"}}})

    nan = vertex + [("float", "w_x", np.where(np.arange(len(p)) == 4, np.nan, 0.5))]
    write_raw_ply(tmp_path / "nan.ply", "ascii", nan, faces)
    read_ply(tmp_path / "nan.ply")       # unused data may be anything
    with pytest.raises(SceneError, match="vertex 4 has a non-finite 'vertex_w'"):
        pbr.load_dict(one_mesh(tmp_path / "nan.ply", {"type": "diffuse", "reflectance": tex("vertex_w")}))


def test_wrong_component_count_at_evaluation(tmp_path):
    path = attribute_meshes(tmp_path)[0]
    scene = pbr.load_dict(one_mesh(path, {"type": "blendbsdf", "weight": tex("vertex_color"),
                                          "bsdf0": {"type": "diffuse"}, "bsdf1": {"type": "diffuse"}}))
    ray = Ray(jt.Array3f(0.5, 0.5, 2), jt.Array3f(0, 0, -1), jt.Float(10))
    si = scene.ray_intersect(ray)
    with pytest.raises(SceneError, match="'vertex_color' has 3 component.*as a scalar"):
        pbr.load_dict(tex("vertex_color")).eval_1(si)
    with pytest.raises(SceneError, match="no shape's BSDF declares a mesh_attribute texture"):
        pbr.load_dict(tex("face_id")).eval(si)
    z = dr.zeros(jt.Array3f, 1)
    bare = SurfaceInteraction(dr.zeros(jt.Float, 1), z, z, Frame(z, z, z), dr.zeros(jt.Array2f, 1), z, z,
                              dr.zeros(jt.UInt32, 1), dr.zeros(jt.UInt32, 1))
    with pytest.raises(ValueError, match="comes from no scene intersection"):
        pbr.load_dict(tex("vertex_color")).eval(bare)
