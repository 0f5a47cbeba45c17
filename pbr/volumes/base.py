"""Volume interface (Mitsuba's Volume): a field over space, evaluated at ``it.p``.

A volume maps world points to its local unit cube by ``to_local`` (the inverse of its
``to_world``); its bounding box is the image of that cube. Heterogeneous media use the
box of their ``sigma_t`` volume as their extent.
"""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import bbox
from .. import jit as jt
from ..color import LUMINANCE


def luminance(c):
    """Y of linear sRGB, in Mitsuba's order of operations."""
    r, g, b = LUMINANCE
    return dr.fma(c[0], r, dr.fma(c[1], g, c[2] * b))


class Volume:
    """A field over space. Subclasses set ``channel_count`` (0: not a grid) and implement
    the eval_* methods they support; the rest raise, as Mitsuba's do."""

    #: Channels of the stored data (1, 3 or 6 for grids; 0 for constvolume, as Mitsuba).
    channel_count: int = 0
    #: True when eval() is the same everywhere.
    is_constant: bool = False
    #: Where the volume is defined, for error messages (scene element, file).
    location: str = ""

    def __init__(self, to_world: np.ndarray | None = None):
        m = np.eye(4) if to_world is None else np.asarray(to_world, dtype=np.float64)
        self._set_to_local(np.linalg.inv(m))

    def _set_to_local(self, to_local: np.ndarray) -> None:
        """World -> unit cube map (float32, as Mitsuba stores it); updates the bounding box."""
        self.to_local = np.asarray(to_local, dtype=np.float32).astype(np.float64)
        self.bbox_min, self.bbox_max = bbox.unit_cube_bounds(np.linalg.inv(self.to_local))

    def local_point(self, p):
        """``to_local`` applied to the world point ``p`` (jt.Array3f)."""
        m = self.to_local
        if np.array_equal(m, np.eye(4)):
            return jt.Array3f(p)
        rows = [dr.fma(float(m[i, 0]), p.x, dr.fma(float(m[i, 1]), p.y,
                                                   dr.fma(float(m[i, 2]), p.z, float(m[i, 3]))))
                for i in range(3)]
        return jt.Array3f(*rows)

    def ray_intersect(self, ray):
        """(hit, t_near, t_far) of ``ray`` with the bounding box (Mitsuba's bbox().ray_intersect)."""
        return bbox.ray_intersect(self.bbox_min, self.bbox_max, ray.o, ray.d)

    # -- evaluation ---------------------------------------------------------------------------

    def eval(self, it, active=True):
        """jt.Spectrum at ``it.p`` (colour data as RGB; one channel as grey)."""
        raise NotImplementedError(f"{type(self).__name__}.eval(): not implemented")

    def eval_1(self, it, active=True):
        """jt.Float at ``it.p``."""
        raise NotImplementedError(f"{type(self).__name__}.eval_1(): not implemented")

    def eval_3(self, it, active=True):
        """jt.Array3f at ``it.p`` (no colour processing)."""
        raise NotImplementedError(f"{type(self).__name__}.eval_3(): not implemented")

    def eval_6(self, it, active=True):
        """Six jt.Float at ``it.p`` (SGGX parameters S_xx, S_yy, S_zz, S_xy, S_xz, S_yz)."""
        raise NotImplementedError(f"{type(self).__name__}.eval_6(): not implemented")

    # -- statistics ---------------------------------------------------------------------------

    def max(self) -> float:
        """Largest value over all channels (the majorant of a density)."""
        raise NotImplementedError

    def max_per_channel(self) -> np.ndarray:
        raise NotImplementedError

    def min_per_channel(self) -> np.ndarray:
        """Smallest value of each channel (pbr: for validating densities and albedos)."""
        raise NotImplementedError

    def mean(self) -> float:
        """Average of eval_1 over the unit cube (used where a texture needs a mean)."""
        raise NotImplementedError

    def resolution(self) -> tuple[int, int, int]:
        return (1, 1, 1)
