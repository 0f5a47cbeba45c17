"""A loaded scene's parameters, read and changed in place, as Mitsuba's ``mi.traverse``.

    params = pbr.traverse(scene)
    params["red.reflectance.value"] = jt.Color3f(0.2, 0.5, 0.1)
    params.update()              # the scene now renders as if it had been loaded so

``params`` is a mapping with Mitsuba 3.9.1's keys, value types and flags
(``mi.SceneParameters``): ``keys()``, ``params[key]``, ``params[key] = value``,
``update(values=None)``, ``flags(key)`` (ParamFlags), ``keep(regexps)``, ``set_dirty(key)``.
Values are Dr.Jit AD arrays of pbr.jit (``dr.enable_grad`` works on them; on a parameter
Mitsuba marks NonDifferentiable it is refused, at the write or at ``update()``), read from
the plugin when first asked for; a write is checked at once (type, shape, NaN) and reaches
the scene at ``update()``, which also
refreshes what depends on it (a plugin's derived terms, the kind tables, the light sampler,
and for moved vertices the mesh's normals and areas, the shape groups and the accelerator).
A failed update leaves the scene, and the values ``params`` shows, as they were. An edited
scene is no longer the one its file describes: checkpoints and cluster renders (which hash
or reload the file) refuse it.

Keys: a plugin declared at the top of the scene (a shape, an emitter, a sensor, a BSDF or
texture that others refer to) is named by its id (``_unnamed_N`` without one, where Mitsuba
uses a memory address); a nested one by its parent's key and its parameter's name
(``light.emitter``, ``box.bsdf``). Each plugin appears once, under the first key that
reaches it.

========================== ============================== ============ ==================
Plugin                     Keys below the plugin's own    Type         Flags
========================== ============================== ============ ==================
a constant texture          ``value``                     Color3f, or  as its parameter
                                                          Float when
                                                          given as one
                                                          number
bitmap                      ``data``, to_uv               TensorXf     as its parameter;
                                                          (H, W, C);   to_uv: NonDiff.
                                                          Matrix3f
diffuse                     reflectance                   texture      --
plastic                     diffuse_reflectance, (spec-   texture;     --; eta:
                            ular_reflectance), eta        float        NonDifferentiable
roughplastic                diffuse_reflectance, (spec-   texture;     --; alpha, eta:
                            ular_reflectance), alpha, eta Float        Discontinuous
conductor                   eta, k, specular_reflectance  texture      eta, k: Discont.
roughconductor              alpha (or alpha_u, alpha_v),  texture      alpha*, eta, k:
                            eta, k, (specular_reflectance)             Discontinuous
dielectric                  eta, (specular_reflectance,   float;       eta:
                            specular_transmittance)       texture      NonDifferentiable
roughdielectric             eta, alpha (or alpha_u,       Float;       eta, alpha*:
                            alpha_v), (specular_*)        texture      Discontinuous
area                        sampling_weight, radiance     float;       sampling_weight:
                                                          texture      NonDifferentiable
point                       sampling_weight, position,    float;       sampling_weight,
                            intensity                     Point3f;     position:
                                                          texture      NonDifferentiable
constant                    sampling_weight, radiance     float;       as area
                                                          texture
spot                        sampling_weight, intensity,   float;       sampling_weight,
                            to_world, cutoff_angle,       Color3f;     to_world:
                            beam_width                    Matrix4f;    NonDifferentiable
                                                          Float
envmap                      sampling_weight, scale, data, float;       sampling_weight,
                            to_world                      Float;       to_world: NonDiff.;
                                                          TensorXf     data: Discontinuous
                                                          (H, W + 2, 3);
                                                          Matrix4f
mesh (obj, ply, serialized, faces, vertex_positions,      UInt, Float  faces: NonDiff.;
cube, ...)                  vertex_normals,               (flat)       positions, normals:
                            vertex_texcoords                           Discontinuous
rectangle, sphere           to_world                      Matrix4f     Discontinuous
twosided                    brdf_0, (brdf_1)              BSDF         --
perspective                 x_fov, to_world, near_clip,   Float;       NonDifferentiable
                            far_clip, principal_point_    Matrix4f;
                            offset_x, _y                  float (clip)
thinlens                    aperture_radius,              Float;       NonDifferentiable
                            focus_distance, x_fov,        Matrix4f;
                            to_world, near_clip, far_clip float (clip)
========================== ============================== ============ ==================

(parenthesised: only where the scene gives them, as Mitsuba lists them). Shapes list their
``bsdf``, ``emitter``, ``interior_medium`` and ``exterior_medium`` below their own key. The
other plugins' keys (the layered and perturbing BSDFs, principled, checkerboard, directional
lights, orthographic and batch sensors, disks, cylinders, homogeneous media, ...) are in
pbr.plugin_parameters' table. Differences from Mitsuba: ``to_world`` is a
jt.Matrix4f (Mitsuba: AffineTransform4f; a write takes a Matrix4f, a 4×4 array, a
pbr Transform or anything with a ``matrix``); a point light's intensity is always a Color3f;
the default BSDF of shapes without one is not listed (pbr shares one among them); the
envmap's halo columns (0 and W + 1) are rewritten from the opposite edges at update, so
that the map stays periodic; array parameters keep their size. Not listed yet: a shape's
silhouette_sampling_weight and a sensor's shutter (pbr's scenes are static), a film's
parameters, and the plugins pbr.plugin_parameters names as not covered.

With pbr's own BVH (accel="bvh"), a vertex edit that changes a tree's depth compiles a new
kernel (the traversal stack's size is the depth); Embree's (the default) has no such limit.

Once traversed, the scene keeps its parameters as kernel inputs (opaque Dr.Jit arrays: the
kind tables of pbr.kinds, the camera's terms, the envmap's scale and frame, a texture's
to_uv), so that an edit reuses
the compiled render kernel instead of compiling one with new literals.
"""
from __future__ import annotations

