"""Interactions: where a ray meets a surface, and what samplers and BSDFs need to know there."""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr

from . import jit as jt
from .frame import Frame
from .ray import spawn_ray, spawn_ray_to

INVALID = 0xFFFFFFFF  # index of "no shape / no emitter / no BSDF"


@dataclass
class Interaction:
    """A point with its geometric normal (enough for emitter sampling and MIS pdfs)."""
    p: object   # jt.Array3f
    n: object   # jt.Array3f, geometric normal (0 for points in the medium or at the sensor)
    time: object = None  # jt.Float, the time of the ray that reached it (None: static scene)
    wavelengths: object = None  # jt.Array4f, the path's wavelengths in nm (spectral mode; else None)

    def spawn_ray(self, d):
        return spawn_ray(self.p, self.n, d, self.time)

    def spawn_ray_to(self, target):
        return spawn_ray_to(self.p, self.n, target, self.time)


@dataclass
class SurfaceInteraction:
    t: object          # jt.Float, ray distance (inf on a miss)
    p: object          # jt.Array3f
    n: object          # jt.Array3f, geometric normal (flipped with flip_normals)
    sh_frame: Frame    # shading frame, n = interpolated normal
    uv: object         # jt.Array2f
    dp_du: object      # jt.Array3f
    wi: object         # jt.Array3f, direction towards the ray origin, in the shading frame
    shape: object      # jt.UInt32, scene shape index (INVALID on a miss)
    prim: object       # jt.UInt32, primitive index within the shape
    bary: object = None        # jt.Array2f, barycentrics (b1, b2) on a triangle: p = (1-b1-b2) p0 + b1 p1 + b2 p2
    attributes: object = None  # the scene's MeshAttributes (pbr.shapes.mesh), read by eval_attribute*
    dp_dv: object = None       # jt.Array3f, ∂p/∂v (with dp_du the uv parameterisation; bumpmap reads it)
    time: object = None        # jt.Float, the ray's time (None: static scene)
    wavelengths: object = None  # jt.Array4f, the path's wavelengths in nm (spectral mode; else None)

    def is_valid(self):
        return self.shape != INVALID

    def to_local(self, v):
        return self.sh_frame.to_local(v)

    def to_world(self, v):
        return self.sh_frame.to_world(v)

    def interaction(self) -> Interaction:
        return Interaction(jt.Array3f(self.p), jt.Array3f(self.n), self.time, self.wavelengths)

    def spawn_ray(self, d):
        return spawn_ray(self.p, self.n, d, self.time)

    def spawn_ray_to(self, target):
        return spawn_ray_to(self.p, self.n, target, self.time)

    # Mesh attributes at the hit (Mitsuba's Shape::eval_attribute*): a face attribute's
    # value on triangle `prim`, or a vertex attribute interpolated with `bary`.
    def eval_attribute(self, name: str, active=True):
        """jt.Spectrum: a 3-component attribute as RGB, a 1-component one as grey."""
        return self._attributes(name).eval(name, self, active, (1, 3))

    def eval_attribute_spectrum(self, name: str, mode, active=True):
        """The attribute as a Spectrum of a spectral or mono ``mode`` (MeshAttributes.eval_spectrum)."""
        return self._attributes(name).eval_spectrum(name, self, active, mode)

    def eval_attribute_1(self, name: str, active=True):
        """jt.Float of a 1-component attribute."""
        return self._attributes(name).eval(name, self, active, (1,))

    def eval_attribute_3(self, name: str, active=True):
        """jt.Color3f of a 3-component attribute."""
        return self._attributes(name).eval(name, self, active, (3,))

    def _attributes(self, name: str):
        if self.attributes is None or self.bary is None:
            raise ValueError(f"mesh attribute {name!r}: this SurfaceInteraction comes from no scene "
                             f"intersection, so it has no mesh attributes")
        return self.attributes


@dataclass
class DirectionSample:
    """A point sampled on an emitter as seen from a reference point (Mitsuba's DirectionSample3f)."""
    p: object       # jt.Array3f, point on the emitter (far away for infinite emitters)
    n: object       # jt.Array3f, emitter surface normal at p
    d: object       # jt.Array3f, unit direction from the reference point to p
    dist: object    # jt.Float, distance to p
    pdf: object     # jt.Float, solid-angle density (or discrete probability for delta emitters)
    delta: object   # jt.Bool
    emitter: object  # jt.UInt32, scene emitter index
    prim: object = None  # jt.UInt32, primitive of the emitter's shape (its triangle), for light pmfs


def zero_direction_sample(n: int = 1) -> DirectionSample:
    z3 = dr.zeros(jt.Array3f, n)
    return DirectionSample(z3, jt.Array3f(z3), jt.Array3f(z3), dr.zeros(jt.Float, n),
                           dr.zeros(jt.Float, n), dr.zeros(jt.Bool, n), dr.full(jt.UInt32, INVALID, n))
