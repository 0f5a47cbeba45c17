"""Reading Mitsuba 3 scenes (XML files or ``load_dict``-style dicts) into pbr plugin objects."""
from __future__ import annotations

from ..errors import SceneError
from .loader import instantiate, load_dict, load_file
from .properties import REQUIRED, Properties
from .transform import Transform

__all__ = ["load_file", "load_dict", "instantiate", "Properties", "REQUIRED", "Transform", "SceneError"]
