"""Peak resident memory of this process: Linux's high-water mark VmHWM (/proc/self/status).

Not getrusage's ru_maxrss: after fork and exec Linux starts a child's ru_maxrss at its
parent's peak, and a process's ru_maxrss is its all-time high, so inside a 1.6 GB pytest
process a growth below that reads 0. VmHWM belongs to the current address space: exec
starts it afresh, and writing 5 to /proc/self/clear_refs resets it to the resident size
now (Linux >= 4.0). A test that needs a child's peak has the child report it.
"""
from __future__ import annotations

from benchmarks.memory import peak_rss  # noqa: F401  (the same reading for tests)


def reset_peak_rss() -> None:
    """Start the peak afresh from the resident memory now."""
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")