import difflib
import enum
import re
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import singledispatch
from typing import Callable

import drjit as dr
import numpy as np

from . import jit as jt
from .bsdfs.conductor import Conductor
from .bsdfs.dielectric import Dielectric
from .bsdfs.diffuse import Diffuse
from .bsdfs.plastic import Plastic
from .bsdfs.roughconductor import RoughConductor
from .bsdfs.roughdielectric import RoughDielectric
from .bsdfs.roughplastic import RoughPlastic, MIN_ALPHA
from .bsdfs.twosided import TwoSided
from .core.transform import Transform
from .emitters.area import AreaEmitter
from .emitters.constant import ConstantEmitter
from .emitters.directional import DirectionalLight
from .emitters.envmap import EnvironmentMap
from .emitters.point import PointLight
from .emitters.spot import SpotLight
from .errors import ParameterError, UnknownParameterError
from .io import angle_weighted_normals
from .kinds import components
from .sensors.batch import BatchSensor
from .sensors.orthographic import OrthographicCamera
from .sensors.perspective import PerspectiveCamera
from .sensors.projective import PerspectiveProjection, rigid_motion_problem
from .sensors.thinlens import SMALLEST_APERTURE, ThinLensCamera
from .shapes.base import Shape
from .shapes.mesh import Mesh
from .shapes.rectangle import Rectangle
from .shapes.sphere import Sphere
from .textures.bitmap import Bitmap
from .textures.constant import ConstantTexture


class ParamFlags(enum.IntFlag):
    """Mitsuba's mi.ParamFlags, with its values."""
    Differentiable = 0
    NonDifferentiable = 1
    Discontinuous = 2
    ReadOnly = 4


# ---------------------------------------------------------------------------- value types
@dataclass(frozen=True)
class ValueType:
    """How a parameter's host value (numpy, float) and its Dr.Jit value correspond."""
    name: str
    to_jit: Callable          # host -> Dr.Jit value
    to_host: Callable         # (checked) numpy array of the right size -> host value
    size: Callable            # host -> number of components a value must have (None: any)


def _color(h):
    return jt.Color3f(*(float(c) for c in h))


COLOR = ValueType("Color3f", _color, lambda a: a.astype(np.float64).reshape(3), lambda h: 3)
POINT = ValueType("Point3f", _color, lambda a: a.astype(np.float64).reshape(3), lambda h: 3)
FLOAT = ValueType("Float", lambda h: jt.Float(float(h)), lambda a: float(a.reshape(-1)[0]),
                  lambda h: 1)
PYFLOAT = ValueType("float", float, lambda a: float(a.reshape(-1)[0]), lambda h: 1)
BOOL = ValueType("bool", bool, lambda a: bool(a.reshape(-1)[0]), lambda h: 1)
INT = ValueType("int", int, lambda a: int(a.reshape(-1)[0]), lambda h: 1)
FLAT = ValueType("Float", jt.floats,
                 lambda a: a.astype(np.float32).reshape(-1), lambda h: h.size)
UINTS = ValueType("UInt", jt.uints,
                  lambda a: a.astype(np.uint32).reshape(-1), lambda h: h.size)
TENSOR = ValueType("TensorXf", jt.tensor,
                   lambda a: a.astype(np.float32), lambda h: h.size)
MATRIX3 = ValueType("Matrix3f", lambda h: jt.Matrix3f(np.asarray(h, np.float32)),
                    lambda a: a.astype(np.float64).reshape(3, 3), lambda h: 9)
MATRIX = ValueType("Matrix4f", lambda h: jt.Matrix4f(np.asarray(h, np.float32)),
                   lambda a: a.astype(np.float64).reshape(4, 4), lambda h: 16)


def _as_numpy(key: str, value, vtype: ValueType, shape: tuple) -> np.ndarray:
    """value as a float64 numpy array of the parameter's size (a number broadcasts to a colour)."""
    if vtype in (MATRIX, MATRIX3):
        value = getattr(value, "matrix", value)
    if isinstance(value, (str, bytes)) or value is None:
        raise ParameterError(key, f"expected a {vtype.name}, got {type(value).__name__} {value!r}")
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ParameterError(key, f"expected a {vtype.name}, got {type(value).__name__}: {e}") from None
    if vtype in (COLOR, POINT) and a.size == 1:
        a = np.repeat(a.reshape(-1), 3)
    want = int(np.prod(shape))
    if a.size != want or (vtype is TENSOR and a.shape != shape):
        raise ParameterError(key, f"expected a {vtype.name} of shape {shape}, got shape {a.shape}")
    if vtype in (TENSOR, MATRIX, MATRIX3):
        a = a.reshape(shape)
    if not np.all(np.isfinite(a)):
        raise ParameterError(key, f"values must be finite, got {_excerpt(a)}")
    return a


