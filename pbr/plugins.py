"""The plugin packages, and the import of every module in them (so that their @register
decorators run), for listing all plugins; a scene load imports only the modules it needs
(registry.plugin_index).

A new plugin is a new module in one of these packages; nothing else needs editing.
"""
import importlib
import pkgutil

PACKAGES = ("scene", "shapes", "bsdfs", "emitters", "textures", "sensors", "film", "samplers", "integrators",
            "volumes", "phase", "media")


def import_all():
    for pkg_name in PACKAGES:
        pkg = importlib.import_module(f"{__package__}.{pkg_name}")
        for info in pkgutil.iter_modules(pkg.__path__):
            importlib.import_module(f"{pkg.__name__}.{info.name}")

