"""More plugins in pbr's spectral and mono modes (docs/spectral.md), value by value against
Mitsuba 3.9.1's scalar_spectral and llvm_ad_mono variants: the combinators (mask, blendbsdf,
null, normalmap, bumpmap), mesh_attribute, the regular and irregular spectrum plugins and
spectra read from .spd files, and the spot light's texture; and the refusals where Mitsuba's
variants cannot evaluate a plugin. The reference scenes of these plugins (bsdf_combinators,
bsdf_normalmap, bsdf_bumpmap, emitter_spot_texture, tex_mesh_attribute in tests/data/modes)
are judged by tests/test_spectral_mode.py's image tests."""
import math
import types

import pbr  # noqa: I001  (first: it picks Dr.Jit's LLVM library)
import drjit as dr
import numpy as np
import pytest

from pbr import jit as jt
from pbr.bsdfs.base import BSDFContext
from pbr.errors import SceneError
from pbr.frame import Frame
from pbr.image import Image, write_exr
from pbr.interaction import SurfaceInteraction
from spectral_mitsuba import array4, lanes
from test_spectral_mode import ATOL, RTOL, check_sampled_weight, mitsuba_eval, pbr_eval, variant, wavelengths

WI = (0.3, 0.2, float(np.sqrt(1 - 0.13)))
WO = (-0.4, 0.1, float(np.sqrt(1 - 0.17)))


# -- spectrum plugins ------------------------------------------------------------------------

PLUGIN_SPECTRA = [
    {"type": "regular", "wavelength_min": 400.0, "wavelength_max": 700.0, "values": "0.1, 0.9, 0.4, 0.7"},
    {"type": "regular", "wavelength_min": 355.5, "wavelength_max": 842.25, "values": "2, 0.5, 1, 3, 0.25, 1.5, 0.75"},
    {"type": "irregular", "wavelengths": "380, 455.5, 610, 700, 790", "values": "0.1, 0.8, 0.3, 0.65, 0.2"},
    {"type": "irregular", "wavelengths": "300, 900", "values": "0.2, 0.9"},
]


@pytest.mark.parametrize("spec", PLUGIN_SPECTRA, ids=["regular", "regular-wide", "irregular", "irregular-wide"])
def test_spectrum_plugins_match_mitsuba_spectral(spec):
    """The regular and irregular plugins: linear between their samples, 0 outside, and their
    means (integral over the range / its width), against Mitsuba's scalar_spectral."""
    wl = wavelengths()
    with variant("scalar_spectral") as mi:
        theirs, theirs_mean = mitsuba_eval(mi, spec, wl), mi.load_dict(spec).mean()
    texture = pbr.load_dict(spec, mode="spectral")
    np.testing.assert_allclose(pbr_eval(texture, wl), theirs, rtol=RTOL, atol=1e-7)
    np.testing.assert_allclose(texture.mean(), theirs_mean, rtol=1e-6)


@pytest.mark.parametrize("spec", PLUGIN_SPECTRA[::2], ids=["regular", "irregular"])
def test_spectrum_plugins_are_refused_in_mono(spec):
    """Mitsuba's mono variants cannot evaluate them (NotImplementedError): refused at load."""
    with variant("llvm_ad_mono") as mi, pytest.raises(RuntimeError, match="not implemented"):
        mi.load_dict(spec).eval(dr.zeros(mi.SurfaceInteraction3f, 1))
    with pytest.raises(SceneError, match=f"plugin '{spec['type']}' is not yet supported in mono mode"):
        pbr.load_dict(spec, mode="mono")


def test_spectrum_plugin_as_a_reflectance_and_a_radiance():
    """A regular spectrum given as a BSDF's reflectance and an area light's radiance is used
    as is (no D65 factor, no upsampling), as Mitsuba's."""
    regular = PLUGIN_SPECTRA[0]
    wl = wavelengths(16)
    diffuse = pbr.load_dict({"type": "diffuse", "reflectance": regular}, mode="spectral")
    np.testing.assert_allclose(pbr_eval(diffuse.reflectance, wl), pbr_eval(pbr.load_dict(regular, mode="spectral"), wl))
    light = pbr.load_dict({"type": "area", "radiance": PLUGIN_SPECTRA[2]}, mode="spectral")
    with variant("scalar_spectral") as mi:
        theirs = mitsuba_eval(mi, PLUGIN_SPECTRA[2], wl)
    np.testing.assert_allclose(pbr_eval(light.radiance, wl), theirs, rtol=RTOL, atol=1e-7)


