"""Fuzz test of the command line (issue 14, hypothesis, derandomized, small example counts).

Scenario YAML with one or two fields replaced by hostile values (huge, tiny, negative, NaN,
strings, lists, nulls, booleans, nested mappings), extra, duplicate or aliased keys, and
command lines with one flag given a hostile value (sizes, seeds, penalties, controller names,
plan files with hostile JSON, output paths at directories, devices, under files, with odd
suffixes) go through ``srhc_drake.cli.main.main`` in-process. Each must end with exit status 0, 1 or 2
(never a traceback, never another status); exit 2 with exactly one line on stderr and nothing
left behind in the working directory (exit 1, a certification that failed, reports on stdout).
The sizes the fuzzer does not touch are kept small so that a valid example stays quick. A few
hostile inputs go through a real ``srhc`` subprocess too.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from srhc_drake.cli.main import main

BASE = {
    "name": "fuzz",
    "n": "2",
    "workspace": "{center: [0.0, 0.0], radius: 10.0}",
    "obstacles": "[{center: [-1.5, 1.6], radius: 0.5}]",
    "start": "[-3.0, 0.0]",
    "goal": "[0.0, 0.0]",
    "goal_tolerance": "0.2",
    "diffusion": "{kind: scalar, scale: 0.5}",
    "planner": "{samples: 16}",
    "controller": "{variant: exact, M: 2.0}",
    "simulation": "{t_max: 50.0}",
    "seed": "0",
}

HOSTILE = [
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1.0e-300",
    ".nan",
    ".inf",
    "-.inf",
    "2147483648",
    "1180591620717411303424",
    "true",
    "null",
    "~",
    "''",
    "'x'",
    "abc",
    "[]",
    "[1]",
    "[1, 2, 3]",
    "[[1, 2], [3]]",
    "{}",
    "{a: 1}",
    "{kind: full, matrix: [[1, 2], [2, 4]]}",
    "{kind: bounded}",
    "[.nan, 0.0]",
    "[1e300, 1e300]",
    "{center: [0, 0], radius: -1}",
    "'" + "a" * 3000 + "'",
    "[" + ", ".join(["1"] * 500) + "]",
    "!!binary aGVsbG8=",
    "{kind: scalar, scale: 1.0e200}",
    "{variant: bounded, M: 1.0e308}",
    "{k: 2147483648}",
    "{samples: 100000000}",
    "{dt: 1.0e-12}",
    "{grid_theta: 1000000}",
    "{eps_max: 1.0e-300}",
]

EXTRA = [
    "",
    "colour: red\n",
    "start: [-2.0, 0.0]\n",
    "a: &a [1, 2]\nb: *a\n",
    "<<: {n: 3}\n",
    "? [1, 2]\n: 3\n",
    "n: 7\n",
    "\t\n",
    "---\n---\n",
    "planner:\n  <<: {spacing: 1}\n",
]


def _yaml(fields: dict, extra: str) -> str:
    return "".join(f"{k}: {v}\n" for k, v in fields.items()) + extra


def _tree(root: Path) -> set:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def _call(argv, cwd: Path, keep: set):
    """main(argv) in ``cwd``; returns (status, stderr lines); checks the common properties."""
    err = io.StringIO()
    old = os.getcwd()
    os.chdir(cwd)
    before = _tree(cwd)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            try:
                rc = main(argv)
            except SystemExit as exc:  # argparse's usage errors
                rc = exc.code
    finally:
        os.chdir(old)
    text = err.getvalue()
    lines = text.strip().splitlines()
    assert "Traceback" not in text, text
    assert rc in (0, 1, 2), (rc, argv, text)
    if rc == 2:
        assert len(lines) == 1, (argv, text)
        assert _tree(cwd) - keep == before - keep, (argv, _tree(cwd) - before)
    return rc, lines


FUZZ = settings(
    max_examples=30,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@FUZZ
@given(
    edits=st.lists(
        st.tuples(st.sampled_from(sorted(BASE)), st.sampled_from(HOSTILE)), min_size=1, max_size=2
    ),
    extra=st.sampled_from(EXTRA),
)
def test_fuzz_scenario_yaml(edits, extra):
    fields = dict(BASE)
    for key, value in edits:
        fields[key] = value
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        (d / "s.yaml").write_text(_yaml(fields, extra))
        _call(["plan", str(d / "s.yaml"), "--json", "out/plan.json"], d, keep=set())


#: hostile values of the command line's flags
FLAG_VALUES = {
    "--runs": ["0", "-1", "abc", "1e3", str(10**9), str(10**12), str(2**70), "3"],
    "--seed": ["-1", str(2**32), str(2**70), "x", "7"],
    "--chunk": ["0", "-5", str(10**9), "2"],
    "--M": ["nan", "-1", "0", "1e308", "inf", "1,,2", "2,4", ",", "5"],
    "--controller": ["fast", "", ",", "exact,exact", "all", "numerical", "bounded"],
    "--plan": [
        "@missing",
        "@dir",
        "@json:{",
        "@json:[]",
        '@json:{"domains": []}',
        "@deep",
        '@json:{"domains": [{"center": [0, 0], "R": 1e308, "eps": 1}]}',
        '@json:{"domains": [{"center": [0], "R": 1, "eps": 0.5}]}',
        '@json:{"domains": [{"center": [0, 0], "R": 1, "eps": 0.5, "x": 1}]}',
    ],
    "--json": ["@dir", "/dev/full", "/dev/null", "@file/x.json", "x" * 300, "ok.json"],
    "--png": ["@file", "/dev/full", "@dir/figs"],
    "--out": ["@file", "/dev/null", "@file/study"],
    "--workers": ["0", "-1", str(10**6)],
    "--scheduler": ["not a url", "tcp://", "http://x y"],
}


def _value(v: str, d: Path) -> str:
    (d / "adir").mkdir(exist_ok=True)
    (d / "afile").write_text("x")
    if v == "@missing":
        return str(d / "nope.json")
    if v.startswith("@dir"):
        return str(d / "adir") + v[4:]
    if v.startswith("@file"):
        return str(d / "afile") + v[5:]
    if v.startswith("@json:"):
        (d / "p.json").write_text(v[6:])
        return str(d / "p.json")
    if v == "@deep":
        (d / "p.json").write_text("[" * 100_000 + "]" * 100_000)
        return str(d / "p.json")
    return v


@FUZZ
@given(
    flags=st.lists(
        st.sampled_from(sorted(FLAG_VALUES)).flatmap(
            lambda f: st.tuples(st.just(f), st.sampled_from(FLAG_VALUES[f]))
        ),
        min_size=1,
        max_size=2,
        unique_by=lambda t: t[0],
    )
)
def test_fuzz_montecarlo_flags(flags):
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        argv = ["montecarlo", "paper_fig2", "--quiet", "--no-verdicts"]
        given_ = {f for f, _ in flags}
        if "--runs" not in given_:
            argv += ["--runs", "4"]
        for f, v in flags:
            argv += [f, _value(v, d)]
        _call(argv, d, keep={"adir", "afile", "p.json"})


@pytest.mark.parametrize(
    "argv",
    [
        ["verify", "--paths", str(10**12)],
        ["baselines", "paper_fig2", "--runs", str(10**10)],
        ["run", "paper_fig2", "--seed", str(2**70)],
        ["plan", "../../../../tmp/x"],
        ["montecarlo", "paper_fig2", "--plan", "DEEP"],
    ],
)
def test_hostile_inputs_subprocess(argv, tmp_path):
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    argv = [str(deep) if a == "DEEP" else a for a in argv]
    before = _tree(tmp_path)
    r = subprocess.run(
        [sys.executable, "-m", "srhc_drake.cli.main", *argv],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])},
    )
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert _tree(tmp_path) == before
    json.dumps(r.stderr)  # plain text
