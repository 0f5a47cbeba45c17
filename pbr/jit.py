"""The Dr.Jit array types pbr computes with, for the active backend.

Modules refer to types through this module (``jt.Float``, ``jt.Array3f``...), never by
importing ``drjit.llvm`` directly, so that ``set_backend('cuda')`` switches every
module at once. Scenes hold arrays of the backend that was active when they were
loaded: set the backend first.

``Spectrum`` is the type of radiometric quantities of RGB mode; a scene loaded in another
colour mode carries its own type (``scene.mode.Spectrum``, pbr.spectral.mode: Array4f
spectral, Array1f mono), which the plugins that support that mode use instead.
"""
from __future__ import annotations

import importlib
import math

import drjit as dr
import numpy as np

from . import _llvm

BACKENDS = ("llvm", "cuda")

backend: str = ""
Float = UInt32 = Int32 = Bool = Float64 = UInt64 = Int64 = ArrayXi64 = None
Array1f = Array2f = Array3f = Array4f = Array2u = Array3u = Array2i = Array3i = Array4u = None
Matrix3f = Matrix4f = TensorXf = TensorXu = PCG32 = Texture2f = Texture1f = None
Spectrum = None
Color3f = None


def set_backend(name: str = "llvm") -> None:
    """Select Dr.Jit's 'llvm' (CPU) or 'cuda' (GPU) backend for all of pbr."""
    global backend, Float, UInt32, Int32, Bool, Float64, UInt64, Int64, ArrayXi64
    global Array1f, Array2f, Array3f, Array4f, Array2u, Array3u, Array2i, Array3i, Array4u
    global Matrix3f, Matrix4f, TensorXf, TensorXu, PCG32, Texture2f, Texture1f, Spectrum, Color3f
    if name not in BACKENDS:
        raise ValueError(f"unknown backend {name!r}: expected one of {', '.join(BACKENDS)}")
    if name == "cuda" and not dr.has_backend(dr.JitBackend.CUDA):
        raise RuntimeError("backend 'cuda' requested, but Dr.Jit finds no CUDA device/driver")
    if name == "llvm" and not dr.has_backend(dr.JitBackend.LLVM):
        raise RuntimeError("Dr.Jit's LLVM backend did not initialise. " + _llvm.FIX)
    m = importlib.import_module(f"drjit.{name}.ad")
    backend = name
    Float, UInt32, Int32, Bool = m.Float, m.UInt32, m.Int32, m.Bool
    Float64, UInt64, Int64 = m.Float64, m.UInt64, m.Int64
    ArrayXi64 = m.ArrayXi64       # a packet of int64 words (the film's scatters)
    Array1f, Array2f, Array3f, Array4f = m.Array1f, m.Array2f, m.Array3f, m.Array4f
    Array2u, Array3u, Array4u = m.Array2u, m.Array3u, m.Array4u
    Array2i, Array3i = m.Array2i, m.Array3i
    Matrix3f, Matrix4f = m.Matrix3f, m.Matrix4f
    TensorXf, TensorXu = m.TensorXf, m.TensorXu
    PCG32 = m.PCG32
    Texture1f, Texture2f = m.Texture1f, m.Texture2f
    Spectrum = Color3f = m.Array3f


#: Dr.Jit maps a numpy buffer instead of copying it, and its LLVM backend compiles loads from
#: a buffer that is not 64-byte aligned as unaligned ones ("align 1"): a kernel, and so its
#: entry in the kernel cache, would depend on where malloc put the array. pbr's arrays start
#: at a multiple of this.
ALIGNMENT = 64


def aligned(a: np.ndarray) -> np.ndarray:
    """a, contiguous, in a buffer that starts at a multiple of ALIGNMENT bytes (a copy only
    where it does not). Refused while dr.freeze records (pbr.renderer's frozen passes): the
    Dr.Jit array would map this buffer, and Dr.Jit 1.5 aborts the process where such an array
    is freed inside a recording; the RuntimeError makes the renderer trace the pass instead."""
    _refuse_in_recording()
    a = np.ascontiguousarray(a)
    if a.ctypes.data % ALIGNMENT == 0:
        return a
    out = _aligned_empty(a.shape, a.dtype)
    out[...] = a
    return out


def _refuse_in_recording() -> None:
    if dr.flag(dr.JitFlag.FreezingScope):
        raise RuntimeError("pbr.jit: an array made from numpy while dr.freeze records a pass; "
                           "make it once, outside the traced code")


def _aligned_empty(shape, dtype) -> np.ndarray:
    """An uninitialised C-contiguous array starting at a multiple of ALIGNMENT bytes."""
    dtype = np.dtype(dtype)
    nbytes = math.prod(shape) * dtype.itemsize
    raw = np.empty(nbytes + ALIGNMENT, dtype=np.uint8)
    start = -raw.ctypes.data % ALIGNMENT
    return raw[start:start + nbytes].view(dtype).reshape(shape)


def _aligned_columns(a: np.ndarray, width: int) -> list[np.ndarray]:
    """The ``width`` columns of a (n, width) float32 array, each a contiguous row of one new
    buffer whose rows start at multiples of ALIGNMENT bytes: one copy for all of them, where
    aligned() of each column would copy each."""
    _refuse_in_recording()
    n = len(a)
    per_row = -(-n * 4 // ALIGNMENT) * ALIGNMENT // 4          # float32s a row, padded
    rows = _aligned_empty((width, per_row), np.float32)
    rows[:, :n] = a.T
    return [rows[k, :n] for k in range(width)]


# numpy -> Dr.Jit arrays of the active backend (one copy, contiguous, of the stated dtype)
def floats(a):
    """jt.Float of a 1-D array."""
    return Float(aligned(np.asarray(a, dtype=np.float32).ravel()))


def tensor(a):
    """jt.TensorXf of an array (float32)."""
    return TensorXf(aligned(np.asarray(a, dtype=np.float32)))


def vec3(a):
    """jt.Array3f of an (n, 3) array."""
    return Array3f(*(Float(c) for c in _aligned_columns(np.asarray(a, dtype=np.float32).reshape(-1, 3), 3)))


def vec2(a):
    """jt.Array2f of an (n, 2) array."""
    return Array2f(*(Float(c) for c in _aligned_columns(np.asarray(a, dtype=np.float32).reshape(-1, 2), 2)))


def uints(a):
    """jt.UInt32 of a 1-D array."""
    return UInt32(aligned(np.asarray(a, dtype=np.uint32).ravel()))


def bools(a):
    """jt.Bool of a 1-D array."""
    return Bool(aligned(np.asarray(a, dtype=bool).ravel()))


def packet_floats(a):
    """jt.Float of the rows of a float32 array, flat, in memory of Dr.Jit's own: a numpy
    buffer is mapped, not copied, and Dr.Jit's LLVM backend turns a packet gather
    (dr.gather(Array4f, ...)) from a mapped buffer that is not 64-byte aligned into one
    gather per component. The copy moves bits through UInt32 (denormals intact)."""
    bits = np.ascontiguousarray(a, dtype=np.float32).ravel().view(np.uint32)
    out = dr.reinterpret_array(Float, UInt32(bits) + dr.opaque(UInt32, 0))
    dr.eval(out)
    return out