@pytest.mark.parametrize("regular", [True, False], ids=["evenly-spaced", "uneven"])
def test_spectrum_file_matches_mitsuba(tmp_path, regular):
    """``<spectrum name="reflectance" filename="x.spd"/>``: Mitsuba's regular (evenly spaced) or
    irregular spectrum of the file's pairs in spectral mode, the luminance of its colour in
    mono mode."""
    w = np.linspace(380, 780, 9) if regular else np.array([360, 410, 480, 500, 620, 700, 830])
    v = np.random.default_rng(4).uniform(0.05, 0.95, w.size)
    spd = tmp_path / "r.spd"
    spd.write_text("# wavelength value\n" + "".join(f"{a:g} {b:.6f}\n" for a, b in zip(w, v)))
    xml = tmp_path / "bsdf.xml"
    xml.write_text(f'<bsdf version="3.0.0" type="diffuse"><spectrum name="reflectance" filename="{spd}"/></bsdf>\n')
    wl = wavelengths()
    si = types.SimpleNamespace(wavelengths=array4(wl))
    with variant("scalar_spectral") as mi:
        bsdf = mi.load_file(str(xml))
        msi = mi.SurfaceInteraction3f()
        theirs = []
        for row in wl:
            msi.wavelengths = mi.Spectrum(*map(float, row))
            theirs.append(list(bsdf.eval_diffuse_reflectance(msi)))
    ours = np.broadcast_to(lanes(pbr.load_file(xml, mode="spectral").reflectance.eval(si)), wl.shape)
    # an evenly spaced file: Mitsuba's regular spectrum rounds t otherwise (a few ulps)
    np.testing.assert_allclose(ours, np.array(theirs, np.float32), rtol=4e-6, atol=1e-7)
    with variant("llvm_ad_mono") as mi:
        mono = float(np.array(mi.load_file(str(xml)).eval_diffuse_reflectance(dr.zeros(mi.SurfaceInteraction3f, 1))[0])[0])
    np.testing.assert_allclose(float(pbr.load_file(xml, mode="mono").reflectance.eval(None).x[0]), mono, rtol=1e-6)


# -- combinators -------------------------------------------------------------------------------

RED = {"type": "rgb", "value": [0.8, 0.2, 0.1]}
COMBINATORS = [
    {"type": "mask", "opacity": 0.35, "bsdf": {"type": "diffuse", "reflectance": RED}},
    {"type": "blendbsdf", "weight": 0.3,
     "bsdf_0": {"type": "diffuse", "reflectance": RED},
     "bsdf_1": {"type": "roughconductor", "material": "Cu", "alpha": 0.25}},
    {"type": "blendbsdf", "weight": 0.6,
     "bsdf_0": {"type": "conductor", "material": "Au"},
     "bsdf_1": {"type": "plastic", "diffuse_reflectance": {"type": "rgb", "value": [0.1, 0.5, 0.7]}}},
    {"type": "null"},
]
COMBINATOR_IDS = ["mask", "blend-diffuse-Cu", "blend-Au-plastic", "null"]


@pytest.mark.parametrize("spec", COMBINATORS, ids=COMBINATOR_IDS)
@pytest.mark.parametrize("sample1", [0.1, 0.8], ids=["first", "second"])
def test_combinators_sample_as_mitsuba(spec, sample1):
    """A combinator's sampled weight at 4 wavelengths (its lobe choice by sample1), against
    Mitsuba's BSDF::sample in scalar_spectral."""
    check_sampled_weight(spec, sample1)


def _mitsuba_eval_bsdf(mi, spec, wl, si_setup=None):
    bsdf = mi.load_dict(spec)
    si = mi.SurfaceInteraction3f()
    si.wi = mi.Vector3f(*WI)
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    if si_setup is not None:
        si_setup(mi, si)
    out = []
    for w in np.asarray(wl).reshape(-1, 4 if mi.is_spectral else 1):
        if mi.is_spectral:
            si.wavelengths = mi.Spectrum(*map(float, w))
        value = bsdf.eval(mi.BSDFContext(), si, mi.Vector3f(*WO))
        out.append(np.ravel(np.array(value, np.float32)))
    return np.array(out, np.float32)


@pytest.mark.parametrize("spec", COMBINATORS[:3], ids=COMBINATOR_IDS[:3])
def test_combinators_eval_as_mitsuba(spec):
    """BSDF::eval (f·cos θo) at 4 wavelengths (spectral) and in mono mode."""
    _check_eval(spec)


def _check_eval(spec, rtol=2e-6):
    """spec's BSDF::eval at 32 × 4 wavelengths (scalar_spectral) and in llvm_ad_mono."""
    wl = wavelengths(32)
    with variant("scalar_spectral") as mi:
        theirs = _mitsuba_eval_bsdf(mi, spec, wl)
    si = types.SimpleNamespace(wi=jt.Array3f(*WI), wavelengths=array4(wl), uv=jt.Array2f(0, 0))
    assert theirs.min() > 0
    ours = pbr.load_dict(spec, mode="spectral").eval(BSDFContext(), si, jt.Array3f(*WO))
    np.testing.assert_allclose(np.broadcast_to(lanes(ours), wl.shape), theirs, rtol=rtol, atol=5e-7)
    with variant("llvm_ad_mono") as mi:
        theirs = _mitsuba_eval_bsdf(mi, spec, [[0.0]])
    si = types.SimpleNamespace(wi=jt.Array3f(*WI), wavelengths=None, uv=jt.Array2f(0, 0))
    ours = pbr.load_dict(spec, mode="mono").eval(BSDFContext(), si, jt.Array3f(*WO))
    assert type(ours) is jt.Array1f
    np.testing.assert_allclose(float(ours.x[0]), theirs.ravel()[0], rtol=rtol, atol=1e-7)


# -- normal and bump maps -------------------------------------------------------------------