def _excerpt(a: np.ndarray) -> str:
    flat = a.reshape(-1)
    bad = flat[~np.isfinite(flat)]
    return f"{bad.size} non-finite of {flat.size} ({bad[:3].tolist()})" if bad.size else str(flat[:6].tolist())


# ------------------------------------------------------------------------------ parameters
@dataclass
class Parameter:
    """One parameter: where it lives and how it is read, checked and written there."""
    vtype: ValueType
    read: Callable            # () -> host value from the plugin
    write: Callable           # (host value) -> None, into the plugin
    chain: tuple              # the plugins above it, outermost first; the last holds it
    prefixes: tuple           # the key of each plugin of chain
    flags: ParamFlags
    check: Callable | None = None   # (host value) -> what is wrong with it, or None


@dataclass
class _Place:
    """Where the traversal is: a plugin, its key prefix and the plugins above it."""
    walk: "_Walk"
    prefix: str
    chain: tuple
    prefixes: tuple
    flags: ParamFlags

    def below(self, name: str, obj, flags=ParamFlags.Differentiable) -> "_Place":
        """The place of obj, the plugin's parameter ``name`` (obj None: a plain group of values)."""
        prefix = f"{self.prefix}.{name}"
        if obj is None:
            return _Place(self.walk, prefix, self.chain, self.prefixes, self.flags | flags)
        return _Place(self.walk, prefix, self.chain + (obj,), self.prefixes + (prefix,), self.flags | flags)

    def put(self, name: str, vtype, read, write, flags=ParamFlags.Differentiable, check=None):
        if flags & ParamFlags.NonDifferentiable:       # as Mitsuba: not both in its own flags
            flags &= ~ParamFlags.Discontinuous
        flags = self.flags | flags                       # (a parent's are added: bumpmap's to_uv)
        self.walk.entries[f"{self.prefix}.{name}"] = Parameter(vtype, read, write, self.chain,
                                                               self.prefixes, flags, check)

    def attribute(self, name: str, vtype, flags=ParamFlags.Differentiable, check=None, attr=None):
        """The plugin's attribute ``attr`` (default ``name``) as parameter ``name``."""
        obj, attr = self.chain[-1], attr or name
        self.put(name, vtype, lambda: getattr(obj, attr), lambda v: setattr(obj, attr, v), flags, check)

    def child(self, name: str, obj, flags=ParamFlags.Differentiable):
        self.walk.visit(obj, f"{self.prefix}.{name}", self.chain, self.prefixes, self.flags | flags)


@dataclass
class _Walk:
    entries: dict = field(default_factory=dict)
    seen: set = field(default_factory=set)
    names: set = field(default_factory=set)

    def visit(self, obj, name: str, chain: tuple = (), prefixes: tuple = (),
              flags=ParamFlags.Differentiable):
        if obj is None or id(obj) in self.seen:
            return
        self.seen.add(id(obj))
        base, n = name, 1
        while name in self.names:             # Mitsuba's rule for a repeated prefix
            name, n = f"{base}_{n}", n + 1
        self.names.add(name)
        _visit(obj, _Place(self, name, chain + (obj,), prefixes + (name,), ParamFlags(flags)))


def _nonnegative(what):
    def check(v):
        a = np.asarray(v)
        if np.all(a >= 0):
            return None
        if a.size <= 6:
            return f"{what} must be >= 0, got {a.tolist()}"
        bad = a[a < 0]
        return f"{what} must be >= 0, got {bad.size} negative of {a.size} ({bad[:3].tolist()}, ...)"
    return check


def _positive(v):
    return None if v > 0 else f"must be > 0, got {v}"


def _interface_eta(b):
    """The check of a dielectric interface's ``eta``: > 0, and unchanged where the interior is
    dispersive (spectral mode, pbr.spectral.dispersion), whose n(λ) rendering reads instead:
    an edit of its n_d would have no effect. (Mitsuba has no dispersive IOR to mirror.)"""
    def check(v):
        if b.dispersion is not None and not np.all(np.asarray(v, np.float32) == np.float32(b.eta)):
            return (f"the interior IOR is dispersive ({b.dispersion.formula}, "
                    f"coefficients {list(b.dispersion.coefficients)}): in spectral mode n(λ) is "
                    f"rendered and eta ({b.eta:g}, n_d / ext_ior) is not read; edit the scene's "
                    f"int_ior or cauchy_*/sellmeier_* and load it again")
        return _positive(v)
    return check


# ------------------------------------------------------------------------- the plugins
@singledispatch
def _visit(obj, at: _Place) -> None:
    """Register obj's parameters (and visit its children) at ``at``; most plugins have none yet."""


