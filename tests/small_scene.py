"""A small Cornell box for tests that run ``pbr render`` in subprocesses."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from pbr.reference import REFERENCE_SCENES

ROOT = Path(__file__).resolve().parent.parent
PBR = [sys.executable, "-m", "pbr"]


def write_cbox(folder: Path, width=24, height=24, rfilter="gaussian", name="scene.xml") -> Path:
    """The reference Cornell box's geometry, seen at width × height with ``rfilter``."""
    geometry = REFERENCE_SCENES / "common" / "cbox_geometry.xml"
    path = Path(folder) / name
    path.write_text(f"""<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="6"/></integrator>
    <sensor type="perspective">
        <string name="fov_axis" value="smaller"/>
        <float name="fov" value="39.3077"/>
        <transform name="to_world"><lookat origin="0, 0, 3.9" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="4"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="{width}"/>
            <integer name="height" value="{height}"/>
            <rfilter type="{rfilter}"/>
        </film>
    </sensor>
    <include filename="{geometry}"/>
</scene>
""")
    return path


def pbr_env(**extra) -> dict:
    env = dict(os.environ, PBR_PROGRESS="0", PYTHONPATH=str(ROOT))
    env.update({k: str(v) for k, v in extra.items()})
    return env


def run_pbr(*args, timeout=300, **env) -> subprocess.CompletedProcess:
    """``pbr ARGS`` in a fresh process (env: extra environment variables)."""
    return subprocess.run([*PBR, *map(str, args)], capture_output=True, text=True, timeout=timeout,
                          cwd=ROOT, env=pbr_env(**env))


class Running:
    """``pbr ARGS`` running in the background; its stderr collected as it comes."""

    def __init__(self, *args, **env):
        import threading
        env.setdefault("PBR_PROGRESS", "1")
        self.proc = subprocess.Popen([*PBR, *map(str, args)], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, cwd=ROOT, env=pbr_env(**env))
        self.err = ""
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        while True:
            chunk = self.proc.stderr.read1(4096) if hasattr(self.proc.stderr, "read1") else b""
            if not chunk:
                return
            self.err += chunk.decode(errors="replace")

    def wait_for_samples(self, timeout=120.0) -> None:
        """Until the progress bar shows finished samples (the kernel has compiled and run)."""
        import re
        import time
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if re.search(r"\|\s*[1-9][0-9.]*[kMG]?/", self.err):
                return
            if self.proc.poll() is not None:
                raise AssertionError(f"pbr exited with {self.proc.returncode}: {self.err}")
            time.sleep(0.05)
        raise AssertionError(f"no finished samples after {timeout} s: {self.err!r}")

    def finish(self, timeout=60.0) -> int:
        rc = self.proc.wait(timeout)
        self._reader.join(5)
        return rc

    def last_line(self) -> str:
        """The last line of stderr (the progress bar's carriage returns split lines too)."""
        lines = [x for x in self.err.replace("\r", "\n").split("\n") if x.strip()]
        return lines[-1] if lines else ""
