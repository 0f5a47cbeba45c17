"""pbr: a physically based path tracer in Dr.Jit, checked against Mitsuba 3."""
from __future__ import annotations

import os as _os
import sys as _sys

__version__ = "0.1.0"

# Dr.Jit reads DRJIT_LIBLLVM_PATH when its LLVM backend starts: choose a working libLLVM first.
if "drjit" not in _sys.modules or not _os.environ.get("DRJIT_LIBLLVM_PATH"):
    from . import _llvm
    _llvm.configure()

from . import jit  # noqa: E402

jit.set_backend(_os.environ.get("PBR_BACKEND", "llvm"))


def set_backend(name: str) -> None:
    """Use Dr.Jit's 'llvm' (CPU, default) or 'cuda' backend. Load scenes after calling this."""
    jit.set_backend(name)