def _texture(at: _Place, name: str, tex, flags=ParamFlags.Differentiable, color=False, check=None):
    """A texture parameter of the plugin at ``at``: its value or data below ``name``."""
    if tex is None:
        return
    plain = isinstance(tex, ConstantTexture) and type(tex).eval is ConstantTexture.eval
    if plain and id(tex) not in at.walk.seen:      # (a subclass may not evaluate its value)
        at.walk.seen.add(id(tex))
        uniform = getattr(tex, "uniform", False) and not color
        place = at.below(name, tex, flags)
        if uniform:
            place.put("value", FLOAT, lambda: float(tex.value[0]),
                      lambda v: setattr(tex, "value", np.full(3, v)), check=check)
        else:
            place.put("value", COLOR, lambda: tex.value.copy(),
                      lambda v: setattr(tex, "value", np.asarray(v, np.float64)), check=check)
        return
    at.child(name, tex, flags)


def to_uv(at: _Place, tex) -> None:
    """A texture's uv transform, made a kernel input (a jt.Matrix3f, as the textures read it)."""
    def kernel_input(m):
        m = jt.Matrix3f(np.asarray(m, np.float32).reshape(3, 3))
        dr.make_opaque(m)
        return m
    tex.to_uv = kernel_input(tex.to_uv)
    at.put("to_uv", MATRIX3, lambda: np.asarray(tex.to_uv, np.float64).reshape(3, 3),
           lambda v: setattr(tex, "to_uv", kernel_input(v)), ParamFlags.NonDifferentiable)


@_visit.register
def _(tex: Bitmap, at: _Place):
    at.put("data", TENSOR, lambda: np.asarray(tex.texture.tensor().numpy(), np.float32),
           tex.set_texels)
    to_uv(at, tex)


@_visit.register
def _(b: Diffuse, at: _Place):
    _texture(at, "reflectance", b.reflectance, check=_nonnegative("reflectance"))


@_visit.register
def _(b: Plastic, at: _Place):
    _texture(at, "diffuse_reflectance", b.diffuse_reflectance, check=_nonnegative("reflectance"))
    _texture(at, "specular_reflectance", b.specular_reflectance)
    at.attribute("eta", PYFLOAT, ParamFlags.NonDifferentiable, _positive)


@_visit.register
def _(b: RoughPlastic, at: _Place):
    _texture(at, "diffuse_reflectance", b.diffuse_reflectance, check=_nonnegative("reflectance"))
    _texture(at, "specular_reflectance", b.specular_reflectance)
    # α = 0 is clamped, as at loading
    at.put("alpha", FLOAT, lambda: b.alpha, lambda v: setattr(b, "alpha", float(np.float32(max(v, MIN_ALPHA)))),
           ParamFlags.Discontinuous, _nonnegative("alpha"))
    at.attribute("eta", FLOAT, ParamFlags.Discontinuous, _positive)


def _alphas(at: _Place, b):
    if b.isotropic:
        _texture(at, "alpha", b.alpha_u, ParamFlags.Discontinuous, check=_nonnegative("alpha"))
    else:
        _texture(at, "alpha_u", b.alpha_u, ParamFlags.Discontinuous, check=_nonnegative("alpha_u"))
        _texture(at, "alpha_v", b.alpha_v, ParamFlags.Discontinuous, check=_nonnegative("alpha_v"))


@_visit.register
def _(b: Conductor, at: _Place):
    _texture(at, "eta", b.eta, ParamFlags.Discontinuous)
    _texture(at, "k", b.k, ParamFlags.Discontinuous)
    _texture(at, "specular_reflectance", b.specular_reflectance)


@_visit.register
def _(b: RoughConductor, at: _Place):
    _alphas(at, b)
    _texture(at, "eta", b.eta, ParamFlags.Discontinuous)
    _texture(at, "k", b.k, ParamFlags.Discontinuous)
    _texture(at, "specular_reflectance", b.specular_reflectance)


@_visit.register
def _(b: Dielectric, at: _Place):
    at.attribute("eta", PYFLOAT, ParamFlags.NonDifferentiable, _interface_eta(b))
    _texture(at, "specular_reflectance", b.specular_reflectance)
    _texture(at, "specular_transmittance", b.specular_transmittance)


@_visit.register
def _(b: RoughDielectric, at: _Place):
    at.attribute("eta", FLOAT, ParamFlags.Discontinuous, _interface_eta(b))
    _alphas(at, b)
    _texture(at, "specular_reflectance", b.specular_reflectance)
    _texture(at, "specular_transmittance", b.specular_transmittance)


def _sampling_weight(at: _Place):
    at.attribute("sampling_weight", PYFLOAT, ParamFlags.NonDifferentiable, _nonnegative("sampling_weight"))


@_visit.register
def _(e: AreaEmitter, at: _Place):
    _sampling_weight(at)
    _texture(at, "radiance", e.radiance, color=True, check=_nonnegative("radiance"))


@_visit.register
def _(e: ConstantEmitter, at: _Place):
    _sampling_weight(at)
    _texture(at, "radiance", e.radiance, color=True, check=_nonnegative("radiance"))


@_visit.register
def _(e: PointLight, at: _Place):
    def intensity(v):
        e.intensity = np.asarray(v, np.float64)
        e._intensity_4pi = e.intensity * 4.0 * dr.pi
    _sampling_weight(at)
    at.put("position", POINT, lambda: np.asarray(e.position, np.float64),
           lambda v: setattr(e, "position", np.asarray(v, np.float64)), ParamFlags.NonDifferentiable)
    at.below("intensity", None).put("value", COLOR, lambda: np.asarray(e.intensity, np.float64), intensity,
              check=_nonnegative("intensity"))


