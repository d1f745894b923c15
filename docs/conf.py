"""Sphinx configuration of the srhc-drake documentation (``make docs``).

At configuration time this file writes three generated pages into the source directory (all
listed in ``.gitignore`` except the committed scenario reference):

* ``scenario_reference.md`` from the scenario dataclasses (:mod:`srhc_drake.scenario.reference`);
* ``api/``, one page with an ``automodule`` per module of the three packages, so a new module is
  documented without editing anything here;
* ``notebooks/*.ipynb``, copies of the repository's notebooks (those whose project imports all
  exist in the tree, :func:`notebook_runs.missing_modules`). They are executed by myst-nb at the
  small size the tests use (``SRHC_NOTEBOOK_SMALL=1``), with a cache in ``_build/.jupyter_cache``
  so that a rebuild re-runs only the notebooks that changed. ``SRHC_DOCS_NOTEBOOKS=DIR`` takes
  already executed notebooks from ``DIR`` instead and executes nothing (the docs test passes the
  notebooks that ``tests/test_notebooks.py`` has just run).

``SRHC_DOCS_ROOT`` names the repository when the source directory is a copy (the docs test).
"""

from __future__ import annotations

import os
import pkgutil
import re
import shutil
import sys
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import Directive

SOURCE = Path(__file__).resolve().parent
ROOT = Path(os.environ.get("SRHC_DOCS_ROOT", SOURCE.parent)).resolve()
sys.path.insert(0, str(ROOT))
os.environ["PYTHONPATH"] = os.pathsep.join(
    [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
)
os.environ.setdefault("SRHC_NOTEBOOK_SMALL", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

project = "srhc-drake"
author = "the srhc-drake developers"
copyright = "2026, the srhc-drake developers"
extensions = ["sphinx.ext.autodoc", "sphinx.ext.mathjax", "numpydoc", "myst_nb"]
myst_enable_extensions = ["dollarmath", "amsmath"]
myst_heading_anchors = 3
numpydoc_show_class_members = False
autodoc_member_order = "bysource"
html_theme = "furo"
html_title = "srhc-drake"
sys.path.insert(0, str(SOURCE))
from _offline import exclude_static, html_css_files, html_static_path, mathjax_path  # noqa: E402, F401

exclude_patterns = ["_build", "jupyter_execute", ".jupyter_cache", *exclude_static]
suppress_warnings = ["mystnb.unknown_mime_type"]

# ------------------------------------------------------------------ generated pages
#: the sub-packages of srhc_drake, bottom layer first (DEVELOPING.md); analysis, diagrams and cli
#: are the repository's top-level folders, installed as srhc_drake.analysis, .diagrams, .cli
PACKAGES = (
    "core",
    "scenario",
    "exitlaw",
    "planning",
    "sampled",
    "robots",
    "engine",
    "systems",
    "viz",
    "diagrams",
    "analysis",
    "cli",
)


def _write_if_changed(path: Path, text: str) -> None:
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


def _api_pages() -> dict[str, str]:
    """``api/index.md`` and one page per module (section titles in module docstrings repeat
    across modules, so each module gets its own page)."""
    index = [
        "# API reference",
        "",
        "Every module of `srhc_drake`, one section per sub-package, bottom layer first: the",
        "method (core … viz) ← `diagrams` (Drake wiring) ← `analysis` (checks, studies, figures)",
        "← `cli`; imports only look down (DEVELOPING.md).",
        "",
    ]
    pages = {}
    for package in PACKAGES:
        modules = [
            info.name
            for info in pkgutil.walk_packages(
                [str(ROOT / "srhc_drake" / package)], f"srhc_drake.{package}."
            )
            if not info.ispkg and not info.name.rsplit(".", 1)[-1].startswith("_")
        ]
        index += [f"## `srhc_drake.{package}`", "", "```{toctree}", ":maxdepth: 1", ""]
        index += sorted(modules)
        index += ["```", ""]
        for name in modules:
            title = f"``{name}``"
            pages[name] = f"{title}\n{'=' * len(title)}\n\n.. automodule:: {name}\n   :members:\n"
    pages["index"] = "\n".join(index)
    return pages


from srhc_drake.scenario.reference import reference_markdown  # noqa: E402

_write_if_changed(SOURCE / "scenario_reference.md", reference_markdown())
_api_dir = SOURCE / "api"
_api_dir.mkdir(exist_ok=True)
_pages = _api_pages()
_files = {f"{k}.md" if k == "index" else f"{k}.rst": text for k, text in _pages.items()}
for _old in _api_dir.iterdir():
    if _old.name not in _files:
        _old.unlink()
for _name, _text in _files.items():
    _write_if_changed(_api_dir / _name, _text)

_executed = os.environ.get("SRHC_DOCS_NOTEBOOKS")
_nb_source = Path(_executed) if _executed else ROOT / "notebooks"
_nb_target = SOURCE / "notebooks"
_nb_target.mkdir(exist_ok=True)
sys.path.insert(0, str(ROOT / "tests"))
from notebook_runs import missing_modules  # noqa: E402

_shown = {nb.name: nb for nb in sorted(_nb_source.glob("*.ipynb")) if not missing_modules(nb)}
for _old in _nb_target.glob("*.ipynb"):
    if _old.name not in _shown:
        _old.unlink()
for _name, _nb in _shown.items():
    _copy = _nb_target / _name
    if not _copy.exists() or _copy.read_bytes() != _nb.read_bytes():
        shutil.copyfile(_nb, _copy)

nb_execution_mode = "off" if _executed else "cache"
nb_execution_cache_path = str(SOURCE / "_build" / ".jupyter_cache")
nb_execution_timeout = 900
nb_execution_raise_on_error = True
nb_execution_show_tb = True

# ------------------------------------------------------------------ docstrings
_LITERAL = re.compile(r"(``.*?``|`[^`]*`)")


def _escape_bars(app, what, name, obj, options, lines):
    """The docstrings write absolute values and norms as |x|, which reST reads as a substitution
    reference; escape every bar outside literals and roles."""
    for i, line in enumerate(lines):
        parts = _LITERAL.split(line)
        lines[i] = "".join(p if j % 2 else p.replace("|", "\\|") for j, p in enumerate(parts))


class _PydrakeSystem(Directive):
    """Drake's ``.. pydrake_system::`` block (a YAML list of a system's ports) as a literal block."""

    has_content = True

    def run(self):
        text = "\n".join(self.content)
        return [nodes.literal_block(text, text, language="yaml")]


def setup(app):
    app.connect("autodoc-process-docstring", _escape_bars, priority=400)
    app.add_directive("pydrake_system", _PydrakeSystem)
