"""Fuzzed inputs (issue 12): every mutated scene file, scene dict, mesh or image either
loads or raises SceneError naming the file, within 10 s and 2 GiB (tests/fuzz_targets.py).

A bounded, derandomized run (reproducible in CI, about 45 s in all); benchmarks/fuzz.py
runs the same targets for longer, with fresh random seeds.
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

import fuzz_targets as fz
from peak_memory import peak_rss, reset_peak_rss
import pbr
import pbr.core

TARGETS = fz.file_targets()
EXAMPLES = {"xml": 300, "obj": 400, "ply": 400, "exr": 250, "png": 250, "hdr": 250, "serialized": 250}
DICT_EXAMPLES = 250


def _settings(n: int):
    return settings(max_examples=n, deadline=None, derandomize=True, database=None, print_blob=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much])


@pytest.fixture(scope="module", autouse=True)
def _tracing_stops_once():
    """check() keeps tracemalloc on between loads; it stops once, here (fz.stop_tracing)."""
    yield
    fz.stop_tracing()


@pytest.fixture(scope="module")
def seed_folder(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz_seeds")


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(TARGETS))
def test_mutated_files_load_or_raise_scene_error(seed_folder, name):
    target = TARGETS[name]
    folder = seed_folder / name
    folder.mkdir()
    outcomes = []
    for path in target.seeds(str(folder)):          # the seeds themselves load
        target.load(path)

    @_settings(EXAMPLES[name])
    @given(target.inputs(str(folder)))
    def run(case):
        seed_path, data = case
        outcomes.append(fz.check_file(target, seed_path, data))

    reset_peak_rss()              # the run's own peak, not the pytest process's (peak_memory)
    rss = peak_rss()
    run()
    grown = peak_rss() - rss
    assert grown < fz.MEMORY_LIMIT, f"peak resident memory grew by {grown / 2**30:.2f} GiB"
    # the mutations reach past the first error check: some inputs still load
    assert "SceneError" in outcomes and "loaded" in outcomes, outcomes.count("loaded")


@pytest.mark.slow
def test_mutated_dicts_load_or_raise_scene_error():
    pbr.load_dict(fz.seed_dict())
    outcomes = []

    @_settings(DICT_EXAMPLES)
    @given(fz.mutated_dict())
    def run(d):
        outcomes.append(fz.check_dict(d))

    run()
    assert "SceneError" in outcomes and "loaded" in outcomes


# -- the attacks the random mutations may or may not draw, each once ---------------------------

def _scene(tmp_path, prolog: bytes, body: bytes, name="attack.xml") -> str:
    path = tmp_path / name
    path.write_bytes(b'<?xml version="1.0"?>\n' + prolog + b'<scene version="3.0.0">\n' + body + b"</scene>\n")
    return str(path)


@pytest.mark.parametrize("prolog", fz._ENTITY_TRICKS[:4] + fz._ENTITY_TRICKS[5:])
def test_entity_declarations_are_refused(tmp_path, prolog):
    path = _scene(tmp_path, prolog, b'<integrator type="path"><integer name="max_depth" value="&l9;"/></integrator>')
    with pytest.raises(pbr.core.SceneError, match=r"attack\.xml:\d+:\d+: entity declarations are not supported"):
        pbr.load_file(path)


def test_external_dtd_is_not_fetched(tmp_path):
    path = _scene(tmp_path, fz._ENTITY_TRICKS[4], b"")
    assert fz.check(lambda: pbr.load_file(path), ("attack.xml",)) == "loaded"


@pytest.mark.parametrize("depth", [200, 20000])
def test_deep_xml_nesting_is_refused(tmp_path, depth):
    path = _scene(tmp_path, b"", b'<bsdf type="twosided">' * depth + b"</bsdf>" * depth)
    with pytest.raises(pbr.core.SceneError, match=r"attack\.xml:\d+:\d+: elements nested more than 128"):
        pbr.load_file(path)


def test_long_reference_chains_are_refused(tmp_path):
    """10 000 BSDFs each referring to the one before: no recursion limit is hit."""
    body = b'<bsdf type="diffuse" id="b0"/>\n' + b"".join(
        b'<bsdf type="twosided" id="b%d"><ref id="b%d"/></bsdf>\n' % (i, i - 1) for i in range(1, 10000))
    path = _scene(tmp_path, b"", body)
    with pytest.raises(pbr.core.SceneError, match=r"attack\.xml:\d+:\d+: .*more than 64 levels deep"):
        pbr.load_file(path)


def test_deep_and_cyclic_dicts_are_refused():
    inner = {"type": "diffuse"}
    for _ in range(5000):
        inner = {"type": "twosided", "bsdf": inner}
    with pytest.raises(pbr.core.SceneError, match="nested more than 64 levels"):
        pbr.load_dict({"type": "scene", "b": inner})
    d = {"type": "scene", "b": {"type": "diffuse"}}
    d["b"]["self"] = d["b"]
    with pytest.raises(pbr.core.SceneError, match=r"dict\['b'\]\['self'\]: the dict contains itself"):
        pbr.load_dict(d)


def test_png_chunk_lengths_are_checked_before_pillow_reads(tmp_path):
    """A chunk length of 2 GB made Pillow's read() allocate 2.1 GiB for a 129-byte file;
    a header claiming more scanlines than the IDAT data can inflate to is a bomb."""
    from pbr.image import read_image, write_png
    write_png(tmp_path / "ok.png", np.full((6, 5, 3), 0.5))
    data = (tmp_path / "ok.png").read_bytes()
    at = data.index(b"IDAT") - 4
    (tmp_path / "long.png").write_bytes(data[:at] + b"\x87\x18\x00\x52" + data[at + 4:])
    assert fz.check(lambda: read_image(tmp_path / "long.png"), ("long.png",)) == "SceneError"
    with pytest.raises(pbr.core.SceneError, match=r"long\.png: PNG chunk b'IDAT' at byte \d+ claims 2266497106"):
        read_image(tmp_path / "long.png")
    ihdr = data.index(b"IHDR") + 4
    wide = data[:ihdr] + (100000).to_bytes(4, "big") * 2 + data[ihdr + 8:]
    (tmp_path / "bomb.png").write_bytes(wide)
    with pytest.raises(pbr.core.SceneError, match=r"bomb\.png: PNG of \d+ bytes of scanlines"):
        read_image(tmp_path / "bomb.png")


def test_ply_without_vertices_but_with_normals(tmp_path):
    from pbr.io import read_ply
    path = tmp_path / "empty.ply"
    path.write_bytes(b"ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                     b"property float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
                     b"element face 0\nproperty list uchar int vertex_indices\nend_header\n")
    assert fz.check(lambda: read_ply(path), ("empty.ply",)) in ("loaded", "SceneError")


def test_the_checker_fails_what_it_should(tmp_path):
    """check() turns a wrong exception, a hang or an unnamed file into a Failure."""
    from pbr.errors import SceneError

    def hang():
        while True:
            pass

    def unnamed():
        raise SceneError("bad", "other.xml:1")

    fz.TIME_LIMIT, limit = 0.2, fz.TIME_LIMIT
    try:
        for load, message in ((lambda: {}[1], "KeyError"), (hang, "hang"), (unnamed, "does not name")):
            with pytest.raises(fz.Failure, match=message):
                fz.check(load, ("scene.xml",))
    finally:
        fz.TIME_LIMIT = limit
    assert fz.check(lambda: None, ("x",)) == "loaded"