def _interaction(uv, wl):
    """A pbr SurfaceInteraction on the z = 0 plane, shading frame = world, at uv."""
    n = len(uv)
    z = dr.zeros(jt.Float, n)
    frame = Frame(jt.Array3f(1.0 + z, z, z), jt.Array3f(z, 1.0 + z, z), jt.Array3f(z, z, 1.0 + z))
    return SurfaceInteraction(z, jt.Array3f(z, z, z), jt.Array3f(z, z, 1.0 + z), frame, jt.vec2(uv),
                              jt.Array3f(1.0 + z, z, z), jt.Array3f(*(c + z for c in WI)),
                              dr.zeros(jt.UInt32, n), dr.zeros(jt.UInt32, n), dp_dv=jt.Array3f(z, 1.0 + z, z),
                              wavelengths=None if wl is None else array4(wl))


def _perturbed_spec(path, kind):
    nested = {"type": "roughconductor", "material": "Al", "alpha": 0.3}
    if kind == "normalmap":
        return {"type": "normalmap", "normalmap": {"type": "bitmap", "filename": str(path), "raw": True}, "bsdf": nested}
    return {"type": "bumpmap", "texture": {"type": "bitmap", "filename": str(path), "raw": True}, "scale": 0.2,
            "bsdf": nested}


@pytest.mark.parametrize("kind", ["normalmap", "bumpmap"])
def test_perturbed_frames_eval_as_mitsuba(tmp_path, kind):
    """normalmap (an RGB bitmap with raw=true, read by eval_3) and bumpmap (a grey height map)
    over a rough conductor: BSDF::eval at random uv and 4 wavelengths, and in mono mode."""
    rng = np.random.default_rng(21)
    channels = 3 if kind == "normalmap" else 1
    texels = rng.uniform(0.3, 0.7, (4, 4, channels)).astype(np.float32)
    if kind == "normalmap":
        texels[..., 2] = rng.uniform(0.85, 1.0, (4, 4))
    path = tmp_path / "map.exr"
    write_exr(path, Image(texels, ("R", "G", "B") if channels == 3 else ("Y",)))
    spec = _perturbed_spec(path, kind)
    uv = rng.random((16, 2)).astype(np.float32)
    wl = wavelengths(16)
    theirs = []
    with variant("scalar_spectral") as mi:
        for k in range(len(uv)):
            def setup(mi, si, k=k):
                si.uv = mi.Point2f(*map(float, uv[k]))
                si.dp_du, si.dp_dv, si.n = mi.Vector3f(1, 0, 0), mi.Vector3f(0, 1, 0), mi.Normal3f(0, 0, 1)
            theirs.append(_mitsuba_eval_bsdf(mi, spec, wl[k:k + 1], setup)[0])
    assert np.array(theirs).min() > 0
    ours = pbr.load_dict(spec, mode="spectral").eval(BSDFContext(), _interaction(uv, wl), jt.Array3f(*WO))
    np.testing.assert_allclose(lanes(ours), np.array(theirs), rtol=3e-6, atol=1e-6)
    with variant("llvm_ad_mono") as mi:
        bsdf = mi.load_dict(spec)
        si = dr.zeros(mi.SurfaceInteraction3f, len(uv))
        si.wi = mi.Vector3f(*WI)
        si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
        si.uv = mi.Point2f(uv[:, 0], uv[:, 1])
        si.dp_du, si.dp_dv, si.n = mi.Vector3f(1, 0, 0), mi.Vector3f(0, 1, 0), mi.Normal3f(0, 0, 1)
        mono = np.array(bsdf.eval(mi.BSDFContext(), si, mi.Vector3f(*WO)), np.float32).reshape(-1)
    ours = pbr.load_dict(spec, mode="mono").eval(BSDFContext(), _interaction(uv, None), jt.Array3f(*WO))
    np.testing.assert_allclose(np.array(ours.x), mono, rtol=3e-6, atol=1e-6)


def test_raw_rgb_bitmap_is_no_spectrum(tmp_path):
    """In spectral mode an RGB bitmap with raw=true loads (a normal map reads it with eval_3)
    but refuses eval, as Mitsuba's ('texture conversion into spectra was explicitly
    disabled'); an upsampled one refuses eval_3 and eval_1_grad."""
    path = tmp_path / "t.exr"
    write_exr(path, Image(np.full((2, 2, 3), 0.5, np.float32), ("R", "G", "B")))
    si = types.SimpleNamespace(uv=jt.Array2f(0.3, 0.4), wavelengths=array4(wavelengths(1)))
    raw = pbr.load_dict({"type": "bitmap", "filename": str(path), "raw": True}, mode="spectral")
    with pytest.raises(SceneError, match="explicitly disabled"):
        raw.eval(si)
    np.testing.assert_allclose([float(c[0]) for c in raw.eval_3(si)], [0.5, 0.5, 0.5])
    upsampled = pbr.load_dict({"type": "bitmap", "filename": str(path)}, mode="spectral")
    with pytest.raises(SceneError, match="holds spectra"):
        upsampled.eval_3(si)
    with pytest.raises(SceneError, match="holds spectra"):
        upsampled.eval_1_grad(si)


# -- the spot light's texture ----------------------------------------------------------------

