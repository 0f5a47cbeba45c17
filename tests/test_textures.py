"""bitmap and checkerboard textures, value by value against Mitsuba's plugins at the same
uv (every filter and wrap mode, raw and sRGB, to_uv, file formats), diffuse with a
texture against Mitsuba's diffuse, and load-time errors.

Tolerance: 1e-5 absolute on values in [0, 1] (2e-5 relative for HDR data). Both sides
interpolate float32 texels with the same Dr.Jit lookup; what differs is the sRGB decode
(exact here, a rational fit in Mitsuba: ≤ 4e-7) and float32 rounding of p = uv·res − ½
for |uv| up to 2.5 (weights off by ≤ 4e-6).
"""
import warnings

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest
from PIL import Image

import pbr
from pbr import jit as jt
from pbr.errors import SceneError
from pbr.frame import Frame
from pbr.image import from_srgb, write_exr
from pbr.interaction import SurfaceInteraction

mi.set_variant("llvm_ad_rgb")

ATOL = 1e-5
N = 2000


def make_si(uv, wi=None):
    """A pbr SurfaceInteraction at uv with the identity shading frame."""
    uv = np.asarray(uv, dtype=np.float32)
    n = uv.shape[1]
    wi = np.tile([[0.0], [0.0], [1.0]], (1, n)) if wi is None else wi
    z = dr.zeros(jt.Array3f, n)
    frame = Frame(jt.Array3f(1, 0, 0) + z, jt.Array3f(0, 1, 0) + z, jt.Array3f(0, 0, 1) + z)
    return SurfaceInteraction(dr.zeros(jt.Float, n), z, frame.n, frame, jt.Array2f(uv[0], uv[1]),
                              frame.s, jt.Array3f(*wi.astype(np.float32)), dr.zeros(jt.UInt32, n),
                              dr.zeros(jt.UInt32, n))


def make_mi_si(uv, wi=None):
    uv = np.asarray(uv, dtype=np.float32)
    si = dr.zeros(mi.SurfaceInteraction3f, uv.shape[1])
    si.uv = mi.Point2f(uv[0], uv[1])
    si.sh_frame = mi.Frame3f(mi.Normal3f(0, 0, 1))
    if wi is not None:
        si.wi = mi.Vector3f(*wi.astype(np.float32))
    return si


@pytest.fixture(scope="module")
def uv():
    """Random uv over several periods (every wrap case), plus texel centres and edges."""
    rng = np.random.default_rng(5)
    u = rng.uniform(-1.5, 2.5, (2, N))
    edges = np.array([[0, 1, 0.5, 1 / 7, 0.5 / 7, 0, 1], [0, 1, 0.5, 0.2, 0.1, 1, 0]])
    return np.concatenate([u, edges], axis=1).astype(np.float32)


@pytest.fixture(scope="module")
def images(tmp_path_factory):
    """Small test images of every supported kind (7×5 so that u and v differ)."""
    d = tmp_path_factory.mktemp("tex")
    rng = np.random.default_rng(2)
    rgb8 = rng.integers(0, 256, (5, 7, 3)).astype(np.uint8)
    files = {"rgb.png": rgb8, "grey.png": rgb8[:, :, 1],
             "rgba.png": np.concatenate([rgb8, rng.integers(0, 256, (5, 7, 1)).astype(np.uint8)], 2),
             "grey16.png": rng.integers(0, 65536, (5, 7)).astype(np.uint16),
             "one.png": rgb8[:1, :1]}
    for name, a in files.items():
        Image.fromarray(a).save(d / name)
    Image.fromarray(rgb8).save(d / "rgb.jpg", quality=95)
    hdr = rng.uniform(0, 4, (5, 7, 3)).astype(np.float32)
    write_exr(d / "linear.exr", hdr)
    mi.Bitmap(hdr).write(str(d / "linear.hdr"))
    return d


