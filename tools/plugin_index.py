"""Rewrite pbr/plugins.py's INDEX (plugin name -> module) from the @register decorators that
importing every plugin module runs. Run after adding a plugin:

    python tools/plugin_index.py

tests/test_startup.py fails while INDEX and the registered plugins differ.
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def render_index(registered: dict[str, str]) -> str:
    """The INDEX literal: one line per module, modules and names sorted."""
    by_module: dict[str, list[str]] = {}
    for name, module in registered.items():
        by_module.setdefault(module.removeprefix("pbr."), []).append(name)
    lines = ["INDEX = {"]
    for module in sorted(by_module):
        entries = ", ".join(f'"{n}": "{module}"' for n in sorted(by_module[module]))
        lines.append(f"    {entries},")
    lines.append("}")
    return "\n".join(lines)


def main():
    from pbr import plugins, registry
    plugins.import_all()
    registered = {name: cls.__module__ for name, (_, cls) in registry._plugins.items()}
    path = ROOT / "pbr" / "plugins.py"
    text = path.read_text()
    new = re.sub(r"^INDEX = \{.*?^\}", render_index(registered), text, count=1, flags=re.M | re.S)
    path.write_text(new)
    print(f"{path}: {len(registered)} plugins")


if __name__ == "__main__":
    main()
