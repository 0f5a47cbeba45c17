"""What every file reader and writer of pbr.io uses: the error for a bad input file, the
numbers of a plain text, and writing to a temporary name then renaming, so that a failed
write leaves nothing behind."""
from __future__ import annotations

import contextlib
import os
from pathlib import Path

import numpy as np

from ..errors import SceneError


def scene_error(location: str, detail: str) -> ValueError:
    """The exception for a bad input file: pbr.errors.SceneError(detail, location).
    `location` is 'file' or 'file:line'."""
    return SceneError(detail, location)


def parse_numbers(text: str, location: str) -> np.ndarray:
    """The numbers of a text (``#`` comments; commas separate as spaces do), SceneError
    naming the line and the word."""
    numbers = []
    for line_no, line in enumerate(text.splitlines(), 1):
        for word in line.split("#", 1)[0].replace(",", " ").split():
            try:
                numbers.append(float(word))
            except ValueError:
                raise scene_error(location, f"line {line_no}: not a number: {word!r}") from None
    return np.array(numbers, np.float64)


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
