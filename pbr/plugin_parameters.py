"""The scene parameters (pbr.traverse) of the plugins beyond pbr.parameters' own table.

Each registration gives Mitsuba 3.9.1's keys (``mi.traverse``), value types and flags for
one plugin, and where the plugin derives terms from them, the refresh that update() runs.

================ ===================================== =========== =======================
Plugin           Keys below the plugin's own           Type        Flags
================ ===================================== =========== =======================
blendbsdf        weight, bsdf_0, bsdf_1                texture;    --
                                                       BSDF
mask             opacity, nested_bsdf                  texture;    opacity: Discontinuous
                                                       BSDF
bumpmap          nested_texture, nested_bsdf, scale    texture;    the nested: Discont.;
                                                       BSDF; float scale: NonDiff.
normalmap        normalmap, nested_bsdf                texture;    normalmap: Discont.
                                                       BSDF
thindielectric   eta, (specular_reflectance,           Float;      eta: Discontinuous
                 specular_transmittance)               texture
pplastic         diffuse_reflectance, (specular_       texture     eta, alpha*: Discont.
                 reflectance), eta, alpha (alpha_u,
                 alpha_v)
null, circular,  transmittance; polarizer: theta;      texture     theta: Discontinuous
polarizer,       retarder: theta, delta                            (polarizer)
retarder
principled       base_color, roughness, metallic,      texture;    roughness, eta or
                 spec_tint, anisotropic, sheen,        Float       specular: Discont.;
                 sheen_tint, spec_trans, flatness,     (eta,       the rates: NonDiff.
                 clearcoat, clearcoat_gloss, eta       specular);
                 (given eta) or specular, the three    float
                 sampling rates
hair             longitudinal_roughness, azimuthal_    Float;      NonDiff.:
                 roughness, scale_tilt, eta,           bool;       use_pigmentation,
                 eumelanin, pheomelanin,               texture;    scale; the others
                 use_pigmentation, (sigma_a), scale    float       Discontinuous
principledthin   base_color, roughness, eta,           texture;    roughness, eta: D.;
                 diff_trans, the others of principled  float       the rates: NonDiff.
                 but clearcoat and metallic, the four
                 sampling rates
checkerboard     color0, color1, to_uv                 texture;    to_uv: NonDiff.
                                                       Matrix3f
bitmap           to_uv (and pbr.parameters' data)      Matrix3f    NonDifferentiable
directional      sampling_weight, irradiance.value,    float;      sampling_weight,
                 to_world                              Color3f;    to_world: NonDiff.
                                                       Matrix4f
projector        sampling_weight, scale, irradiance,   float;      sampling_weight,
                 to_world                              Float;      to_world: NonDiff.
                                                       texture;
                                                       Matrix4f
directionalarea  sampling_weight, radiance             float;      sampling_weight:
                                                       texture     NonDiff.
spot             (pbr.parameters), with its cone's     --          --
                 refresh here
orthographic     near_clip, far_clip, to_world         float;      NonDifferentiable
                                                       Matrix4f
batch            its sensors, by their ids             sensor      --
disk             to_world                              Matrix4f    Discontinuous
instance         to_world                              Matrix4f    NonDifferentiable
bsplinecurve,    control_point_count, segment_indices, int; UInt;  NonDiff.; control_
linearcurve      control_points (x, y, z, r per point) Float       points: Discontinuous
                                                                   (bspline), NonDiff.
                                                                   (linear)
sdfgrid          to_world, grid                        Matrix4f;   NonDifferentiable
                                                       TensorXf
shapegroup       its shapes, by their ids (at the top, shape       --
                 as Mitsuba)
cylinder         to_world (the unit cylinder's: the    Matrix4f    Discontinuous
                 rigid frame times (r, r, length))
homogeneous      scale, albedo, sigma_t,               float;      scale: NonDiff.
                 phase_function                        volume;
                                                       phase
constvolume      value.value                           Float or    --
                                                       Color3f
heterogeneous    scale, albedo, sigma_t,               float;      scale: NonDiff.
                 phase_function                        volume;
                                                       phase
gridvolume       data                                  TensorXf    --
                                                       (Z, Y, X, C)
hg               g                                     Float       Discontinuous
blendphase       weight, phase_0, phase_1              volume;     --
                                                       phase
sggx             S                                     volume      --
mesh_attribute   scale                                 float       NonDifferentiable
a mesh           its attributes by name (vertex_color, Float       --
                 face_weight, ...), beside pbr.        (flat)
                 parameters' keys
volume (texture) volume                                volume      --
================ ===================================== =========== =======================

Mitsuba lists no keys of its own for measured, isotropic, rayleigh, ellipsoids,
radiancemeter and irradiancemeter (but their shutter), and has no coateddiffuse,
coatedconductor or phong.

Not covered yet (Mitsuba lists them; pbr.traverse does not): sunsky and its variants,
tabphase's values, and the shutter of sensors.

Differences from Mitsuba: ``to_uv`` is a jt.Matrix3f (Mitsuba: ScalarAffineTransform3f; a
write takes a 3×3 array or anything with a ``matrix``). As Mitsuba's, a principled lobe
that the scene left out (a weight never given, or given as 0) is switched on by writing its
weight, which changes the BSDF's code and so compiles a kernel; writing a lobe that was on
does not. Hair's use_pigmentation is what the scene gave (sigma_a or the pigments): a write
of the other value is refused; hair's sigma_a is listed only where the scene gives one
(Mitsuba lists a null texture that its own mapping cannot read). An sdfgrid's grid edit
that changes which voxels hold the surface can change the depth of pbr's BVH over them,
and so compile a kernel (its traversal stack), as a vertex edit can with accel="bvh".
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from .bsdfs.blendbsdf import BlendBSDF
from .bsdfs.bumpmap import BumpMap
from .bsdfs.filter import NullFilter
from .bsdfs.hair import Hair
from .bsdfs.mask import Mask
from .bsdfs.normalmap import NormalMap
from .bsdfs.polarizer import Polarizer
from .bsdfs.plastic_coat import specular_sampling_weight
from .bsdfs.pplastic import PolarizedPlastic
from .bsdfs.principled import Principled
from .bsdfs.principledthin import PrincipledThin
from .bsdfs.retarder import Retarder
from .bsdfs.thindielectric import ThinDielectric
from .core.transform import Transform
from .parameters import (BOOL, COLOR, FLAT, INT, UINTS, FLOAT, MATRIX, PYFLOAT, TENSOR, ParamFlags, _alphas, _nonnegative, _positive,
                         _interface_eta, _refresh, _sampling_weight, _shape_children, _texture, _visit, clip_planes, refresh_clip_planes, to_uv)
from .emitters.directional import DirectionalLight
from .emitters.directionalarea import DirectionalAreaLight
from .emitters.projector import Projector
from .emitters.spot import SpotLight
from .sensors.batch import BatchSensor
from .sensors.orthographic import OrthographicCamera
from .shapes.bsplinecurve import BSplineCurve
from .shapes.cylinder import Cylinder
from .shapes.linearcurve import LinearCurve
from .shapes.disk import Disk
from .shapes.instance import Instance
from .shapes.sdfgrid import SDFGrid
from .shapes.shapegroup import ShapeGroupPlugin
from .media.heterogeneous import HeterogeneousMedium
from .media.homogeneous import HomogeneousMedium
from .phase.blendphase import BlendPhase
from .phase.hg import HGPhase
from .phase.sggx import SGGXPhase
from .textures.checkerboard import Checkerboard
from .textures.mesh_attribute import MeshAttribute
from .textures.volume import VolumeTexture
from .volumes.const import ConstVolume
from .volumes.grid import GridVolume

D, ND = ParamFlags.Discontinuous, ParamFlags.NonDifferentiable

def _within(lo: float, hi: float, what: str) -> Callable:
    def check(v):
        a = np.asarray(v)
        return None if np.all((a >= lo) & (a <= hi)) else f"{what} must lie in [{lo:g}, {hi:g}], got {a.tolist()}"
    return check


# ------------------------------------------------------------------------------- BSDFs
@_visit.register
def _(b: BlendBSDF, at):
    _texture(at, "weight", b.weight, check=_within(0.0, 1.0, "weight"))
    at.child("bsdf_0", b.bsdf0)
    at.child("bsdf_1", b.bsdf1)


@_visit.register
def _(b: Mask, at):
    _texture(at, "opacity", b.opacity, D, check=_within(0.0, 1.0, "opacity"))
    at.child("nested_bsdf", b.nested)


@_visit.register
def _(b: BumpMap, at):
    at.child("nested_bsdf", b.nested, D)
    at.child("nested_texture", b.height, D)
    at.attribute("scale", PYFLOAT, ND)


@_visit.register
def _(b: NormalMap, at):
    at.child("nested_bsdf", b.nested)
    at.child("normalmap", b.normalmap, D)


@_visit.register
def _(b: ThinDielectric, at):
    at.attribute("eta", FLOAT, D, _interface_eta(b))
    _texture(at, "specular_reflectance", b.specular_reflectance)
    _texture(at, "specular_transmittance", b.specular_transmittance)


@_visit.register
def _(b: PolarizedPlastic, at):
    _texture(at, "diffuse_reflectance", b.diffuse_reflectance, check=_within(0.0, 1.0, "diffuse_reflectance"))
    _texture(at, "specular_reflectance", b.specular_reflectance)
    _texture(at, "eta", b.eta, D, check=_positive_all("eta"))
    _alphas(at, b)


@_refresh.register
def _(b: PolarizedPlastic, keys: set):
    b.specular_weight = specular_sampling_weight(b.diffuse_reflectance, b.specular_reflectance)


@_visit.register
def _(b: NullFilter, at):
    if isinstance(b, (Polarizer, Retarder)):
        _texture(at, "theta", b.theta, D if isinstance(b, Polarizer) else ParamFlags.Differentiable)
    if isinstance(b, Retarder):
        _texture(at, "delta", b.delta)
    _texture(at, "transmittance", b.transmittance)


@_visit.register
def _(b: Hair, at):
    roughness = _within(0.0, 1.0, "roughness")
    at.attribute("longitudinal_roughness", FLOAT, D, roughness)
    at.attribute("azimuthal_roughness", FLOAT, D, roughness)
    at.attribute("scale_tilt", FLOAT, D)
    at.attribute("eta", FLOAT, D, lambda v: None if v > 0 and v != 1.0 else f"must be > 0 and differ from 1, got {v}")
    at.attribute("eumelanin", FLOAT, D, _nonnegative("eumelanin"))
    at.attribute("pheomelanin", FLOAT, D, _nonnegative("pheomelanin"))
    at.put("use_pigmentation", BOOL, lambda: b.sigma_a is None, _fixed(lambda: b.sigma_a is None), ND)
    _texture(at, "sigma_a", b.sigma_a, color=True)
    at.attribute("scale", PYFLOAT, ND, _nonnegative("scale"))


@_refresh.register
def _(b: Hair, keys: set):
    b.set_fiber()


def _fixed(current):
    """A write that keeps the value (pbr decides it at loading)."""
    def write(v):
        if v != current():
            raise ValueError(f"pbr keeps the value the scene gave ({current()}): load the scene with the other")
    return write


def _positive_all(what):
    def check(v):
        a = np.asarray(v)
        return None if np.all(a > 0) else f"{what} must be > 0, got {a.tolist()}"
    return check


def _lobes(at, b, names: tuple, discontinuous: tuple = ()):
    for name in names:
        tex = b.base_color if name == "base_color" else b.roughness if name == "roughness" else b.tex[name]
        hi = 2.0 if name == "diff_trans" else 1.0
        check = _nonnegative(name) if name == "base_color" else _within(0.0, hi, name)
        _texture(at, name, tex, D if name in discontinuous else ParamFlags.Differentiable, check=check)


def _rates(at, b, rates: dict):
    for key, attr in rates.items():
        at.attribute(key, PYFLOAT, ND, _nonnegative(key), attr=attr)


PRINCIPLED_RATES = {"main_specular_sampling_rate": "spec_srate", "clearcoat_sampling_rate": "clearcoat_srate",
                    "diffuse_reflectance_sampling_rate": "diffuse_srate"}
THIN_RATES = {"specular_reflectance_sampling_rate": "spec_refl_srate",
              "diffuse_reflectance_sampling_rate": "diff_refl_srate",
              "diffuse_transmittance_sampling_rate": "diff_trans_srate",
              "specular_transmittance_sampling_rate": "spec_trans_srate"}


@_visit.register
def _(b: Principled, at):
    _lobes(at, b, ("clearcoat", "clearcoat_gloss", "metallic"))
    _rates(at, b, PRINCIPLED_RATES)
    if b.specular is None:                 # given as eta: Mitsuba lists the one the scene gave
        at.attribute("eta", FLOAT, D, _positive)
    else:
        at.attribute("specular", FLOAT, D, _within(0.0, 12.4999, "specular"))
    _lobes(at, b, ("roughness", "base_color", "anisotropic", "spec_tint", "sheen", "sheen_tint",
                   "spec_trans", "flatness"), discontinuous=("roughness",))


@_refresh.register
def _(b: Principled, keys: set):
    _switch_lobes_on(b, keys)
    if b.specular is not None and "specular" in keys:
        b.set_specular(b.specular)
    elif "eta" in keys and b.has["spec_trans"] and b.eta == 1.0:
        b.eta = 1.001                      # as at loading: an index-matched interface cannot refract
    b.flags = b._lobe_flags()


@_visit.register
def _(b: PrincipledThin, at):
    _texture(at, "eta", b.eta, D, check=_positive_all("eta"))
    _lobes(at, b, ("roughness", "diff_trans"), discontinuous=("roughness",))
    _rates(at, b, THIN_RATES)
    _lobes(at, b, ("base_color", "anisotropic", "spec_tint", "sheen", "sheen_tint", "spec_trans", "flatness"))


@_refresh.register
def _(b: PrincipledThin, keys: set):
    _switch_lobes_on(b, keys)
    b.flags = b._lobe_flags()


def _switch_lobes_on(b, keys: set):
    """Mitsuba's parameters_changed: a lobe whose weight was written is on from then on."""
    b.has = {name: on or name in keys for name, on in b.has.items()}   # (a new dict: a failed update restores)


