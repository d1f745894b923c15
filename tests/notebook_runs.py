"""Execute a notebook of notebooks/ once per test session, at the small size (SRHC_NOTEBOOK_SMALL=1).

``tests/test_notebooks.py`` checks the executed notebooks and ``tests/test_docs.py`` renders them
into the documentation, so each notebook runs once per session whichever test asks first.
"""

from __future__ import annotations

import importlib
import importlib.machinery
import importlib.util
import os
import re
from contextlib import contextmanager
from pathlib import Path

import nbclient
import nbformat

NOTEBOOK_DIR = Path(__file__).resolve().parents[1] / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))

_EXECUTED: dict[Path, nbformat.NotebookNode] = {}


@contextmanager
def _environment(**values: str):
    old = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


_IMPORT = re.compile(r"^\s*(?:from|import)\s+((?:srhc_drake|diagrams|analysis)[\w.]*)", re.M)


def missing_modules(path: Path) -> list[str]:
    """The project modules a notebook imports that this tree does not have (a notebook may land
    before the module it shows); such a notebook is skipped by the tests and left out of the
    docs."""
    book = nbformat.read(path, as_version=4)
    names = {m for c in book.cells if c.cell_type == "code" for m in _IMPORT.findall(c.source)}
    return sorted(n for n in names if not _exists(n))


def _exists(name: str) -> bool:
    # look in the package's own directory: an editable install of another checkout on sys.path
    # would otherwise answer for a module this tree does not have
    parent, _, last = name.rpartition(".")
    if not parent:
        return importlib.util.find_spec(name) is not None
    if not _exists(parent):
        return False
    package = importlib.import_module(parent)
    return importlib.machinery.PathFinder.find_spec(last, package.__path__) is not None


def executed(path: Path) -> nbformat.NotebookNode:
    """The notebook at ``path`` after running every cell at the small size (cached)."""
    path = Path(path).resolve()
    if path not in _EXECUTED:
        book = nbformat.read(path, as_version=4)
        client = nbclient.NotebookClient(
            book,
            timeout=300,
            kernel_name="python3",
            resources={"metadata": {"path": str(path.parent)}},
        )
        with _environment(SRHC_NOTEBOOK_SMALL="1", MPLBACKEND="Agg"):
            client.execute()
        _EXECUTED[path] = book
    return _EXECUTED[path]
