"""Every notebook in notebooks/ runs top to bottom without an error (nbclient, a fresh kernel).

Needs nbclient, nbformat, ipykernel and matplotlib (the test extras). The kernel is this
Python, with the repository on its path and the notebook's folder as working directory;
figures go through the kernel's inline matplotlib backend (no display needed).
"""
import os
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
CELL_TIMEOUT = 300   # s; each notebook runs in under a minute on a 2-core machine


def test_the_notebooks_are_there():
    names = {p.name for p in NOTEBOOKS}
    assert {"radiometry.ipynb", "rendering_equation.ipynb", "pbr_vs_mitsuba.ipynb"} <= names, names


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path, monkeypatch):
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    monkeypatch.delenv("MPLBACKEND", raising=False)    # the kernel's inline backend draws the figures
    monkeypatch.setenv("PBR_PROGRESS", "0")
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name="python3",
                                     resources={"metadata": {"path": str(path.parent)}})
    client.execute()       # raises CellExecutionError, naming the cell, on any error
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors
    first = nb.cells[0]
    assert first.cell_type == "markdown" and "What this shows" in first.source \
        and "How to change it" in first.source, f"{path.name}: the first cell must say what it shows and how to change it"
    assert "# Parameters" in nb.cells[1].source, f"{path.name}: the second cell must be the parameters cell"
