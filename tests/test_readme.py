"""The README's promises: its Python example runs, its nbconvert command works with the installed
extras, and the Python versions it states are the package's."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
import tomllib
from pathlib import Path

import nbformat

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def _python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README, flags=re.S)


def _env() -> dict:
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return dict(os.environ, PYTHONPATH=path, MPLBACKEND="Agg")


def test_python_examples_run(tmp_path):
    blocks = _python_blocks()
    assert any("DiagramBuilder()" in b for b in blocks), "the hand-wired example is there"
    for code in blocks:
        proc = subprocess.run(
            [sys.executable, "-c", code],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            env=_env(),
            timeout=600,
        )
        assert proc.returncode == 0, proc.stderr[-3000:]
        assert proc.stdout.strip(), "the example prints what it did"
        if "DiagramBuilder()" in code:  # the hand-wired diagram reaches the goal
            assert proc.stdout.split()[0] == "goal", proc.stdout


def test_python_versions_are_the_packages():
    spec = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["requires-python"]
    assert spec == ">=3.11,<3.13"
    assert "Python 3.11 or 3.12" in README
    assert f'requires-python = "{spec}"' in README


def test_install_routes_are_stated():
    for command in (
        "make demo",
        "make test",
        "make docs",
        "pip install -e .",
        "pip install -e '.[dev]'",
    ):
        assert command in README, command


def test_nbconvert_command_works(tmp_path):
    """The README's command, with the venv of this interpreter, at the small size."""
    line = next(ln for ln in README.splitlines() if "nbconvert" in ln and "--execute" in ln)
    argv = shlex.split(line)
    assert argv[0] == ".venv/bin/jupyter"
    argv[0] = str(Path(sys.executable).with_name("jupyter"))
    out = argv.index("--output-dir") + 1
    argv[out] = str(tmp_path)
    proc = subprocess.run(
        argv,
        cwd=ROOT,
        capture_output=True,
        text=True,
        env=dict(_env(), SRHC_NOTEBOOK_SMALL="1"),
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    (result,) = tmp_path.glob("*.ipynb")
    book = nbformat.read(result, as_version=4)
    outputs = [o for c in book.cells if c.cell_type == "code" for o in c.outputs]
    assert any("image/png" in o.get("data", {}) for o in outputs)


def test_readme_counts_come_from_the_code():
    """The README's "srhc verify (N checks …; beside them M measurements" is what the code runs
    (the structure of run_all does not depend on the number of paths)."""
    from srhc_drake.analysis.checks.verify import run_all

    m = re.search(r"`srhc verify` \((\d+) checks.*?beside them (\d+) measurements", README)
    assert m, "the README states the number of verify checks"
    out = run_all(n_paths=64)
    assert (int(m.group(1)), int(m.group(2))) == (out["checks"], out["measured_only"])


def test_readme_diagram_example_uses_the_projects_seeded_noise():
    (code,) = [b for b in _python_blocks() if "DiagramBuilder()" in b]
    assert "RandomSource" not in code and "add_white_noise" not in code
    assert "SwitchRestartedNoise" in code and ".set_seed(" in code