def test_textured_spot_matches_mitsuba():
    """A spot's texture (a checkerboard of colours: reflectance spectra, upsampled) times its
    intensity (an emitter's D65 spectrum), sampled from points around the axis."""
    from test_spectral_mode import _delta_light
    spec = {"type": "spot", "cutoff_angle": 35.0, "beam_width": 20.0, "to_world": "lookat",
            "intensity": {"type": "rgb", "value": [4.0, 3.0, 2.0]},
            "texture": {"type": "checkerboard", "color0": {"type": "rgb", "value": [0.9, 0.3, 0.1]},
                        "color1": {"type": "rgb", "value": [0.1, 0.4, 0.8]}}}
    rng = np.random.default_rng(5)
    points = np.array([0.0, -0.3, 0.2]) + rng.normal(0, 0.25, (24, 3))
    wl = wavelengths(24)
    with variant("scalar_spectral") as mi:
        emitter = mi.load_dict(_delta_light(mi, spec))
        it = mi.Interaction3f()
        theirs = []
        for p, w in zip(points, wl):
            it.p = mi.Point3f(*map(float, p))
            it.wavelengths = mi.Spectrum(*map(float, w))
            theirs.append(list(emitter.sample_direction(it, mi.Point2f(0.5, 0.5))[1]))
    theirs = np.array(theirs, np.float32)
    emitter = pbr.load_dict(_delta_light(pbr, spec), mode="spectral")
    emitter.index = 0
    it = types.SimpleNamespace(p=jt.vec3(points.astype(np.float32)), wavelengths=array4(wl))
    _, weight = emitter.sample_direction(it, jt.Array2f(0.5, 0.5))
    assert (theirs.max(axis=1) > 0).sum() > 10
    np.testing.assert_allclose(lanes(weight), theirs, rtol=2e-6, atol=ATOL * theirs.max() * 4)


# -- mesh attributes -------------------------------------------------------------------------

ATTRIBUTES = [("vertex_color", 1.0), ("vertex_w", 2.0), ("face_id", 1.0), ("face_k_color", 1 / 255)]


def _attribute_scenes(lib, paths, mode=None):
    """Two height fields with every attribute of test_mesh_attribute, pbr's read by its
    shared blend of mesh_attribute BSDFs, Mitsuba's plain diffuse (the texture is evaluated
    on its own there)."""
    from test_mesh_attribute import OFFSETS, READER
    from pbr.core import Transform

    def translate(v):
        return Transform.translate(v) if lib is pbr else lib.ScalarTransform4f().translate(v)
    shapes = {f"mesh{i}": {"type": "ply", "filename": str(path), "to_world": translate(OFFSETS[i]),
                           "bsdf": {"type": "ref", "id": "reader"} if lib is pbr else {"type": "diffuse"}}
              for i, path in enumerate(paths)}
    if lib is pbr:
        return pbr.load_dict({"type": "scene", "reader": READER, **shapes}, mode=mode)
    return lib.load_dict({"type": "scene", **shapes})


@pytest.mark.filterwarnings("ignore:.*mono mode. the film writes luminance")
def test_mesh_attributes_match_mitsuba(tmp_path):
    """mesh_attribute at ray hits in spectral mode (a 3-component ``*color*`` attribute: the
    corners' upsampled spectra blended; 1 component: its value at every wavelength) against
    Mitsuba's scalar_spectral (whose llvm_ad_spectral aborts on colour attributes in LLVM), and
    in mono mode (the blended colour's luminance) against llvm_ad_mono."""
    from test_mesh_attribute import attribute_meshes, hit_rays
    from pbr.ray import Ray
    paths = attribute_meshes(tmp_path)
    o, shape, _ = hit_rays(paths, n_per_mesh=40)
    o32 = o.astype(np.float32)
    n = len(o32)
    on_mesh = shape >= 0
    wl = wavelengths(n)
    with variant("llvm_ad_mono") as mi:
        scene = _attribute_scenes(mi, paths)             # (alive while its hits are evaluated)
        mi_si = scene.ray_intersect(mi.Ray3f(mi.Point3f(*o32.T), mi.Vector3f(0, 0, -1)))
        mono = {name: np.array(mi.load_dict({"type": "mesh_attribute", "name": name, "scale": scale}).eval(mi_si),
                               np.float32).reshape(-1) for name, scale in ATTRIBUTES}
    ray = Ray(jt.Array3f(*o32.T), jt.Array3f(0, 0, -1) + dr.zeros(jt.Array3f, n), dr.full(jt.Float, dr.largest(jt.Float), n))
    si = _attribute_scenes(pbr, paths, "spectral").ray_intersect(ray)
    si.wavelengths = array4(wl)
    with variant("scalar_spectral") as mi:
        scene = _attribute_scenes(mi, paths)
        hits = [scene.ray_intersect(mi.Ray3f(mi.Point3f(*map(float, p)), mi.Vector3f(0, 0, -1))) for p in o32]
        for h, w in zip(hits, wl):
            h.wavelengths = mi.Spectrum(*map(float, w))
        for name, scale in ATTRIBUTES:
            texture = mi.load_dict({"type": "mesh_attribute", "name": name, "scale": scale})
            theirs = np.array([list(texture.eval(h)) if h.is_valid() else [0.0] * 4 for h in hits], np.float32)
            ours = pbr.load_dict({"type": "mesh_attribute", "name": name, "scale": scale}, mode="spectral").eval(si)
            assert theirs[on_mesh].max() > 0.1 * scale, name
            np.testing.assert_allclose(np.broadcast_to(lanes(ours), wl.shape), theirs, rtol=3e-6, atol=2e-6 * scale,
                                       err_msg=name)
    si = _attribute_scenes(pbr, paths, "mono").ray_intersect(ray)
    for name, scale in ATTRIBUTES:
        ours = pbr.load_dict({"type": "mesh_attribute", "name": name, "scale": scale}, mode="mono").eval(si)
        assert type(ours) is jt.Array1f
        np.testing.assert_allclose(np.array(ours.x), mono[name], rtol=3e-6, atol=2e-6 * scale, err_msg=name)


