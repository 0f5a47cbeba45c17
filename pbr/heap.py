"""Host memory that numpy's temporaries freed, handed back to the operating system before a
step whose own peak adds to what the process holds (an Embree BVH build: 90 MiB for a
million triangles).

glibc's malloc keeps such memory resident: once it frees a block it had mapped for a large
array, it raises its mmap threshold to that block's size (up to 32 MiB) and its trim
threshold to twice that, so later arrays up to that size come from the heap, and pages they
free stay with the process unless 64 MiB lie free at the heap's top. ``malloc_trim(0)`` gives
back every free page of the heap (glibc >= 2.8). Elsewhere (another C library) nothing is
done. The step it precedes runs no slower: the pages it needs are faulted in either way.
"""
from __future__ import annotations

import ctypes
import functools


@functools.lru_cache(maxsize=1)
def _malloc_trim():
    """glibc's malloc_trim, or None where the C library has none."""
    try:
        # the process's own symbols, libc's among them (ctypes.util.find_library would run
        # a subprocess: 14 ms of imports at a scene's first load)
        trim = ctypes.CDLL(None).malloc_trim
    except (OSError, AttributeError, TypeError):
        return None
    trim.argtypes, trim.restype = [ctypes.c_size_t], ctypes.c_int
    return trim


def release_free_memory() -> None:
    """Return the free pages of the C heap to the operating system (where glibc can)."""
    trim = _malloc_trim()
    if trim is not None:
        trim(0)