# ----------------------------------------------------------------------------- emitters
@_refresh.register
def _(e: SpotLight, keys: set):       # (its keys: pbr.parameters)
    if e.beam_width > e.cutoff_angle:
        raise ValueError(f"beam_width {e.beam_width} exceeds cutoff_angle {e.cutoff_angle}")
    if e.texture is not None and e.cutoff_angle >= 90.0:
        raise ValueError(f"a textured spot needs cutoff_angle < 90, got {e.cutoff_angle}")
    e.set_cone()



@_visit.register
def _(e: DirectionalLight, at):
    def to_world(m):
        axes = [m[:3, :3] @ np.eye(3)[k] for k in range(3)]
        lengths = [float(np.linalg.norm(a)) for a in axes]
        if max(abs(n - 1.0) for n in lengths) > 1e-3:
            raise ValueError(f"to_world must not scale (a directional light's axes), got lengths {lengths}")
        e._disk_x, e._disk_y, e.direction = (a / n for a, n in zip(axes, lengths))
    _sampling_weight(at)
    if e.spectrum is None:
        at.below("irradiance", None).put("value", COLOR, lambda: np.asarray(e.irradiance, np.float64),
                                         lambda v: setattr(e, "irradiance", np.asarray(v, np.float64)),
                                         check=_nonnegative("irradiance"))
    at.put("to_world", MATRIX, lambda: _frame(e._disk_x, e._disk_y, e.direction), to_world, ND)