# -- principled ------------------------------------------------------------------------------

BASE = {"type": "rgb", "value": [0.8, 0.35, 0.15]}
PRINCIPLED = [
    {"type": "principled", "base_color": BASE, "roughness": 0.35, "metallic": 0.3, "spec_tint": 0.4,
     "sheen": 0.5, "sheen_tint": 0.6, "clearcoat": 0.5, "clearcoat_gloss": 0.4, "anisotropic": 0.3},
    {"type": "principled", "base_color": BASE, "roughness": 0.3, "spec_trans": 0.6, "eta": 1.4, "spec_tint": 0.5},
    {"type": "principledthin", "base_color": BASE, "roughness": 0.4, "spec_trans": 0.4, "diff_trans": 0.5,
     "spec_tint": 0.5, "sheen": 0.4, "sheen_tint": 0.7, "eta": 1.45},
]
PRINCIPLED_IDS = ["opaque", "transmissive", "thin"]


@pytest.mark.parametrize("spec", PRINCIPLED, ids=PRINCIPLED_IDS)
@pytest.mark.parametrize("sample1", [0.05, 0.5, 0.95], ids=["diffuse", "middle", "specular"])
def test_principled_samples_as_mitsuba(spec, sample1):
    """principled and principledthin: the base colour upsampled, its luminance for the tints
    (Mitsuba's luminance(spectrum, wavelengths)), against BSDF::sample in scalar_spectral.
    The weight is eval/pdf of five lobes summed in float32 in another order than Mitsuba's:
    within 3e-6 (test_bsdf_principled allows 1e-3 in RGB)."""
    check_sampled_weight(spec, sample1, rtol=3e-6)


@pytest.mark.parametrize("spec", PRINCIPLED, ids=PRINCIPLED_IDS)
def test_principled_eval_as_mitsuba(spec):
    """BSDF::eval at 4 wavelengths and in mono mode (the base colour's luminance is its value)."""
    _check_eval(spec, rtol=3e-6)


# -- hair ------------------------------------------------------------------------------------

HAIR = [{"type": "hair"},
        {"type": "hair", "eumelanin": 0.2, "pheomelanin": 0.6, "longitudinal_roughness": 0.1,
         "azimuthal_roughness": 0.8, "scale_tilt": 5.0},
        {"type": "hair", "sigma_a": {"type": "rgb", "value": [0.2, 0.25, 0.7]}, "scale": 2.0},
        {"type": "hair", "sigma_a": 1.5, "int_ior": 1.33, "longitudinal_roughness": 0.45}]
HAIR_IDS = ["brown", "blond", "sigma_a-rgb", "sigma_a-float"]


@pytest.mark.parametrize("spec", HAIR, ids=HAIR_IDS)
@pytest.mark.parametrize("sample1", [0.1, 0.45, 0.9], ids=["R", "TT", "TRT"])
def test_hair_samples_as_mitsuba(spec, sample1):
    """hair: the pigments' absorptions as spectra of their (clamped) colours' coefficients, the
    segment choice by the attenuations' luminance at the path's wavelengths, against
    BSDF::sample in scalar_spectral (a chain of exp, Fresnel and the logistic: within 3e-6,
    test_bsdf_hair's tolerance in RGB is looser)."""
    check_sampled_weight(spec, sample1, rtol=3e-6)


@pytest.mark.parametrize("spec", HAIR[2:], ids=HAIR_IDS[2:])
def test_hair_eval_as_mitsuba(spec):
    _check_eval(spec, rtol=3e-6)


def test_hair_pigments_are_refused_in_mono():
    """Mitsuba's mono variants cannot evaluate the pigments' upsampled absorption."""
    with variant("llvm_ad_mono") as mi, pytest.raises(RuntimeError, match="non-spectral color type"):
        si = dr.zeros(mi.SurfaceInteraction3f, 1)
        si.wi = mi.Vector3f(*WI)
        mi.load_dict(HAIR[0]).eval(mi.BSDFContext(), si, mi.Vector3f(*WO))
    with pytest.raises(SceneError, match="give 'sigma_a' in mono mode"):
        pbr.load_dict(HAIR[0], mode="mono")


# -- measured --------------------------------------------------------------------------------

def spectral_fields(fields: dict) -> dict:
    """The fields of an RGB measured file as a spectral one: 'spectra' at 7 wavelengths on
    [360, 1000] nm mixing the RGB slices with smooth weights (how the spectral files of
    tests/data/modes/bsdf_measured_spectral-spectral were made from reference_scenes/bsdf_measured's)."""
    fields = dict(fields)
    rgb = fields.pop("rgb")
    w = np.array([360, 420, 500, 560, 640, 760, 1000], np.float32)
    mix = np.stack([np.exp(-((w - c) / 120.0) ** 2) for c in (620, 540, 450)], axis=1)   # (7, 3)
    fields["spectra"] = np.einsum("ijcxy,kc->ijkxy", rgb, mix).astype(np.float32)
    fields["wavelengths"] = w
    return fields


