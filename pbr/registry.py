"""Plugin registry: maps Mitsuba plugin names to pbr classes.

A plugin class is registered under its Mitsuba name and category::

    @register("bsdf", "diffuse")
    class Diffuse(BSDF):
        def __init__(self, props: Properties): ...

The scene loader looks the name up, builds a Properties object from the XML
element or dict entry, and calls the class with it. Later issues add plugins by
registering classes; the parser never changes.
"""
from __future__ import annotations

import importlib

from .plugins import INDEX, WRAPPERS, import_all

CATEGORIES = ("scene", "shape", "bsdf", "emitter", "sensor", "film", "rfilter", "sampler",
              "integrator", "texture", "medium", "phase", "volume", "spectrum")

_plugins: dict[str, tuple[str, type]] = {}


def register(category: str, name: str):
    if category not in CATEGORIES:
        raise ValueError(f"unknown plugin category {category!r}")

    def deco(cls):
        if name in _plugins and _plugins[name][1] is not cls:
            raise ValueError(f"plugin {name!r} registered twice")
        _plugins[name] = (category, cls)
        cls.plugin_name = name
        cls.plugin_category = category
        return cls
    return deco


def lookup(name: str) -> tuple[str, type] | None:
    """(category, class) of a plugin name, or None if unknown. Imports only the module that
    registers it (found by ``plugin_index``), so loading a scene imports the plugins it uses."""
    if name not in _plugins and not _loaded:
        module = plugin_index().get(name)
        if module is not None:
            importlib.import_module(module)
    return _plugins.get(name)


def names(category: str | None = None) -> list[str]:
    _load_builtin_plugins()
    return sorted(n for n, (c, _) in _plugins.items() if category in (None, c))


_loaded = False


def plugin_index() -> dict[str, str]:
    """Plugin name -> the module that registers it (pbr.plugins.INDEX), without importing it."""
    return {name: f"{__package__}.{module}" for name, module in INDEX.items()}


def wrapper(category: str) -> type:
    """The class that a plain value given for a ``category`` parameter is wrapped in
    (pbr.plugins.WRAPPERS), imported on first use."""
    module, name = WRAPPERS[category]
    return getattr(importlib.import_module(f"{__package__}.{module}"), name)


def _load_builtin_plugins() -> None:
    """Import every module that registers plugins (once), e.g. to list them all."""
    global _loaded
    if _loaded:
        return
    _loaded = True
    import_all()
