"""Execute every notebook in notebooks/ at reduced size (SRHC_NOTEBOOK_SMALL=1) with nbclient.

The notebooks are thin layers over the library; running them checks that the calls they make
still exist and run. The committed notebooks have no outputs; readers see them rendered with
their figures in the documentation (``make docs``, ``tests/test_docs.py``).
"""

from __future__ import annotations

import pytest

nbformat = pytest.importorskip("nbformat")
pytest.importorskip("nbclient")

from notebook_runs import NOTEBOOKS, executed, missing_modules  # noqa: E402


def test_notebooks_exist():
    names = {p.stem for p in NOTEBOOKS}
    assert {"exit_problem", "monte_carlo", "bounded_inputs", "paper_example"} <= names
    assert "sampled_control" in names and "robots" in names
    assert "tradeoff" in names


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_committed_without_outputs(path):
    book = nbformat.read(path, as_version=4)
    for cell in book.cells:
        if cell.cell_type == "code":
            assert not cell.outputs and cell.execution_count is None, f"{path.name} has outputs"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_small(path):
    missing = missing_modules(path)
    assert not missing, f"{path.name} imports {', '.join(missing)}, which this tree does not have"
    book = executed(path)
    outputs = [o for c in book.cells if c.cell_type == "code" for o in c.outputs]
    text = "".join(o.get("text", "") for o in outputs)
    assert "size: small" in text
    assert not [o for o in outputs if o.output_type == "error"]
    # every notebook shows at least one figure to its reader
    assert any("image/png" in o.get("data", {}) for o in outputs), f"{path.name} draws nothing"
