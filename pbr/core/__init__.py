"""The format layer (Mitsuba's src/core): reading Mitsuba 3 scenes (XML files or
``load_dict``-style dicts) into nodes, their Properties, transforms and spectra, and the
instantiation of plugins by name through the registry. It imports no plugin package; the
Scene that assembles the plugins is one floor up (pbr.render)."""
from __future__ import annotations

from ..errors import SceneError
from .loader import instantiate, instantiate_default, load_dict, load_file
from .properties import REQUIRED, Properties
from .transform import Transform

__all__ = ["load_file", "load_dict", "instantiate", "instantiate_default", "Properties", "REQUIRED", "Transform", "SceneError"]