def _spectral_measurement(path, isotropic=True):
    """A spectral RGL file from the synthetic RGB one of tools/make_measured_example.py."""
    from test_bsdf_measured import THETA_I, make_measured_example
    from pbr.io.tensorfile import write_tensor_file
    phi_i = np.array([0.0, math.pi], np.float32) if isotropic else np.linspace(-math.pi, math.pi, 5)
    write_tensor_file(path, spectral_fields(make_measured_example.synthesize(theta_i=THETA_I, phi_i=phi_i,
                                                                             alpha=(0.2, 0.35))))
    return str(path)


@pytest.mark.parametrize("isotropic", [True, False], ids=["isotropic", "anisotropic"])
def test_spectral_measurement_matches_mitsuba(tmp_path, isotropic):
    """measured in spectral mode: the file's spectra interpolated at the path's wavelengths
    (Mitsuba's m_spectra.eval with λ as the third parameter): sample weight and eval, within
    1e-4 as test_bsdf_measured's (Mitsuba's scalar_spectral gives the same file's weight 1.6e-5
    apart from one load of it to the next, in one process)."""
    spec = {"type": "measured", "filename": _spectral_measurement(tmp_path / "s.bsdf", isotropic)}
    check_sampled_weight(spec, 0.5, rtol=1e-4)
    wl = wavelengths(32)
    with variant("scalar_spectral") as mi:
        theirs = _mitsuba_eval_bsdf(mi, spec, wl)
    si = types.SimpleNamespace(wi=jt.Array3f(*WI), wavelengths=array4(wl), uv=jt.Array2f(0, 0))
    ours = pbr.load_dict(spec, mode="spectral").eval(BSDFContext(), si, jt.Array3f(*WO))
    assert theirs.min() > 0
    np.testing.assert_allclose(lanes(ours), theirs, rtol=1e-4, atol=1e-7)


def test_measurement_formats_are_refused_as_by_mitsuba(tmp_path):
    """A spectral file in RGB mode, an RGB file in spectral mode, either in mono mode."""
    from test_bsdf_measured import make_measured_example
    spectral = _spectral_measurement(tmp_path / "s.bsdf")
    rgb = str(make_measured_example.write_example(tmp_path / "r.bsdf", theta_i=[0.0, 0.5, 1.0], phi_i=[0.0, math.pi]))
    for path, mode, message in ((spectral, "rgb", "needs spectral mode"), (rgb, "spectral", "needs RGB mode"),
                                (spectral, "mono", "mono variants refuse"), (rgb, "mono", "mono variants refuse")):
        with pytest.raises(SceneError, match=message):
            pbr.load_dict({"type": "measured", "filename": path}, mode=mode)
    with variant("scalar_spectral") as mi, pytest.raises(RuntimeError, match="RGB variant"):
        mi.load_dict({"type": "measured", "filename": rgb})
    with variant("llvm_ad_mono") as mi, pytest.raises(RuntimeError, match="spectral variant"):
        mi.load_dict({"type": "measured", "filename": spectral})


def test_d65_with_a_child_texture_matches_mitsuba():
    """d65 around a checkerboard of colours: scale · D65(λ) times the texture's (reflectance)
    spectrum at uv in spectral mode; the texture itself in mono mode (Mitsuba's expand)."""
    spec = {"type": "d65", "scale": 2.5,
            "nested": {"type": "checkerboard", "color0": {"type": "rgb", "value": [0.8, 0.3, 0.1]}, "color1": 0.25}}
    rng = np.random.default_rng(13)
    uv = rng.random((40, 2)).astype(np.float32) * 2
    wl = wavelengths(40)
    with variant("scalar_spectral") as mi:
        theirs = mitsuba_eval(mi, spec, wl, uv)
    ours = pbr.load_dict(spec, mode="spectral").eval(types.SimpleNamespace(uv=jt.vec2(uv), wavelengths=array4(wl)))
    # the product of two float32 factors, each within a few ulps of Mitsuba's (srgb_model_eval's
    # rsqrt: tests/test_spectral_srgb_model.py): 1e-6 relative
    np.testing.assert_allclose(lanes(ours), theirs, rtol=1e-6, atol=ATOL * theirs.max())
    assert type(pbr.load_dict(spec, mode="mono")).__name__ == "Checkerboard"


PPLASTIC = [{"type": "pplastic", "diffuse_reflectance": {"type": "rgb", "value": [0.1, 0.5, 0.8]}, "alpha": 0.2},
            {"type": "pplastic", "distribution": "ggx", "alpha_u": 0.1, "alpha_v": 0.35, "eta": 1.7,
             "diffuse_reflectance": {"type": "rgb", "value": [0.7, 0.3, 0.2]},
             "specular_reflectance": {"type": "rgb", "value": [0.9, 0.8, 0.6]}}]


@pytest.mark.parametrize("spec", PPLASTIC, ids=["beckmann", "ggx-aniso"])
@pytest.mark.parametrize("sample1", [0.2, 0.8], ids=["first", "second"])
def test_pplastic_samples_as_mitsuba(spec, sample1):
    """pplastic without polarization (Mitsuba's scalar_spectral is unpolarized): Fresnel
    reflectances, the colours upsampled, the lobe choice by their srgb_model_mean."""
    check_sampled_weight(spec, sample1, rtol=2e-6)