@_visit.register
def _(e: DirectionalAreaLight, at):
    _sampling_weight(at)
    _texture(at, "radiance", e.radiance, color=True, check=_nonnegative("radiance"))


@_visit.register
def _(e: Projector, at):
    def to_world(m):
        problem = e.place(Transform.from_matrix(m))
        if problem:
            raise ValueError(problem)
    _sampling_weight(at)
    at.attribute("scale", FLOAT, check=_nonnegative("scale"))
    _texture(at, "irradiance", e.irradiance, color=True, check=_nonnegative("irradiance"))
    at.put("to_world", MATRIX, lambda: e.to_world.matrix.copy(), to_world, ND)


def _frame(x, y, z) -> np.ndarray:
    """The 4×4 rotation with columns x, y, z."""
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2] = x, y, z
    return m


# ------------------------------------------------------------------------------ sensors
@_visit.register
def _(cam: OrthographicCamera, at):
    clip_planes(at, cam)
    at.put("to_world", MATRIX, lambda: cam.to_world_matrix.copy(),
           lambda v: setattr(cam, "to_world", Transform.from_matrix(v)), ND)


@_refresh.register
def _(cam: OrthographicCamera, keys: set):
    refresh_clip_planes(cam)
    problem = cam._update_pose()
    if problem:
        raise ValueError(problem)