@_visit.register
def _(e: SpotLight, at: _Place):
    _sampling_weight(at)
    at.below("intensity", None).put("value", COLOR, lambda: np.asarray(e.intensity, np.float64),
                                    lambda v: setattr(e, "intensity", np.asarray(v, np.float64)),
                                    check=_nonnegative("intensity"))
    at.put("to_world", MATRIX, lambda: e.to_world.matrix.copy(), lambda v: e.place(Transform.from_matrix(v)),
           ParamFlags.NonDifferentiable)
    at.put("cutoff_angle", FLOAT, lambda: e.cutoff_angle, lambda v: setattr(e, "cutoff_angle", float(v)),
           check=_within_open(0.0, 180.0))
    at.attribute("beam_width", FLOAT, check=_nonnegative("beam_width"))


def _within_open(lo, hi):
    def check(v):
        return None if lo < v <= hi else f"must lie in ({lo:g}, {hi:g}], got {v}"
    return check


@_visit.register
def _(e: EnvironmentMap, at: _Place):
    def data(v):
        inner = np.ascontiguousarray(v[:, 1:-1])          # the halo follows the edges
        e.set_texels(inner, f"envmap '{e.filename}'")
    _sampling_weight(at)
    at.put("scale", FLOAT, lambda: _number(e.scale), lambda v: setattr(e, "scale", float(v)),
           check=_nonnegative("scale"))
    # spectral mode: cells of model coefficients (any sign) and their scale f >= 0
    texels = _nonnegative("envmap texels")
    check = (lambda v: texels(np.asarray(v)[..., 3:])) if e.mode.is_spectral else texels
    at.put("data", TENSOR, lambda: np.asarray(e.texture.tensor().numpy(), np.float32), data,
           ParamFlags.Discontinuous, check)
    at.put("to_world", MATRIX, lambda: _rotation_matrix(e.to_world), lambda v: _rotate_envmap(e, v),
           ParamFlags.NonDifferentiable)


def _rotation_matrix(rows) -> np.ndarray:
    """The 4×4 matrix of 3×3 rows (numbers or the width-1 kernel inputs of _opaque_terms)."""
    m = np.eye(4)
    m[:3, :3] = [[_number(c) for c in row] for row in rows]
    return m


def _rotate_envmap(e: EnvironmentMap, m: np.ndarray) -> None:
    r = m[:3, :3]
    if np.abs(r @ r.T - np.eye(3)).max() > 1e-3:       # (a translation is ignored, as at loading)
        raise ValueError(f"to_world of an envmap must be a rotation, got linear part {r.tolist()}")
    e.to_local, e.to_world = r.T.tolist(), r.tolist()


def _shape_children(s: Shape, at: _Place):
    at.child("bsdf", s.bsdf)
    at.child("emitter", s.emitter)
    at.child("interior_medium", s.interior_medium)
    at.child("exterior_medium", s.exterior_medium)


@_visit.register
def _(s: Shape, at: _Place):
    _shape_children(s, at)


@_visit.register
def _(m: Mesh, at: _Place):
    if isinstance(m, Rectangle):              # Mitsuba's rectangle is no mesh: its to_world
        at.put("to_world", MATRIX, lambda: m.to_world.matrix.copy(),
               lambda v: m.set_to_world(Transform.from_matrix(v)), ParamFlags.Discontinuous)
    else:
        _mesh(m, at)
    _shape_children(m, at)


@_visit.register
def _(s: Sphere, at: _Place):
    def to_world(v):
        problem = s.place(Transform.from_matrix(v))
        if problem:
            warnings.warn(f"sphere {s.id!r}: {problem}", stacklevel=4)
    at.put("to_world", MATRIX, lambda: s.to_world.matrix.copy(), to_world, ParamFlags.Discontinuous)
    _shape_children(s, at)


def _mesh(m: Mesh, at: _Place):
    def faces(v):
        if v.size and v.max() >= len(m.positions):
            raise ValueError(f"face index {int(v.max())} out of range for {len(m.positions)} vertices")
        m.faces = v.reshape(-1, 3)

    def normals(v):
        m.normals = v.reshape(-1, 3)
    at.put("faces", UINTS, lambda: m.faces.reshape(-1).copy(), faces, ParamFlags.NonDifferentiable)
    at.put("vertex_positions", FLAT, lambda: m.positions.reshape(-1).copy(),
           lambda v: setattr(m, "positions", v.reshape(-1, 3)), ParamFlags.Discontinuous)
    at.put("vertex_normals", FLAT,
           lambda: np.zeros(0, np.float32) if m.normals is None else m.normals.reshape(-1).copy(),
           normals, ParamFlags.Discontinuous)
    at.put("vertex_texcoords", FLAT,
           lambda: np.zeros(0, np.float32) if m.uvs is None else m.uvs.reshape(-1).copy(),
           lambda v: setattr(m, "uvs", v.reshape(-1, 2) if v.size else None))
    for name, values in m.attributes.items():       # vertex_color, face_weight, ... (Mitsuba's names)
        at.put(name, FLAT, lambda name=name: m.attributes[name].reshape(-1),
               lambda v, name=name, k=values.shape[1]: setattr(m, "attributes", {**m.attributes, name: v.reshape(-1, k)}))


