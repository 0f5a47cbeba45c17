"""Affine transforms of scene descriptions: a 4×4 float64 matrix and its inverse.

Conventions follow Mitsuba 3 (column vectors, p' = M p): ``a @ b`` applies ``b``
first, and a ``<transform>`` block composes its operations in document order, each
new one applied after the ones before it.
"""
from __future__ import annotations

import math

import numpy as np

from .. import jit as jt

_EYE = np.eye(4)


def _vec3(v, what: str) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64).reshape(-1)
    if a.shape != (3,):
        raise ValueError(f"{what} needs 3 components, got {np.asarray(v).tolist()!r}")
    if not all(map(math.isfinite, a.tolist())):
        raise ValueError(f"{what} {a.tolist()} is not finite")
    return a


def _diagonal(x: float, y: float, z: float) -> np.ndarray:
    """diag(x, y, z, 1) as a new float64 4×4 array."""
    return np.array([[x, 0.0, 0.0, 0.0], [0.0, y, 0.0, 0.0], [0.0, 0.0, z, 0.0], [0.0, 0.0, 0.0, 1.0]])


def coordinate_system(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing unit ``n`` to an orthonormal basis (Duff et al. 2017,
    the branch-free construction Mitsuba's ``coordinate_system`` uses)."""
    sign = 1.0 if n[2] >= 0.0 else -1.0
    a = -1.0 / (sign + n[2])
    b = n[0] * n[1] * a
    s = np.array([1.0 + sign * n[0] * n[0] * a, sign * b, -sign * n[0]])
    t = np.array([b, sign + n[1] * n[1] * a, -n[1]])
    return s, t


class Transform:
    """``matrix`` maps local to world coordinates; ``inverse`` maps back."""

    __slots__ = ("matrix", "inverse")

    def __init__(self, matrix=None, inverse=None):
        self.matrix = _EYE.copy() if matrix is None else np.array(matrix, dtype=np.float64)
        if inverse is None:
            inverse = np.linalg.inv(self.matrix) if matrix is not None else _EYE.copy()
        self.inverse = np.array(inverse, dtype=np.float64)

    @classmethod
    def _owning(cls, matrix: np.ndarray, inverse: np.ndarray) -> "Transform":
        """From float64 4×4 arrays that nothing else holds (not copied: ~1/4 of the cost of
        a scene file's transforms)."""
        t = cls.__new__(cls)
        t.matrix, t.inverse = matrix, inverse
        return t

    # -- construction -------------------------------------------------------------------

    @classmethod
    def translate(cls, v) -> "Transform":
        t = _vec3(v, "translation")
        m, inv = _EYE.copy(), _EYE.copy()
        m[:3, 3], inv[:3, 3] = t, -t
        return cls._owning(m, inv)

    @classmethod
    def scale(cls, v) -> "Transform":
        """Per-axis scale; a scalar scales all three axes."""
        a = np.asarray(v, dtype=np.float64).reshape(-1)
        x, y, z = _vec3(np.repeat(a, 3) if a.size == 1 else a, "scale").tolist()
        if 0.0 in (x, y, z):
            raise ValueError(f"scale {[x, y, z]} is singular (a zero factor)")
        return cls._owning(_diagonal(x, y, z), _diagonal(1.0 / x, 1.0 / y, 1.0 / z))

    @classmethod
    def rotate(cls, axis, angle_deg: float) -> "Transform":
        """Counter-clockwise rotation by ``angle_deg`` about ``axis`` (right-handed):
        R = cos θ I + sin θ [a]× + (1 − cos θ) a aᵀ.

        Like Mitsuba (dr::rotate), the axis is used as given, not normalised: a
        non-unit axis gives the same (non-orthogonal) matrix Mitsuba builds.
        """
        a = _vec3(axis, "rotation axis").tolist()
        if not any(a):
            raise ValueError("rotation axis cannot be zero")
        theta = np.deg2rad(float(angle_deg))
        if not math.isfinite(theta):
            raise ValueError(f"rotation angle {angle_deg} is not finite")
        c, s = float(np.cos(theta)), float(np.sin(theta))
        # Term by term in numpy's order, c I + s [a]× + (1 − c)(a aᵀ): the same float64 values
        # (signed zeros included) without a dozen small-array operations.
        eye = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
        cross = ((0.0, -a[2], a[1]), (a[2], 0.0, -a[0]), (-a[1], a[0], 0.0))
        rows = [[c * eye[i][j] + s * cross[i][j] + (1.0 - c) * (a[i] * a[j]) for j in range(3)] + [0.0]
                for i in range(3)]
        m = np.array(rows + [[0.0, 0.0, 0.0, 1.0]])
        return cls._owning(m, np.linalg.inv(m))

    @classmethod
    def lookat(cls, origin, target, up=None) -> "Transform":
        """Camera-to-world frame with columns (left, up, dir, origin), as Mitsuba's
        ``look_at``: dir = normalize(target − origin), left = normalize(up × dir),
        up' = dir × left. A missing or zero ``up`` is chosen perpendicular to dir
        (Mitsuba's ``coordinate_system``)."""
        o = _vec3(origin, "lookat origin")
        t = _vec3(target, "lookat target")
        d = t - o
        if not np.any(d):
            raise ValueError(f"lookat target {t.tolist()} equals the origin")
        d /= np.linalg.norm(d)
        u = np.zeros(3) if up is None else _vec3(up, "lookat up")
        if not np.any(u):
            u = coordinate_system(d)[0]
        left = np.cross(u, d)
        norm = np.linalg.norm(left)
        if norm <= 1e-12 * np.linalg.norm(u):
            raise ValueError(f"lookat up {u.tolist()} is parallel to the viewing direction {d.tolist()}")
        left /= norm
        new_up = np.cross(d, left)
        r = np.column_stack([left, new_up, d])
        m, inv = _EYE.copy(), _EYE.copy()
        m[:3, :3], m[:3, 3] = r, o
        inv[:3, :3], inv[:3, 3] = r.T, -r.T @ o        # rigid motion: R⁻¹ = Rᵀ
        return cls(m, inv)

    @classmethod
    def from_matrix(cls, m) -> "Transform":
        """From anything numpy reads as 4×4: nested lists, arrays, Dr.Jit matrices, a
        Transform, or a Mitsuba transform (``mi.ScalarTransform4f``: its ``.matrix``)."""
        if isinstance(m, Transform):
            return cls(m.matrix, m.inverse)
        if hasattr(m, "matrix") and not isinstance(m, np.ndarray):
            m = m.matrix
        a = np.array(m, dtype=np.float64)
        if a.shape == (4, 4, 1):               # a width-1 Dr.Jit Matrix4f
            a = a[..., 0]
        if a.shape != (4, 4):
            raise ValueError(f"a transform matrix must be 4×4, got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"transform matrix {a.tolist()} is not finite")
        if abs(np.linalg.det(a)) <= 1e-300:
            raise ValueError(f"transform matrix {a.tolist()} is singular")
        return cls(a, np.linalg.inv(a))

    def __matmul__(self, other: "Transform") -> "Transform":
        """(a @ b) p = a (b p)."""
        if not isinstance(other, Transform):
            return NotImplemented
        return Transform._owning(self.matrix @ other.matrix, other.inverse @ self.inverse)

    # -- application (one (3,) array or N×3 rows) ---------------------------------------

    def apply_point(self, p) -> np.ndarray:
        """M p with the homogeneous divide (a no-op for affine matrices)."""
        p = np.asarray(p, dtype=np.float64)
        q = p @ self.matrix[:3, :3].T + self.matrix[:3, 3]
        if self.matrix[3].tolist() == [0.0, 0.0, 0.0, 1.0] and np.isfinite(q).all():
            return q                 # w = p·0 + 1 is exactly 1 where p is finite (q is)
        w = p @ self.matrix[3, :3] + self.matrix[3, 3]
        return q / w[..., None] if np.ndim(w) else q / w

    def apply_vector(self, v) -> np.ndarray:
        return np.asarray(v, dtype=np.float64) @ self.matrix[:3, :3].T

    def apply_normal(self, n) -> np.ndarray:
        """(M⁻¹)ᵀ n, not renormalised."""
        return np.asarray(n, dtype=np.float64) @ self.inverse[:3, :3]

    # -- queries --------------------------------------------------------------------------

    @property
    def translation(self) -> np.ndarray:
        return self.matrix[:3, 3].copy()

    def is_identity(self) -> bool:
        return bool(np.array_equal(self.matrix, _EYE))

    def has_uniform_scale(self, rtol: float = 1e-6) -> bool:
        """True when the linear part is s·R with R orthogonal (MᵀM = s² I): a similarity."""
        m = self.matrix[:3, :3]
        g = m.T @ m
        s2 = np.trace(g) / 3.0
        return bool(np.allclose(g, s2 * np.eye(3), rtol=0.0, atol=rtol * s2))

    def to_jit(self):
        """The matrix as a ``jt.Matrix4f`` (float32) of the active backend."""
        return jt.Matrix4f(self.matrix.astype(np.float32))

    def __eq__(self, other) -> bool:
        return isinstance(other, Transform) and np.array_equal(self.matrix, other.matrix)

    __hash__ = None

    def __repr__(self) -> str:
        rows = ", ".join("[" + ", ".join(f"{x:.6g}" for x in r) + "]" for r in self.matrix)
        return f"Transform([{rows}])"
