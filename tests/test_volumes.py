"""Volumes (constvolume, gridvolume, the volume texture) and .vol files, against Mitsuba 3.9.1."""
import struct

import drjit as dr
import mitsuba as mi
import numpy as np
import pytest

import pbr
from pbr import jit as jt
from pbr.errors import SceneError
from pbr.io.vol import read_vol, write_vol

mi.set_variant("llvm_ad_rgb")

RTOL, ATOL = 2e-5, 2e-6   # float32 lookups of the same texels; to_local rounded differently


class It:
    """The one field volumes read from an interaction."""
    def __init__(self, p):
        self.p = p


def random_points(n=4000, lo=-0.2, hi=1.2, seed=1):
    return np.random.default_rng(seed).uniform(lo, hi, (3, n)).astype(np.float32)


def grid_data(res=(5, 4, 3), channels=1, seed=0):
    """Positive values, different in every cell and channel; shape (z, y, x, c)."""
    x, y, z = res
    rng = np.random.default_rng(seed)
    return rng.uniform(0.1, 2.0, (z, y, x, channels)).astype(np.float32)


def ours_and_theirs(d):
    return pbr.load_dict(d), mi.load_dict(d)


def mi_interaction(p):
    it = dr.zeros(mi.Interaction3f, p.shape[1])
    it.p = mi.Point3f(p)
    return it


def test_vol_roundtrip(tmp_path):
    data = grid_data((6, 5, 4), 3)
    write_vol(tmp_path / "g.vol", data, (-1, 0, 2), (1, 3, 5))
    g = read_vol(tmp_path / "g.vol")
    np.testing.assert_array_equal(g.data, data)
    assert g.size == (6, 5, 4) and g.channel_count == 3
    np.testing.assert_array_equal(g.bbox_min, [-1, 0, 2])
    np.testing.assert_array_equal(g.bbox_max, [1, 3, 5])
    # byte layout: x fastest, channels innermost (Mitsuba's data[((z*yres + y)*xres + x)*c + k])
    raw = (tmp_path / "g.vol").read_bytes()
    assert raw[:4] == b"VOL\x03"
    assert struct.unpack_from("<5i", raw, 4) == (1, 6, 5, 4, 3)
    z, y, x, c = 3, 2, 4, 1
    (v,) = struct.unpack_from("<f", raw, 48 + 4 * (((z * 5 + y) * 6 + x) * 3 + c))
    assert v == data[z, y, x, c]


def test_vol_written_by_pbr_reads_in_mitsuba(tmp_path):
    data = grid_data((4, 3, 2), 1)
    write_vol(tmp_path / "g.vol", data, (0, 0, 0), (2, 1, 1))
    grid = mi.VolumeGrid(str(tmp_path / "g.vol"))
    np.testing.assert_array_equal(np.array(grid).reshape(data.shape), data)
    assert grid.max() == pytest.approx(float(data.max()))


@pytest.mark.parametrize("channels", [1, 3, 6])
@pytest.mark.parametrize("filter_type", ["trilinear", "nearest"])
@pytest.mark.parametrize("wrap_mode", ["clamp", "repeat", "mirror"])
def test_gridvolume_matches_mitsuba(tmp_path, channels, filter_type, wrap_mode):
    data = grid_data((5, 4, 3), channels)
    path = tmp_path / "g.vol"
    write_vol(path, data)
    d = {"type": "gridvolume", "filename": str(path), "filter_type": filter_type, "wrap_mode": wrap_mode}
    ours, theirs = ours_and_theirs(d)
    p = random_points()
    a_it, b_it = It(jt.Array3f(p)), mi_interaction(p)
    np.testing.assert_allclose(ours.eval_1(a_it).numpy(), np.array(theirs.eval_1(b_it)), rtol=RTOL, atol=ATOL)
    if channels in (1, 3):
        np.testing.assert_allclose(ours.eval(a_it).numpy(), np.array(theirs.eval(b_it)), rtol=RTOL, atol=ATOL)
    if channels == 3:
        np.testing.assert_allclose(ours.eval_3(a_it).numpy(), np.array(theirs.eval_3(b_it)), rtol=RTOL, atol=ATOL)
    if channels == 6:
        a6 = np.array([c.numpy() for c in ours.eval_6(a_it)])
        np.testing.assert_allclose(a6, np.array(theirs.eval_6(b_it)), rtol=RTOL, atol=ATOL)
    assert ours.max() == pytest.approx(theirs.max(), rel=1e-7)
    assert ours.resolution() == tuple(theirs.resolution())
    np.testing.assert_allclose(ours.bbox_min, np.array(theirs.bbox().min), atol=1e-7)
    np.testing.assert_allclose(ours.bbox_max, np.array(theirs.bbox().max), atol=1e-7)


