"""Loading a scene: parse (XML or dict) into SceneNodes, then instantiate plugins.

Objects are built children first, on demand: a plugin's constructor queries a child and
gets it instantiated then; the result is cached on the node, so a ``<ref>`` used twice
yields the same object. After the root, every object nobody queried (declarations kept
for refs) is built too, so that its parameters are checked, as Mitsuba builds them all.
"""
from __future__ import annotations

import contextlib
import gc
import os

from .. import registry
from ..errors import SceneError
from .dictform import read_dict
from .properties import Document, SceneNode, instantiate, same_category
from .xml import read_file, read_string


def instantiate_default(category: str, plugin_type: str, mode=None):
    """The plugin built with no parameters (Mitsuba's ``create_object(Properties(name))``),
    e.g. the perspective sensor a scene without sensors gets; ``mode``: the scene's colour
    mode (None: rgb)."""
    found = registry.lookup(plugin_type)
    if found is None or not same_category(found[0], category):
        raise SceneError(f"no {category} plugin '{plugin_type}' is registered", f"default {category}")
    element = f"{category} '{plugin_type}'"
    node = SceneNode(category=found[0], plugin_type=plugin_type, cls=found[1], element=element,
                     location=f"default {element}",
                     document=Document(source="default", root_dir=os.getcwd(), mode=mode))
    return instantiate(node)


def load_file(path: str | os.PathLike, *, accel: str = "auto", bvh_width: int = 2, mode="rgb", **params):
    """Load a Mitsuba 3 XML scene; ``params`` override its ``<default>``s ($name); ``accel``
    and ``bvh_width``: the accelerator (Document.accel, Document.bvh_width); ``mode``: the
    colour mode, "rgb", "spectral" or "mono" (pbr.spectral.mode)."""
    with _collector_paused():
        return _build(read_file(os.fspath(path), {k: str(v) for k, v in params.items()}), accel, bvh_width, mode)


def load_string(text: str, *, accel: str = "auto", bvh_width: int = 2, mode="rgb", **params):
    """Load a Mitsuba 3 XML scene given as text (relative file names: from the working folder)."""
    with _collector_paused():
        return _build(read_string(text, {k: str(v) for k, v in params.items()}), accel, bvh_width, mode)


def load_dict(d: dict, *, accel: str = "auto", bvh_width: int = 2, mode="rgb"):
    """Load a scene given in ``mitsuba.load_dict`` form."""
    with _collector_paused():
        return _build(read_dict(d), accel, bvh_width, mode)


def _build(root: SceneNode, accel: str, bvh_width: int, mode="rgb"):
    if bvh_width not in (2, 4):
        raise ValueError(f"bvh_width must be 2 or 4, got {bvh_width!r}")
    root.document.accel, root.document.bvh_width = accel, bvh_width
    root.document.mode = registry.wrapper("mode")(mode)
    obj = instantiate(root)
    for node in root.document.nodes:
        if node.instance is None:
            instantiate(node)
    return obj


@contextlib.contextmanager
def _collector_paused():
    """Python's cyclic garbage collector off while a scene is read and built: that allocates
    tens of thousands of objects that nearly all live on, and each collection pass re-scans
    the young ones (10-15 % of many_emitters' load); it resumes, with its counts, after."""
    was_on = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_on:
            gc.enable()
