"""Fuzz targets for pbr's readers, shared by tests/test_fuzz.py and benchmarks/fuzz.py.

Each target has seed inputs (valid files or a valid scene dict), a hypothesis strategy
that mutates a seed, and the load under test. ``check`` runs one load and enforces the
contract: it returns, or raises SceneError naming the file (for dicts, the key path);
never another exception, never more than ``TIME_LIMIT`` seconds or ``MEMORY_LIMIT``
bytes of Python/numpy allocations (tracemalloc).

Mutations: truncation, overwritten / inserted / deleted / repeated bytes, numbers swapped
for extreme ones (0, -1, 2^31, 2^32, 2^64, 1e308, nan, inf, ...), huge element counts in
headers, and for XML deep nesting, entity tricks (billion laughs, quadratic blow-up,
external and parameter entities), odd attribute values and bad includes; for dicts,
values replaced by arbitrary ones, deep nesting, cycles.
"""
from __future__ import annotations

import contextlib
import os
import re
import shutil
import signal
import struct
import tempfile
import tracemalloc
import warnings
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
from hypothesis import strategies as st

from pbr.errors import SceneError

TIME_LIMIT = 10.0                 # seconds per input
MEMORY_LIMIT = 2 << 30            # bytes traced per input

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VERSIONS = os.path.join(ROOT, "tests", "data", "scenes", "versions")


class Hang(Exception):
    """A load that ran past TIME_LIMIT."""


class Failure(AssertionError):
    """A load that broke the contract; the message says how."""


# -- the contract -------------------------------------------------------------------------------

@contextlib.contextmanager
def _time_limit(seconds: float):
    def on_alarm(signum, frame):
        raise Hang(f"still running after {seconds:g} s")
    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def check(load: Callable[[], Any], names: tuple[str, ...]) -> str:
    """Run ``load``; 'loaded' or 'SceneError', else raise Failure. A SceneError must
    name one of ``names`` (the files involved, or 'dict')."""
    if not tracemalloc.is_tracing():
        tracemalloc.start()           # stopped once, by stop_tracing(), not per load: see there
    tracemalloc.reset_peak()
    base = tracemalloc.get_traced_memory()[0]
    try:
        with _time_limit(TIME_LIMIT), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            load()
        outcome = "loaded"
    except SceneError as e:
        if not any(n in str(e) for n in names):
            raise Failure(f"SceneError does not name {' or '.join(names)}: {e}") from e
        outcome = "SceneError"
    except Hang as e:
        raise Failure(f"hang: {e}") from e
    except BaseException as e:   # noqa: BLE001 (RecursionError, MemoryError, KeyboardInterrupt-free)
        if isinstance(e, KeyboardInterrupt):
            raise
        raise Failure(f"{type(e).__name__} instead of SceneError: {e}") from e
    finally:
        peak = tracemalloc.get_traced_memory()[1] - base
    if peak > MEMORY_LIMIT:
        raise Failure(f"{peak / 2**30:.2f} GiB allocated (limit {MEMORY_LIMIT / 2**30:g} GiB)")
    return outcome


def stop_tracing() -> None:
    """Stop the tracing that check() started, once no other thread can be allocating.

    CPython 3.11's tracemalloc.stop() frees the traceback buffer that its hook of the raw
    allocator writes without the GIL; a thread of Dr.Jit's that calls PyGILState_Ensure
    (a new thread state: a raw calloc) at that moment segfaults in traceback_new (seen in CI:
    a stop per load, thousands of them, crashed test_fuzz at the same place twice). So tracing
    runs from the first load to the end of the fuzzing, and stops after queued kernels and
    their callbacks are done."""
    import gc

    import drjit as dr
    if tracemalloc.is_tracing():
        dr.sync_thread()
        gc.collect()
        tracemalloc.stop()


# -- byte mutations -------------------------------------------------------------------------------

