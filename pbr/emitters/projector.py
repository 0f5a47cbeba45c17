"""Projector: a pinhole that projects an ``irradiance`` image into the scene, as Mitsuba's
``projector`` (src/emitters/projector.cpp); the reciprocal of the perspective camera.

=============== ========= ======== =========================================================
Parameter       Type      Default  Meaning
=============== ========= ======== =========================================================
irradiance      texture   1        the projected image (e.g. a bitmap) or a constant, W/m²
scale           float     1        factor on the irradiance, >= 0
to_world        transform identity pinhole at its origin looking along its +z; a rotation
                                   and translation
fov             float     --       field of view in degrees, in (0, 180), along fov_axis
                                   (not with focal_length); aspect: the image's W/H
fov_axis        string    x        axis of fov: x, y, diagonal, smaller or larger (any case)
focal_length    string    50mm     35 mm-equivalent focal length, used when fov is absent
power           float     --       instead of a constant irradiance's amount: the power Φ in
                                   W, >= 0
lumens          float     --       instead of the amount: the luminous flux in lm, >= 0
lux             float     --       instead of the amount: the illuminance π s E on the plane
                                   z = 1, >= 0
temperature     float     --       instead of the colour: a blackbody's colour, T in K, > 0
sampling_weight float     1        relative probability of choosing this emitter in emitter
                                   sampling, >= 0
(medium)        medium    none     the medium the emitter sits in (at most one)
=============== ========= ======== =========================================================

In the frame of ``to_world`` the pinhole sits at the origin looking along +z; a point
x_l = (x, y, z), z > 0, lies on image position (as the camera's film, x right, y down)

    uv = (½ (1 − x / (z tan(fov_x/2))), ½ (1 − y / (z tan(fov_y/2)))),  tan(fov_y/2) = tan(fov_x/2)/aspect,

with aspect = W/H of the image (1 for a constant). It receives, with pdf 1 along
d = (p − x)/|p − x|, the weight π s E(uv) / (z² cos θ), cos θ = −n·d with the optical
axis n: the irradiance on the plane z = 1 is then π s E (``scale`` s), and the power
Φ = π s ∫ E dA over the image rectangle, of area A = 4 tan(fov_x/2) tan(fov_y/2).
``irradiance`` may be given as ``power``, ``lumens`` or ``lux`` (the illuminance π s E on
the plane z = 1) for a constant image. A delta position: never hit by rays.

In spectral and mono mode the irradiance is the mode's spectrum, an emitter's colour (rgb:
D65 times the upsampled colour; a bitmap: its upsampled texels), looked up at the shading
point's wavelengths, as Mitsuba's; its amounts and temperature are RGB only.
"""
from __future__ import annotations

import math

import drjit as dr
import numpy as np

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..interaction import DirectionSample
from ..registry import register
from ..sensors.base import horizontal_fov
from .base import DeltaEmitter, EmitterFlags, apply, broadcast, lookup_interaction, refuse_amounts
from .light_bounds import LightBounds
from .units import read_emission


def texture_resolution(texture) -> tuple[int, int]:
    """(W, H) of an image texture; (1, 1) for any other (Mitsuba's Texture::resolution)."""
    return (int(getattr(texture, "width", 1)), int(getattr(texture, "height", 1)))


@register("emitter", "projector")
class Projector(DeltaEmitter):
    flags = int(EmitterFlags.DeltaPosition)
    modes = ALL_MODES
    # gathered in a kind (kernel inputs under pbr.traverse); _l0 .. _l2: the rows of to_local
    kind_params = DeltaEmitter.kind_params + ("position", "axis", "scale", "_l0", "_l1", "_l2")
    kind_ignore = DeltaEmitter.kind_ignore + ("to_local", "to_world")

    def __init__(self, props):
        self._read_common(props)
        self.mode = props.mode
        refuse_amounts(props, ("power", "lumens", "lux", "temperature"), "irradiance")
        problem = self.place(props.get_transform("to_world"))
        if problem:
            props.error(problem)
        self.scale = props.get_float("scale", 1.0, min=0.0)

        emission = read_emission(props, "irradiance")
        if emission.unit:
            resolution = (1, 1)
        else:
            resolution = texture_resolution(emission.texture)
        self.aspect = resolution[0] / resolution[1]
        self.x_fov = horizontal_fov(props, self.aspect)
        self._tan_x = math.tan(math.radians(0.5 * self.x_fov))
        self._tan_y = self._tan_x / self.aspect
        self.image_area = 4.0 * self._tan_x * self._tan_y            # at z = 1
        self.irradiance = emission.resolve(math.pi * self.scale * self.image_area,
                                           photometric_factor=math.pi * self.scale)
        if self.irradiance.is_constant and (self.irradiance.value < 0).any():
            props.error(f"irradiance {self.irradiance.value.tolist()} is negative")

    def place(self, to_world) -> str | None:
        """Position and frame of a rigid to_world (also pbr.traverse's); what is wrong with it."""
        r = to_world.matrix[:3, :3]
        if np.abs(r @ r.T - np.eye(3)).max() > 1e-3:
            return ("to_world of a projector must be a rotation and translation, "
                    f"got linear part {r.tolist()}")
        self.to_world = to_world
        self.position = to_world.translation
        self.axis = r[:, 2]
        self.to_local = r.T.tolist()
        self._l0, self._l1, self._l2 = (np.array(row, dtype=np.float64) for row in self.to_local)
        return None

    def sample_direction(self, it, sample, active=True):
        n = dr.width(it.p)
        p = broadcast(self.position, n)
        local = apply((self._l0, self._l1, self._l2), it.p - p)
        uv = jt.Array2f(0.5 - 0.5 * local.x / (local.z * self._tan_x),
                        0.5 - 0.5 * local.y / (local.z * self._tan_y))
        lit = active & (uv.x >= 0) & (uv.x <= 1) & (uv.y >= 0) & (uv.y <= 1) & (local.z > 0)
        query = lookup_interaction(p, uv)
        query.wavelengths = getattr(it, "wavelengths", None)
        spec = self.irradiance.eval(query, lit)

        d = p - it.p
        dist = dr.sqrt(dr.squared_norm(d))
        d = d * dr.rcp(dist)
        axis = broadcast(self.axis, n)
        ds = DirectionSample(p, axis, d, dist, dr.select(lit, 1.0, 0.0), dr.full(jt.Bool, True, n),
                             self.index_lanes(n))
        # z² cos θ = dist² cos³ θ: irradiance π s E on the plane z = 1
        weight = spec * (math.pi * self.scale / (dr.square(local.z) * -dr.dot(axis, d)))
        return ds, self.mode.Spectrum(dr.select(lit, weight, 0.0))

    def light_bounds(self):
        """pbrt's ProjectionLight::Bounds: the point, emitting within the frustum, θ_o = 0 and
        θ_e the angle of its corner; Φ = π s A₁ Ē (A₁ the image's area at z = 1)."""
        p = np.asarray(self.position, np.float64)
        cos_e = 1.0 / math.sqrt(1.0 + self._tan_x ** 2 + self._tan_y ** 2)
        phi = math.pi * self.scale * self.image_area * float(self.irradiance.mean())
        return LightBounds.of(p, p, self.axis, phi, 1.0, cos_e)

    def __repr__(self):
        return (f"Projector(position={self.position.tolist()}, x_fov={self.x_fov:.6g}, "
                f"scale={self.scale}, irradiance={self.irradiance!r})")
