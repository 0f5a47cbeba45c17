"""Mitsuba reference renders of the scenes in ``reference_scenes/``.

A scene is a folder ``reference_scenes/<name>/`` holding ``scene.xml`` (Mitsuba 3 XML) and,
optionally, ``settings.json``. :func:`generate` renders it with Mitsuba (``llvm_ad_rgb``), its
integrator wrapped in Mitsuba's ``moment`` integrator, and writes beside it:

* ``reference.exr``     -- mean radiance, linear Rec.709 RGB (channels R, G, B);
* ``reference_var.exr`` -- per-sample variance of the radiance in CIE XYZ (channels X, Y, Z);
* ``meta.json``         -- how it was made (Mitsuba version, variant, spp, seed, time, ...).

These are what Mitsuba's own ``src/render/tests/test_renders.py`` makes for its Z-test: the
moment AOVs hold, per pixel, m1 = E[XYZ] and m2 = E[XYZ^2]; the reference is m1 converted to
RGB and the variance is m2 - m1^2 in XYZ. Mitsuba stores that XYZ variance re-encoded as RGB
and converts it back on reading; we store it as XYZ directly (Mitsuba's reader gives the same
array, without the round trip), clamped at 0 where float rounding makes m2 - m1^2 negative.

``settings.json`` (all keys optional)::

    {"spp": 16384,                        samples per pixel of the reference
     "test_spp": 64,                      samples per pixel of pbr's render in the tests
     "description": "...",
     "analytic": {"rgb": [r, g, b],        every pixel's exact expected value
                  "derivation": "..."},
     "zero_region": [x0, y0, x1, y1],     pixels (half-open box) that must be exactly 0
     "nonzero_region": [x0, y0, x1, y1],  pixels that must all be > 0
     "variant": "scalar_rgb",             Mitsuba's variant, where llvm_ad_rgb cannot (VARIANTS)
     "renderer": "pbr",                   who renders the reference: "mitsuba" (default) or,
                                          for plugins Mitsuba lacks (pbrt-v4's coateddiffuse,
                                          coatedconductor), "pbr" itself
     "evaluated": true}                   Mitsuba's loops and virtual calls in evaluated
                                          mode, where its symbolic ones fail (its
                                          timed_sunsky: "jit_var_schedule: not permitted")

A Mitsuba reference never touches pbr's renderer; this module imports Mitsuba only to generate
(and, for a "pbr" reference, only to write its EXR files). A "pbr" reference is pbr's own
render, by its moment integrator in the same passes, at seeds from PBR_SEED_BASE on (far from
the tests' seeds, so a test render is independent of it): it checks pbr against itself (a
regression test), not against an oracle; its meta.json says ``"renderer": "pbr"`` and pbr's
version instead of Mitsuba's.
"""
from __future__ import annotations

import argparse
import contextlib
import datetime
import hashlib
import json
import math
import re
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import drjit as dr
import numpy as np
import OpenEXR

import pbr
from . import __version__, color, distributed as pd
from .integrators.moment import MomentIntegrator

REFERENCE_SCENES = Path(__file__).resolve().parent.parent / "reference_scenes"
VARIANT = "llvm_ad_rgb"
#: variants a scene's settings may ask for instead: scalar_rgb where Mitsuba's llvm_ad_rgb plugin
#: aborts (its sunsky, in LLVM: "Cannot select: fmaximum"); the spectral and mono variants for the
#: references of pbr's colour modes (tests/data/cbox_spectral, cbox_mono; scalar_spectral where
#: llvm_ad_spectral aborts, as on tex_mesh_attribute's vertex colours and on sunsky)
VARIANTS = (VARIANT, "scalar_rgb", "llvm_ad_spectral", "llvm_ad_mono", "scalar_spectral")
RENDERERS = ("mitsuba", "pbr")  # settings.json "renderer"
PBR_SEED_BASE = 1 << 20         # seed of a pbr reference's first pass
MIN_SPP = 16384                 # fewest samples per pixel a committed reference may have
PASS_SAMPLES = 1 << 24          # camera samples per render pass: bounds Mitsuba's wavefront memory

