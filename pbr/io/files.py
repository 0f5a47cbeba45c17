"""What every file reader and writer of pbr.io uses: the error for a bad input file, and
writing to a temporary name then renaming, so that a failed write leaves nothing behind."""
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
