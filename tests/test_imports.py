"""pbr's modules import each other without cycles (at module level), and the two cycles that
were cut stay cut: image <-> io <-> ply and loader <-> properties <-> xml (also through
imports inside functions)."""
import ast
from pathlib import Path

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
