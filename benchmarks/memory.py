"""Peak resident memory of this process: Linux's high-water mark VmHWM (/proc/self/status).

Not getrusage's ru_maxrss: after fork and exec Linux starts a child's ru_maxrss at its
parent's peak, so a benchmark process started by a larger parent (the suite, holding the
reference images) reads the parent's peak wherever its own is lower. VmHWM belongs to the
address space, which exec starts afresh.
"""
from __future__ import annotations


def peak_rss() -> int:
    """The peak resident memory of this process since exec (or the last reset: writing 5 to
    /proc/self/clear_refs), bytes."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                value, unit = line.split()[1:3]
                assert unit == "kB", line
                return int(value) * 1024
    raise RuntimeError("no VmHWM in /proc/self/status")


def reset_peak() -> bool:
    """Restart the high-water mark at the present resident memory (writing 5 to
    /proc/self/clear_refs, Linux 4.0+); False where the kernel refuses."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
    except OSError:
        return False
    return True


def peak_rss_mib() -> float:
    """peak_rss in MiB."""
    return peak_rss() / 2.0 ** 20