SCENE_FILE = "scene.xml"
SETTINGS_FILE = "settings.json"
MEAN_FILE = "reference.exr"
VAR_FILE = "reference_var.exr"
META_FILE = "meta.json"

# Linear Rec.709 RGB -> CIE XYZ (D65), the matrix Mitsuba's srgb_to_xyz() and Bitmap use.
RGB_TO_XYZ = np.array(color.RGB_TO_XYZ)

_NESTED = "nested"              # name of the moment integrator's child: its AOVs are nested.X, ...


class ReferenceError(ValueError):
    """A scene folder, its settings or its reference files are malformed."""


# ---------------------------------------------------------------------------------------------
# Scene folders and their settings
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Region:
    """Half-open pixel box [x0, x1) x [y0, y1]; x is the column, y the row (0 = top)."""
    x0: int
    y0: int
    x1: int
    y1: int

    def slices(self) -> tuple[slice, slice]:
        """Index an (height, width, ...) image: ``img[region.slices()]``."""
        return slice(self.y0, self.y1), slice(self.x0, self.x1)


@dataclass(frozen=True)
class Analytic:
    """The exact value every pixel converges to."""
    rgb: tuple[float, float, float]
    derivation: str


@dataclass(frozen=True)
class Settings:
    spp: int = MIN_SPP
    description: str = ""
    analytic: Analytic | None = None
    zero_region: Region | None = None
    nonzero_region: Region | None = None
    variant: str = VARIANT
    renderer: str = "mitsuba"
    evaluated: bool = False


def scene_names(root: Path = REFERENCE_SCENES) -> list[str]:
    """Names of the scene folders under ``root`` (those holding a scene.xml), sorted."""
    return sorted(p.parent.name for p in Path(root).glob(f"*/{SCENE_FILE}"))


def scenes_with_reference(root: Path = REFERENCE_SCENES) -> list[str]:
    """The scene names whose folder holds a rendered reference (reference.exr), sorted."""
    return [n for n in scene_names(root) if (Path(root) / n / MEAN_FILE).exists()]


def scene_dir(name: str, root: Path = REFERENCE_SCENES) -> Path:
    """The folder of scene ``name``; a clear error when there is none."""
    path = Path(root) / name
    if not (path / SCENE_FILE).is_file():
        raise ReferenceError(f"no scene '{name}': {path / SCENE_FILE} does not exist "
                             f"(scenes: {', '.join(scene_names(root))})")
    return path


def load_settings(scene_dir: Path | str) -> Settings:
    """Read ``settings.json`` of a scene folder (defaults where the file or a key is absent)."""
    path = Path(scene_dir) / SETTINGS_FILE
    if not path.exists():
        return Settings()
    try:
        raw = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise ReferenceError(f"{path}: invalid JSON: {e}") from None
    if not isinstance(raw, dict):
        raise ReferenceError(f"{path}: expected a JSON object, got {type(raw).__name__}")
    known = {"spp", "test_spp", "description", "analytic", "zero_region", "nonzero_region", "variant",
             "renderer", "evaluated"}   # test_spp: tests/test_reference_scenes.py
    unknown = set(raw) - known
    if unknown:
        raise ReferenceError(f"{path}: unknown key(s) {sorted(unknown)}; known: {sorted(known)}")

    spp = raw.get("spp", MIN_SPP)
    if not isinstance(spp, int) or isinstance(spp, bool) or spp < 1:
        raise ReferenceError(f"{path}: 'spp' must be a positive integer, got {spp!r}")
    description = raw.get("description", "")
    variant = raw.get("variant", VARIANT)
    if variant not in VARIANTS:
        raise ReferenceError(f"{path}: 'variant' must be one of {list(VARIANTS)}, got {variant!r}")
    if not isinstance(description, str):
        raise ReferenceError(f"{path}: 'description' must be a string, got {description!r}")
    renderer = raw.get("renderer", "mitsuba")
    if renderer not in RENDERERS:
        raise ReferenceError(f"{path}: 'renderer' must be one of {list(RENDERERS)}, got {renderer!r}")
    if renderer == "pbr" and "variant" in raw:
        raise ReferenceError(f"{path}: 'variant' is Mitsuba's; a \"renderer\": \"pbr\" reference has none")
    evaluated = raw.get("evaluated", False)
    if not isinstance(evaluated, bool):
        raise ReferenceError(f"{path}: 'evaluated' must be true or false, got {evaluated!r}")
    return Settings(spp=spp, description=description, variant=variant, renderer=renderer,
                    evaluated=evaluated,
                    analytic=_parse_analytic(path, raw.get("analytic")),
                    zero_region=_parse_region(path, "zero_region", raw.get("zero_region")),
                    nonzero_region=_parse_region(path, "nonzero_region", raw.get("nonzero_region")))