EXTREME_NUMBERS = [b"0", b"-0", b"-1", b"1", b"2147483647", b"2147483648", b"4294967295",
                   b"4294967296", b"9223372036854775808", b"18446744073709551616",
                   b"99999999999999999999999999", b"1e308", b"-1e308", b"1e-320", b"3.4e38",
                   b"nan", b"-nan", b"inf", b"-inf", b"0x10", b"1_0", b"", b"1e", b"--1", b"+"]
_NUMBER = re.compile(rb"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")


@st.composite
def mutated_bytes(draw, data: bytes, text: bool) -> bytes:
    """``data`` after 1 to 4 random edits (number swaps only for text formats)."""
    ops = ["truncate", "overwrite", "insert", "delete", "repeat"] + (["number"] * 3 if text else [])
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(ops))
        n = len(data)
        i = draw(st.integers(0, n))
        if op == "truncate":
            data = data[:i]
        elif op == "overwrite":
            chunk = draw(st.binary(min_size=1, max_size=8))
            data = data[:i] + chunk + data[i + len(chunk):]
        elif op == "insert":
            data = data[:i] + draw(st.binary(min_size=1, max_size=16)) + data[i:]
        elif op == "delete":
            data = data[:i] + data[i + draw(st.integers(1, 64)):]
        elif op == "repeat":
            j = draw(st.integers(i, min(n, i + 256)))
            data = data[:i] + data[i:j] * draw(st.integers(2, 64)) + data[j:]
        else:
            numbers = list(_NUMBER.finditer(data))
            if numbers:
                m = numbers[draw(st.integers(0, len(numbers) - 1))]
                data = data[:m.start()] + draw(st.sampled_from(EXTREME_NUMBERS)) + data[m.end():]
    return data


@dataclass
class FileTarget:
    """Files of one format: seeds, how to mutate them, how to load one."""
    name: str
    suffix: str
    text: bool                         # a text format: also swap numbers
    seeds: Callable[[str], list[str]]  # writes seed files into a folder, returns their paths
    load: Callable[[str], Any]
    extra: Callable[[bytes], Any] | None = None   # format-specific mutations: bytes -> strategy

    def inputs(self, folder: str):
        """Strategy of (path of a seed, mutated bytes)."""
        seeds = [(p, open(p, "rb").read()) for p in self.seeds(folder)]

        @st.composite
        def one(draw):
            path, data = draw(st.sampled_from(seeds))
            if self.extra is not None and draw(st.booleans()):
                data = draw(self.extra(data))
            return path, draw(mutated_bytes(data, self.text))
        return one()


# -- meshes -------------------------------------------------------------------------------------

def _mesh():
    from pbr.io import generate
    return generate.uv_sphere(4, 6)


def _obj_seeds(folder: str) -> list[str]:
    from pbr.io import write_obj
    write_obj(os.path.join(folder, "sphere.obj"), _mesh())
    quads = os.path.join(folder, "quads.obj")
    with open(quads, "w") as f:
        f.write("# quads, separate v/vt/vn, negative indices\no box\n"
                "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1\n"
                "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nvn 0 0 -1\ng side\nusemtl m\ns 1\n"
                "f 1/1/1 2/2/1 3/3/1 4/4/1\nf -5/1/2 -4/2/2 -1/3/2\nf 1/1/2 2/4/2 5/3/2\n")
    return [os.path.join(folder, "sphere.obj"), quads]


