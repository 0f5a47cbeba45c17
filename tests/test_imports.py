"""pbr's modules import each other without cycles (at module level), and the two cycles that
were cut stay cut: image <-> io <-> ply and loader <-> properties <-> xml (also through
imports inside functions); rendering imports no package of the test extra."""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent / "pbr"


def module_graph(module_level_only: bool):
    mods = {}
    for p in ROOT.rglob("*.py"):
        parts = p.relative_to(ROOT.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        mods[name] = p
    graph = {m: set() for m in mods}
    for m, p in mods.items():
        pkg = m if p.name == "__init__.py" else m.rsplit(".", 1)[0]
        tree = ast.parse(p.read_text(encoding="utf-8"))
        nodes = tree.body if module_level_only else list(ast.walk(tree))
        for n in nodes:
            if isinstance(n, ast.ImportFrom):
                if n.level:
                    base = pkg.split(".")[: len(pkg.split(".")) - (n.level - 1)]
                    target = ".".join(base + ([n.module] if n.module else []))
                else:
                    target = n.module or ""
                for c in [target] + [f"{target}.{a.name}" for a in n.names]:
                    # "from . import x" names the submodule x, not the package
                    if c in graph and c != m and not (c == pkg and n.module is None):
                        graph[m].add(c)
            elif isinstance(n, ast.Import):
                graph[m].update(a.name for a in n.names if a.name in graph and a.name != m)
    return graph


def cycles(graph):
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_no_module_level_import_cycles():
    assert cycles(module_graph(module_level_only=True)) == []


def test_cut_cycles_stay_cut():
    graph = module_graph(module_level_only=False)
    for a, b in (("pbr.io.ply", "pbr.image"), ("pbr.scene.properties", "pbr.scene.loader"),
                 ("pbr.scene.xml", "pbr.scene.loader"), ("pbr.io.obj", "pbr.io")):
        assert b not in graph[a], f"{a} imports {b}"


# The test extra's packages (pyproject.toml) and the modules they install.
TEST_ONLY_MODULES = {"pytest": "pytest", "scipy": "scipy", "matplotlib": "matplotlib", "nbclient": "nbclient",
                     "nbformat": "nbformat", "ipykernel": "ipykernel", "hypothesis": "hypothesis",
                     "colour-science": "colour"}

RENDER = """
import sys, pbr
from pbr.image import write_exr, write_png
scene = pbr.load_file(sys.argv[1])
write_exr(sys.argv[2] + "/cbox.exr", pbr.render(scene, spp=1, progress=False))
scene = pbr.load_dict({"type": "scene", "sky": {"type": "sunsky", "sun_direction": [0, 0.3, 1]},
    "ball": {"type": "sphere", "bsdf": {"type": "conductor", "material": "Au"}},
    "camera": {"type": "perspective", "to_world": pbr.scene.transform.Transform.translate([0, 0, 4])
               @ pbr.scene.transform.Transform.rotate([0, 1, 0], 180),
               "film": {"type": "hdrfilm", "width": 16, "height": 16}}})
write_png(sys.argv[2] + "/sky.png", pbr.render(scene, spp=4, progress=False))
print(" ".join(sorted(name for name in sys.modules if "." not in name)))
"""


def test_the_test_extra_is_the_list_checked_here():
    import re
    tomllib = pytest.importorskip("tomllib")      # Python >= 3.11
    extra = tomllib.loads((ROOT.parent / "pyproject.toml").read_text())["project"]["optional-dependencies"]["test"]
    assert sorted(re.match(r"[A-Za-z0-9_.-]+", r).group(0) for r in extra) == sorted(TEST_ONLY_MODULES)


def test_rendering_imports_no_test_only_package(tmp_path):
    """`import pbr`, loading scenes (cbox; a sunsky and a gold conductor, which read Mitsuba's
    data files), rendering them and writing EXR and PNG import nothing of the test extra
    (colour-science made the CIE tables in pbr/data: tools/make_cie_tables.py)."""
    import subprocess
    import sys

    from small_scene import pbr_env
    r = subprocess.run([sys.executable, "-c", RENDER, str(ROOT.parent / "reference_scenes" / "cbox" / "scene.xml"),
                        str(tmp_path)], capture_output=True, text=True, cwd=tmp_path, timeout=300, env=pbr_env())
    assert r.returncode == 0, r.stderr
    loaded = set(r.stdout.split())
    assert {"pbr", "drjit", "numpy", "OpenEXR", "PIL"} <= loaded, sorted(loaded)   # (the check sees imports)
    assert not loaded & set(TEST_ONLY_MODULES.values()), sorted(loaded & set(TEST_ONLY_MODULES.values()))
    assert (tmp_path / "cbox.exr").stat().st_size > 0 and (tmp_path / "sky.png").stat().st_size > 0