@_visit.register
def _(cam: BatchSensor, at):
    for k, child in enumerate(cam.sensors):
        at.child(getattr(child, "id", None) or f"_unnamed_{k}", child)


# ------------------------------------------------------------------------------- shapes
@_visit.register
def _(s: Disk, at):
    def write(m):
        problem = s.place(Transform.from_matrix(m))
        if problem:
            raise ValueError(problem)
    at.put("to_world", MATRIX, lambda: s.to_world.matrix.copy(), write, D)
    _shape_children(s, at)


@_visit.register
def _(s: Cylinder, at):
    def write(m):
        if np.linalg.det(m[:3, :3]) == 0:
            raise ValueError("to_world collapses the cylinder (its linear part is singular)")
        s.place(m, f"cylinder {s.id!r}")
    # the unit cylinder's to_world, as Mitsuba's: the rigid frame times (radius, radius, length)
    at.put("to_world", MATRIX, lambda: s.to_world.matrix @ np.diag([s.radius, s.radius, s.length, 1.0]),
           write, D)
    _shape_children(s, at)


# -------------------------------------------------------------------------------- media
@_visit.register(HomogeneousMedium)
@_visit.register(HeterogeneousMedium)
def _(m, at):
    """Mitsuba's keys of a homogeneous or heterogeneous medium: the same four."""
    at.attribute("scale", PYFLOAT, ND, _nonnegative("scale"))
    at.child("albedo", m.albedo)
    at.child("sigma_t", m.sigma_t)
    at.child("phase_function", m.phase)