def _parse_analytic(path: Path, raw) -> Analytic | None:
    if raw is None:
        return None
    if not isinstance(raw, dict) or set(raw) != {"rgb", "derivation"}:
        raise ReferenceError(f"{path}: 'analytic' must be {{\"rgb\": [r, g, b], "
                             f"\"derivation\": \"...\"}}, got {raw!r}")
    rgb = raw["rgb"]
    if (not isinstance(rgb, list) or len(rgb) != 3
            or not all(isinstance(c, (int, float)) and math.isfinite(c) for c in rgb)):
        raise ReferenceError(f"{path}: 'analytic.rgb' must be three finite numbers, got {rgb!r}")
    return Analytic(rgb=tuple(float(c) for c in rgb), derivation=str(raw["derivation"]))


def _parse_region(path: Path, key: str, raw) -> Region | None:
    if raw is None:
        return None
    if (not isinstance(raw, list) or len(raw) != 4
            or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in raw)
            or raw[0] >= raw[2] or raw[1] >= raw[3]):
        raise ReferenceError(f"{path}: '{key}' must be [x0, y0, x1, y1], non-negative "
                             f"integers with x0 < x1 and y0 < y1, got {raw!r}")
    return Region(*raw)


# ---------------------------------------------------------------------------------------------
# What a reference depends on
# ---------------------------------------------------------------------------------------------

def input_files(scene_dir: Path | str) -> list[Path]:
    """scene.xml, every XML file it includes and every file any of them names (meshes, ...).

    Includes resolve against the including file's folder; other file names against the scene
    folder, as Mitsuba's file resolver does.
    """
    scene_dir = Path(scene_dir)
    found: list[Path] = []

    def visit(xml_path: Path) -> None:
        if xml_path in found:
            return
        found.append(xml_path)
        try:
            root = ET.parse(xml_path).getroot()
        except ET.ParseError as e:
            raise ReferenceError(f"{xml_path}: {e}") from None
        for elem in root.iter():
            if elem.tag == "include":
                visit(_existing(xml_path.parent / elem.get("filename", ""), xml_path, elem))
            elif elem.tag == "string" and elem.get("name") == "filename":
                data = _existing(scene_dir / elem.get("value", ""), xml_path, elem)
                if data not in found:
                    found.append(data)

    visit(_existing(scene_dir / SCENE_FILE, None, None))
    return found


def _existing(path: Path, xml_path: Path | None, elem: ET.Element | None) -> Path:
    path = path.resolve()
    if not path.is_file():
        where = f"{xml_path}: <{elem.tag} {elem.attrib}>: " if xml_path is not None else ""
        raise ReferenceError(f"{where}file {path} does not exist")
    return path


def input_digest(scene_dir: Path | str) -> str:
    """SHA-256 over the contents of :func:`input_files`: changes whenever the scene does."""
    h = hashlib.sha256()
    for path in input_files(scene_dir):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


# ---------------------------------------------------------------------------------------------
# Generating a reference with Mitsuba
# ---------------------------------------------------------------------------------------------

