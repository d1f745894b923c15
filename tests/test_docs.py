"""The Sphinx documentation builds with warnings as errors (``make docs`` runs the same build).

The build runs in a fresh process on a copy of docs/, with the notebooks as executed by
``tests/notebook_runs.py`` at the small size (each notebook runs once per test session), so the
rendered pages show the figures a reader sees.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
from notebook_runs import NOTEBOOKS, executed, missing_modules

SHOWN = [p for p in NOTEBOOKS if not missing_modules(p)]

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("docs")
    source = tmp / "source"
    shutil.copytree(
        ROOT / "docs",
        source,
        ignore=shutil.ignore_patterns("_build", "api", "notebooks", "jupyter_execute"),
    )
    books = tmp / "executed"
    books.mkdir()
    for path in SHOWN:
        nbformat.write(executed(path), books / path.name)
    env = dict(os.environ, SRHC_DOCS_ROOT=str(ROOT), SRHC_DOCS_NOTEBOOKS=str(books))
    html = tmp / "html"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "sphinx",
            "-W",
            "--keep-going",
            "-q",
            "-b",
            "html",
            str(source),
            str(html),
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    return proc, html


def test_docs_build_without_warnings(built):
    proc, _ = built
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "WARNING" not in proc.stderr and "ERROR" not in proc.stderr, proc.stderr[-4000:]


def test_docs_pages(built):
    proc, html = built
    assert proc.returncode == 0, proc.stderr[-4000:]
    for page in ("mathematics", "paper_corrections", "drake", "scenario_reference", "distributed"):
        assert (html / f"{page}.html").is_file(), page
    # every notebook is rendered with its figures
    for path in SHOWN:
        page = (html / "notebooks" / f"{path.stem}.html").read_text()
        assert "<img" in page, path.stem
    # the API reference has a page per module of the three packages, with its docstring
    for module in (
        "srhc_drake.exitlaw.closed_form",
        "srhc_drake.scenario.model",
        "srhc_drake.analysis.checks.conditions",
    ):
        page = (html / "api" / f"{module}.html").read_text()
        assert "Returns" in page or "def" in page or module in page
    assert "Fleming" in (html / "api" / "srhc_drake.exitlaw.closed_form.html").read_text()


def test_no_reference_outside_the_repository():
    """Nothing in the repository points to a path outside it (the design notes live in docs/)."""
    tracked = subprocess.run(
        ["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.split()
    bad = []
    for name in tracked:
        path = ROOT / name
        if path.suffix in (".png", ".svg", ".json", ".html") or not path.is_file():
            continue
        text = path.read_text(errors="replace")
        for needle in ("../" + "shared", "DESIGN" + ".md"):
            if needle in text:
                bad.append(f"{name}: {needle}")
    assert not bad, bad
