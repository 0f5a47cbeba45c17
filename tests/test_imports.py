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


@pytest.mark.slow
def test_no_module_level_import_cycles():
    assert cycles(module_graph(module_level_only=True)) == []


@pytest.mark.slow
def test_cut_cycles_stay_cut():
    graph = module_graph(module_level_only=False)
    for a, b in (("pbr.io.ply", "pbr.image"), ("pbr.core.properties", "pbr.core.loader"),
                 ("pbr.core.xml", "pbr.core.loader"), ("pbr.io.obj", "pbr.io")):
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
    "camera": {"type": "perspective", "to_world": pbr.core.transform.Transform.translate([0, 0, 4])
               @ pbr.core.transform.Transform.rotate([0, 1, 0], 180),
               "film": {"type": "hdrfilm", "width": 16, "height": 16}}})
write_png(sys.argv[2] + "/sky.png", pbr.render(scene, spp=4, progress=False))
print(" ".join(sorted(name for name in sys.modules if "." not in name)))
"""


def test_the_test_extra_is_the_list_checked_here():
    import re
    tomllib = pytest.importorskip("tomllib")      # Python >= 3.11
    extra = tomllib.loads((ROOT.parent / "pyproject.toml").read_text())["project"]["optional-dependencies"]["test"]
    assert sorted(re.match(r"[A-Za-z0-9_.-]+", r).group(0) for r in extra) == sorted(TEST_ONLY_MODULES)


@pytest.mark.slow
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


#: The floors of the house, lowest first (ARCHITECTURE.md): a module imports only from its own
#: floor or below, at module level or inside a function.
FLOORS = [
    {"pbr.errors", "pbr.jit", "pbr._llvm", "pbr.heap", "pbr.color", "pbr.registry", "pbr.plugins"},
    {"pbr.core", "pbr.io", "pbr.image"},                              # the format layer
    {"pbr.frame", "pbr.ray", "pbr.warp", "pbr.bbox", "pbr.interaction", "pbr.chi2",
     "pbr.distribution2d", "pbr.continuous_distribution", "pbr.spectral"},  # math the plugins share
    {"pbr.kinds", "pbr.distribution", "pbr.accel", "pbr.shapes", "pbr.bsdfs", "pbr.emitters",
     "pbr.textures", "pbr.sensors", "pbr.film", "pbr.samplers", "pbr.integrators", "pbr.volumes",
     "pbr.phase", "pbr.media"},                                        # the plugins
    {"pbr.scene"},                                                    # the Scene that assembles them
    {"pbr.renderer", "pbr.freeze", "pbr.checkpoint", "pbr.distributed", "pbr.distributed_reference", "pbr.budget", "pbr.denoise",
     "pbr.measure", "pbr.reference", "pbr.compare", "pbr.figure", "pbr.raster", "pbr.cli", "pbr.parameters",
     "pbr.plugin_parameters", "pbr.differentiable",
     "pbr.__main__"},                                                 # what renders and compares
]


def floor_of(module: str) -> int | None:
    for i, floor in enumerate(FLOORS):
        if any(module == p or module.startswith(p + ".") for p in floor):
            return i
    return None


def test_no_import_runs_up_a_floor():
    graph = module_graph(module_level_only=False)
    unplaced = sorted(m for m in graph if m != "pbr" and floor_of(m) is None)
    assert not unplaced, f"modules on no floor: {unplaced}"
    assert "pbr.core.loader" in graph["pbr.scene.scene"]        # the graph sees imports at all
    up = [f"{m} -> {t}" for m, targets in graph.items() for t in targets
          if floor_of(m) is not None and floor_of(t) is not None and floor_of(t) > floor_of(m)]
    assert not up, "imports to a higher floor:\n" + "\n".join(sorted(up))
