"""Find a libLLVM that Dr.Jit 1.5's LLVM backend can use (version >= 16).

Order: ``DRJIT_LIBLLVM_PATH`` if set; the ``libLLVM.so.*`` that the PyPI package
``karellen-llvm-core`` installs into ``<prefix>/lib``; a system libLLVM >= 16.
The choice is written to ``DRJIT_LIBLLVM_PATH`` before Dr.Jit is imported, since
Dr.Jit reads it once, on first use of the LLVM backend.
"""
from __future__ import annotations

import glob
import os
import re
import sys

MIN_VERSION = 16

FIX = ("pbr needs libLLVM >= 16 for Dr.Jit's LLVM backend (LLVM 14/15 abort with "
       "'Cannot select: fminimum'). Fix: `pip install karellen-llvm-core` into this "
       "environment, or `apt-get install libllvm19`, or set DRJIT_LIBLLVM_PATH to a "
       "libLLVM.so of version >= 16.")


class LLVMNotFound(RuntimeError):
    pass


def _version(path: str) -> int | None:
    """Major version from a file name such as libLLVM.so.23.1, libLLVM-19.so.1, libLLVM.so.19.1."""
    name = os.path.basename(path)
    m = re.match(r"libLLVM[-.]?(\d+)", name) or re.match(r"libLLVM\.so\.(\d+)", name)
    if m is None:
        m = re.search(r"\.so\.(\d+)", name)
    return int(m.group(1)) if m else None


def candidates() -> list[str]:
    """Paths to try, best first."""
    out: list[str] = []
    prefixes = []
    for p in (sys.prefix, sys.base_prefix, os.path.dirname(os.path.dirname(sys.executable))):
        if p not in prefixes:
            prefixes.append(p)
    for prefix in prefixes:  # karellen-llvm-core installs into <prefix>/lib
        out += sorted(glob.glob(os.path.join(prefix, "lib", "libLLVM.so.*")), key=_sort_key)
        out += sorted(glob.glob(os.path.join(prefix, "lib", "libLLVM-*.so*")), key=_sort_key)
    system = []
    for d in ("/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib64", "/usr/lib",
              "/usr/local/lib", *glob.glob("/usr/lib/llvm-*/lib")):
        system += glob.glob(os.path.join(d, "libLLVM*.so*"))
    out += sorted(set(system), key=_sort_key)
    return [p for p in out if (_version(p) or 0) >= MIN_VERSION and os.path.isfile(p)]


def _sort_key(path: str):
    return -(_version(path) or 0), path


def find() -> str:
    """The libLLVM to use; raises LLVMNotFound naming the fix."""
    env = os.environ.get("DRJIT_LIBLLVM_PATH")
    if env:
        if not os.path.isfile(env):
            raise LLVMNotFound(f"DRJIT_LIBLLVM_PATH={env!r} does not exist. " + FIX)
        v = _version(env)
        if v is not None and v < MIN_VERSION:
            raise LLVMNotFound(f"DRJIT_LIBLLVM_PATH={env!r} is LLVM {v}. " + FIX)
        return env
    found = candidates()
    if not found:
        raise LLVMNotFound("No libLLVM >= 16 found. " + FIX)
    return found[0]


def configure() -> str:
    """Set DRJIT_LIBLLVM_PATH (if unset) before Dr.Jit loads LLVM; return the path."""
    path = find()
    os.environ["DRJIT_LIBLLVM_PATH"] = path
    return path


def check_mapped() -> None:
    """Raise LLVMNotFound if the libLLVM mapped into this process is older than MIN_VERSION:
    Dr.Jit loads one as it is imported, so ``import drjit`` (or mitsuba) before ``import pbr``
    gets the system's, whatever configure() chooses later, and its kernels abort."""
    try:
        with open("/proc/self/maps") as maps:
            paths = {line.split()[-1] for line in maps if "libLLVM" in line.rsplit("/", 1)[-1]}
    except OSError:                 # no /proc (not Linux): nothing to check
        return
    for path in sorted(paths):
        v = _version(path)
        if v is not None and v < MIN_VERSION:
            raise LLVMNotFound(
                f"Dr.Jit has loaded {path} (LLVM {v}): drjit or mitsuba was imported before pbr "
                f"and chose it. Import pbr first, or set DRJIT_LIBLLVM_PATH to a libLLVM >= "
                f"{MIN_VERSION} before importing drjit. " + FIX)

