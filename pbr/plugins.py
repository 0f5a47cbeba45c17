"""Imports every module that registers a plugin (see pbr.registry)."""
from .scene import scene  # noqa: F401
from .shapes import mesh, sphere, disk  # noqa: F401
from .bsdfs import diffuse, twosided  # noqa: F401
from .emitters import area, constant  # noqa: F401
from .sensors import perspective  # noqa: F401
from .film import hdrfilm, rfilter  # noqa: F401
from .samplers import independent  # noqa: F401
from .integrators import path, direct, moment, aov  # noqa: F401
