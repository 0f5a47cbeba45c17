"""LLVM's C API, from the libLLVM that Dr.Jit's LLVM backend has already loaded.

A small ctypes wrapper for one job: compile a module of textual LLVM IR to native code with
MCJIT and look up its function and global addresses (``compile_ir``). The library is opened
with ``RTLD_NOLOAD``, so it is the very copy Dr.Jit mapped (found in ``/proc/self/maps``, else
``pbr._llvm.find()``, the one given to Dr.Jit in ``DRJIT_LIBLLVM_PATH``) and never a second
one; without it loaded, nothing is compiled. Only x86-64 hosts are initialised
(``LLVMInitializeX86*``); elsewhere ``compile_ir`` refuses in one line.

Every failure -- the library not loaded, a parse or verifier error (LLVM's message is part of
the exception), an engine that cannot be created -- raises ``OSError``.
"""
from __future__ import annotations

import ctypes
import os
import platform
import sys
from ctypes import POINTER, Structure, byref, c_char_p, c_int, c_size_t, c_uint, c_uint64, \
    c_void_p

from .. import _llvm

__all__ = ["Engine", "compile_ir", "library"]

#: ``LLVMVerifierFailureAction``: return a status and a message, print nothing, never abort.
_RETURN_STATUS = 2

#: Host architectures whose code generator is initialised here, and its initialisers.
_TARGETS = {"x86_64": ("LLVMInitializeX86TargetInfo", "LLVMInitializeX86Target",
                       "LLVMInitializeX86TargetMC", "LLVMInitializeX86AsmPrinter")}
_MACHINES = {"amd64": "x86_64", "x86_64": "x86_64"}


class _MCJITOptions(Structure):
    """``LLVMMCJITCompilerOptions`` (llvm-c/ExecutionEngine.h)."""
    _fields_ = [("OptLevel", c_uint), ("CodeModel", c_int), ("NoFramePointerElim", c_int),
                ("EnableFastISel", c_int), ("MCJMM", c_void_p)]


#: LLVM C functions: name -> (result, arguments). LLVMBool results are c_int (nonzero: error).
_API = {
    "LLVMContextCreate": (c_void_p, []),
    "LLVMContextDispose": (None, [c_void_p]),
    "LLVMCreateMemoryBufferWithMemoryRangeCopy": (c_void_p, [c_char_p, c_size_t, c_char_p]),
    "LLVMParseIRInContext": (c_int, [c_void_p, c_void_p, POINTER(c_void_p), POINTER(c_void_p)]),
    "LLVMVerifyModule": (c_int, [c_void_p, c_int, POINTER(c_void_p)]),
    "LLVMDisposeMessage": (None, [c_void_p]),
    "LLVMGetDefaultTargetTriple": (c_void_p, []),
    "LLVMSetTarget": (None, [c_void_p, c_char_p]),
    "LLVMLinkInMCJIT": (None, []),
    "LLVMInitializeMCJITCompilerOptions": (None, [POINTER(_MCJITOptions), c_size_t]),
    "LLVMCreateMCJITCompilerForModule": (c_int, [POINTER(c_void_p), c_void_p,
                                                 POINTER(_MCJITOptions), c_size_t,
                                                 POINTER(c_void_p)]),
    "LLVMGetFunctionAddress": (c_uint64, [c_void_p, c_char_p]),
    "LLVMGetGlobalValueAddress": (c_uint64, [c_void_p, c_char_p]),
    "LLVMDisposeExecutionEngine": (None, [c_void_p]),
}


class _Library:
    """The loaded libLLVM's C functions by name, typed from ``_API``."""

    def __init__(self, path: str):
        # NOLOAD: fails unless already mapped. LOCAL, not GLOBAL: the functions are looked up
        # through this handle, and LLVM's symbols stay out of libraries loaded later.
        try:
            lib = ctypes.CDLL(path, mode=os.RTLD_NOLOAD | os.RTLD_LOCAL)
        except OSError:
            raise OSError(f"{path} is not loaded into this process (Dr.Jit's LLVM backend "
                          f"loads it; pbr compiles with the same copy only)") from None
        self.path = path
        for name, (restype, argtypes) in _API.items():
            fn = getattr(lib, name)          # AttributeError: not exported by this build
            fn.restype, fn.argtypes = restype, argtypes
            setattr(self, name, fn)
        self._lib = lib

    def message(self, pointer: c_void_p) -> str:
        """The text of an LLVM-allocated message, which is then freed."""
        if not pointer.value:
            return ""
        text = ctypes.string_at(pointer.value).decode(errors="replace").strip()
        self.LLVMDisposeMessage(pointer)
        return text

    def initialise_host(self) -> None:
        machine = _MACHINES.get(platform.machine().lower())
        if machine not in _TARGETS:
            raise OSError(f"pbr's LLVM adapter is generated for x86-64 only (this host is "
                          f"{platform.machine()})")
        for name in _TARGETS[machine]:
            fn = getattr(self._lib, name)
            fn.restype, fn.argtypes = None, []
            fn()                             # idempotent: Dr.Jit has called them already
        self.LLVMLinkInMCJIT()


