"""Checkpoints: a render's film and progress on disk, so that it can be resumed bit for bit.

A checkpoint (a NumPy ``.npz`` archive) holds the film's fixed-point sums exactly (the int64
words ``hi`` and ``lo`` and the counters of non-finite and clamped samples, see
pbr/film/hdrfilm.py), the progress (samples per pixel done, and the pixels done of the sweep
under way) and what the render must match to continue it: the scene hash, seed, spp, sensor,
film channels, backend and pbr version. Every sample draws from a stream keyed by its pixel
and index and the film sums in integers, so the resumed render ends with the image of an
uninterrupted one, bit for bit.

Writing is atomic: the archive goes to a temporary file in the same folder, is flushed to
disk, then renamed over the old one (``os.replace``): a crash leaves the old checkpoint or the
new one, never a torn file.

The scene hash is a SHA-256 over the parsed scene (every object's plugin type, id and
parameters after ``$name`` substitution, includes expanded) and the bytes of every file a
string parameter names (meshes, textures): it changes with the scene file, the files it uses
and the parameters given to the loader, not with comments or formatting.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import NamedTuple

import drjit as dr
import numpy as np

from .core.dictform import read_dict
from .core.properties import SceneNode
from .core.xml import read_file, read_string

FORMAT = 1



class CheckpointError(ValueError):
    """A checkpoint that cannot be read or belongs to another render."""


class LoadSource(NamedTuple):
    """What a scene was loaded from, kept on it as ``scene.load_source``: kind 'file' (source:
    a path), 'string' (the XML text) or 'dict' (the dict), and the $name parameters."""
    kind: str
    source: object
    params: dict


def remember_source(scene, kind: str, source, params: dict | None = None) -> None:
    """Record on ``scene`` what it was loaded from, for :func:`scene_hash_of` (only on a Scene,
    which declares ``load_source``: other plugins' attributes are their parameters)."""
    if hasattr(type(scene), "load_source"):
        scene.load_source = LoadSource(kind, source, dict(params or {}))


def loaded_from(scene) -> LoadSource | None:
    """What ``scene`` was loaded from, or None if pbr.load_file/load_string/load_dict did not
    load it."""
    return getattr(scene, "load_source", None)


def scene_hash_of(scene) -> str:
    """The hash of the file or dict ``scene`` was loaded from (by pbr.load_file/load_dict)."""
    if loaded_from(scene) is None:
        raise CheckpointError("this scene was not loaded by pbr.load_file, load_string or load_dict: "
                              "pass scene_hash= to render() to checkpoint it")
    kind, source, params = loaded_from(scene)
    if kind == "file":
        return scene_hash(source, params)
    if kind == "string":
        return string_hash(source, params)
    return dict_hash(source)


def scene_hash(path, params: dict | None = None) -> str:
    """Hash of the scene file ``path`` loaded with ``params`` ($name values)."""
    return _tree_hash(read_file(os.fspath(path), {k: str(v) for k, v in (params or {}).items()}))


def string_hash(text: str, params: dict | None = None) -> str:
    """Hash of the scene given as XML text, loaded with ``params``."""
    return _tree_hash(read_string(text, {k: str(v) for k, v in (params or {}).items()}))


def dict_hash(d: dict) -> str:
    """Hash of a scene given in dict form."""
    return _tree_hash(read_dict(d))


def _tree_hash(root) -> str:
    import hashlib  # lazy, as json below: a load only records its source
    h = hashlib.sha256()
    nodes = root.document.nodes
    index = {id(n): i for i, n in enumerate(nodes)}
    for node in nodes:
        _update(h, ("node", node.category, node.plugin_type, node.id, node.is_root))
        for name, entry in node.entries.items():
            _update(h, ("entry", name, entry.kind))
            _value(h, entry.value, index, set())
            if entry.kind == "string":
                path = node.document.resolve(entry.value, node.scene_dir)
                if path is not None and os.path.isfile(path):
                    _update(h, ("file", _file_digest(path)))
    return h.hexdigest()


def _update(h, item) -> None:
    h.update(repr(item).encode() + b"\0")


def _value(h, value, index: dict, seen: set) -> None:
    """Feed ``value`` to ``h`` by content (never by identity or memory address)."""
    if isinstance(value, SceneNode):
        _update(h, ("node-ref", index.get(id(value), -1)))
    elif value is None or isinstance(value, (bool, int, float, str, bytes)):
        _update(h, (type(value).__name__, value))
    elif isinstance(value, np.ndarray):
        _update(h, ("array", value.dtype.str, value.shape))
        h.update(np.ascontiguousarray(value).tobytes())
    elif dr.is_array_v(value):
        _value(h, np.asarray(value.numpy()), index, seen)
    elif isinstance(value, (list, tuple)):
        _update(h, (type(value).__name__, len(value)))
        for v in value:
            _value(h, v, index, seen)
    elif isinstance(value, dict):
        _update(h, ("dict", len(value)))
        for k in sorted(value, key=repr):
            _update(h, ("key", repr(k)))
            _value(h, value[k], index, seen)
    elif id(value) in seen:
        _update(h, ("cycle", type(value).__name__))
    elif hasattr(value, "__dict__"):
        seen.add(id(value))
        _update(h, ("object", type(value).__module__, type(value).__qualname__))
        _value(h, {k: v for k, v in vars(value).items() if not callable(v)}, index, seen)
    else:
        _update(h, ("other", type(value).__qualname__, str(value)))


def _file_digest(path: str) -> str:
    import hashlib  # lazy, as json below: a load only records its source
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@dataclass
class Checkpoint:
    """What a render must match to continue (``identity``), its progress and its film."""
    identity: dict                 # scene_hash, seed, spp, sensor, channels, backend, version
    progress: dict                 # spp_done, sweep_spp, sweep_pixels (pbr.renderer.Progress)
    film: dict = field(repr=False)  # hi, lo, counts (HDRFilm.state())

    def check(self, path, expected: dict) -> None:
        """Raise CheckpointError naming the first field of ``expected`` that differs."""
        names = {"scene_hash": "scene", "seed": "seed", "spp": "spp", "sensor": "sensor",
                 "channels": "film channels", "backend": "backend", "version": "pbr version"}
        for key, what in names.items():
            ours, theirs = self.identity.get(key), expected.get(key)
            if ours != theirs:
                if key == "scene_hash":
                    detail = (f"is of another scene (or other parameters or files): hash "
                              f"{str(ours)[:12]}, this scene's {str(theirs)[:12]}")
                elif key == "version":
                    detail = f"was written by pbr {ours}, this is pbr {theirs}"
                else:
                    detail = f"is of {what} {ours}, this render's is {theirs}"
                raise CheckpointError(f"{os.fspath(path)}: checkpoint {detail}; not resuming")


def save(path, checkpoint: Checkpoint) -> None:
    """Write ``checkpoint`` to ``path`` atomically (temporary file, fsync, os.replace)."""
    path = os.fspath(path)
    import json
    meta = json.dumps({"format": FORMAT, "identity": checkpoint.identity,
                       "progress": checkpoint.progress}).encode()
    tmp = os.path.join(os.path.dirname(os.path.abspath(path)),
                       f".{os.path.basename(path)}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            np.savez(f, meta=np.frombuffer(meta, np.uint8), **checkpoint.film)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def load(path) -> Checkpoint:
    """Read a checkpoint written by :func:`save`; CheckpointError if it is not one."""
    path = os.fspath(path)
    try:
        import json
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(z["meta"].tobytes().decode())
            film = {k: z[k] for k in ("hi", "lo", "counts")}
    except FileNotFoundError:
        raise CheckpointError(f"{path}: no such checkpoint") from None
    except (OSError, ValueError, KeyError, UnicodeDecodeError, EOFError):
        raise CheckpointError(f"{path}: not a pbr checkpoint (not an .npz archive with its fields)") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise CheckpointError(f"{path}: checkpoint format {meta.get('format') if isinstance(meta, dict) else '?'}"
                              f", this pbr reads format {FORMAT}")
    try:
        return Checkpoint(dict(meta["identity"]), dict(meta["progress"]), film)
    except (KeyError, TypeError) as e:
        raise CheckpointError(f"{path}: not a pbr checkpoint (missing {e})") from None
