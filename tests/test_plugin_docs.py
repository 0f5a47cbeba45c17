"""docs/plugins.md is what tools/plugin_docs.py writes from the plugins' docstrings, and every
plugin module opens with its parameters."""
import importlib
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

import plugin_docs  # noqa: E402


def test_plugin_reference_is_current():
    path = ROOT / "docs" / "plugins.md"
    assert path.read_text() == plugin_docs.render(), \
        "docs/plugins.md is stale: run python tools/plugin_docs.py"


def test_every_plugin_module_states_its_parameters():
    """A parameter table, or 'Parameters:' in words (none, or those of a base)."""
    from pbr.plugins import INDEX
    missing = []
    for module in sorted(set(INDEX.values())):
        doc = importlib.import_module(f"pbr.{module}").__doc__ or ""
        classes = " ".join(c.__doc__ or "" for c in vars(importlib.import_module(f"pbr.{module}")).values()
                           if isinstance(c, type) and getattr(c, "plugin_name", None) in INDEX)
        if not any(k in doc + classes for k in ("Parameter ", "Parameters:", "Parameter\n")):
            missing.append(module)
    assert not missing, f"plugin modules without a parameter table: {missing}"


def _anchor(heading: str) -> str:
    """GitHub's anchor of a Markdown heading: lower case, punctuation dropped, spaces to '-'."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def test_links_into_the_plugin_reference_name_its_sections():
    """The guide's and the README's links plugins.md#x point at a heading of plugins.md."""
    reference = (ROOT / "docs" / "plugins.md").read_text()
    anchors = {_anchor(line.lstrip("#")) for line in reference.split("\n") if line.startswith("## ")}
    links = []
    for doc in ("docs/guide.md", "README.md", "ARCHITECTURE.md"):
        links += [(doc, a) for a in re.findall(r"plugins\.md#([\w-]+)", (ROOT / doc).read_text())]
    assert links, "the guide links to the plugin reference's families"
    missing = [(doc, a) for doc, a in links if a not in anchors]
    assert not missing, f"links to no section of docs/plugins.md: {missing}"


def test_differences_become_headings_under_their_plugin():
    """A 'Differences from Mitsuba:' line of a docstring is a heading in docs/plugins.md."""
    text = plugin_docs.render()
    assert "\nDifferences from Mitsuba:\n" not in text
    assert text.count("\n#### Differences from Mitsuba\n") >= 10


#: Mitsuba 3.9.1 plugins that exist only in its polarized or spectral variants.
NOT_RGB = {"stokes", "specfilm"}


def test_every_plugin_of_mitsubas_rgb_variants_is_in_pbr_and_in_the_guide():
    """Every plugin the installed Mitsuba ships (its plugins/ folder), but the polarized and
    spectral ones, is registered in pbr, and every pbr plugin is named in the guide's table of
    what is implemented."""
    import mitsuba

    import pbr.plugins
    shipped = {p.stem for p in (pathlib.Path(mitsuba.__file__).parent / "plugins").glob("*.so")}
    assert len(shipped) > 90, "the mitsuba wheel's plugins/ folder was not found"
    assert sorted(shipped - NOT_RGB - set(pbr.plugins.INDEX)) == []
    guide = (ROOT / "docs" / "guide.md").read_text()
    table = guide[guide.index("## What is implemented"):]
    table = table[:table.index("\n## ", 1)]
    named = set(re.findall(r"`([a-z_0-9]+)`", table))
    assert sorted(set(pbr.plugins.INDEX) - {"scene"} - named) == []