@_refresh.register
def _(m: HeterogeneousMedium, keys: set):
    m.max_density = float(np.float32(m.scale) * np.float32(m.sigma_t.max()))   # the majorant, as at loading


@_visit.register
def _(v: GridVolume, at):
    def write(data):
        if data.shape[-1] != v.channel_count:
            raise ValueError(f"expected {v.channel_count} channels, got {data.shape[-1]}")
        v.set_data(np.ascontiguousarray(data, np.float32))
    # (a 6-channel grid is an SGGX matrix, whose off-diagonal entries may be negative)
    at.put("data", TENSOR, lambda: v.grid.data, write,
           check=None if v.channel_count == 6 else _nonnegative("volume data"))


@_visit.register
def _(p: SGGXPhase, at):
    at.child("S", p.S)


@_visit.register
def _(p: BlendPhase, at):
    at.child("weight", p.weight)
    at.child("phase_0", p.nested[0])
    at.child("phase_1", p.nested[1])


@_visit.register
def _(v: ConstVolume, at):
    value = at.below("value", None)         # Mitsuba's constvolume holds a constant texture
    if v.uniform:
        value.put("value", FLOAT, lambda: float(v.value[0]), lambda x: v.set_value(np.full(3, x)),
                  check=_nonnegative("value"))
    else:
        value.put("value", COLOR, lambda: v.value.copy(), lambda x: v.set_value(np.asarray(x, np.float64)),
                  check=_nonnegative("value"))


