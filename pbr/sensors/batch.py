"""Batch sensor (Mitsuba's ``batch``): several sensors side by side in one film.

========= =============== =========== ===============================================
Parameter Type            Default     Meaning
========= =============== =========== ===============================================
(sensors) sensor or shape --          the child sensors, left to right in document
                                      order; a shape child must carry a sensor (e.g.
                                      an irradiancemeter)
film      film            hdrfilm     the batch's film, W × H pixels, W divisible by
                                      the number of children N
sampler   sampler         independent the sampler of the whole batch
========= =============== =========== ===============================================

Child i covers the columns [i W/N, (i + 1) W/N) of the film. Its own film is resized to
(W/N, H) with no crop, and its film-dependent terms are recomputed (Mitsuba's
``set_size`` + ``parameters_changed``): a perspective child keeps the x field of view it
computed from its own film at construction and takes the new aspect ratio. The children's
samplers, films' filters and media are ignored; the batch's own are used.

A film sample s ∈ [0, 1]² (relative to the batch's crop window) goes to child
i = min(⌊N s.x⌋, N - 1) as (N s.x - ⌊N s.x⌋, s.y). ⌊·⌋ truncates towards zero, as
Mitsuba's UInt32 conversion: a border sample left of the film (-1 < N s.x < 0) stays
with child 0 at a negative x, one right of it with child N - 1 at N s.x - N.

For light tracing, ``sample_direction`` is Mitsuba's: one of the children that see the
point, chosen by reservoir sampling. The particle tracer samples environment emitters seen
directly by direction from the sensor's to_world origin, as Mitsuba's does; for a batch that
is the batch's own to_world (identity), not a child's position, so those contributions are
off unless the children sit there (Mitsuba 3.9.1 has the same bias: +1 to 4 % on a sky).
"""
from __future__ import annotations

from dataclasses import fields, replace

import drjit as dr

from .. import jit as jt
from ..ray import Ray
from ..registry import CATEGORIES, register
from .base import Sensor

# Children the batch reads itself or through Sensor: the others are an error.
_OWN_CATEGORIES = ("sensor", "shape", "film", "sampler", "medium")


def resize_film(film, size: tuple[int, int]) -> None:
    """Mitsuba's Film::set_size: the film becomes ``size`` pixels, its crop the whole film."""
    film.full_size = film.size = (int(size[0]), int(size[1]))
    film.crop_offset = (0, 0)


@register("sensor", "batch")
class BatchSensor(Sensor):

    def __init__(self, props):
        super().__init__(props)
        for category in CATEGORIES:
            if category in _OWN_CATEGORIES:
                continue
            others = props.get_objects(category)
            if others:
                props.error(f"batch takes sensors and shapes carrying a sensor as children, "
                            f"got a {category} ({type(others[0]).__name__})")
        self.sensors = []
        for child in props.get_objects("sensor", "shape"):
            if isinstance(child, Sensor):
                self.sensors.append(child)
            elif getattr(child, "sensor", None) is not None:
                self.sensors.append(child.sensor)
            else:
                props.error(f"a shape child of batch must carry a sensor (got shape "
                            f"{type(child).__name__} without one)")
        n = len(self.sensors)
        if n == 0:
            props.error("batch needs at least one child sensor, got none")
        w, h = self.film.full_size
        if w % n != 0:
            props.error(f"the film width {w} must be divisible by the number of child "
                        f"sensors ({n})")
        for s in self.sensors:
            resize_film(s.film, (w // n, h))
            update = getattr(s, "_update_film", None)   # meters' rays do not depend on the film
            if update is not None:
                update()

    def set_scene(self, scene) -> None:
        for s in self.sensors:          # e.g. a distant child aims by the scene's bounds
            if hasattr(s, "set_scene"):
                s.set_scene(scene)

    def child_index(self, film_pos):
        """(i, the film position within child i) for film positions of the batch."""
        n = len(self.sensors)
        x = film_pos.x * n
        whole = dr.trunc(x)
        index = jt.UInt32(dr.clip(jt.Int32(whole), 0, n - 1))
        return index, jt.Array2f(x - whole, film_pos.y)

    def sample_ray(self, film_pos, aperture_sample=None, active=True):
        index, pos = self.child_index(film_pos)
        ray = weight = None
        for i, s in enumerate(self.sensors):
            mine = jt.Bool(active) & (index == i)
            r, w = s.sample_ray(pos, aperture_sample, mine)
            if ray is None:
                ray, weight = r, jt.Spectrum(w)
                continue
            ray = Ray(dr.select(mine, r.o, ray.o), dr.select(mine, r.d, ray.d),
                      dr.select(mine, r.maxt, ray.maxt))
            weight = dr.select(mine, w, weight)
        return ray, weight

    def sample_direction(self, it, sample=None, active=True):
        """Mitsuba's BatchSensor::sample_direction (without gradients): every child is asked
        in turn (with the sample's x reused), and one of the v children that see ``it``
        (pdf ≠ 0) is kept by reservoir sampling, each with probability 1/v; its film
        position is shifted to the child's columns. The pdf is divided and the weight
        multiplied by v/N: each child's importance is normalised to its own film, and the
        particles of a render cover all N of them."""
        n = len(self.sensors)
        sx, sy = sample.x, sample.y
        width = dr.width(it.p)
        valid = dr.zeros(jt.UInt32, width)
        active = jt.Bool(active) | dr.zeros(jt.Bool, width)
        result = weight = None
        for i, s in enumerate(self.sensors):
            ds, w = s.sample_direction(it, jt.Array2f(sx, sy), active)
            ds = replace(ds, uv=jt.Array2f(ds.uv.x + float(i * s.film.size[0]), ds.uv.y))
            mine = active & (ds.pdf != 0)
            valid += dr.select(mine, 1, 0)
            x = sx * jt.Float(valid)
            whole = jt.UInt32(x)
            accept = mine & (whole == valid - 1)
            sx = dr.select(mine, x - jt.Float(whole), sx)
            arrays = [f.name for f in fields(ds) if getattr(ds, f.name) is not None]   # prim: None
            if result is None:
                result = replace(ds, **{name: dr.zeros(type(getattr(ds, name)), width) for name in arrays})
                weight = dr.zeros(jt.Spectrum, width)
            result = replace(result, **{name: dr.select(accept, getattr(ds, name), getattr(result, name))
                                        for name in arrays})
            weight = dr.select(accept, w, weight)
        share = jt.Float(dr.select(valid > 0, valid, 1)) / float(n)
        return replace(result, pdf=result.pdf / share), weight * share

    def __repr__(self):
        children = ", ".join(type(s).__name__ for s in self.sensors)
        return f"BatchSensor([{children}], film={self.film!r}, sampler={self.sampler!r})"