def _ply_seeds(folder: str) -> list[str]:
    from pbr.io import write_ply
    mesh = _mesh()
    mesh.attributes["vertex_color"] = np.linspace(0, 1, 3 * mesh.vertex_count, dtype=np.float32).reshape(-1, 3)
    write_ply(os.path.join(folder, "sphere.ply"), mesh)
    ascii_ply = os.path.join(folder, "ascii.ply")
    with open(ascii_ply, "w") as f:
        f.write("ply\nformat ascii 1.0\ncomment fuzz seed\nelement vertex 4\nproperty float x\n"
                "property float y\nproperty float z\nproperty float nx\nproperty float ny\n"
                "property float nz\nproperty float u\nproperty float v\nproperty uchar red\n"
                "property uchar green\nproperty uchar blue\nelement material 1\nproperty list uchar "
                "uchar name\nelement face 2\nproperty list uchar int vertex_indices\nproperty float "
                "quality\nend_header\n0 0 0 0 0 1 0 0 255 0 0\n1 0 0 0 0 1 1 0 0 255 0\n"
                "1 1 0 0 0 1 1 1 0 0 255\n0 1 0 0 0 1 0 1 9 9 9\n3 97 98 99\n4 0 1 2 3 0.5\n3 0 2 3 1\n")
    big_endian = os.path.join(folder, "big.ply")
    with open(big_endian, "wb") as f:
        f.write(b"ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\n"
                b"property double y\nproperty double z\nelement face 1\nproperty list uint short "
                b"vertex_index\nend_header\n")
        f.write(struct.pack(">9d", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack(">I3h", 3, 0, 1, 2))
    return [os.path.join(folder, "sphere.ply"), ascii_ply, big_endian]


def _ply_header_counts(data: bytes):
    """Element counts or list types in the header swapped for extreme ones."""
    header_end = data.find(b"end_header")
    counts = list(re.finditer(rb"element \w+ (\d+)", data[:max(header_end, 0)]))
    if not counts:
        return st.just(data)

    @st.composite
    def one(draw):
        m = counts[draw(st.integers(0, len(counts) - 1))]
        value = draw(st.sampled_from([b"0", b"1", b"4294967295", b"4294967296", b"1000000000000",
                                      b"99999999999999999999999"]))
        return data[:m.start(1)] + value + data[m.end(1):]
    return one()


def _serialized_seeds(folder: str) -> list[str]:
    from pbr.io.serialized import write_serialized
    mesh = _mesh()
    path = os.path.join(folder, "sphere.serialized")
    write_serialized(path, [mesh, _mesh()])
    return [path]


# -- images -------------------------------------------------------------------------------------

def _exr_seeds(folder: str) -> list[str]:
    from pbr.image import Image, write_exr
    rgb = np.linspace(0, 2, 5 * 4 * 3, dtype=np.float32).reshape(5, 4, 3)
    write_exr(os.path.join(folder, "rgb.exr"), rgb)
    layers = Image(np.linspace(-1, 1, 3 * 2 * 4, dtype=np.float32).reshape(3, 2, 4),
                   ("R", "G", "nested.R", "depth"), {"pbr_spp": 16})
    write_exr(os.path.join(folder, "layers.exr"), layers)
    return [os.path.join(folder, "rgb.exr"), os.path.join(folder, "layers.exr")]


def _png_seeds(folder: str) -> list[str]:
    from PIL import Image as PILImage
    from pbr.image import write_png
    write_png(os.path.join(folder, "rgb.png"), np.linspace(0, 1, 6 * 5 * 3).reshape(6, 5, 3))
    grey = PILImage.fromarray(np.arange(48, dtype=np.uint8).reshape(6, 8))
    grey.save(os.path.join(folder, "grey.png"))
    PILImage.fromarray(np.arange(96, dtype=np.uint8).reshape(4, 6, 4), "RGBA").save(
        os.path.join(folder, "rgba.png"))
    grey.convert("P").save(os.path.join(folder, "palette.png"))
    return [os.path.join(folder, n) for n in ("rgb.png", "grey.png", "rgba.png", "palette.png")]


def _hdr_seeds(folder: str) -> list[str]:
    width, height = 8, 2
    rows = b""
    for y in range(height):
        rows += bytes([2, 2, width >> 8, width & 255])
        for k in range(4):     # one literal run and one repeat run per component
            rows += bytes([4]) + bytes(range(10 * k + y, 10 * k + y + 4)) + bytes([128 + 4, 130])
    path = os.path.join(folder, "rle.hdr")
    with open(path, "wb") as f:
        f.write(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\nEXPOSURE=2\n\n-Y 2 +X 8\n" + rows)
    flat = os.path.join(folder, "flat.hdr")
    with open(flat, "wb") as f:
        f.write(b"#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 2 +X 3\n" + bytes(range(24)))
    return [path, flat]


# -- XML scenes -----------------------------------------------------------------------------------

_XML_FILES = ("v3_0_0.xml", "v0_6_0.xml", "sub_v3.xml", "bsdf_v0_6_0.xml", "bsdf_v3_0_0.xml")


def _xml_seeds(folder: str) -> list[str]:
    for n in _XML_FILES:
        shutil.copy(os.path.join(VERSIONS, n), folder)
    _obj_seeds(folder)
    _ply_seeds(folder)
    meshes = os.path.join(folder, "meshes.xml")
    with open(meshes, "w") as f:
        f.write('<?xml version="1.0"?>\n<scene version="3.0.0">\n'
                '    <default name="res" value="16"/>\n'
                '    <shape type="obj" id="quads">\n        <string name="filename" value="quads.obj"/>\n'
                '        <boolean name="face_normals" value="false"/>\n    </shape>\n'
                '    <shape type="ply">\n        <string name="filename" value="sphere.ply"/>\n'
                '        <transform name="to_world"><matrix value="1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1"/>'
                '</transform>\n    </shape>\n'
                '    <shape type="obj">\n        <string name="filename" value="sphere.obj"/>\n'
                '        <bsdf type="twosided"><bsdf type="roughplastic">'
                '<spectrum name="diffuse_reflectance" value="400:0.1, 700:0.9"/></bsdf></bsdf>\n'
                '        <emitter type="area"><rgb name="radiance" value="1, 2, 3"/></emitter>\n    </shape>\n'
                '    <sensor type="perspective"><film type="hdrfilm">'
                '<integer name="width" value="$res"/><integer name="height" value="$res"/></film>'
                '</sensor>\n</scene>\n')
    return [os.path.join(folder, n) for n in ("v3_0_0.xml", "v0_6_0.xml", "meshes.xml")]


_LAUGHS = (b'<!DOCTYPE scene [\n<!ENTITY l0 "lol">\n'
           + b"".join(b'<!ENTITY l%d "%s">\n' % (i, b"&l%d;" % (i - 1) * 10) for i in range(1, 10))
           + b"]>\n")
_ENTITY_TRICKS = [
    _LAUGHS,                                                                   # billion laughs
    b'<!DOCTYPE scene [<!ENTITY big "' + b"x" * 100000 + b'">]>\n',          # quadratic blow-up
    b'<!DOCTYPE scene [<!ENTITY ext SYSTEM "file:///etc/passwd">]>\n',        # external entity
    b'<!DOCTYPE scene [<!ENTITY % p SYSTEM "http://127.0.0.1:1/x.dtd"> %p;]>\n',   # parameter entity
    b'<!DOCTYPE scene SYSTEM "http://127.0.0.1:1/scene.dtd">\n',               # external DTD
    b'<!DOCTYPE scene [<!ENTITY v "3.0.0">]>\n',
]
_ENTITY_USES = [b"&l9;", b"&big;" * 1000, b"&ext;", b"&v;", b"&undefined;", b"&#0;", b"&#x110000;",
                b"&lt;", b"&#36;x"]


def _xml_extra(data: bytes):
    """XML-specific edits: entity declarations and uses, deep nesting, attribute values, includes."""
    body = data.find(b"<scene")
    values = list(re.finditer(rb'(?:value|filename|id|name|type|version)="([^"]*)"', data))

    @st.composite
    def one(draw):
        out = data
        kind = draw(st.sampled_from(["entity", "nest", "value", "include", "element"]))
        if kind == "entity" and body >= 0:
            use = draw(st.sampled_from(_ENTITY_USES))
            out = out[:body] + draw(st.sampled_from(_ENTITY_TRICKS)) + out[body:]
            if values:
                m = values[draw(st.integers(0, len(values) - 1))]
                out = out[:m.start(1) + len(out) - len(data)] + use + out[m.end(1) + len(out) - len(data):]
        elif kind == "nest":
            depth = draw(st.sampled_from([2, 50, 200, 1000, 20000]))
            open_tag = draw(st.sampled_from([b'<bsdf type="twosided">', b'<transform name="t">',
                                             b'<shape type="sphere">', b"<scene>", b'<texture type="bitmap">']))
            close_tag = b"</" + open_tag[1:].split(b" ")[0].rstrip(b">") + b">"
            at = out.rfind(b"</scene>")
            if at >= 0:
                out = out[:at] + open_tag * depth + close_tag * depth + out[at:]
        elif kind == "value" and values:
            m = values[draw(st.integers(0, len(values) - 1))]
            new = draw(st.one_of(st.sampled_from(EXTREME_NUMBERS + [b"$res", b"$", b"\\$", b"$undefined",
                                                                    b"a" * 10000, b"1 2", b"1, 2, 3, 4"]),
                                 st.text(max_size=20).map(lambda s: s.replace('"', "").encode())))
            out = out[:m.start(1)] + new + out[m.end(1):]
        elif kind == "include" and body >= 0:
            target = draw(st.sampled_from([b"v3_0_0.xml", b"meshes.xml", b"sphere.ply", b"missing.xml",
                                           b"/", b"", b"sub_v3.xml", b"bsdf_v0_6_0.xml"]))
            at = out.find(b">", body) + 1
            out = out[:at] + b'<include filename="' + target + b'"/>' + out[at:]
        elif kind == "element" and body >= 0:
            at = out.find(b">", body) + 1
            out = out[:at] + draw(st.sampled_from([
                b'<path value="."/>', b'<alias id="white" as="w2"/>', b'<default name="res" value=""/>',
                b'<ref id="missing"/>', b"<![CDATA[x]]>", b"<?pi x?>", b'<float name="x" value="1">text</float>',
                b'<spectrum name="s" filename="missing.spd"/>', b'<rgb name="r" value="nan"/>',
                b'<shape type="sphere"><ref id="glass"/><ref id="glass"/></shape>',
            ])) + out[at:]
        return out
    return one()


def _load_xml(path: str):
    import pbr
    return pbr.load_file(path)


def _load_mesh(path: str):
    from pbr.io import read_mesh
    return read_mesh(path)


def _load_serialized(path: str):
    from pbr.io.serialized import read_serialized
    return read_serialized(path, shape_index=1)


def _load_image(path: str):
    from pbr.image import read_image
    return read_image(path)


def file_targets() -> dict[str, FileTarget]:
    targets = {
        "xml": FileTarget("xml", ".xml", True, _xml_seeds, _load_xml, _xml_extra),
        "obj": FileTarget("obj", ".obj", True, _obj_seeds, _load_mesh),
        "ply": FileTarget("ply", ".ply", True, _ply_seeds, _load_mesh, _ply_header_counts),
        "exr": FileTarget("exr", ".exr", False, _exr_seeds, _load_image),
        "png": FileTarget("png", ".png", False, _png_seeds, _load_image),
        "hdr": FileTarget("hdr", ".hdr", False, _hdr_seeds, _load_image),
    }
    if os.path.exists(os.path.join(ROOT, "pbr", "io", "serialized.py")):
        targets["serialized"] = FileTarget("serialized", ".serialized", False, _serialized_seeds,
                                           _load_serialized)
    return targets


def check_file(target: FileTarget, seed_path: str, data: bytes) -> str:
    """Write ``data`` over a copy of the seed's folder and load it."""
    folder = os.path.dirname(seed_path)
    with tempfile.TemporaryDirectory(prefix=f"fuzz_{target.name}_") as tmp:
        for n in os.listdir(folder):
            if os.path.isfile(os.path.join(folder, n)):
                os.symlink(os.path.join(folder, n), os.path.join(tmp, n))
        path = os.path.join(tmp, os.path.basename(seed_path))
        os.unlink(path)
        with open(path, "wb") as f:
            f.write(data)
        return check(lambda: target.load(path), (os.path.basename(path),) + _XML_NAMES)


_XML_NAMES = _XML_FILES + ("meshes.xml", "sphere.obj", "quads.obj", "sphere.ply", "missing.xml",
                           "ascii.ply", "big.ply")


# -- dict scenes -----------------------------------------------------------------------------------

def seed_dict() -> dict:
    return {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 4},
        "sensor": {"type": "perspective", "fov": 40.0,
                   "to_world": np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 4], [0, 0, 0, 1.0]]),
                   "film": {"type": "hdrfilm", "width": 16, "height": 12, "rfilter": {"type": "gaussian"}},
                   "sampler": {"type": "independent", "sample_count": 4}},
        "white": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.8, 0.7, 0.6]}},
        "ball": {"type": "sphere", "center": [0.0, 0.0, 0.0], "radius": 0.5,
                 "bsdf": {"type": "ref", "id": "white"}},
        "light": {"type": "rectangle", "flip_normals": True,
                  "emitter": {"type": "area", "radiance": {"type": "spectrum", "value": 2.0}}},
        "sky": {"type": "constant", "radiance": {"type": "rgb", "value": 0.5}},
        "glass": {"type": "dielectric", "int_ior": "bk7", "ext_ior": 1.0},
        "checks": {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": {
            "type": "checkerboard", "to_uv": np.eye(4) * 2}}},
    }


