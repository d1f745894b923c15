"""The checks of ``make lint`` beyond ruff (issue 22, "Checks that keep it so").

- mypy (configured in pyproject.toml ``[tool.mypy]``) and import-linter (``[tool.importlinter]``)
  each fail on a planted violation, with the message that names it, and pass on the same tree
  without it: a minimal copy of the package in ``tmp_path`` run under the project's own
  pyproject.toml. The real tree is checked by ``make lint`` itself (mypy on the whole package
  takes about 20 s without a cache); import-linter on the real tree takes under a second and runs
  here too.
- Every public function and method of srhc_drake's method packages, of diagrams/, analysis/ and
  cli/ has annotated parameters and return (an ``ast`` walk; numba kernels excepted, see
  ``_is_kernel``); analysis/ has a list of older functions still to annotate, which only shrinks
  (``ANALYSIS_TO_ANNOTATE``).
"""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
LAYERS = (
    "cli",
    "analysis",
    "diagrams",
    "viz",
    "engine",
    "systems",
    "robots",
    "sampled",
    "planning",
    "scenario",
    "exitlaw",
    "world",
    "core",
)


def _env(path: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "MYPYPATH")}
    env["PYTHONPATH"] = str(path)
    return env


def _mini_tree(tmp_path: Path) -> Path:
    """srhc_drake with every layer as an empty package, core/errors.py copied from the real
    tree, and the project's pyproject.toml beside it."""
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    pkg = tmp_path / "srhc_drake"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    for layer in LAYERS:
        (pkg / layer).mkdir()
        (pkg / layer / "__init__.py").write_text("")
    shutil.copy(ROOT / "srhc_drake" / "core" / "errors.py", pkg / "core" / "errors.py")
    return pkg