@_visit.register
def _(b: TwoSided, at: _Place):
    at.child("brdf_0", b.front)
    at.child("brdf_1", b.back)          # (the same BSDF, listed once, where it has one)


@_visit.register
def _(cam: PerspectiveProjection, at: _Place):
    def fov(v):
        if not 0 < v < 180:
            raise ValueError(f"x_fov must lie in (0, 180) degrees, got {v}")
        cam.x_fov = float(v)

    def to_world(v):
        problem = rigid_motion_problem(v)
        if problem:
            raise ValueError(problem)
        cam.to_world = Transform.from_matrix(v)
    if isinstance(cam, ThinLensCamera):      # 0 is replaced by the smallest aperture, as at loading
        at.put("aperture_radius", FLOAT, lambda: _number(cam.aperture_radius),
               lambda v: setattr(cam, "aperture_radius", float(v) if v > 0 else SMALLEST_APERTURE),
               ParamFlags.NonDifferentiable, _nonnegative("aperture_radius"))
        at.put("focus_distance", FLOAT, lambda: _number(cam.focus_distance),
               lambda v: setattr(cam, "focus_distance", float(v)), ParamFlags.NonDifferentiable, _positive)
    clip_planes(at, cam)
    at.put("x_fov", FLOAT, lambda: cam.x_fov, fov, ParamFlags.NonDifferentiable)
    for k, axis in enumerate("xy" if isinstance(cam, PerspectiveCamera) else ""):   # (not thinlens')
        at.put(f"principal_point_offset_{axis}", FLOAT, lambda k=k: cam.principal_point_offset[k],
               lambda v, k=k: _set_principal_point(cam, k, v), ParamFlags.NonDifferentiable)
    at.put("to_world", MATRIX, lambda: cam.to_world_matrix.copy(), to_world, ParamFlags.NonDifferentiable)


def _set_principal_point(cam, k: int, v: float) -> None:
    offset = list(cam.principal_point_offset)
    offset[k] = float(v)
    cam.principal_point_offset = tuple(offset)


def clip_planes(at: _Place, cam) -> None:
    """A projective camera's near_clip and far_clip (Mitsuba: float, NonDifferentiable)."""
    for name in ("near_clip", "far_clip"):
        at.attribute(name, PYFLOAT, ParamFlags.NonDifferentiable, _positive)


def refresh_clip_planes(cam) -> None:
    if not cam.far_clip > cam.near_clip:
        raise ValueError(f"far_clip {cam.far_clip} must be greater than near_clip {cam.near_clip}")
    cam._clip = (cam.near_clip, cam.far_clip)


# -------------------------------------------------------------- refreshing derived state
@singledispatch
def _refresh(obj, keys: set) -> None:
    """Recompute what obj derives from its parameters after ``keys`` (names below it) changed."""
    if hasattr(obj, "parameters_changed"):
        obj.parameters_changed()


@_refresh.register
def _(m: Mesh, keys: set):
    if not keys - {"bsdf", "emitter"}:     # only its children changed
        return
    if m.normals is not None and "vertex_positions" in keys and "vertex_normals" not in keys:
        m.normals = angle_weighted_normals(m.positions, m.faces)   # as Mitsuba: from the new positions
    m._build_sampling()          # areas, 1/A (Mesh's own: what loading computes)
    m._jt_pos = None             # the sampling arrays, rebuilt on first use


@_refresh.register
def _(cam: PerspectiveProjection, keys: set):
    refresh_clip_planes(cam)
    cam._update_pose()
    cam._update_film()


def _number(v) -> float:
    """A Python float of a number or of a width-1 Dr.Jit array (an opaque parameter)."""
    return float(v[0]) if dr.is_array_v(v) else float(v)


def _opaque(v):
    """Numbers (in lists and tuples) as width-1 opaque jt.Floats: kernel inputs, not literals."""
    if isinstance(v, (list, tuple)):
        return type(v)(_opaque(c) for c in v)
    return dr.opaque(jt.Float, _number(v))


def _cameras(sensors: list) -> list:
    """The sensors and those of batch sensors."""
    return [c for s in sensors for c in ([s] + _cameras(s.sensors) if isinstance(s, BatchSensor) else [s])]


def _opaque_terms(scene) -> None:
    """The terms kernels read outside the kind tables as kernel inputs: the perspective
    cameras', an environment's scale and bounding sphere (which moves with the geometry)."""
    for cam in _cameras(scene.sensors):
        if isinstance(cam, (PerspectiveCamera, ThinLensCamera)):
            for name in ("_rotation", "_origin", "_tan_x", "_tan_y", "_image_rect", "_normalization"):
                setattr(cam, name, _opaque(getattr(cam, name)))
        if isinstance(cam, OrthographicCamera):
            cam._matrix, cam._direction = _opaque((cam._matrix, cam._direction))
        if isinstance(cam, (PerspectiveCamera, ThinLensCamera, OrthographicCamera)):
            cam._clip, cam._film_scale, cam._film_offset = _opaque((cam._clip, cam._film_scale, cam._film_offset))
        if isinstance(cam, ThinLensCamera):
            cam.focus_distance, cam.aperture_radius = _opaque((cam.focus_distance, cam.aperture_radius))
    for e in scene.emitters:
        if isinstance(e, EnvironmentMap):
            e.scale = _opaque(e.scale)
            e.to_local, e.to_world = _opaque((e.to_local, e.to_world))
        if isinstance(e, (EnvironmentMap, ConstantEmitter, DirectionalLight)):
            center, radius = e.bsphere
            e.bsphere = (dr.opaque(jt.Array3f, [_number(c) for c in components(center)]), _opaque(radius))