class _Opaque:
    """An object pbr knows nothing about."""


def _any_value():
    scalars = st.one_of(st.none(), st.booleans(), st.integers(-2**70, 2**70),
                        st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
                        st.binary(max_size=8), st.just(_Opaque()), st.sampled_from(["bk7", "ggx", "", "$x"]))
    arrays = st.one_of(
        st.lists(st.floats(), max_size=20),
        st.integers(0, 5).flatmap(lambda n: st.just(np.full((n, n), np.nan if n == 3 else 1.0)) |
                                  st.just(np.zeros((4, 4))) | st.just(np.eye(4)[:3])),
        st.just(np.zeros((2, 0))), st.just(np.array(["a", "b", "c"])),
    )
    plugin_dicts = st.fixed_dictionaries(
        {"type": st.sampled_from(["diffuse", "ref", "rgb", "spectrum", "resources", "sphere", "scene",
                                  "bitmap", "obj", "nosuch", "twosided", "checkerboard", "hdrfilm"])},
        optional={"id": st.one_of(st.text(max_size=5), st.integers()), "value": scalars | arrays,
                  "filename": st.sampled_from(["", "/", "missing.png", "/etc/passwd", "."]),
                  "path": st.sampled_from(["", "/nonexistent", "."]), "x.y": st.just(1)})
    return st.one_of(scalars, arrays, plugin_dicts)


