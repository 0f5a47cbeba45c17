"""Rules of the house that a reader of pbr/ relies on (issue #21): no code outside a shape's
own module switches on a shape kind by name, and no function is over 100 lines."""
import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent / "pbr"


def shape_kinds() -> dict[str, Path]:
    """Each Shape subclass's ``kind`` and the module that defines it."""
    kinds = {}
    for p in (ROOT / "shapes").glob("*.py"):
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ClassDef):
                for item in node.body:
                    if (isinstance(item, ast.Assign) and len(item.targets) == 1
                            and getattr(item.targets[0], "id", None) == "kind"
                            and isinstance(item.value, ast.Constant) and item.value.value):
                        kinds[item.value.value] = p
    return kinds


def test_no_switch_on_a_shape_kind_outside_its_module():
    kinds = shape_kinds()
    assert {"mesh", "sphere", "disk", "cylinder", "instance"} <= set(kinds)
    compare = re.compile(r"""kind\s*(?:==|!=|in)\s*\(?\s*["'](\w+)["']""")
    found = []
    for p in ROOT.rglob("*.py"):
        for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1):
            for kind in compare.findall(line):
                if kind in kinds and kinds[kind] != p:
                    found.append(f"{p.relative_to(ROOT.parent)}:{i}: {line.strip()}")
    assert not found, "switches on shape kinds:\n" + "\n".join(found)



def test_no_function_over_100_lines():
    long = []
    for p in ROOT.rglob("*.py"):
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > 100:
                    long.append(f"{p.relative_to(ROOT.parent)}:{node.lineno} {node.name}: {n} lines")
    assert not long, "\n".join(long)