# ------------------------------------------------------------------------ the mapping
def _jit_ids(value) -> int:
    """A hash of the Dr.Jit variables value refers to (an in-place edit changes it)."""
    return hash(tuple(dr.detail.collect_indices(value)))


class _Values(dict):
    """The parameters' Dr.Jit values, each read from its plugin when first asked for: a
    traversal copies no mesh or texture that is never read."""

    def __init__(self, entries: dict):
        super().__init__()
        self.entries = entries

    def __missing__(self, key: str):
        e = self.entries[key]
        value = self[key] = e.vtype.to_jit(e.read())
        return value


class _Shapes(dict):
    """Each parameter's shape, as its value had it when first read (a write keeps it)."""

    def __init__(self, values: _Values):
        super().__init__()
        self.values = values

    def __missing__(self, key: str):
        vtype, value = self.values.entries[key].vtype, self.values[key]
        if vtype is TENSOR:
            shape = tuple(value.shape)
        elif vtype in (MATRIX, MATRIX3):
            shape = (3, 3) if vtype is MATRIX3 else (4, 4)
        elif vtype in (FLAT, UINTS):
            shape = (dr.width(value),)
        else:
            shape = (vtype.size(None),)
        self[key] = shape
        return shape


class SceneParameters(Mapping):
    """The parameters of a scene (pbr.traverse), as Mitsuba's mi.SceneParameters."""

    def __init__(self, scene, entries: dict):
        self._scene = scene
        self._entries = entries
        self._values = _Values(entries)
        self._shapes = _Shapes(self._values)
        self._read_ids: dict = {}
        self._dirty: set = set()

    # -- Mapping
    def _entry(self, key: str) -> Parameter:
        try:
            return self._entries[key]
        except KeyError:
            close = difflib.get_close_matches(str(key), list(self._entries), n=3)
            hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
            raise UnknownParameterError(key, f"no such parameter{hint}") from None

    def __getitem__(self, key: str):
        self._entry(key)
        value = self._values[key]
        self._read_ids.setdefault(key, _jit_ids(value))
        return value

    def __setitem__(self, key: str, value):
        e = self._entry(key)
        if e.flags & ParamFlags.ReadOnly:
            raise ParameterError(key, "is read-only")
        self._refuse_gradient(key, value)
        a = _as_numpy(key, value, e.vtype, self._shapes[key])
        if e.vtype in (PYFLOAT, BOOL, INT):
            self._values[key] = e.vtype.to_host(a)
        elif dr.is_array_v(value) and type(value) is type(self._values[key]):
            self._values[key] = value     # the caller's array itself (its AD graph, if any)
        else:
            self._values[key] = e.vtype.to_jit(e.vtype.to_host(a))
        self._dirty.add(key)

    def _refuse_gradient(self, key: str, value) -> None:
        """A parameter Mitsuba marks non-differentiable takes no value that carries a gradient."""
        if (self._entries[key].flags & ParamFlags.NonDifferentiable and dr.is_array_v(value)
                and dr.grad_enabled(value)):
            raise ParameterError(key, "is not differentiable (ParamFlags.NonDifferentiable, as in Mitsuba), "
                                      "but its value has gradients enabled: dr.disable_grad() it or "
                                      "write dr.detach(value)")

    def __contains__(self, key) -> bool:
        return key in self._entries

    def __len__(self) -> int:
        return len(self._entries)

    def __iter__(self):
        """(key, value) pairs, as Mitsuba's SceneParameters iterates."""
        return ((k, self[k]) for k in list(self._entries))

    def items(self):
        return iter(self)

    def keys(self):
        return self._entries.keys()

    def flags(self, key: str) -> ParamFlags:
        return self._entry(key).flags

    def set_dirty(self, key: str) -> None:
        """Mark key as changed (after an in-place edit that update() cannot see, e.g. a scatter)."""
        self._entry(key)
        self._dirty.add(key)

    def keep(self, keys) -> None:
        """Keep only the keys that one of the regular expressions ``keys`` matches (re.match)."""
        patterns = [re.compile(k).match for k in (keys if isinstance(keys, list) else [keys])]
        kept = [k for k in self._entries if any(p(k) for p in patterns)]
        self._entries = {k: self._entries[k] for k in kept}

    # -- update
    def update(self, values: Mapping | None = None) -> list:
        """Push the changed values into the scene and refresh what depends on them; returns
        [(plugin, keys changed below it)] as Mitsuba does. ``values``: written first (keys
        the mapping lacks are skipped, as by Mitsuba)."""
        for k, v in (values or {}).items():
            if k in self:
                self[k] = v
        for k, ids in self._read_ids.items():        # edited in place since read
            if k in self._entries and _jit_ids(self._values[k]) != ids:
                self._dirty.add(k)
        for k in self._read_ids:                     # dr.enable_grad(params[k]) since read
            if k in self._entries:
                self._refuse_gradient(k, self._values[k])
        dirty = [k for k in self._entries if k in self._dirty]
        self._dirty.clear()
        self._read_ids.clear()
        if not dirty:
            return []
        saved = _Snapshot(self._scene, [self._entries[k] for k in dirty])
        try:
            changed = self._apply({k: self._checked(k) for k in dirty})
        except Exception:
            saved.restore()            # the scene as it was, and the values it holds
            for k in dirty:
                self._values.pop(k, None)            # read again from the plugin
            raise
        self._reread(dirty, changed)
        # No longer the scene its file or dict describes: checkpoints and cluster renders, which
        # hash or reload that, refuse it (pbr.checkpoint.scene_hash_of) instead of mixing the two.
        self._scene.load_source = None
        dr.eval()
        return [(obj, keys) for obj, keys in changed]

    def _checked(self, key: str):
        e = self._entries[key]
        a = _as_numpy(key, self._values[key], e.vtype, self._shapes[key])
        host = e.vtype.to_host(a)
        problem = e.check(host) if e.check is not None else None
        if problem:
            raise ParameterError(key, problem)
        return host

    def _apply(self, hosts: dict) -> list:
        """Write, then refresh the plugins bottom-up and the scene; errors name the keys."""
        below: dict = {}                              # id(plugin) -> (plugin, depth, {names})
        for key, host in hosts.items():
            e = self._entries[key]
            try:
                e.write(host)
            except ValueError as err:
                raise ParameterError(key, str(err)) from None
            for depth, (obj, prefix) in enumerate(zip(e.chain, e.prefixes)):
                # what changed below obj, by the name obj gives it (Mitsuba's parameters_changed)
                _, _, names, keys = below.setdefault(id(obj), (obj, depth, set(), []))
                names.add(key[len(prefix) + 1:].split(".")[0])
                keys.append(key)
        order = sorted(below.values(), key=lambda t: -t[1])
        for obj, _, names, keys in order:
            try:
                _refresh(obj, names)
            except ValueError as err:
                raise ParameterError(", ".join(sorted(set(keys))), str(err)) from None
        geometry = any(isinstance(self._entries[k].chain[-1], Shape) for k in hosts)   # a shape's own
        if geometry:
            for s in self._scene.shapes:
                if hasattr(s, "shapegroup"):      # an instance's bounds follow its group's shapes
                    s._bbox = None
        emitters = any(obj in self._scene.emitters for obj, *_ in order)
        self._scene.parameters_changed(geometry=geometry, emitters=emitters)
        _opaque_terms(self._scene)
        return [(obj, names) for obj, _, names, _ in order]

    def _reread(self, dirty: list, changed: list) -> None:
        """Values of untouched keys of the refreshed plugins (a mesh's recomputed normals)."""
        touched = {id(obj) for obj, _ in changed}
        for k, e in self._entries.items():
            if k not in dirty and id(e.chain[-1]) in touched:
                self._values.pop(k, None)

    def __repr__(self) -> str:
        if not self._entries:
            return "SceneParameters[]"
        width = max(len(k) for k in self._entries) + 2
        lines = []
        for k, e in self._entries.items():
            f = "" if e.flags & (ParamFlags.NonDifferentiable | ParamFlags.ReadOnly) else "∂"
            f += ", D" if e.flags & ParamFlags.Discontinuous else ""
            lines.append(f"  {k:{width}}  {f:7}  {type(self._values[k]).__name__:9} "
                         f"{type(e.chain[-1]).__name__}")
        return "SceneParameters[\n" + "\n".join(lines) + "\n]"