def _run(tool: str, args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    exe = BIN / tool
    if not exe.exists():
        pytest.fail(f"{tool} is not installed next to {sys.executable} (the dev extra has it)")
    return subprocess.run(
        [str(exe), *args], cwd=cwd, env=_env(cwd), capture_output=True, text=True, timeout=300
    )


def _mypy(cwd: Path) -> subprocess.CompletedProcess:
    return _run("mypy", ["--cache-dir", str(cwd / ".mypy_cache")], cwd)


def _lint_imports(cwd: Path) -> subprocess.CompletedProcess:
    return _run("lint-imports", ["--no-cache"], cwd)


PLANTED_TYPE_ERROR = """\
from srhc_drake.core.errors import InputError


def field_of(error: InputError) -> int:
    return error.field
"""


def test_mypy_fails_on_a_planted_type_error(tmp_path):
    pkg = _mini_tree(tmp_path)
    clean = _mypy(tmp_path)
    assert clean.returncode == 0, clean.stdout + clean.stderr
    (pkg / "core" / "planted.py").write_text(PLANTED_TYPE_ERROR)
    res = _mypy(tmp_path)
    assert res.returncode == 1, res.stdout + res.stderr
    assert (
        'srhc_drake/core/planted.py:5: error: Incompatible return value type (got "str", '
        'expected "int")  [return-value]'
    ) in res.stdout


def test_import_linter_fails_on_a_core_module_importing_diagrams(tmp_path):
    pkg = _mini_tree(tmp_path)
    clean = _lint_imports(tmp_path)
    assert clean.returncode == 0, clean.stdout + clean.stderr
    assert "1 kept, 0 broken" in clean.stdout
    (pkg / "core" / "planted.py").write_text("import srhc_drake.diagrams\n")
    res = _lint_imports(tmp_path)
    assert res.returncode == 1, res.stdout + res.stderr
    assert "BROKEN" in res.stdout and "0 kept, 1 broken" in res.stdout
    assert "srhc_drake.core.planted -> srhc_drake.diagrams (l.1)" in res.stdout


def test_import_layers_kept_on_the_real_tree():
    res = _run("lint-imports", ["--no-cache"], ROOT)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "0 broken" in res.stdout


# ----------------------------------------------------------------------------- annotations
METHOD_PACKAGES = (
    "core",
    "scenario",
    "exitlaw",
    "planning",
    "sampled",
    "engine",
    "systems",
    "robots",
    "viz",
    "world",
)


#: the top-level layers installed as srhc_drake.diagrams / .analysis / .cli
LAYER_DIRS = ("diagrams", "analysis", "cli")

#: public functions of analysis/ written before it was type-checked, still without annotations:
#: the test fails on any other unannotated function, and on an entry here that is annotated now
#: (so the list only shrinks)
ANALYSIS_TO_ANNOTATE: dict[str, set[str]] = {
    "analysis/baselines/linear_gaussian.py": {"simulate_linear"},
    "analysis/baselines/tracking.py": {"Reference.at", "compare_on_scenario", "simulate_tracking"},
    "analysis/checks/verify.py": {
        "check_bounded",
        "check_controlled",
        "check_hitting_probability",
        "check_time_penalty",
        "format_table",
    },
    "analysis/figures.py": {
        "bounded_figure",
        "domain_energy_figure",
        "fan_figure",
        "histogram_figure",
        "save_all",
    },
    "analysis/risk_figure.py": {"risk_figure", "u_max_text"},
    "analysis/statistics.py": {
        "ExactSum.add",
        "empirical_bernstein_upper",
        "fsum",
        "json_value",
        "standard_error",
        "summary",
    },
    "analysis/studies/aerial.py": {
        "aerial_study",
        "batch_summary",
        "drake_aerial_runs",
        "main",
        "plot_aerial",
        "validate_cell_runs",
    },
    "analysis/studies/agreement.py": {
        "agreement_study",
        "batch_samples",
        "compare_samples",
        "discrete_monitoring_model",
        "drake_samples",
        "main",
        "sampled_agreement_study",
        "sampled_batch_samples",
    },
    "analysis/studies/assembly.py": {
        "StudyAssembler.add_chunk",
        "assemble_study",
        "bounded_theory",
        "digest_chunk",
        "open_chunks",
    },
    "analysis/studies/barn.py": {"barn_plan", "barn_study"},
    "analysis/studies/barn_rate.py": {"barn_rate_study"},
    "analysis/studies/barn_sensing.py": {"barn_sensing_study", "sensing_plan"},
    "analysis/studies/barn_worlds.py": {
        "barn_world",
        "challenge_score",
        "check_domains",
        "corridor_plan",
        "grid_path",
    },
    "analysis/studies/certification.py": {"point_study", "rate_certification", "vehicle_study"},
    "analysis/studies/chunk_store.py": {
        "ChunkStore.__init__",
        "ChunkStore.verify",
        "StudyLock.__init__",
        "plan_hash",
        "plan_parts",
        "scenario_hash",
        "study_identity",
    },
    "analysis/studies/durable.py": {"run_durable_study"},
    "analysis/studies/executors.py": {
        "DaskExecutor.__init__",
        "DaskExecutor.chunks",
        "LocalExecutor.chunks",
        "lost_scheduler",
        "make_executor",
    },
    "analysis/studies/montecarlo.py": {
        "bounded_sweep",
        "prepare_study",
        "run_study",
        "variants_for",
    },
    "analysis/studies/plan_file.py": {"load_plan"},
    "analysis/studies/rare_event.py": {
        "annulus_risk",
        "bootstrap_t",
        "combine",
        "coverage",
        "plan_risk",
        "plan_theory",
        "scenario_risk",
    },
    "analysis/studies/robots.py": {
        "capped_penalty",
        "ground_robot_study",
        "main",
        "plot_study",
        "vehicle_drake_runs",
    },
    "analysis/studies/run_table.py": {
        "batch_columns",
        "concat_columns",
        "quadrotor_columns",
        "sampled_columns",
        "study_columns",
        "write_table",
    },
    "analysis/studies/sampled.py": {
        "continuous_exact",
        "ledger_bounded",
        "plot_risk",
        "rate_list",
        "rate_study",
        "risk_statement",
        "risk_study",
        "row_of",
        "sampled_verdicts",
    },
    "analysis/studies/sampled_rare_event.py": {"design_risk", "is_summary"},
    "analysis/studies/sampled_scale.py": {"merge_tallies", "run_scale_study"},
    "analysis/studies/sensing.py": {
        "certify_sensing_plan",
        "check_sensing_run",
        "drake_records",
        "entry_cost",
        "sensing_study",
    },
    "analysis/studies/sensing_rate.py": {
        "batch_verdicts",
        "sampled_drake_records",
        "sampled_sensing_study",
    },
    "analysis/studies/sensing_result.py": {"sensing_certification"},
    "analysis/studies/tradeoff.py": {
        "check_tradeoff_work",
        "parse_penalties",
        "tradeoff_figure",
        "tradeoff_point",
        "tradeoff_study",
    },
    "analysis/studies/user_vehicle.py": {"user_vehicle_study"},
}


def _sources() -> list[Path]:
    roots = [ROOT / "srhc_drake" / p for p in METHOD_PACKAGES] + [ROOT / d for d in LAYER_DIRS]
    return sorted(f for r in roots for f in r.rglob("*.py") if not f.name.startswith("_"))


def _is_kernel(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    """Decorated ``@kernel`` / ``@kernel(...)`` (srhc_drake.core.jit): numba ignores Python
    annotations and types a kernel's arguments itself when it compiles it (uint64 RNG states,
    float64 arrays, ...), so the kernels are not asked for annotations."""
    for d in fn.decorator_list:
        target = d.func if isinstance(d, ast.Call) else d
        if isinstance(target, ast.Name) and target.id in ("kernel", "njit"):
            return True
    return False


def _missing(fn: ast.FunctionDef | ast.AsyncFunctionDef, method: bool) -> list[str]:
    """The parameters without an annotation, and ``return`` when the return has none
    (``self``/``cls`` of a method and ``__init__``'s return excepted; none for a kernel)."""
    if _is_kernel(fn):
        return []
    args = [*fn.args.posonlyargs, *fn.args.args, *fn.args.kwonlyargs]
    static = any(isinstance(d, ast.Name) and d.id == "staticmethod" for d in fn.decorator_list)
    if method and not static and args:
        args = args[1:]
    missing = [a.arg for a in args if a.annotation is None]
    missing += [f"*{v.arg}" for v in (fn.args.vararg, fn.args.kwarg) if v and not v.annotation]
    if fn.returns is None and fn.name != "__init__":
        missing.append("return")
    return missing


def unannotated() -> set[str]:
    """``path:qualname`` of each public function or method (of a public class; ``__init__``
    included) with a parameter or its return not annotated."""
    out = set()
    for f in _sources():
        rel = f.relative_to(ROOT).as_posix()
        for node in ast.parse(f.read_text()).body:
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                if not node.name.startswith("_") and _missing(node, False):
                    out.add(f"{rel}:{node.name}")
            elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                for sub in node.body:
                    if not isinstance(sub, ast.FunctionDef | ast.AsyncFunctionDef):
                        continue
                    public = not sub.name.startswith("_") or sub.name == "__init__"
                    if public and _missing(sub, True):
                        out.add(f"{rel}:{node.name}.{sub.name}")
    return out


def test_the_annotation_walk_sees_a_missing_annotation():
    tree = ast.parse(
        "def f(x: int, y) -> int: ...\n"
        "class A:\n    def g(self, z: int): ...\n"
        "@kernel(inline=True)\ndef k(x): ...\n"
    )
    f, a, k = tree.body
    assert _missing(f, False) == ["y"]
    assert _missing(a.body[0], True) == ["return"]
    assert _missing(k, False) == []


def test_public_functions_are_annotated():
    """No public function or method of the method packages, diagrams/, analysis/ or cli/ lacks an
    annotation (but those of :data:`ANALYSIS_TO_ANNOTATE`, each of which still does)."""
    known = {f"{path}:{name}" for path, names in ANALYSIS_TO_ANNOTATE.items() for name in names}
    found = unannotated()
    missing = sorted(found - known)
    assert not missing, "public functions without annotations:\n" + "\n".join(missing)
    done = sorted(known - found)
    assert not done, "annotated now, remove from ANALYSIS_TO_ANNOTATE:\n" + "\n".join(done)


def test_mypy_checks_every_method_package():
    """``[tool.mypy] packages`` names every sub-package of srhc_drake, the symlinked layers
    (diagrams, analysis, cli) included (a new sub-package is not left unchecked)."""
    import tomllib

    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mypy"]
    subs = {p.name for p in (ROOT / "srhc_drake").iterdir() if (p / "__init__.py").exists()}
    assert set(LAYER_DIRS) <= subs
    assert {f"srhc_drake.{s}" for s in subs} == set(cfg["packages"])
    assert cfg["modules"] == ["srhc_drake"]
