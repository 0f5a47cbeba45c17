"""Start-up: a scene load imports only the plugin modules it uses (registry.plugin_index),
and the index names every registered plugin with the module that registers it."""
import subprocess
import sys

import pytest

from pbr import registry


def test_index_matches_the_registered_plugins():
    index = registry.plugin_index()
    registry.names()                       # imports every plugin module
    for name, (_, cls) in registry._plugins.items():
        assert index.get(name) == cls.__module__, \
            f"{name}: registered by {cls.__module__}, indexed as {index.get(name)} " \
            f"(python tools/plugin_index.py rewrites pbr/plugins.py's INDEX)"
    assert set(index) == set(registry._plugins), set(index) ^ set(registry._plugins)


@pytest.mark.slow
def test_cbox_imports_only_its_plugins():
    code = """
import sys, pbr
pbr.load_file("reference_scenes/cbox/scene.xml")
print(" ".join(m for m in sys.modules if m.startswith("pbr.")))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    loaded = set(out.stdout.split())
    assert "pbr.bsdfs.diffuse" in loaded and "pbr.integrators.path" in loaded
    for unused in ("pbr.bsdfs.principled", "pbr.media.heterogeneous", "pbr.emitters.envmap",
                   "pbr.shapes.sdfgrid", "pbr.integrators.aov"):
        assert unused not in loaded, unused