def _paths(d: dict, prefix=(), seen=None) -> list[tuple]:
    """Key paths into ``d``, at most 8 deep, each dict visited once (edits make cycles)."""
    seen = set() if seen is None else seen
    seen.add(id(d))
    out = []
    for k, v in d.items():
        out.append(prefix + (k,))
        if isinstance(v, dict) and id(v) not in seen and len(prefix) < 8:
            out += _paths(v, prefix + (k,), seen)
    return out


@st.composite
def mutated_dict(draw) -> dict:
    d = seed_dict()
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(d)
        path = draw(st.sampled_from(paths))
        parent = d
        for k in path[:-1]:
            parent = parent[k]
        op = draw(st.sampled_from(["replace", "replace", "delete", "add", "nest", "cycle", "key"]))
        if op == "replace":
            parent[path[-1]] = draw(_any_value())
        elif op == "delete":
            del parent[path[-1]]
        elif op == "add":
            parent[draw(st.text(max_size=8))] = draw(_any_value())
        elif op == "nest":
            depth = draw(st.sampled_from([2, 100, 1000, 5000]))
            inner: dict = {"type": "diffuse"}
            for _ in range(depth):
                inner = {"type": draw(st.sampled_from(["twosided", "scene", "mask"])), "bsdf": inner}
            parent[path[-1]] = inner
        elif op == "cycle":
            child = parent[path[-1]]
            if isinstance(child, dict):
                child["self"] = parent
        else:
            parent[draw(st.one_of(st.integers(), st.none(), st.just(("a",)), st.just(1.5)))] = 1
    return d


def check_dict(d: dict) -> str:
    import pbr
    return check(lambda: pbr.load_dict(d), ("dict",))
