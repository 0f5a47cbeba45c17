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
import drjit as _dr  # noqa: E402  (after _llvm.configure, as jit)

jit.set_backend(_os.environ.get("PBR_BACKEND", "llvm"))
if jit.backend == "llvm":
    from . import _llvm
    _llvm.check_mapped()


def _set_thread_count() -> None:
    """DRJIT_NUM_THREADS: the LLVM backend's worker threads (Dr.Jit 1.5 does not read it)."""
    value = _os.environ.get("DRJIT_NUM_THREADS", "").strip()
    if not value:
        return
    if not value.isdigit() or int(value) < 1:
        raise ValueError(f"DRJIT_NUM_THREADS must be a positive integer, got {value!r}")
    _dr.set_thread_count(int(value))


_set_thread_count()


def set_backend(name: str) -> None:
    """Use Dr.Jit's 'llvm' (CPU, default) or 'cuda' backend. Load scenes after calling this."""
    jit.set_backend(name)


def load_file(path, *, accel="auto", bvh_width=2, mode="rgb", **params):
    """Load a Mitsuba 3 XML scene; ``params`` override its <default> values ($name substitution).

    ``accel``: what rays are traced with: "embree" (Embree inside the kernels, LLVM only),
    "bvh" (pbr's own BVH) or "auto" (Embree where it loads, else the BVH). ``bvh_width``:
    children per node of pbr's BVHs, 2 or 4. ``mode``: "rgb" (default), "spectral" (4
    wavelengths a path, as Mitsuba's *_spectral variants) or "mono" (luminance, as *_mono);
    docs/spectral.md says which plugins each mode supports."""
    from . import checkpoint  # lean start-up: `import pbr` loads no scene machinery
    from .core.loader import load_file as _load
    scene = _load(path, accel=accel, bvh_width=bvh_width, mode=mode, **params)
    checkpoint.remember_source(scene, "file", path, params)   # for the checkpoints' scene hash
    return scene


def load_string(text, *, accel="auto", bvh_width=2, mode="rgb", **params):
    """Load a Mitsuba 3 XML scene given as a string (mi.load_string); as load_file otherwise,
    with relative file names looked up from the working folder."""
    from . import checkpoint  # lean start-up: `import pbr` loads no scene machinery
    from .core.loader import load_string as _load
    scene = _load(text, accel=accel, bvh_width=bvh_width, mode=mode, **params)
    checkpoint.remember_source(scene, "string", text, params)
    return scene


def load_dict(d, *, accel="auto", bvh_width=2, mode="rgb"):
    """Load a scene from the dictionary form that mi.load_dict takes (``accel``, ``bvh_width``,
    ``mode`` as load_file's)."""
    from . import checkpoint  # lean start-up: `import pbr` loads no scene machinery
    from .core.loader import load_dict as _load
    scene = _load(d, accel=accel, bvh_width=bvh_width, mode=mode)
    checkpoint.remember_source(scene, "dict", d)
    return scene


def render(scene, spp=None, seed=0, *, checkpoint=None, checkpoint_every=0.0, resume=None, stop=None,
           client=None, time=None, target_error=None, max_spp=None, params=None, seed_grad=0, **kwargs):
    """Render a scene (loaded, or a scene file's path); returns a pbr.Image (channels R, G, B
    for radiance integrators).

    ``checkpoint``: a file that keeps the accumulated film (after every pass, or every
    ``checkpoint_every`` seconds, on interruption and at the end); ``resume``: a checkpoint
    of the same scene, seed and spp to continue from: the image equals an uninterrupted
    render's, bit for bit. ``stop``: a threading.Event (or function) that interrupts the
    render between passes (pbr.renderer.RenderInterrupted). ``client``: a
    dask.distributed.Client whose workers render it, bit for bit the same image (the scene
    from its file: see pbr.distributed.render, which takes the other keywords). Other
    keywords: see pbr.renderer.render (sensor, progress, max_lanes, integrator, scene_hash).

    ``time`` (seconds) and/or ``target_error`` (relative standard error): render whole-spp
    sweeps until the time is spent or the image's estimated error is below the target, up
    to ``max_spp``, instead of ``spp`` samples (pbr.budget.render: the image is the fixed-spp
    render of the spp reached, ``image.spp``, bit for bit; the independent sampler only).

    ``params`` (pbr.traverse of the scene): a differentiable render, as Mitsuba's mi.render:
    the image as a jt.TensorXf attached to the AD graph of the parameters whose gradients are
    enabled, for dr.forward / dr.backward; ``seed_grad`` seeds the gradient passes (0:
    Mitsuba's default). Keywords: sensor, integrator, max_lanes (pbr.differentiable).
    """
    if params is not None:
        if time is not None or target_error is not None or client is not None or checkpoint is not None or resume is not None or stop is not None:
            raise ValueError("a differentiable render (params=) takes spp, seed, seed_grad, sensor, "
                             "integrator and max_lanes only")
        from .differentiable import render as _ad_render  # lean start-up
        if isinstance(scene, (str, _os.PathLike)):
            raise ValueError("a differentiable render needs the loaded scene that params traverse")
        return _ad_render(scene, params, spp=spp, seed=seed, seed_grad=seed_grad, **kwargs)
    budgeted = time is not None or target_error is not None
    if budgeted and (spp is not None or client is not None):
        raise ValueError("time/target_error choose the spp: give max_spp, not spp, and no client")
    if not budgeted and max_spp is not None:
        raise ValueError("max_spp bounds a time or target_error render; for a fixed spp give spp")
    if client is not None:
        from .distributed import render as _cluster_render  # lean start-up: `import pbr` loads no scene machinery
        return _cluster_render(client, scene, spp, seed, checkpoint=checkpoint, checkpoint_every=checkpoint_every,
                               resume=resume, stop=stop, **kwargs)
    if isinstance(scene, (str, _os.PathLike)):
        scene = load_file(scene)
    if budgeted:
        from .budget import render as _budget_render
        return _budget_render(scene, time, target_error, max_spp, seed, checkpoint=checkpoint,
                              checkpoint_every=checkpoint_every, resume=resume, stop=stop, **kwargs)
    from .renderer import render as _render
    return _render(scene, spp=spp, seed=seed, checkpoint=checkpoint, checkpoint_every=checkpoint_every,
                   resume=resume, stop=stop, **kwargs)


def traverse(scene):
    """The scene's parameters as Mitsuba's mi.traverse gives them: a mutable mapping whose
    update() pushes edits into the scene (pbr.parameters.SceneParameters)."""
    from .parameters import traverse as _traverse  # lean start-up: `import pbr` loads no scene machinery
    return _traverse(scene)


def __getattr__(name):
    if name in ("SceneParameters", "ParamFlags"):
        from . import parameters as _module
        return getattr(_module, name)
    if name == "Image":
        from .image import Image  # lean start-up: `import pbr` loads no scene machinery
        return Image
    raise AttributeError(f"module 'pbr' has no attribute {name!r}")
