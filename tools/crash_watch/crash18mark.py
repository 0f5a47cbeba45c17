"""pytest plugin for tools/crash_watch.sh: marks the start (getpgid(1818)) and the end
(getpgid(1819)) of the Embree agreement tests on the height field, where the crash happens, so
that gdb (gdb_watch.py) watches only those tests' kernels. pbr is imported first: it chooses
Dr.Jit's libLLVM, which importing drjit first would not let it do."""
import ctypes

import pbr  # noqa: F401

_libc = ctypes.CDLL(None)
_WATCHED = ("test_closest_hits_agree_with_bvh[height_field]",
            "test_any_hits_agree_with_bvh[height_field]")


def pytest_runtest_call(item):
    if item.name in _WATCHED:
        _libc.getpgid(1818)


def pytest_runtest_teardown(item):
    if item.name == _WATCHED[-1]:
        _libc.getpgid(1819)