def pass_spp(spp: int, pixels: int, pass_samples: int | None = None) -> int:
    """Largest divisor of ``spp`` whose pass of ``pixels * divisor`` samples fits the budget
    (``pass_samples``, default :data:`PASS_SAMPLES`)."""
    budget = PASS_SAMPLES if pass_samples is None else pass_samples
    d = max(1, min(spp, budget // pixels))
    while spp % d:
        d -= 1
    return d


def adjoint_as_path(scene_xml: Path) -> dict:
    """max_depth, rr_depth and hide_emitters of the scene's (adjoint) integrator, for the path
    tracer that renders its reference."""
    kinds = {"max_depth": int, "rr_depth": int, "hide_emitters": lambda v: v.strip().lower() == "true"}
    params = {}
    for elem in ET.parse(scene_xml).getroot().iter("integrator"):
        for child in elem:
            name = child.get("name")
            if name in kinds:
                params[name] = kinds[name](child.get("value"))
    return params


def has_reference(scene_dir: Path | str) -> bool:
    """Whether all three reference files exist."""
    return all((Path(scene_dir) / f).is_file() for f in (MEAN_FILE, VAR_FILE, META_FILE))


def generate(scene_dir: Path | str, spp: int | None = None, seed: int = 0, force: bool = False,
             log: Callable[[str], None] | None = None, pass_samples: int | None = None) -> dict:
    """Render the reference of a scene folder with Mitsuba and write its files; returns meta.

    ``spp`` defaults to the scene's settings. An existing reference is kept (and its meta
    returned) unless ``force``. The samples are taken in equal passes of
    :func:`pass_spp` samples per pixel (``pass_samples`` camera samples at most, default
    :data:`PASS_SAMPLES`), pass ``i`` seeded ``seed * passes + i``; with a box filter each
    pass's per-pixel moments are means over the same number of samples, so the passes'
    moments average to those of one render of ``spp`` samples. pbr/distributed_reference.py
    renders the same passes on a cluster.
    """
    scene_dir = Path(scene_dir)
    settings, spp = reference_settings(scene_dir, spp)
    if not force and has_reference(scene_dir):
        return read_meta(scene_dir)
    log = log or (lambda message: None)
    start = time.perf_counter()
    passes = open_passes(scene_dir, settings, spp, seed, pass_samples)
    plan, sums = passes.plan, MomentSums()
    for i in range(plan.count):
        sums.add(passes.render(i))
        log(f"{scene_dir.name}: pass {i + 1}/{plan.count} ({plan.per_pass} spp), "
            f"{time.perf_counter() - start:.1f} s")
    return write_reference(scene_dir, settings, plan, sums, spp, seed, time.perf_counter() - start)


def reference_settings(scene_dir: Path, spp: int | None) -> tuple[Settings, int]:
    """The settings of a scene folder and the spp of its reference (``spp``, else the settings')."""
    scene_xml = scene_dir / SCENE_FILE
    if not scene_xml.is_file():
        raise ReferenceError(f"{scene_xml} does not exist")
    settings = load_settings(scene_dir)
    spp = settings.spp if spp is None else spp
    if not isinstance(spp, int) or spp < 1:
        raise ReferenceError(f"{scene_dir}: spp must be a positive integer, got {spp!r}")
    return settings, spp


@dataclass(frozen=True)
class PassPlan:
    """A reference's passes: ``count`` passes of ``per_pass`` samples per pixel."""
    width: int
    height: int
    per_pass: int
    count: int
    integrator: str          # what renders it, for meta.json


@dataclass
class PassLayers:
    """What pass ``index`` rendered, as its renderer returned it: the mean (E[XYZ], or for
    pbr's moment film the mean RGB, ``rgb``) and E[XYZ²] per pixel, (height, width, 3)."""
    index: int
    mean: np.ndarray
    second: np.ndarray
    rgb: bool = False


@dataclass
class MomentSums:
    """The passes' moments summed in float64, in pass order (the order fixes the bits)."""
    m1: np.ndarray | None = None
    m2: np.ndarray | None = None
    passes: int = 0

    def add(self, layers: PassLayers) -> None:
        if layers.index != self.passes:
            raise ValueError(f"pass {layers.index} added after {self.passes} passes: passes add in order")
        mean = rgb_to_xyz(layers.mean) if layers.rgb else np.asarray(layers.mean, dtype=np.float64)
        if self.m1 is None:
            self.m1, self.m2 = np.zeros_like(mean), np.zeros_like(mean)
        self.m1 += mean
        self.m2 += np.asarray(layers.second, dtype=np.float64)
        self.passes += 1


def open_passes(scene_dir: Path, settings: Settings, spp: int, seed: int, pass_samples: int | None = None):
    """The scene loaded by the renderer its settings name, ready to render its passes."""
    kind = MitsubaPasses if settings.renderer == "mitsuba" else PbrPasses
    return kind(Path(scene_dir), settings, spp, seed, pass_samples)


class MitsubaPasses:
    """Mitsuba's moment integrator around the scene's; pass i seeded seed · passes + i."""

    def __init__(self, scene_dir: Path, settings: Settings, spp: int, seed: int, pass_samples: int | None):
        self.settings, self.seed = settings, seed
        mi = _mitsuba(settings.variant)
        with _jit_mode(settings.evaluated):
            scene_xml = scene_dir / SCENE_FILE
            self.scene = mi.load_file(str(scene_xml))
            nested = self.scene.integrator()
            if isinstance(nested, mi.AdjointIntegrator):
                # moment wraps sampling integrators only; path has the particle tracer's expectation
                nested = mi.load_dict({"type": "path", **adjoint_as_path(scene_xml)})
            self.moment = mi.load_dict({"type": "moment", _NESTED: nested})
        self.film = self.scene.sensors()[0].film()
        width, height = (int(v) for v in self.film.size())
        per_pass = pass_spp(spp, width * height, pass_samples)
        self.plan = PassPlan(width, height, per_pass, spp // per_pass, f"moment({_one_line(str(nested))})")

    def render(self, i: int) -> PassLayers:
        _mitsuba(self.settings.variant)             # another scene may have chosen another
        with _jit_mode(self.settings.evaluated):
            self.moment.render(self.scene, seed=self.seed * self.plan.count + i, spp=self.plan.per_pass,
                               develop=False)
            layers = dict(self.film.bitmap(raw=False).split())
        return PassLayers(i, np.array(layers[_NESTED]), np.array(layers["m2_" + _NESTED]))


class PbrPasses:
    """pbr's moment integrator around the scene's; pass i seeded PBR_SEED_BASE + seed · passes + i."""

    def __init__(self, scene_dir: Path, settings: Settings, spp: int, seed: int, pass_samples: int | None):
        self.settings, self.seed = settings, seed
        with _jit_mode(settings.evaluated):
            self.scene = pbr.load_file(str(scene_dir / SCENE_FILE))
        self.moment = MomentIntegrator.wrap(self.scene.integrator)
        width, height = self.scene.sensors[0].film.size
        per_pass = pass_spp(spp, width * height, pass_samples)
        self.plan = PassPlan(width, height, per_pass, spp // per_pass,
                             f"pbr moment({type(self.scene.integrator).__name__})")

    def render(self, i: int) -> PassLayers:
        seed = PBR_SEED_BASE + self.seed * self.plan.count + i
        with _jit_mode(self.settings.evaluated):
            img = np.asarray(pbr.render(self.scene, spp=self.plan.per_pass, seed=seed, integrator=self.moment))
        return PassLayers(i, img[..., :3], img[..., 3:6], rgb=True)     # the moment film: mean RGB, E[XYZ²]


def write_reference(scene_dir: Path, settings: Settings, plan: PassPlan, sums: MomentSums, spp: int, seed: int,
                    seconds: float) -> dict:
    """Write reference.exr, reference_var.exr and meta.json of the passes summed; returns meta."""
    if sums.passes != plan.count:
        raise ValueError(f"{scene_dir}: {sums.passes} of {plan.count} passes summed")
    m1, m2 = sums.m1 / plan.count, sums.m2 / plan.count
    var = np.maximum(m2 - m1 * m1, 0.0)
    mi = _mitsuba(settings.variant if settings.renderer == "mitsuba" else VARIANT)
    xyz = mi.Bitmap.PixelFormat.XYZ
    mean_bitmap = mi.Bitmap(m1.astype(np.float32), xyz)
    mean_bitmap = mean_bitmap.convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32, False)
    mean_bitmap.write(str(scene_dir / MEAN_FILE))
    mi.Bitmap(var.astype(np.float32), xyz).write(str(scene_dir / VAR_FILE))

    if settings.renderer == "mitsuba":
        meta = {"mitsuba_version": mi.__version__, "variant": settings.variant,
                **({"evaluated": True} if settings.evaluated else {})}
    else:
        meta = {"renderer": "pbr", "pbr_version": __version__, "seed_base": PBR_SEED_BASE}
    meta.update({
        "integrator": plan.integrator,
        "spp": spp,
        "pass_spp": plan.per_pass,
        "seed": seed,
        "seconds": round(seconds, 2),
        "width": plan.width,
        "height": plan.height,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "input_sha256": input_digest(scene_dir),
        "mean": f"{MEAN_FILE}: mean radiance, linear Rec.709 RGB",
        "variance": f"{VAR_FILE}: per-sample variance of CIE XYZ radiance",
    })
    if settings.analytic is not None:
        meta["analytic"] = {"rgb": list(settings.analytic.rgb),
                            "derivation": settings.analytic.derivation}
    (scene_dir / META_FILE).write_text(json.dumps(meta, indent=2) + "\n")
    return meta


@contextlib.contextmanager
def _jit_mode(evaluated: bool):
    """Dr.Jit's symbolic loops and calls off for the block when ``evaluated`` (restored after)."""
    flags = (dr.JitFlag.SymbolicLoops, dr.JitFlag.SymbolicCalls)
    old = [dr.flag(f) for f in flags]
    try:
        if evaluated:
            for f in flags:
                dr.set_flag(f, False)
        yield
    finally:
        for f, v in zip(flags, old):
            dr.set_flag(f, v)


def _mitsuba(variant: str = VARIANT):
    import mitsuba as mi  # the oracle only, never on the render path (pbr's init chose its libLLVM)
    mi.set_variant(variant)
    return mi


def _one_line(text: str) -> str:
    return re.sub(r"\s*\n\s*", " ", text).replace("[ ", "[").replace(" ]", "]").strip()


# ---------------------------------------------------------------------------------------------
# Reading a reference (numpy + OpenEXR only)
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Reference:
    """A scene's reference: images are (height, width, 3) float64 arrays."""
    mean_rgb: np.ndarray
    mean_xyz: np.ndarray
    var_xyz: np.ndarray     # per-sample variance: the variance of a mean of n samples is var / n
    meta: dict


def read_meta(scene_dir: Path | str) -> dict:
    path = Path(scene_dir) / META_FILE
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise ReferenceError(f"{path} does not exist: run `pbr reference --scene "
                             f"{Path(scene_dir).name}`") from None
    except json.JSONDecodeError as e:
        raise ReferenceError(f"{path}: invalid JSON: {e}") from None


def rgb_to_xyz(rgb: np.ndarray) -> np.ndarray:
    """Linear Rec.709 RGB -> CIE XYZ over the last axis, as Mitsuba converts."""
    return np.asarray(rgb, dtype=np.float64) @ RGB_TO_XYZ.T


def read_exr(path: Path | str, channels: str) -> np.ndarray:
    """The named one-letter channels of an EXR file as an (height, width, len) float64 array."""
    path = Path(path)
    if not path.is_file():
        raise ReferenceError(f"{path} does not exist")
    with OpenEXR.File(str(path), separate_channels=True) as f:
        stored = f.channels()
        missing = [c for c in channels if c not in stored]
        if missing:
            raise ReferenceError(f"{path}: channel(s) {missing} missing; it has {sorted(stored)}")
        return np.stack([np.asarray(stored[c].pixels, dtype=np.float64) for c in channels], -1)


def load_reference(scene_dir: Path | str) -> Reference:
    """Read a scene's reference files (no Mitsuba needed)."""
    scene_dir = Path(scene_dir)
    mean_rgb = read_exr(scene_dir / MEAN_FILE, "RGB")
    var_xyz = read_exr(scene_dir / VAR_FILE, "XYZ")
    if mean_rgb.shape != var_xyz.shape:
        raise ReferenceError(f"{scene_dir}: {MEAN_FILE} is {mean_rgb.shape[:2]} but "
                             f"{VAR_FILE} is {var_xyz.shape[:2]}")
    return Reference(mean_rgb=mean_rgb, mean_xyz=rgb_to_xyz(mean_rgb), var_xyz=var_xyz,
                     meta=read_meta(scene_dir))


# ---------------------------------------------------------------------------------------------
# `pbr reference`
# ---------------------------------------------------------------------------------------------

def main_reference(argv: Sequence[str] | None = None) -> int:
    """``pbr reference [--scene NAME ...] [--spp N] [--force] [--cluster ADDRESS]``: (re)generate
    the references."""
    parser = argparse.ArgumentParser(
        prog="pbr reference",
        description="Render Mitsuba references (mean + per-sample variance) of the scenes in "
                    f"{REFERENCE_SCENES}. Existing references are kept unless --force.")
    parser.add_argument("--scene", metavar="NAME", action="append",
                        help="only this scene (a folder name); repeat for several")
    parser.add_argument("--spp", type=int, metavar="N",
                        help=f"samples per pixel (default: the scene's settings.json, else {MIN_SPP})")
    parser.add_argument("--seed", type=int, default=0, help="base seed (default 0)")
    parser.add_argument("--force", action="store_true", help="re-render existing references")
    parser.add_argument("--pass-samples", type=int, metavar="N",
                        help=f"camera samples per pass at most (default 2^{PASS_SAMPLES.bit_length() - 1}): "
                             "bounds Mitsuba's memory; passes are the cluster's tasks")
    parser.add_argument("--cluster", metavar="ADDRESS",
                        help="render the passes on the Dask scheduler at ADDRESS (tcp://host:8786), or on a "
                             "new local cluster of N worker processes (local:N), one task per scene and pass; "
                             "every worker reads the scene folders at their paths")
    parser.add_argument("--root", type=Path, default=REFERENCE_SCENES, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    for name in ("spp", "pass_samples"):
        value = getattr(args, name)
        if value is not None and value < 1:
            parser.error(f"--{name.replace('_', '-')} must be a positive integer, got {value}")

    log = lambda message: print(message, flush=True)   # noqa: E731
    try:
        names = args.scene or scene_names(args.root)
        dirs = [scene_dir(name, args.root) for name in names]
        kept = [d for d in dirs if not args.force and has_reference(d)]
        for d in kept:
            meta = read_meta(d)
            log(f"{d.name}: {meta['width']}x{meta['height']}, {meta['spp']} spp, kept")
        todo = [d for d in dirs if d not in kept]
        if args.cluster:
            return _reference_on_cluster(args, todo, log)
        for d in todo:
            meta = generate(d, spp=args.spp, seed=args.seed, force=True, log=log, pass_samples=args.pass_samples)
            log(f"{d.name}: {meta['width']}x{meta['height']}, {meta['spp']} spp, rendered in {meta['seconds']} s")
    except ReferenceError as e:
        log(f"pbr reference: error: {e}")
        return 1
    return 0


def _reference_on_cluster(args, dirs: list[Path], log) -> int:
    """The references of ``dirs`` on the cluster at args.cluster (a LocalCluster for local:N)."""
    try:
        import distributed  # noqa: F401  (optional dependency: the distributed extra)
    except ImportError:
        log("pbr reference: error: --cluster needs Dask: pip install 'pbr[distributed]' (or 'dask[distributed]')")
        return 1
    from .distributed_reference import generate_many  # cycle: distributed_reference imports this module
    if not dirs:
        return 0
    try:
        with pd.connect(args.cluster) as client:
            metas = generate_many(client, dirs, args.spp, args.seed, pass_samples=args.pass_samples, log=log)
    except ReferenceError:
        raise
    except (OSError, TimeoutError, ValueError) as e:
        log(f"pbr reference: error: cluster {args.cluster}: {e}")
        return 1
    for d, meta in zip(dirs, metas):
        log(f"{d.name}: {meta['width']}x{meta['height']}, {meta['spp']} spp, rendered in {meta['seconds']} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main_reference())