@pytest.mark.parametrize("spec", PPLASTIC, ids=["beckmann", "ggx-aniso"])
def test_pplastic_eval_as_mitsuba(spec):
    _check_eval(spec, rtol=2e-6)


FILTERS = [{"type": "polarizer", "transmittance": {"type": "rgb", "value": [0.9, 0.4, 0.6]}},
           {"type": "retarder", "transmittance": {"type": "rgb", "value": [0.3, 0.8, 0.5]}, "delta": 45.0},
           {"type": "circular", "transmittance": 0.7}]


@pytest.mark.parametrize("spec", FILTERS, ids=["polarizer", "retarder", "circular"])
def test_filters_sample_as_mitsuba(spec):
    """The thin filters without polarization: a Null lobe of weight c · transmittance (c = ½ for
    the polarizers), the transmittance an upsampled colour."""
    check_sampled_weight(spec, 0.5)


@pytest.mark.parametrize("wavelength", [-1.0, 520.0], ids=["all", "one"])
def test_measured_polarized_matches_mitsuba(tmp_path, wavelength):
    """measured_polarized without polarization: M00 at each of the path's wavelengths (its
    default −1, spectral mode only) or at the one given, against scalar_spectral; in mono mode
    with a wavelength against llvm_ad_mono, without one refused as Mitsuba refuses it."""
    from test_bsdf_measured_polarized import synthesize
    from pbr.io.tensorfile import write_tensor_file
    path = tmp_path / "p.pbsdf"
    write_tensor_file(path, synthesize())
    spec = {"type": "measured_polarized", "filename": str(path), "wavelength": wavelength, "alpha_sample": 0.3}
    check_sampled_weight(spec, 0.5, rtol=5e-6)     # a 4-D float32 interpolation in another order
    if wavelength == -1.0:
        with variant("llvm_ad_mono") as mi, pytest.raises(RuntimeError, match="specific wavelength"):
            mi.load_dict(spec)
        with pytest.raises(SceneError, match="in mono mode the measured polarized BSDF renders one wavelength"):
            pbr.load_dict(spec, mode="mono")
    else:
        _check_eval(spec, rtol=5e-6)


@pytest.mark.parametrize("suffix", [".exr", ".png"])
def test_float16_bitmap_matches_mitsuba(tmp_path, suffix):
    """format float16 in spectral mode: the linear texels in half precision, their Jakob–Hanika
    coefficients rounded to half precision as well (Mitsuba's upsample_spectral writes them
    into the half-precision bitmap), bilinear lookups and the mean against scalar_spectral."""
    from pbr.image import write_png
    rng = np.random.default_rng(17)
    pixels = rng.random((4, 5, 3)).astype(np.float32)
    path = tmp_path / f"t{suffix}"
    if suffix == ".png":
        write_png(path, Image(np.round(pixels * 255) / 255, ("R", "G", "B")))
    else:
        write_exr(path, Image(pixels, ("R", "G", "B")))
    spec = {"type": "bitmap", "filename": str(path), "format": "float16"}
    uv = rng.random((48, 2)).astype(np.float32)
    wl = wavelengths(48)
    with variant("scalar_spectral") as mi:
        theirs, theirs_mean = mitsuba_eval(mi, spec, wl, uv), mi.load_dict(spec).mean()
    bitmap = pbr.load_dict(spec, mode="spectral")
    ours = lanes(bitmap.eval(types.SimpleNamespace(uv=jt.vec2(uv), wavelengths=array4(wl))))
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=2.5e-7)
    np.testing.assert_allclose(bitmap.mean(), theirs_mean, rtol=1e-5)
    full = pbr.load_dict({"type": "bitmap", "filename": str(path)}, mode="spectral")
    assert np.abs(lanes(full.eval(types.SimpleNamespace(uv=jt.vec2(uv), wavelengths=array4(wl)))) - ours).max() > 1e-5


def test_rawconstant_in_spectral_and_mono_mode():
    """rawconstant: one value at every wavelength (a diffuse reflectance's eval, against
    Mitsuba); a 3-vector is a normal map's (eval_3) and has no spectrum, as Mitsuba's."""
    spec = {"type": "diffuse", "reflectance": {"type": "rawconstant", "value": 0.3}}
    check_sampled_weight(spec, 0.5)
    normal = {"type": "normalmap", "normalmap": {"type": "rawconstant", "value": [0.6, 0.45, 0.9]},
              "bsdf": {"type": "roughconductor", "material": "Al", "alpha": 0.3}}
    wl = wavelengths(8)
    with variant("scalar_spectral") as mi:
        theirs = _mitsuba_eval_bsdf(mi, normal, wl)
    ours = pbr.load_dict(normal, mode="spectral").eval(BSDFContext(), _interaction(np.zeros((8, 2), np.float32), wl),
                                                       jt.Array3f(*WO))
    assert theirs.min() > 0
    np.testing.assert_allclose(lanes(ours), theirs, rtol=3e-6, atol=1e-7)
    vector = pbr.load_dict({"type": "rawconstant", "value": [0.6, 0.45, 0.9]}, mode="spectral")
    with variant("scalar_spectral") as mi, pytest.raises(RuntimeError, match="not defined for 3 channels"):
        mi.load_dict({"type": "rawconstant", "value": [0.6, 0.45, 0.9]}).eval(mi.SurfaceInteraction3f())
    with pytest.raises(SceneError, match="not defined for 3 channels in spectral mode"):
        vector.eval(None)
    assert float(pbr.load_dict({"type": "rawconstant", "value": 0.3}, mode="mono").eval(None).x[0]) == np.float32(0.3)