class _Snapshot:
    """The attributes of the scene and of the plugins an update may change, to put back."""

    def __init__(self, scene, entries: list):
        objs = {id(scene): scene}
        for e in entries:
            objs.update((id(o), o) for o in e.chain)
        if any(isinstance(o, Shape) for e in entries for o in e.chain):   # bounds move
            objs.update((id(o), o) for o in scene.shapes + scene.emitters + scene.sensors)
        self._saved = [(o, dict(vars(o))) for o in objs.values()]

    def restore(self) -> None:
        for obj, attrs in self._saved:
            obj.__dict__.clear()
            obj.__dict__.update(attrs)


# ---------------------------------------------------------------------------- traverse
def traverse(scene) -> SceneParameters:
    """The parameters of ``scene`` (module docstring), with its parameters made kernel inputs."""
    # the other plugins' keys, registered at the first call (the module imports this one)
    from . import plugin_parameters  # noqa: F401
    walk = _Walk()
    unnamed = iter(range(1 << 30))

    def name(obj):
        return getattr(obj, "id", None) or f"_unnamed_{next(unnamed)}"
    top_emitters = [e for e in scene.emitters if not getattr(e, "is_area", False)]
    groups = list({id(s.shapegroup): s.shapegroup for s in scene.shapes if hasattr(s, "shapegroup")}.values())
    for obj in list(scene.sensors) + list(scene.declared) + list(scene.shapes) + groups + top_emitters:
        walk.visit(obj, name(obj))
    if not scene.opaque_parameters:
        scene.opaque_parameters = True
        _opaque_terms(scene)
        scene.parameters_changed()
    return SceneParameters(scene, walk.entries)

