"""Shared pieces of the scene generators: the cache folder and XML writing."""
from __future__ import annotations

import os
from pathlib import Path

from pbr.io import atomic_output

SCENES_DIR = Path(__file__).resolve().parent
#: Generated inputs (meshes, shape lists). Not committed: they are regenerated on first use.
CACHE_DIR = SCENES_DIR.parent / "results" / "cache"


def cache_path(name: str) -> Path:
    CACHE_DIR.mkdir(parents=True, exist_ok=True)
    return CACHE_DIR / name


def fmt(values) -> str:
    """'x, y, z' with enough digits to round-trip float32."""
    return ", ".join(f"{float(v):.7g}" for v in values)


def write_xml(path: Path, comment: str, body: list[str]) -> Path:
    """Write a Mitsuba 3 XML file of ``body`` lines inside <scene version="3.0.0">, atomically."""
    text = ['<?xml version="1.0" encoding="utf-8"?>', f"<!-- {comment} -->",
            '<scene version="3.0.0">', *("    " + line for line in body), "</scene>", ""]
    with atomic_output(path) as tmp:
        Path(tmp).write_text("\n".join(text))
    return path


def is_fresh(output: Path, generator: str) -> bool:
    """Whether ``output`` exists and is newer than its generator script (else regenerate)."""
    return output.is_file() and os.path.getmtime(output) >= os.path.getmtime(SCENES_DIR / generator)
