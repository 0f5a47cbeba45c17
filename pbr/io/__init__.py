"""File input/output: mesh formats (OBJ, PLY), procedural meshes, and shared file helpers.

`scene_error` and `atomic_output` are defined before the submodules are imported,
because the submodules use them.
"""
from __future__ import annotations

import contextlib
import os
from pathlib import Path


def scene_error(location: str, detail: str) -> ValueError:
    """The exception for a bad input file: pbr.errors.SceneError(detail, location), or a
    ValueError where that module does not exist. `location` is 'file' or 'file:line'."""
    try:
        from pbr.errors import SceneError
    except ImportError:
        return ValueError(f"{location}: {detail}")
    return SceneError(detail, location)


@contextlib.contextmanager
def atomic_output(path):
    """Yield a temporary path beside `path`; on success rename it to `path`, on error delete it.

    A failed or interrupted write thus never leaves a partial file under the final name.
    The temporary name keeps the suffix, for writers that choose the format by extension.
    """
    final = Path(path)
    tmp = final.with_name(f".{final.stem}.tmp{os.getpid()}{final.suffix}")
    try:
        yield tmp
        os.replace(tmp, final)
    finally:
        tmp.unlink(missing_ok=True)


from .meshdata import MeshData, angle_weighted_normals  # noqa: E402
from .obj import read_obj, write_obj  # noqa: E402
from .ply import read_ply, write_ply  # noqa: E402

__all__ = ["MeshData", "angle_weighted_normals", "read_obj", "write_obj", "read_ply", "write_ply",
           "read_mesh", "scene_error", "atomic_output"]


def read_mesh(path) -> MeshData:
    """Read an .obj or .ply file, chosen by extension."""
    suffix = Path(path).suffix.lower()
    if suffix == ".obj":
        return read_obj(path)
    if suffix == ".ply":
        return read_ply(path)
    raise scene_error(f"{os.fspath(path)}", f"unknown mesh format {suffix!r} (expected .obj or .ply)")