def both(d):
    """(pbr texture, Mitsuba texture) from the same dict."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")        # out-of-[0, 1] HDR data warns on both sides
        return pbr.load_dict(d), mi.load_dict(d)


def compare(pt, mt, uv, rtol=0.0):
    si, msi = make_si(uv), make_mi_si(uv)
    p, m = np.array(pt.eval(si)), np.array(mt.eval(msi))
    tol = ATOL + rtol * np.abs(m).max()
    assert np.abs(p - m).max() <= tol, f"eval differs by {np.abs(p - m).max():.3g}"
    p1, m1 = np.array(pt.eval_1(si)), np.array(mt.eval_1(msi))
    assert np.abs(p1 - m1).max() <= tol, f"eval_1 differs by {np.abs(p1 - m1).max():.3g}"
    assert abs(pt.mean() - mt.mean()[0]) <= tol


TO_UV = mi.ScalarTransform4f().translate([0.3, -0.2, 0.7]).rotate([0, 0, 1], 30).scale([2, 3, 4])


@pytest.mark.parametrize("filter_type", ["bilinear", "nearest"])
@pytest.mark.parametrize("wrap_mode", ["repeat", "mirror", "clamp"])
@pytest.mark.parametrize("raw", [False, True])
@pytest.mark.parametrize("name", ["rgb.png", "grey.png"])
def test_bitmap_modes_match_mitsuba(images, uv, name, filter_type, wrap_mode, raw):
    d = {"type": "bitmap", "filename": str(images / name), "filter_type": filter_type,
         "wrap_mode": wrap_mode, "raw": raw}
    compare(*both(d), uv)


@pytest.mark.parametrize("name", ["rgba.png", "grey16.png", "one.png", "rgb.jpg", "linear.exr", "linear.hdr"])
@pytest.mark.parametrize("fmt", ["auto", "variant", "float16"])
def test_bitmap_formats_match_mitsuba(images, uv, name, fmt):
    """Alpha dropped, 16-bit data stored as half, 1×1 padded, JPEG, EXR and RGBE data.
    (format='uint8' of float data is left out: Mitsuba dithers while quantising.)"""
    d = {"type": "bitmap", "filename": str(images / name), "format": fmt}
    compare(*both(d), uv, rtol=2e-5 if name.startswith("linear") else 0.0)


def test_bitmap_to_uv_matches_mitsuba(images, uv):
    d = {"type": "bitmap", "filename": str(images / "rgb.png"), "to_uv": TO_UV}
    compare(*both(d), uv)


@pytest.mark.parametrize("wrap_mode", ["repeat", "clamp"])
@pytest.mark.parametrize("name", ["rgb.png", "grey.png"])
def test_bitmap_gradient_matches_mitsuba(images, uv, name, wrap_mode):
    """eval_1_grad (what bumpmap uses), to_uv included. Relative tolerance 1e-5: the
    gradient is texel differences times the resolution (up to ~20 here)."""
    d = {"type": "bitmap", "filename": str(images / name), "wrap_mode": wrap_mode, "to_uv": TO_UV}
    pt, mt = both(d)
    p = np.array(pt.eval_1_grad(make_si(uv)))
    m = np.array(mt.eval_1_grad(make_mi_si(uv)))
    assert np.abs(p - m).max() <= 1e-5 * np.abs(m).max()


def test_bitmap_texel_centres_are_the_decoded_file(images):
    """Independent of Mitsuba: at texel centres ((i+½)/W, (j+½)/H) bilinear lookup returns
    texel (row j from the top, column i) of the file, sRGB-decoded (IEC 61966-2-1)."""
    a = np.asarray(Image.open(images / "rgb.png"), dtype=np.float64) / 255.0
    h, w = a.shape[:2]
    j, i = np.mgrid[0:h, 0:w]
    uv = np.stack([(i.ravel() + 0.5) / w, (j.ravel() + 0.5) / h])
    t = pbr.load_dict({"type": "bitmap", "filename": str(images / "rgb.png")})
    got = np.array(t.eval(make_si(uv))).T.reshape(h, w, 3)
    assert np.abs(got - from_srgb(a)).max() < 1e-6
    raw = pbr.load_dict({"type": "bitmap", "filename": str(images / "rgb.png"), "raw": True})
    assert np.abs(np.array(raw.eval(make_si(uv))).T.reshape(h, w, 3) - a).max() < 1e-6


@pytest.mark.parametrize("to_uv", [None, TO_UV])
def test_checkerboard_matches_mitsuba(images, uv, to_uv):
    d = {"type": "checkerboard", "color0": {"type": "rgb", "value": [0.9, 0.5, 0.1]},
         "color1": {"type": "bitmap", "filename": str(images / "rgb.png")}}
    if to_uv is not None:
        d["to_uv"] = to_uv
    compare(*both(d), uv)
    compare(*both({"type": "checkerboard"}), uv)      # defaults 0.4 / 0.2


def test_diffuse_with_bitmap_reflectance_matches_mitsuba(images, uv):
    """diffuse.py's texture path: f·cos with a textured reflectance."""
    rng = np.random.default_rng(9)
    wi = rng.normal(size=(3, uv.shape[1]))
    wi[2] = np.abs(wi[2])
    wi /= np.linalg.norm(wi, axis=0)
    wo = np.array(wi[[1, 0, 2]])
    d = {"type": "diffuse", "reflectance": {"type": "bitmap", "filename": str(images / "rgb.png")}}
    pb, mb = both(d)
    p = np.array(pb.eval(pbr.bsdfs.base.BSDFContext(), make_si(uv, wi), jt.Array3f(*wo.astype(np.float32))))
    m = np.array(mb.eval(mi.BSDFContext(), make_mi_si(uv, wi), mi.Vector3f(*wo.astype(np.float32))))
    assert np.abs(p - m).max() <= ATOL


@pytest.mark.parametrize("entry, message", [
    ({"filter_type": "cubic"}, "filter_type"),
    ({"wrap_mode": "wrap"}, "wrap_mode"),
    ({"format": "int8"}, "format"),
    ({"filename": "does_not_exist.png"}, "not found"),
])
def test_bitmap_bad_parameters(images, entry, message):
    d = {"type": "bitmap", "filename": str(images / "rgb.png"), **entry}
    with pytest.raises(SceneError, match=message):
        pbr.load_dict(d)


def test_bitmap_rejects_other_channels(tmp_path):
    write_exr(tmp_path / "uv.exr", np.zeros((2, 2, 2), np.float32), channels=("U", "V"))
    with pytest.raises(SceneError, match="U, V"):
        pbr.load_dict({"type": "bitmap", "filename": str(tmp_path / "uv.exr")})


@pytest.mark.parametrize("name", ["color", "Vertex_color", "", "colour_vertex_"])
def test_mesh_attribute_name_must_have_a_prefix(name):
    """Attribute names start with vertex_ or face_ (Mitsuba's Mesh::add_attribute); Mitsuba's
    texture only checks that the name contains one, and then reads 0 for "colour_vertex_".
    Evaluation is tested in test_mesh_attribute.py."""
    with pytest.raises(SceneError, match="must start with 'vertex_' or 'face_'"):
        pbr.load_dict({"type": "mesh_attribute", "name": name})


def test_mesh_attribute_loads():
    tex = pbr.load_dict({"type": "mesh_attribute", "name": "face_id", "scale": 0.5})
    assert (tex.name, tex.scale) == ("face_id", 0.5)