@_refresh.register
def _(m: HomogeneousMedium, keys: set):
    if "albedo" in keys and m.albedo.is_constant and np.any(m.albedo.value > 1):
        raise ValueError(f"albedo must be <= 1, got {m.albedo.value.tolist()}")


@_visit.register
def _(p: HGPhase, at):
    at.attribute("g", FLOAT, D, lambda g: None if -1 < g < 1 else f"g must lie in (-1, 1), got {g}",
                 attr="g_value")


@_visit.register
def _(s: Instance, at):
    def write(m):
        if not np.array_equal(m[3], [0.0, 0.0, 0.0, 1.0]):
            raise ValueError(f"to_world must be affine (last row 0 0 0 1), got {m.tolist()}")
        s.to_world, s._bbox = Transform.from_matrix(m), None
    at.put("to_world", MATRIX, lambda: s.to_world.matrix.copy(), write, ND)


def _curve(s, at, flags, tail: int):
    """Mitsuba's curve keys: control points as x, y, z, radius per point; segment_indices the
    first point of each segment (``tail`` more points follow it in its curve)."""
    def points(v):
        v = v.reshape(-1, 4)
        if np.any(v[:, 3] < 0):
            raise ValueError(f"a control point's radius must be >= 0, got {v[v[:, 3] < 0][0, 3]}")
        s.points, s.radius = np.ascontiguousarray(v[:, :3]), np.ascontiguousarray(v[:, 3])

    def segments(v):
        if v.size and int(v.max()) + tail >= len(s.points):
            raise ValueError(f"segment index {int(v.max())} leaves fewer than {tail} points after it")
        s.segments = v.astype(np.int64)
    at.put("control_point_count", INT, lambda: len(s.points), _fixed(lambda: len(s.points)), ND)
    at.put("segment_indices", UINTS, lambda: s.segments.astype(np.uint32), segments, ND)
    at.put("control_points", FLAT, lambda: np.concatenate([s.points, s.radius[:, None]], 1).reshape(-1),
           points, flags)
    _shape_children(s, at)


@_visit.register
def _(s: BSplineCurve, at):
    _curve(s, at, D, 3)


@_visit.register
def _(s: LinearCurve, at):
    _curve(s, at, ND, 1)


@_visit.register
def _(s: SDFGrid, at):
    def to_world(m):
        if np.linalg.det(m[:3, :3]) == 0:
            raise ValueError(f"to_world must be invertible, got {m.tolist()}")
        s.to_world = Transform.from_matrix(m)

    def grid(v):
        problem = s.set_grid(np.ascontiguousarray(v[..., 0], np.float32))
        if problem:
            raise ValueError(f"the grid {problem}")
    at.put("to_world", MATRIX, lambda: s.to_world.matrix.copy(), to_world, ND)
    at.put("grid", TENSOR, lambda: s.grid[..., None], grid, ND)
    _shape_children(s, at)


@_visit.register
def _(g: ShapeGroupPlugin, at):
    for k, shape in enumerate(g.shapes):
        at.child(shape.id or f"_unnamed_{k}", shape)


@_refresh.register
def _(g: ShapeGroupPlugin, keys: set):
    g._accel = g._bbox = None       # built again over the edited shapes (their instances': _apply)


# ----------------------------------------------------------------------------- textures
@_visit.register
def _(tex: MeshAttribute, at):
    at.attribute("scale", PYFLOAT, ND)


@_visit.register
def _(tex: VolumeTexture, at):
    at.child("volume", tex.volume)


@_visit.register
def _(tex: Checkerboard, at):
    _texture(at, "color0", tex.color0)
    _texture(at, "color1", tex.color1)
    to_uv(at, tex)