_library: _Library | None = None


def _mapped() -> str | None:
    """The libLLVM mapped into this process (``/proc/self/maps``), if any."""
    try:
        with open("/proc/self/maps") as maps:
            for line in maps:
                path = line.split()[-1]
                if os.path.basename(path).startswith("libLLVM"):
                    return path
    except OSError:
        pass
    return None


def library() -> _Library:
    """The libLLVM Dr.Jit loaded, opened once (``RTLD_NOLOAD``: never a second copy): the one
    mapped into the process, else the one ``pbr._llvm`` gave Dr.Jit."""
    global _library
    if _library is None:
        path = _mapped()
        if path is None:
            try:
                path = _llvm.find()
            except _llvm.LLVMNotFound as e:
                raise OSError(str(e)) from None
        _library = _Library(path)
    return _library


class Engine:
    """An MCJIT execution engine owning one compiled module (and the LLVM context it was
    parsed in). Its code stays mapped as long as the engine lives."""

    def __init__(self, lib: _Library, context: int, engine: int):
        self._lib, self._context, self._engine = lib, context, engine

    def function(self, name: str) -> int:
        return self._address(self._lib.LLVMGetFunctionAddress, name)

    def global_value(self, name: str) -> int:
        return self._address(self._lib.LLVMGetGlobalValueAddress, name)

    def _address(self, lookup, name: str) -> int:
        address = lookup(self._engine, name.encode())
        if not address:
            raise OSError(f"LLVM: no symbol {name!r} in the compiled module")
        return address

    def __del__(self):
        # At interpreter exit Dr.Jit may still call the code (a variable's free callback).
        if sys.is_finalizing() or not getattr(self, "_engine", None):
            return
        self._lib.LLVMDisposeExecutionEngine(self._engine)   # and the module it owns
        self._lib.LLVMContextDispose(self._context)
        self._engine = None


def compile_ir(ir: str, name: str = "pbr", opt_level: int = 2) -> Engine:
    """Parse, verify and compile ``ir`` for the host with MCJIT; raises OSError with LLVM's
    message on any failure."""
    lib = library()
    lib.initialise_host()
    context = lib.LLVMContextCreate()
    try:
        module = _parse(lib, context, ir, name)
        engine = _mcjit(lib, module, opt_level)
    except BaseException:
        lib.LLVMContextDispose(context)
        raise
    return Engine(lib, context, engine)


def _parse(lib: _Library, context: int, ir: str, name: str) -> int:
    text = ir.encode()
    buffer = lib.LLVMCreateMemoryBufferWithMemoryRangeCopy(text, len(text), name.encode())
    module, error = c_void_p(), c_void_p()
    if lib.LLVMParseIRInContext(context, buffer, byref(module), byref(error)):  # owns buffer
        raise OSError(f"LLVM could not parse {name}'s IR: {lib.message(error)}")
    if lib.LLVMVerifyModule(module, _RETURN_STATUS, byref(error)):   # the context frees it
        raise OSError(f"LLVM rejected {name}'s IR: {lib.message(error)}")
    lib.message(error)
    triple = c_void_p(lib.LLVMGetDefaultTargetTriple())
    lib.LLVMSetTarget(module, ctypes.string_at(triple.value))
    lib.message(triple)
    return module.value


def _mcjit(lib: _Library, module: int, opt_level: int) -> int:
    options = _MCJITOptions()
    lib.LLVMInitializeMCJITCompilerOptions(byref(options), ctypes.sizeof(options))
    options.OptLevel = opt_level
    engine, error = c_void_p(), c_void_p()
    if lib.LLVMCreateMCJITCompilerForModule(byref(engine), module, byref(options),
                                            ctypes.sizeof(options), byref(error)):
        raise OSError(f"LLVM could not create an MCJIT engine: {lib.message(error)}")
    return engine.value                      # which owns the module (freed with it on error)
