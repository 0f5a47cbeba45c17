"""File input/output: mesh formats (OBJ, PLY), procedural meshes, and shared file helpers.

`scene_error` and `atomic_output` live in files.py, which every reader imports.
"""
from __future__ import annotations

import os
from pathlib import Path

from .files import atomic_output, scene_error  # noqa: E402
from .meshdata import MeshData, angle_weighted_normals  # noqa: E402

__all__ = ["MeshData", "angle_weighted_normals", "read_obj", "write_obj", "read_ply", "write_ply",
           "read_mesh", "scene_error", "atomic_output"]


#: Readers and writers imported at first use (a scene without OBJ or PLY files needs neither).
_LAZY = {"read_obj": "obj", "write_obj": "obj", "read_ply": "ply", "write_ply": "ply"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def read_mesh(path) -> MeshData:
    """Read an .obj or .ply file, chosen by extension."""
    suffix = Path(path).suffix.lower()
    if suffix == ".obj":
        from .obj import read_obj
        return read_obj(path)
    if suffix == ".ply":
        from .ply import read_ply
        return read_ply(path)
    raise scene_error(f"{os.fspath(path)}", f"unknown mesh format {suffix!r} (expected .obj or .ply)")
