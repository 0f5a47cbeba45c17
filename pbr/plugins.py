"""Imports every module of the plugin packages, so that their @register decorators run.

A new plugin is a new module in one of these packages; nothing else needs editing.
"""
import importlib
import pkgutil

PACKAGES = ("scene", "shapes", "bsdfs", "emitters", "textures", "sensors", "film", "samplers", "integrators",
            "volumes", "phase", "media")


def _import_all():
    for pkg_name in PACKAGES:
        pkg = importlib.import_module(f"{__package__}.{pkg_name}")
        for info in pkgutil.iter_modules(pkg.__path__):
            importlib.import_module(f"{pkg.__name__}.{info.name}")


_import_all()
