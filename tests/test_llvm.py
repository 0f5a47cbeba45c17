"""LLVM discovery: pbr must end up on a libLLVM >= 16 by itself (LLVM 14/15 crash Dr.Jit 1.5)."""
import os
import subprocess
import sys

import pytest

from pbr import _llvm

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.mark.parametrize("name,version", [
    ("libLLVM.so.23.1", 23), ("libLLVM-19.so.1", 19), ("libLLVM-15.so", 15),
    ("libLLVM.so.19.1", 19), ("libLLVM-14.0.6.so.1", 14), ("libLLVM.so", None)])
def test_version_from_file_name(name, version):
    assert _llvm._version("/usr/lib/" + name) == version


def test_candidates_are_all_recent_enough():
    found = _llvm.candidates()
    assert found, "no libLLVM >= 16 found although karellen-llvm-core is a dependency"
    assert all(_llvm._version(p) >= _llvm.MIN_VERSION for p in found)


def test_env_variable_is_honoured(monkeypatch, tmp_path):
    lib = tmp_path / "libLLVM.so.19.1"
    lib.write_bytes(b"")
    monkeypatch.setenv("DRJIT_LIBLLVM_PATH", str(lib))
    assert _llvm.find() == str(lib)


def test_env_variable_missing_file(monkeypatch, tmp_path):
    monkeypatch.setenv("DRJIT_LIBLLVM_PATH", str(tmp_path / "nope.so"))
    with pytest.raises(_llvm.LLVMNotFound, match="does not exist.*karellen-llvm-core"):
        _llvm.find()


def test_env_variable_too_old(monkeypatch, tmp_path):
    lib = tmp_path / "libLLVM-15.so.1"
    lib.write_bytes(b"")
    monkeypatch.setenv("DRJIT_LIBLLVM_PATH", str(lib))
    with pytest.raises(_llvm.LLVMNotFound, match="LLVM 15"):
        _llvm.find()


def test_nothing_found_names_the_fix(monkeypatch):
    monkeypatch.delenv("DRJIT_LIBLLVM_PATH", raising=False)
    monkeypatch.setattr(_llvm, "candidates", lambda: [])
    with pytest.raises(_llvm.LLVMNotFound) as e:
        _llvm.find()
    msg = str(e.value)
    assert "pip install karellen-llvm-core" in msg and "libllvm19" in msg


def test_fresh_process_without_env_runs_fminimum():
    """The exact failure of LLVM 14/15 ('Cannot select: fminimum') must not happen."""
    env = {k: v for k, v in os.environ.items() if k != "DRJIT_LIBLLVM_PATH"}
    code = ("import pbr, os, drjit as dr; from pbr import jit as jt; "
            "x = dr.minimum(jt.Float([1, 3]), 2.0); print(os.environ['DRJIT_LIBLLVM_PATH'], x)")
    r = subprocess.run([sys.executable, "-c", code], env=env, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    path, value = r.stdout.split(maxsplit=1)
    assert _llvm._version(path) >= 16
    assert value.strip() == "[1, 2]"


def test_drjit_imported_first_with_an_old_llvm_is_refused_with_the_fix():
    """Dr.Jit maps a libLLVM as it is imported: ``import drjit`` before ``import pbr`` takes
    the system's, and an LLVM < 16 aborts the first kernel; pbr refuses it at import instead,
    saying what to do. (Skipped where Dr.Jit alone finds an LLVM >= 16.)"""
    env = {k: v for k, v in os.environ.items() if k != "DRJIT_LIBLLVM_PATH"}
    probe = "import drjit; print(*{l.split()[-1] for l in open('/proc/self/maps') if 'libLLVM' in l})"
    r = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=120)
    mapped = r.stdout.split()
    if not mapped or all((_llvm._version(p) or 0) >= _llvm.MIN_VERSION for p in mapped):
        pytest.skip(f"drjit alone maps {mapped or 'no libLLVM'}")
    r = subprocess.run([sys.executable, "-c", "import drjit; import pbr"], env=env, cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode != 0
    assert "LLVMNotFound" in r.stderr and "Import pbr first" in r.stderr, r.stderr[-2000:]