def test_sunsky_refusals():
    """Mono mode: Mitsuba's sun and sky model throws there, and pbr refuses both plugins with that
    reason; timed_sunsky in spectral mode is not yet supported."""
    for plugin in ("sunsky", "timed_sunsky"):
        with variant("llvm_ad_mono") as mi, pytest.raises(RuntimeError, match="can only render in Spectral or RGB"):
            mi.load_dict({"type": plugin})
        with pytest.raises(SceneError, match="can only render in Spectral or RGB modes"):
            pbr.load_dict({"type": "scene", "sky": {"type": plugin}}, mode="mono")
    with pytest.raises(SceneError, match="plugin 'timed_sunsky' is not yet supported in spectral mode"):
        pbr.load_dict({"type": "scene", "sky": {"type": "timed_sunsky"}}, mode="spectral")


SUNSKY = {"plain": {"sun_direction": [0.3, -0.2, 0.4]},
          "coloured_ground": {"sun_direction": [0.55216736, -0.82734454, 0.10301517], "turbidity": 7.3,
                              "albedo": {"type": "rgb", "value": [0.1, 0.5, 0.9]}},
          "complex_sun": {"sun_direction": [0.3, -0.2, 0.4], "complex_sun": True, "turbidity": 4.5,
                          "sun_aperture": 3.0},
          "scaled": {"sun_direction": [0.05, 0.1, 1.0], "sun_scale": 0.5, "sky_scale": 2.0, "albedo": 0.8}}


@pytest.mark.parametrize("case", SUNSKY)
def test_sunsky_matches_mitsuba_spectral(case):
    """sunsky in spectral mode: its 11 channels interpolated at the path's wavelengths (the sky's
    Hosek–Wilkie fits, the sun's irradiance or complex_sun's polynomial with its limb darkening),
    eval from random directions and near the sun, and sample_direction's weight, against
    Mitsuba's scalar_spectral (its LLVM sunsky aborts in this environment)."""
    from emitter_queries import miss
    from test_sunsky import SPHERE, near_sun_directions, rim_distance, unit_directions
    params = {"type": "sunsky", **SUNSKY[case]}
    ours = pbr.load_dict({"type": "scene", "light": params, "ball": SPHERE}, mode="spectral").emitters[0]
    d = np.concatenate([unit_directions(64), near_sun_directions(ours, 32, spread=0.9)])
    # (at exactly 720 nm Mitsuba reads channel 11, past its table: NaN in scalar_spectral)
    wl = np.concatenate([wavelengths(len(d) - 1), [[320.0, 719.99, 719.9, 340.0]]]).astype(np.float32)
    u = np.random.default_rng(3).random((len(d), 2)).astype(np.float32)
    p = np.random.default_rng(4).normal(size=(len(d), 3)).astype(np.float32)
    with variant("scalar_spectral") as mi:
        scene = mi.load_dict({"type": "scene", "light": params, "ball": SPHERE})
        emitter = scene.emitters()[0]
        theirs, theirs_w, theirs_d = [], [], []
        for v, w, uu, pp in zip(d, wl, u, p):
            si = mi.SurfaceInteraction3f()
            si.wi = mi.Vector3f(*map(float, -v))
            si.wavelengths = mi.Spectrum(*map(float, w))
            theirs.append(list(emitter.eval(si)))
            it = mi.Interaction3f()
            it.p, it.wavelengths = mi.Point3f(*map(float, pp)), mi.Spectrum(*map(float, w))
            ds, w = emitter.sample_direction(it, mi.Point2f(*map(float, uu)))
            theirs_w.append(list(w))
            theirs_d.append(list(ds.d))
    theirs, theirs_w = np.array(theirs, np.float32), np.array(theirs_w, np.float32)
    si = miss(d)
    si.wavelengths = array4(wl)
    got = lanes(ours.eval(si))
    on_sun = theirs.max(axis=1) > 10 * np.median(theirs.max(axis=1))
    assert theirs.max() > 0 and (SUNSKY[case].get("sun_scale", 1) == 0 or on_sun.any())
    # test_sunsky's tolerances: 2e-5 (float32 sky fits), 1e-4 with complex_sun's limb darkening (cos ψ)
    np.testing.assert_allclose(got, theirs, rtol=2e-5 if not params.get("complex_sun") else 1e-4, atol=1e-7)
    it = types.SimpleNamespace(p=jt.vec3(p), wavelengths=array4(wl), time=None)
    ours.index = 0
    _, weight = ours.sample_direction(it, jt.vec2(u))
    # (not on the sun's rim, where Mitsuba counts every sun sample as inside: test_sunsky's rule)
    keep = np.abs(rim_distance(ours, np.array(theirs_d, np.float32))) > 1e-6
    assert keep.sum() > 0.9 * len(keep)
    np.testing.assert_allclose(lanes(weight)[keep], theirs_w[keep], rtol=1e-4, atol=1e-6 * theirs_w.max())
