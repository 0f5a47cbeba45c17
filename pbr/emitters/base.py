"""Emitter interface, in Mitsuba's terms: sample a direction from a reference point, evaluate, pdf."""
from __future__ import annotations

import enum

import drjit as dr
import numpy as np

from .. import jit as jt
from ..frame import Frame
from ..interaction import INVALID, SurfaceInteraction
from ..kinds import Batchable, components
from ..spectral.mode import RGB


class EmitterFlags(enum.IntFlag):
    Empty = 0
    DeltaPosition = 1 << 0
    DeltaDirection = 1 << 1
    Infinite = 1 << 2
    Surface = 1 << 3
    SpatiallyVarying = 1 << 4
    Delta = DeltaPosition | DeltaDirection


class Emitter(Batchable):
    #: the index differs per instance; the rest of what the host alone reads takes no part
    kind_params = ("index",)
    kind_ignore = ("id", "sampling_weight", "_location", "location", "_emission")
    flags: int = 0
    is_area: bool = False        # attached to a shape (set_shape is called)
    sampling_weight: float = 1.0
    index: int = -1              # position in scene.emitters, set by the scene
    id: str | None = None
    medium = None                # Medium around the emitter (None: vacuum)
    mode = RGB                   # its Spectrum's colour mode; a plugin that supports the others sets its own

    def _read_common(self, props):
        self.id = props.id
        self.sampling_weight = props.get_float("sampling_weight", 1.0, min=0.0)
        # The medium the emitter sits in (Mitsuba's Endpoint: at most one medium child)
        media = props.get_objects("medium")
        if len(media) > 1:
            props.error(f"only a single medium can be specified per emitter, got {len(media)}")
        self.medium = media[0] if media else None

    #: light_bounds gives one bounds per primitive of the shape (its triangles), whose index
    #: sample_direction_prim and pdf_direction_prim take.
    per_primitive: bool = False

    def is_environment(self) -> bool:
        return bool(self.flags & EmitterFlags.Infinite) and not bool(self.flags & EmitterFlags.Delta)

    def index_lanes(self, n):
        """The emitter's index in every lane (a per-lane gather in a kind's proxy)."""
        return jt.UInt32(self.index) + dr.zeros(jt.UInt32, n)

    def set_scene(self, scene) -> None:
        """Called once the scene is built (bounds are known)."""

    def sample_direction(self, it, sample, active=True):
        """-> (DirectionSample, radiance/pdf as jt.Spectrum), unoccluded."""
        raise NotImplementedError

    def pdf_direction(self, it, ds, active=True):
        raise NotImplementedError

    def light_bounds(self):
        """LightBounds of the emitter for many-light sampling (pbr.emitters.light_sampler), one
        per primitive if per_primitive; None: unbounded (chosen apart, as infinite lights)."""
        return None

    def sample_direction_prim(self, it, sample, prim, active=True):
        """sample_direction restricted to primitive ``prim`` (per_primitive emitters)."""
        return self.sample_direction(it, sample, active)

    def pdf_direction_prim(self, it, ds, prim, active=True):
        """pdf_direction of the sample_direction_prim density."""
        return self.pdf_direction(it, ds, active)

    def eval(self, si, active=True):
        """Radiance leaving the emitter towards si.wi (world direction -ray.d on a miss)."""
        raise NotImplementedError

    def sample_ray(self, sample1, sample2, sample3, active=True, time=None):
        """-> (Ray leaving the emitter, weight): a light path's first segment for light tracing,
        weight = emitted radiance·cos θ / (pdf of the origin and direction) (Mitsuba's
        Emitter::sample_ray(time, sample1, sample2, sample3); sample1 is the wavelength sample,
        which RGB rendering leaves unused); the ray at ``time`` (jt.Float, None: static)."""
        raise NotImplementedError(f"emitter {type(self).__name__} cannot sample rays (light tracing)")

    def sample_position(self, sample, active=True):
        """-> (PositionSample on the emitter, 1/pdf of its area density); delta positions
        have weight 1 (Mitsuba's Emitter::sample_position)."""
        raise NotImplementedError(f"emitter {type(self).__name__} cannot sample positions")

    def __repr__(self):
        return f"{type(self).__name__}(id={self.id!r})"


class DeltaEmitter(Emitter):
    """A light that only emitter sampling reaches (delta position or direction): rays never hit
    it, and a direction has probability density 0 under any other strategy."""

    def pdf_direction(self, it, ds, active=True):
        return dr.zeros(jt.Float, dr.width(ds.pdf))

    def eval(self, si, active=True):
        return dr.zeros(self.mode.Spectrum, dr.width(si.t))


def constant_rgb(props, texture, name: str):
    """The (3,) value of a texture that must be constant and non-negative."""
    if not texture.is_constant:
        props.error(f"'{name}' cannot vary spatially (a {type(texture).__name__} texture was given)")
    if (texture.value < 0).any():
        props.error(f"'{name}' = {texture.value.tolist()} is negative")
    return texture.value


def refuse_amounts(props, names, quantity: str) -> None:
    """Spectral and mono mode: parameters not yet supported there (a spot's texture); refuse
    the first of ``names`` given."""
    given = [k for k in names if props.has(k)]
    if given and not props.mode.is_rgb:
        props.error(f"'{given[0]}' is not yet supported in {props.mode.name} mode: give the "
                    f"{quantity} (docs/spectral.md)")


def spectral_strength(props, texture, strength):
    """(the strength a delta light reads at the interaction's wavelengths: the mode's spectrum
    in spectral and mono mode, None in RGB, where the (3,) ``strength`` is used; the (3,)
    vector of its mean there, for the light bounds)."""
    if props.mode.is_rgb:
        return None, strength
    return texture, np.full(3, texture.mean())


def broadcast(v, n: int):
    """A 3-vector parameter as a jt.Array3f of width n (Python constants, or the values
    gathered in a kind's proxy)."""
    return jt.Array3f(*(c + dr.zeros(jt.Float, n) for c in components(v)))


def lookup_interaction(p, uv, wavelengths=None) -> SurfaceInteraction:
    """A surface interaction carrying only a position, uv (and in spectral mode the path's
    wavelengths): what a texture lookup needs."""
    n = dr.width(uv)
    z3 = dr.zeros(jt.Array3f, n)
    return SurfaceInteraction(dr.zeros(jt.Float, n), p, z3, Frame(z3, z3, z3), uv, z3, z3,
                              dr.full(jt.UInt32, INVALID, n), dr.zeros(jt.UInt32, n),
                              wavelengths=wavelengths)


def apply(m, v):
    """m · v for a 3×3 matrix given by its rows: Python constants, or (3,) vector parameters
    (pbr.kinds.components: gathered in a kind's proxy)."""
    rows = [components(r) for r in m]
    return jt.Array3f(*(r[0] * v.x + r[1] * v.y + r[2] * v.z for r in rows))
