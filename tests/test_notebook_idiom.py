"""The notebooks follow the Drake course's idiom (issue 25): one parameters cell at the top that
reads ``running_as_notebook`` (``srhc_drake.viz.notebook``: True in Jupyter, False under the
test runner) instead of environment variables in many cells, and ``StartMeshcat()`` where a
notebook uses Meshcat."""

from __future__ import annotations

import os

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

from notebook_runs import NOTEBOOKS  # noqa: E402


def _code(path):
    return [c.source for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_one_parameters_cell_and_start_meshcat(path):
    cells = _code(path)
    assert "from srhc_drake.viz.notebook import running_as_notebook" in cells[0]
    for src in cells:
        assert "os.environ" not in src and "SMALL" not in src
    for src in cells[1:]:
        assert "running_as_notebook else" not in src, "sizes belong in the parameters cell"
    text = "\n".join(cells)
    if "Meshcat" in text:
        assert "from pydrake.geometry import StartMeshcat" in text
        assert "meshcat = StartMeshcat()" in text and "MeshcatParams" not in text


def test_running_as_notebook_is_true_in_a_kernel_and_false_here(monkeypatch):
    from srhc_drake.viz.notebook import TESTING_VARIABLE, running_as_notebook

    assert running_as_notebook is False  # plain Python (pytest)
    book = nbformat.v4.new_notebook()
    book.cells = [
        nbformat.v4.new_code_cell(
            "from srhc_drake.viz.notebook import running_as_notebook\nprint(running_as_notebook)"
        )
    ]
    monkeypatch.delenv(TESTING_VARIABLE, raising=False)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    monkeypatch.setenv("PYTHONPATH", root + os.pathsep + os.environ.get("PYTHONPATH", ""))
    nbclient.NotebookClient(book, timeout=120, kernel_name="python3").execute()
    assert book.cells[0].outputs[0]["text"].strip() == "True"
    monkeypatch.setenv(TESTING_VARIABLE, "1")
    nbclient.NotebookClient(book, timeout=120, kernel_name="python3").execute()
    assert book.cells[0].outputs[0]["text"].strip() == "False"