def test_gridvolume_cell_centres(tmp_path):
    """Trilinear lookups at cell centres return the stored values; between two centres the mean."""
    data = grid_data((4, 3, 2), 1)
    write_vol(tmp_path / "g.vol", data)
    vol = pbr.load_dict({"type": "gridvolume", "filename": str(tmp_path / "g.vol")})
    z, y, x = np.meshgrid(np.arange(2), np.arange(3), np.arange(4), indexing="ij")
    centres = np.stack([(x.ravel() + 0.5) / 4, (y.ravel() + 0.5) / 3, (z.ravel() + 0.5) / 2])
    np.testing.assert_allclose(vol.eval_1(It(jt.Array3f(centres.astype(np.float32)))).numpy(),
                               data[..., 0].ravel(), rtol=1e-6)
    mid = jt.Array3f(2 / 4, 0.5 / 3, 0.5 / 2)   # halfway between cells x = 1 and x = 2
    assert vol.eval_1(It(mid)).numpy()[0] == pytest.approx(0.5 * (data[0, 0, 1, 0] + data[0, 0, 2, 0]), rel=1e-6)


@pytest.mark.parametrize("use_grid_bbox", [False, True])
def test_gridvolume_bbox_and_to_world(tmp_path, use_grid_bbox):
    data = grid_data((5, 4, 3), 3)
    write_vol(tmp_path / "g.vol", data, (-1.0, 0.5, 2.0), (3.0, 1.5, 2.5))
    to_world = mi.ScalarTransform4f().translate([0.3, -0.2, 0.1]).rotate([0, 0.6, 0.8], 30).scale([2, 1, 0.5])
    d = {"type": "gridvolume", "filename": str(tmp_path / "g.vol"), "use_grid_bbox": use_grid_bbox,
         "to_world": to_world}
    ours, theirs = ours_and_theirs(d)
    np.testing.assert_allclose(ours.bbox_min, np.array(theirs.bbox().min), rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(ours.bbox_max, np.array(theirs.bbox().max), rtol=1e-5, atol=1e-5)
    lo, hi = ours.bbox_min, ours.bbox_max
    p = (lo[:, None] + (hi - lo)[:, None] * random_points()).astype(np.float32)
    np.testing.assert_allclose(ours.eval(It(jt.Array3f(p))).numpy(), np.array(theirs.eval(mi_interaction(p))),
                               rtol=1e-4, atol=1e-4)   # to_local products in float32, in different orders


def test_gridvolume_max_value(tmp_path):
    write_vol(tmp_path / "g.vol", grid_data((3, 3, 3), 1))
    ours, theirs = ours_and_theirs({"type": "gridvolume", "filename": str(tmp_path / "g.vol"), "max_value": 7.5})
    assert ours.max() == theirs.max() == 7.5


def test_constvolume_matches_mitsuba():
    to_world = mi.ScalarTransform4f().translate([1, 2, 3]).scale(2)
    for value in (0.4, {"type": "rgb", "value": [0.2, 0.5, 0.9]}):
        d = {"type": "constvolume", "value": value, "to_world": to_world}
        ours, theirs = ours_and_theirs(d)
        p = random_points(100)
        a = ours.eval(It(jt.Array3f(p))).numpy()
        assert a.shape == (3, p.shape[1])
        np.testing.assert_allclose(a, np.broadcast_to(np.array(theirs.eval(mi_interaction(p))), a.shape), rtol=1e-7)
        a = ours.eval_1(It(jt.Array3f(p))).numpy()
        np.testing.assert_allclose(a, np.broadcast_to(np.array(theirs.eval_1(mi_interaction(p))), a.shape),
                                   rtol=1e-6)
        assert ours.max() == pytest.approx(theirs.max(), rel=1e-7)
        np.testing.assert_allclose(ours.bbox_min, np.array(theirs.bbox().min), atol=1e-6)
        np.testing.assert_allclose(ours.bbox_max, np.array(theirs.bbox().max), atol=1e-6)


def test_volume_texture_matches_mitsuba(tmp_path):
    write_vol(tmp_path / "g.vol", grid_data((5, 4, 3), 3))
    d = {"type": "volume", "volume": {"type": "gridvolume", "filename": str(tmp_path / "g.vol")}}
    ours, theirs = ours_and_theirs(d)
    p = random_points(500)
    si = dr.zeros(mi.SurfaceInteraction3f, p.shape[1])
    si.p = mi.Point3f(p)
    np.testing.assert_allclose(ours.eval(It(jt.Array3f(p))).numpy(), np.array(theirs.eval(si)), rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(ours.eval_1(It(jt.Array3f(p))).numpy(), np.array(theirs.eval_1(si)),
                               rtol=RTOL, atol=ATOL)
    assert ours.max() == pytest.approx(theirs.max(), rel=1e-7)


# --- bad input ---------------------------------------------------------------------------

def _header(magic=b"VOL", version=3, encoding=1, res=(2, 2, 2), channels=1, bbox=(0, 0, 0, 1, 1, 1)):
    return struct.pack("<3sBiiiii6f", magic, version, encoding, *res, channels, *bbox)


BAD_FILES = {
    "magic": (_header(magic=b"VOX") + bytes(32), "not a .vol file"),
    "version": (_header(version=2) + bytes(32), "version 2"),
    "encoding": (_header(encoding=2) + bytes(32), "encoding 2"),
    "channels": (_header(channels=2) + bytes(64), "channel count 2"),
    "resolution": (_header(res=(2, 0, 2)) + bytes(0), "resolution"),
    "bbox": (_header(bbox=(0, 0, 0, 1, 0, 1)) + bytes(32), "bounding box"),
    "truncated_header": (b"VOL\x03\x01\x00", "truncated"),
    "too_short": (_header() + bytes(28), "size mismatch"),
    "too_long": (_header() + bytes(36), "size mismatch"),
    "nan": (_header() + struct.pack("<8f", 1, 1, 1, float("nan"), 1, 1, 1, 1), "NaN"),
}


@pytest.mark.parametrize("case", BAD_FILES)
def test_bad_vol_files_name_the_file_and_element(tmp_path, case):
    content, message = BAD_FILES[case]
    path = tmp_path / f"{case}.vol"
    path.write_bytes(content)
    with pytest.raises(SceneError) as e:
        pbr.load_dict({"type": "gridvolume", "filename": str(path)})
    text = str(e.value)
    assert message in text and str(path) in text and "gridvolume" in text, text


def test_bad_parameters(tmp_path):
    write_vol(tmp_path / "g.vol", grid_data((2, 2, 2), 1))
    with pytest.raises(SceneError, match="filter_type"):
        pbr.load_dict({"type": "gridvolume", "filename": str(tmp_path / "g.vol"), "filter_type": "cubic"})
    with pytest.raises(SceneError, match="not found"):
        pbr.load_dict({"type": "gridvolume", "filename": str(tmp_path / "missing.vol")})
    with pytest.raises(SceneError, match="spatially varying"):
        pbr.load_dict({"type": "constvolume", "value": {"type": "checkerboard"}})


def test_procedural_cloud(tmp_path):
    from pbr.volumes.procedural import cloud
    c = cloud((16, 12, 8), seed=3)
    assert c.shape == (8, 12, 16) and c.dtype == np.float32
    np.testing.assert_array_equal(c, cloud((16, 12, 8), seed=3))       # deterministic
    assert not np.array_equal(c, cloud((16, 12, 8), seed=4))
    assert c.min() == 0 and c.max() == 1 and 0.1 < (c > 0).mean() < 0.6
    write_vol(tmp_path / "cloud.vol", c)
    ours, theirs = ours_and_theirs({"type": "gridvolume", "filename": str(tmp_path / "cloud.vol")})
    p = random_points(1000, 0, 1)
    np.testing.assert_allclose(ours.eval_1(It(jt.Array3f(p))).numpy(), np.array(theirs.eval_1(mi_interaction(p))),
                               rtol=RTOL, atol=ATOL)
