"""Ellipsoid sets, the data of the ``ellipsoids`` and ``ellipsoidsmesh`` shapes (Mitsuba's
EllipsoidsData): per ellipsoid a center c, scales s, a rotation quaternion q = (x, y, z, w)
and an extent e, and arbitrary per-ellipsoid attributes.

The ellipsoid is { c + R(q) diag(s e) u : |u| = 1 }, R(q) the matrix of Dr.Jit's
``quat_to_matrix``, which does not normalize q (a quaternion of norm ≠ 1 gives no rotation:
pbr refuses those whose norm is off by more than QUAT_TOLERANCE, which Mitsuba takes as they
are). The extent is the shape's ``extent`` parameter, or with ``extent_adaptive_clamping``

    e_i = extent · sqrt(2 log(opacity_i / 0.01)) / 3,

the radius at which a Gaussian of peak opacity_i falls to 0.01 (NaN for opacity_i < 0.01,
which Mitsuba's intersection never hits; pbr leaves such ellipsoids out).

The data comes from exactly one of:

* ``data``: a tensor (N, 10) or (N·10,) of rows (c, s, q);
* ``centers`` (N, 3), ``scales`` (N, 3) and ``quaternions`` (N, 4) tensors;
* ``filename``: a PLY file whose first element holds, all float32, x y z nx ny nz, the
  attributes, scale_0..2 (log scales: s = max(exp(·), 1e-6) · scale_factor · the mean scale
  of to_world) and rot_0..3 (w x y z; normalized after to_world's rotation). A 3D Gaussian
  splatting file (attributes f_dc_0 .. f_rest_*, opacity) gives ``sh_coeffs`` (reordered
  to coefficient-major RGB triples) and ``opacities`` (the sigmoid of opacity, clipped to
  [1e-8, 1 - 1e-8]); any other file gives one attribute per run of properties sharing the
  prefix before their last ``_``.

Every other tensor parameter of the shape is an attribute (N, D).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..io.ply import read_ply_elements
from .base import Shape, outward

#: Floats per ellipsoid in ``data``: center, scale, quaternion.
STRUCT_SIZE = 10
#: Largest accepted | |q| − 1 | of a given quaternion.
QUAT_TOLERANCE = 1e-3
#: Gaussian response at which adaptive clamping cuts an ellipsoid off.
ADAPTIVE_ALPHA = 0.01


@dataclass
class EllipsoidSet:
    """N ellipsoids, float32: centers (N, 3), scales (N, 3), quats (N, 4) (x, y, z, w),
    extents (N,); attributes name -> (N, D)."""
    centers: np.ndarray
    scales: np.ndarray
    quats: np.ndarray
    extents: np.ndarray
    attributes: dict = field(default_factory=dict)

    @property
    def count(self) -> int:
        return len(self.centers)

    def radii(self) -> np.ndarray:
        """(N, 3) float32 semi-axes s · e (the float32 product Mitsuba forms)."""
        return self.scales * self.extents[:, None]

    def valid(self) -> np.ndarray:
        """(N,) whether an ellipsoid has finite, positive semi-axes (adaptive clamping may
        give it NaN ones)."""
        r = self.radii()
        return np.all(np.isfinite(r) & (r > 0), axis=1)

    def rotations(self) -> np.ndarray:
        """(N, 3, 3) float64 R(q), rows first (Dr.Jit's quat_to_matrix, unnormalized q)."""
        rows = quat_to_matrix(*(self.quats[:, k].astype(np.float64) for k in range(4)))
        return np.stack([np.stack(r, axis=-1) for r in rows], axis=1)

    def boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """(N, 3) float32 world boxes, rounded outwards: c ± d, d_i = |row i of R^-T ∘ s e|
        (R^-T = R for a unit q; the inverse covers the surface Mitsuba's test, which uses
        R^T, finds for a slightly non-unit one). Invalid ellipsoids get empty boxes."""
        ok = self.valid()
        rot = self.rotations()
        rot[~ok] = np.eye(3)
        m = np.linalg.inv(np.transpose(rot, (0, 2, 1)))
        delta = np.linalg.norm(m * np.where(ok[:, None], self.radii(), 0.0)[:, None, :], axis=2)
        c = self.centers.astype(np.float64)
        return outward(c - delta, c + delta)


def quat_to_matrix(x, y, z, w):
    """Rows of Dr.Jit's quat_to_matrix of (x, y, z, w), for numpy or jt values:
    q' = √2 q, R = I − [[y'²+z'², −(x'y'−z'w'), …]] (no normalization)."""
    s = math.sqrt(2.0)
    x, y, z, w = x * s, y * s, z * s, w * s
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    xw, yw, zw = x * w, y * w, z * w
    return ((1.0 - (yy + zz), xy - zw, xz + yw),
            (xy + zw, 1.0 - (xx + zz), yz - xw),
            (xz - yw, yz + xw, 1.0 - (xx + yy)))


def read_ellipsoids(props, skip: tuple[str, ...] = ()) -> EllipsoidSet:
    """The ellipsoids of a shape's Properties (see the module docstring); ``skip``: the
    shape's own parameters that are not attributes (e.g. ``shell``), read by the caller."""
    given = [k for k in ("filename", "data", "centers") if props.has(k)]
    if len(given) > 1:
        props.error(f"cannot specify both {given[0]!r} and {given[1]!r}")
    if not given:
        props.error("must specify either 'data' or 'filename' or 'centers'")
    if given[0] != "filename":
        for k in ("scale_factor", "to_world"):
            if props.has(k):
                props.error(f"{k!r} is only supported when loading a PLY file ('filename')")
    if given[0] == "filename":
        centers, scales, quats, attributes = _from_ply(props)
    elif given[0] == "data":
        centers, scales, quats = _from_data(props)
        attributes = {}
    else:
        centers, scales, quats = _from_tensors(props)
        attributes = {}
    _check(props, centers, scales, quats, given[0])
    extent = props.get_float("extent", 3.0, min=0.0, min_exclusive=True)
    adaptive = props.get_bool("extent_adaptive_clamping", False)
    attributes.update(_attribute_tensors(props, len(centers), skip))
    if adaptive and "opacities" not in attributes:
        warnings.warn(f"{props.location}: ellipsoids must have attribute 'opacities' to use adaptive "
                      f"clamping; adaptive clamping disabled (as Mitsuba does)", stacklevel=3)
        adaptive = False
    n = len(centers)
    if adaptive:
        opacity = attributes["opacities"].reshape(-1)[:n].astype(np.float32)
        with np.errstate(invalid="ignore", divide="ignore"):
            extents = (np.sqrt(np.float32(2) * np.log(opacity / np.float32(ADAPTIVE_ALPHA)))
                       * np.float32(extent) / np.float32(3)).astype(np.float32)
    else:
        extents = np.full(n, extent, np.float32)
    return EllipsoidSet(centers, scales, quats, extents, attributes)


def _from_data(props):
    data = props.get_tensor("data")
    if data.ndim > 2 or (data.ndim == 2 and data.shape[1] != STRUCT_SIZE):
        props.error(f"tensor 'data' must have shape (N, {STRUCT_SIZE}) or (N * {STRUCT_SIZE}), "
                    f"got {list(data.shape)}")
    if data.ndim < 2 and data.size % STRUCT_SIZE != 0:
        props.error(f"flat tensor 'data' must have a multiple of {STRUCT_SIZE} entries, got {data.size}")
    rows = data.reshape(-1, STRUCT_SIZE)
    return (np.ascontiguousarray(rows[:, 0:3]), np.ascontiguousarray(rows[:, 3:6]),
            np.ascontiguousarray(rows[:, 6:10]))


def _from_tensors(props):
    out = []
    for name, width in (("centers", 3), ("scales", 3), ("quaternions", 4)):
        t = props.get_tensor(name)
        if t.ndim != 2 or t.shape[1] != width:
            props.error(f"tensor {name!r} must have shape (N, {width}), got {list(t.shape)}")
        out.append(t)
    rows = [len(t) for t in out]
    if len(set(rows)) > 1:
        props.error(f"tensors 'centers', 'scales' and 'quaternions' must have the same number of "
                    f"rows, got {rows}")
    return out


def _check(props, centers, scales, quats, source):
    """Finite centers, positive scales and unit quaternions (what Mitsuba does not check)."""
    names = {"data": ("data (columns 0-2)", "data (columns 3-5)", "data (columns 6-9)")}.get(
        source, ("centers", "scales", "quaternions"))
    if source == "filename":
        names = ("x y z", "scale_0..2", "rot_0..3")
    bad = np.flatnonzero(~np.isfinite(centers).all(axis=1))
    if bad.size:
        props.error(f"ellipsoid {bad[0]}: {names[0]} {centers[bad[0]].tolist()} is not finite")
    bad = np.flatnonzero(~(np.isfinite(scales) & (scales > 0)).all(axis=1))
    if bad.size:
        props.error(f"ellipsoid {bad[0]}: {names[1]} {scales[bad[0]].tolist()} must be finite and > 0 "
                    f"({bad.size} such)")
    norm = np.linalg.norm(quats.astype(np.float64), axis=1)
    bad = np.flatnonzero(~(np.abs(norm - 1.0) <= QUAT_TOLERANCE))
    if bad.size:
        props.error(f"ellipsoid {bad[0]}: quaternion {names[2]} {quats[bad[0]].tolist()} has norm "
                    f"{norm[bad[0]]:.6g}; it must be a unit quaternion (x, y, z, w) ({bad.size} such)")


def _attribute_tensors(props, n: int, skip) -> dict:
    out = {}
    for name in props.unused():
        if name in skip:
            continue
        t = props.get_tensor(name)
        if t.ndim != 2:
            props.error(f"ellipsoids attribute {name!r} must be a 2-dimensional tensor, got shape {list(t.shape)}")
        if t.shape[0] != n:
            props.error(f"ellipsoids attribute {name!r} must have the same number of entries as "
                        f"ellipsoids ({t.shape[0]} vs {n})")
        out[name] = np.ascontiguousarray(t, np.float32)
    return out


# ------------------------------------------------------------------------------- PLY

_HEAD = ("x", "y", "z", "nx", "ny", "nz")
_TAIL = ("scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3")


def _from_ply(props):
    scale_factor = props.get_float("scale_factor", 1.0)
    to_world = props.get_transform("to_world")
    path = props.get_path("filename")
    elements = read_ply_elements(path)
    if not elements:
        props.error(f"PLY file '{path}' has no elements")
    element, properties, columns = elements[0]
    names = [p for p, _ in properties]
    if len(names) < len(_HEAD) + len(_TAIL) or tuple(names[:6]) != _HEAD or tuple(names[-7:]) != _TAIL:
        props.error(f"invalid structure in PLY file '{path}': element {element!r} must hold "
                    f"{' '.join(_HEAD)}, the attributes, {' '.join(_TAIL)}; it holds {' '.join(names)}")
    not_float = [p for p, t in properties if t != "f4"]
    if not_float:
        props.error(f"PLY file '{path}': ellipsoid properties must be float32, {not_float} are not")
    values = np.stack([np.asarray(columns[p], np.float32) for p in names], axis=1)   # (N, P)
    centers, scales, quats = _ply_frames(props, values, scale_factor, to_world)
    return centers, scales, quats, _ply_attributes(names, values)


def _ply_frames(props, values, scale_factor, to_world):
    m = to_world.matrix
    lin = m[:3, :3]
    u, sigma, vt = np.linalg.svd(lin)
    rot = u @ vt                                            # polar decomposition lin = rot · S
    if np.linalg.det(rot) < 0:
        props.error(f"to_world must not mirror (determinant {np.linalg.det(lin):.6g})")
    stretch = vt.T @ np.diag(sigma) @ vt
    world_scale = float(np.mean(np.diag(stretch)))
    centers = to_world.apply_point(values[:, 0:3].astype(np.float64)).astype(np.float32)
    with np.errstate(over="ignore"):
        scales = np.maximum(np.exp(values[:, -7:-4]), np.float32(1e-6))
    scales = (scales * np.float32(scale_factor) * np.float32(world_scale)).astype(np.float32)
    q = values[:, [-3, -2, -1, -4]].astype(np.float64)          # rot_1..3, rot_0 = (x, y, z, w)
    q = _quat_mul(_matrix_to_quat(rot), q)
    with np.errstate(invalid="ignore", divide="ignore"):
        q /= np.linalg.norm(q, axis=1, keepdims=True)
    return centers, scales, q.astype(np.float32)


def _ply_attributes(names, values) -> dict:
    extras = names[6:-7]
    n_extra = len(extras)
    if n_extra and extras[0] == "f_dc_0" and extras[-1] == "opacity":
        count = n_extra - 1
        sh_n = count // 3
        src = values[:, 6:6 + count]
        sh = np.empty_like(src)
        sh[:, 0:3] = src[:, 0:3]
        for j in range(1, sh_n):      # the file holds f_rest channel-major: R..., G..., B...
            sh[:, 3 * j + 0] = src[:, (j - 1) + 3]
            sh[:, 3 * j + 1] = src[:, (j - 1) + sh_n + 2]
            sh[:, 3 * j + 2] = src[:, (j - 1) + 2 * sh_n + 1]
        with np.errstate(over="ignore"):
            opacity = np.float32(1) / (np.float32(1) + np.exp(-values[:, -8]))
        opacity = np.clip(opacity, np.float32(1e-8), np.float32(1 - 1e-8)).astype(np.float32)
        return {"sh_coeffs": sh, "opacities": opacity[:, None]}
    def prefix(name):
        return name[:name.rfind("_")] if "_" in name else name
    out, start = {}, 0
    while start < n_extra:
        end = start + 1
        while end < n_extra and prefix(extras[end]) == prefix(extras[start]):
            end += 1
        out[prefix(extras[start])] = np.ascontiguousarray(values[:, 6 + start:6 + end])
        start = end
    return out


def _matrix_to_quat(r: np.ndarray) -> np.ndarray:
    """(x, y, z, w) of a rotation matrix (Shepperd's method)."""
    tr = np.trace(r)
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        return np.array([(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s])
    i = int(np.argmax(np.diag(r)))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2.0 * math.sqrt(max(1.0 + r[i, i] - r[j, j] - r[k, k], 0.0))
    q = np.zeros(4)
    q[i] = 0.25 * s
    q[j] = (r[j, i] + r[i, j]) / s
    q[k] = (r[k, i] + r[i, k]) / s
    q[3] = (r[k, j] - r[j, k]) / s
    return q


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a b of (x, y, z, w) quaternions (a (4,), b (N, 4)): rotation b, then a."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b.T
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=1)


class EllipsoidsShape(Shape):
    """What both ellipsoid shapes share: their EllipsoidSet and its attributes."""
    kind_ignore = Shape.kind_ignore + ("ellipsoids", "attributes")
    #: Mitsuba's ellipsoid shapes implement eval_attribute_1 and _3, not the colour one
    colour_attributes = False

    def _read_ellipsoids(self, props, skip=()):
        self._read_common(props)
        if self.emitter is not None or self.sensor is not None:
            what = "an area emitter" if self.emitter is not None else "a sensor's shape"
            props.error(f"an {props.plugin_type} shape cannot be {what} (it has no area sampling, "
                        f"as in Mitsuba)")
        self.ellipsoids = read_ellipsoids(props, skip)
        self.name = props.location
        # mesh_attribute textures read per-primitive (face_*) attributes by primitive index
        self.attributes = {k: v for k, v in self.ellipsoids.attributes.items() if k.startswith("face_")}

    def surface_area(self) -> float:
        raise NotImplementedError(f"an {self.kind} shape reports no surface area (as in Mitsuba)")

    def sample_position(self, sample, active=True):
        raise NotImplementedError(f"an {self.kind} shape has no area sampling (as in Mitsuba)")
