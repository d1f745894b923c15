"""Bad input through the command line (issue 7): every sub-command answers a bad scenario or a
bad flag with exactly one line on stderr that names the problem and the field, exit status 2,
and no traceback. Most cases go through ``srhc_drake.cli.main.main`` in-process; a few through a real
``srhc`` subprocess, which also shows that nothing else reaches stderr."""

from __future__ import annotations

import subprocess
import sys

import pytest

from srhc_drake.cli.main import main

BASE = """name: base
n: 2
workspace: {center: [0.0, 0.0], radius: 10.0}
obstacles:
  - {center: [-1.5, 1.6], radius: 0.5}
start: [-3.0, 0.0]
goal: [0.0, 0.0]
goal_tolerance: 0.2
diffusion: {kind: scalar, scale: 0.5}
"""


def _edit(old: str, new: str) -> str:
    assert old in BASE
    return BASE.replace(old, new)


#: name -> (scenario text or None, argv with {scen} / {file}, file text or None, expected field)
CASES = {
    "yaml syntax error": ("name: x\nn: [2\n", ["plan", "{scen}"], None, "YAML syntax error"),
    "unknown key": (BASE + "colour: red\n", ["plan", "{scen}"], None, "colour: unknown key"),
    "unknown nested key": (
        _edit("radius: 0.5}", "radius: 0.5, mass: 1}"),
        ["run", "{scen}"],
        None,
        "mass",
    ),
    "start inside obstacle": (
        _edit("start: [-3.0, 0.0]", "start: [-1.5, 1.6]"),
        ["plan", "{scen}"],
        None,
        "start: is inside obstacle 0",
    ),
    "goal outside workspace": (
        _edit("goal: [0.0, 0.0]", "goal: [20.0, 0.0]"),
        ["montecarlo", "{scen}"],
        None,
        "goal: is outside the workspace",
    ),
    "obstacle outside workspace": (
        _edit("center: [-1.5, 1.6]", "center: [9.8, 0.0]"),
        ["diagram", "{scen}", "--svg", "x.svg"],
        None,
        "obstacles[0]",
    ),
    "negative radius": (
        _edit("radius: 0.5", "radius: -0.5"),
        ["plan", "{scen}"],
        None,
        "obstacles[0].radius",
    ),
    "zero workspace radius": (
        _edit("radius: 10.0", "radius: 0"),
        ["plan", "{scen}"],
        None,
        "workspace.radius",
    ),
    "NaN start": (
        _edit("start: [-3.0, 0.0]", "start: [.nan, 0.0]"),
        ["montecarlo", "{scen}"],
        None,
        "start: must be finite",
    ),
    "infinite goal tolerance": (
        _edit("goal_tolerance: 0.2", "goal_tolerance: .inf"),
        ["plan", "{scen}"],
        None,
        "goal_tolerance",
    ),
    "wrong vector length": (
        _edit("start: [-3.0, 0.0]", "start: [-3.0, 0.0, 1.0]"),
        ["plan", "{scen}"],
        None,
        "start: must have 2 numbers",
    ),
    "singular sigma (full)": (
        _edit("{kind: scalar, scale: 0.5}", "{kind: full, matrix: [[1.0, 1.0], [1.0, 1.0]]}"),
        ["plan", "{scen}"],
        None,
        "diffusion: σσᵀ is singular",
    ),
    "singular sigma (diagonal)": (
        _edit("{kind: scalar, scale: 0.5}", "{kind: diagonal, diagonal: [1.0, 0.0]}"),
        ["montecarlo", "{scen}"],
        None,
        "diffusion.diagonal",
    ),
    "empty scenario file": ("", ["plan", "{scen}"], None, "scenario"),
    "missing file": (None, ["plan", "no/such/file.yaml"], None, "file not found"),
    "missing file (run)": (None, ["run", "nope.yaml"], None, "file not found"),
    "unknown scenario name": (None, ["plan", "no_such_scenario"], None, "unknown scenario"),
    "negative runs": (None, ["montecarlo", "paper_fig2", "--runs", "-5"], None, "--runs"),
    "zero chunk": (None, ["montecarlo", "paper_fig2", "--chunk", "0"], None, "--chunk"),
    "negative seed (plan)": (None, ["plan", "paper_fig2", "--seed", "-1"], None, "--seed"),
    "negative seed (run)": (None, ["run", "paper_fig2", "--seed", "-1"], None, "--seed"),
    "non-positive t-max": (None, ["run", "paper_fig2", "--t-max", "-1"], None, "--t-max"),
    "NaN penalty": (None, ["run", "paper_fig2", "--M", "nan"], None, "--M"),
    "negative penalty": (None, ["montecarlo", "paper_fig2", "--M", "-1"], None, "--M"),
    "exact with a drift": (
        None,
        ["montecarlo", "wind_2d", "--controller", "exact"],
        None,
        "controller.variant",
    ),
    "exact with a drift (diagram)": (
        None,
        ["diagram", "wind_2d", "--controller", "exact", "--svg", "x.svg"],
        None,
        "controller.variant",
    ),
    "unknown controller": (
        None,
        ["montecarlo", "paper_fig2", "--controller", "fast"],
        None,
        "--controller",
    ),
    "zero workers": (None, ["montecarlo", "paper_fig2", "--workers", "0"], None, "--workers"),
    "resume without out": (None, ["montecarlo", "paper_fig2", "--resume"], None, "--resume"),
    "verify paths": (None, ["verify", "--paths", "-1"], None, "--paths"),
    "bench unknown": (None, ["bench", "--only", "nonexistent"], None, "--only"),
    "runs not an integer": (None, ["montecarlo", "paper_fig2", "--runs", "abc"], None, "--runs"),
    "plan file missing": (BASE, ["montecarlo", "{scen}", "--plan", "nope.json"], None, "--plan"),
    "plan not JSON": (BASE, ["montecarlo", "{scen}", "--plan", "{file}"], "{domains:", "--plan"),
    "plan eps not below R": (
        BASE,
        ["montecarlo", "{scen}", "--plan", "{file}"],
        '{"k": 2, "domains": [{"center": [-2, 0], "R": 1.0, "eps": 0.1},'
        ' {"center": [0, 0], "R": 1.0, "eps": 1.5}]}',
        "plan.domains[1].eps: must be smaller than R",
    ),
    "plan centre length": (
        BASE,
        ["montecarlo", "{scen}", "--plan", "{file}"],
        '{"k": 2, "domains": [{"center": [-2, 0, 1], "R": 1.0, "eps": 0.1}]}',
        "plan.domains[0].center",
    ),
    "plan negative R": (
        BASE,
        ["montecarlo", "{scen}", "--plan", "{file}"],
        '{"k": 2, "domains": [{"center": [0, 0], "R": -1.0, "eps": 0.1}]}',
        "plan.domains[0].R",
    ),
    # YAML that is ambiguous or unbounded (issue 14)
    "duplicate key": (
        BASE + "start: [-2.0, 0.0]\n",
        ["plan", "{scen}"],
        None,
        "start: duplicate key",
    ),
    "duplicate nested key": (
        _edit("radius: 0.5}", "radius: 0.5, radius: 0.7}"),
        ["plan", "{scen}"],
        None,
        "radius: duplicate key",
    ),
    "alias": (
        BASE.replace("start: [-3.0, 0.0]", "start: &s [-3.0, 0.0]\nxx: *s"),
        ["plan", "{scen}"],
        None,
        "anchors and aliases are not accepted",
    ),
    "merge key": (
        BASE + "planner:\n  <<: {spacing: 1.0}\n",
        ["plan", "{scen}"],
        None,
        "merge keys",
    ),
    "alias bomb": (
        "a: &a [x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
        "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]\nd: [*c, *c, *c, *c, *c, *c, *c, *c, *c]\n",
        ["montecarlo", "{scen}"],
        None,
        "anchors and aliases are not accepted",
    ),
    "list as a key": (BASE + "[1, 2]: 3\n", ["plan", "{scen}"], None, "mapping key"),
    "huge list value": (
        _edit("goal_tolerance: 0.2", "goal_tolerance: [" + "1, " * 5000 + "1]"),
        ["plan", "{scen}"],
        None,
        "goal_tolerance: must be a number, got [1, 1",
    ),
    "name is not a path": (None, ["plan", "..%2F..%2Fetc"], None, "unknown scenario"),
    "relative path outside": (None, ["plan", "../../../../tmp/no_such_x"], None, "file not found"),
    "directory as scenario": (None, ["plan", "{dir}"], None, "is a directory"),
    "/dev/null as scenario": (None, ["plan", "/dev/null"], None, "not a regular file"),
    "very long path": (None, ["plan", "/" + "a" * 5000 + ".yaml"], None, "File name too long"),
    # output paths, checked before anything is computed (issue 14)
    "json at a directory": (
        None,
        ["plan", "paper_fig2", "--json", "{dir}"],
        None,
        "--json: {dir} is a directory",
    ),
    "json under a regular file": (
        None,
        ["plan", "paper_fig2", "--json", "{afile}/x.json"],
        None,
        "which is a file",
    ),
    "json at /dev/full": (
        None,
        ["plan", "paper_fig2", "--json", "/dev/full"],
        None,
        "--json: /dev/full is not a regular file",
    ),
    "png at /dev/full": (
        None,
        ["plan", "paper_fig2", "--png", "/dev/full"],
        None,
        "--png: /dev/full is not a regular file",
    ),
    "png unknown type": (
        None,
        ["plan", "paper_fig2", "--png", "x.weird"],
        None,
        "--png: unknown file type '.weird'",
    ),
    "png without type": (
        None,
        ["plan", "paper_fig2", "--png", "figure"],
        None,
        "unknown file type '(none)'",
    ),
    "long output path": (
        None,
        ["plan", "paper_fig2", "--json", "x" * 300 + ".json"],
        None,
        "--json: path too long",
    ),
    "montecarlo png at a file": (
        None,
        ["montecarlo", "paper_fig2", "--png", "{afile}"],
        None,
        "--png: {afile} exists and is not a directory",
    ),
    "montecarlo out under a file": (
        None,
        ["montecarlo", "paper_fig2", "--out", "{afile}/s"],
        None,
        "--out",
    ),
    "montecarlo json at a directory": (
        None,
        ["montecarlo", "paper_fig2", "--json", "{dir}"],
        None,
        "is a directory",
    ),
    "verify json at /dev/full": (None, ["verify", "--json", "/dev/full"], None, "--json"),
    "baselines json under a file": (
        None,
        ["baselines", "paper_fig2", "--json", "{afile}/b.json"],
        None,
        "--json",
    ),
    "bench markdown at a directory": (None, ["bench", "--markdown", "{dir}"], None, "--markdown"),
    "diagram svg at a directory": (
        None,
        ["diagram", "paper_fig2", "--svg", "{dir}"],
        None,
        "--svg",
    ),
    "diagram dot at /dev/full": (
        None,
        ["diagram", "paper_fig2", "--svg", "x.svg", "--dot", "/dev/full"],
        None,
        "--dot",
    ),
    "run out at a file": (
        None,
        ["run", "paper_fig2", "--out", "{afile}"],
        None,
        "--out: {afile} exists and is not a directory",
    ),
    "run json at /dev/full": (None, ["run", "paper_fig2", "--json", "/dev/full"], None, "--json"),
    # sizes beyond the documented limits (docs/limits.md), refused before allocating
    "runs 10**12": (
        None,
        ["montecarlo", "paper_fig2", "--runs", str(10**12)],
        None,
        "--runs: 1000000000000 runs (160 B of records per run) needs about",
    ),
    "runs 10**9": (
        None,
        ["montecarlo", "paper_fig2", "--runs", str(10**9)],
        None,
        "more than the limit",
    ),
    "runs 10**9 drake": (
        None,
        ["montecarlo", "paper_fig2", "--runs", str(10**9), "--engine", "drake"],
        None,
        "--runs",
    ),
    "huge chunk": (
        None,
        ["montecarlo", "paper_fig2", "--runs", "1000000", "--chunk", "1000000"],
        None,
        "--chunk",
    ),
    "too many workers": (
        None,
        ["montecarlo", "paper_fig2", "--workers", "100000"],
        None,
        "--workers: must be in [1,",
    ),
    "M 1e308 flag": (None, ["montecarlo", "paper_fig2", "--M", "1e308"], None, "--M"),
    "verify paths 10**12": (None, ["verify", "--paths", str(10**12)], None, "--paths"),
    "baselines runs 10**10": (
        None,
        ["baselines", "paper_fig2", "--runs", str(10**10)],
        None,
        "--runs",
    ),
    "baselines dt 1e-300": (None, ["baselines", "paper_fig2", "--dt", "1e-300"], None, "--dt"),
    "baselines milp waypoints 10**6": (
        None,
        ["baselines", "paper_fig2", "--milp-waypoints", str(10**6)],
        None,
        "--milp-waypoints",
    ),
    "run seed 2**70": (
        None,
        ["run", "paper_fig2", "--seed", str(2**70)],
        None,
        "--seed: must be in [0, 4294967295]",
    ),
    "plan seed 2**32": (None, ["plan", "paper_fig2", "--seed", str(2**32)], None, "--seed"),
    "montecarlo seed 2**64": (
        None,
        ["montecarlo", "paper_fig2", "--seed", str(2**64)],
        None,
        "--seed",
    ),
    "n: 7": (BASE.replace("n: 2", "n: 7"), ["montecarlo", "{scen}"], None, "n: must be at most 3"),
    "goal_tolerance 1e-300": (
        _edit("goal_tolerance: 0.2", "goal_tolerance: 1.0e-300"),
        ["montecarlo", "{scen}"],
        None,
        "goal_tolerance: must be at least",
    ),
    "eps_max 1e-300": (
        BASE + "planner: {eps_max: 1.0e-300}\n",
        ["montecarlo", "{scen}"],
        None,
        "planner.eps_max: must be at least",
    ),
    "M 1e308": (
        BASE + "controller: {variant: bounded, M: 1.0e308}\n",
        ["montecarlo", "{scen}"],
        None,
        "controller.M: must be at most 700",
    ),
    "workspace radius 1e308": (
        _edit("radius: 10.0", "radius: 1.0e308"),
        ["plan", "{scen}"],
        None,
        "workspace.radius",
    ),
    "diffusion scale 1e200": (
        _edit("scale: 0.5", "scale: 1.0e200"),
        ["plan", "{scen}"],
        None,
        "diffusion.scale: |value| must be at most",
    ),
    "planner k 2**31": (
        BASE + f"planner: {{k: {2**31}}}\n",
        ["plan", "{scen}"],
        None,
        "planner.k: must be at most 100",
    ),
    "planner samples 2**31": (
        BASE + f"planner: {{samples: {2**31}}}\n",
        ["plan", "{scen}"],
        None,
        "planner.samples",
    ),
    "planner samples 10**8": (
        BASE + "planner: {samples: 100000000}\n",
        ["plan", "{scen}"],
        None,
        "planner.samples",
    ),
    "inclusion margin zero": (
        BASE + "planner: {inclusion_margin: 0.0}\n",
        ["plan", "{scen}"],
        None,
        "planner.inclusion_margin: must be positive",
    ),
    "inclusion margin 1e300": (
        BASE + "planner: {inclusion_margin: 1.0e300}\n",
        ["sensing", "{scen}"],
        None,
        "planner.inclusion_margin: |value| must be at most",
    ),
    # at rounding size the switch test ‖x − x_i‖ ≤ ε_i + m fails on the ε-sphere (was: a plan
    # failing (15), (16), (19), exit 1)
    # the room check of the sampled design with sensing names the inclusion margin it needs
    "sensing rate inclusion margin 5": (
        BASE + "planner: {inclusion_margin: 5.0}\n"
        "controller: {variant: bounded, rate_hz: 100.0, "
        "u_max: 5.0}\nsensing: {radius: 3.0}\n",
        ["plan", "{scen}"],
        None,
        "2 × planner.inclusion_margin + 0.03",
    ),
    "inclusion margin 1e-300": (
        BASE + "planner: {inclusion_margin: 1.0e-300}\n",
        ["plan", "{scen}"],
        None,
        "planner.inclusion_margin: must be at least",
    ),
    "planner dt 1e-12": (BASE + "planner: {dt: 1.0e-12}\n", ["plan", "{scen}"], None, "planner.dt"),
    "planner memory": (
        BASE + "planner: {samples: 100000, dt: 0.0001}\n",
        ["plan", "{scen}"],
        None,
        "planner.samples: 100000 candidates of 10000 steps needs about",
    ),
    "grid theta 10**6": (
        BASE + "controller: {grid_theta: 1000000}\n",
        ["plan", "{scen}"],
        None,
        "controller.grid_theta",
    ),
    "simulation dt_max 1e-300": (
        BASE + "simulation: {dt_max: 1.0e-300}\n",
        ["plan", "{scen}"],
        None,
        "simulation.dt_max",
    ),
    "scenario seed 2**40": (BASE + f"seed: {2**40}\n", ["plan", "{scen}"], None, "seed: must be"),
    "too many obstacles": (
        BASE.replace(
            "obstacles:\n", "obstacles:\n" + "  - {center: [5.0, 5.0], radius: 0.1}\n" * 1001
        ),
        ["plan", "{scen}"],
        None,
        "obstacles: at most 1000",
    ),
    "accuracy 1e-30": (
        BASE + "simulation: {accuracy: 1.0e-30}\n",
        ["run", "{scen}"],
        None,
        "simulation.accuracy",
    ),
    "sensing runs 10**12": (None, ["sensing", "paper_fig2", "--runs", str(10**12)], None, "--runs"),
    "sensing json at a directory": (
        None,
        ["sensing", "paper_fig2", "--json", "{dir}"],
        None,
        "--json",
    ),
    "risk png unknown type": (
        None,
        ["risk", "paper_fig2", "--png", "chart.weird"],
        None,
        "--png: unknown file type",
    ),
    "plan is a directory": (
        None,
        ["montecarlo", "paper_fig2", "--plan", "{dir}"],
        None,
        "is a directory, not a file",
    ),
    "plan is /dev/null": (
        None,
        ["montecarlo", "paper_fig2", "--plan", "/dev/null"],
        None,
        "--plan: '/dev/null' is not a regular file",
    ),
    "plan nested too deeply": (
        BASE,
        ["montecarlo", "{scen}", "--plan", "{file}"],
        "[" * 100000 + "]" * 100000,
        "--plan: JSON nested too deeply",
    ),
    "navigation normalization out of range": (
        "name: wide\nn: 2\nworkspace: {center: [0.0, 0.0], radius: 100.0}\nobstacles:\n"
        + "".join(f"  - {{center: [{-80.0 + 4.0 * i}, 30.0], radius: 0.5}}\n" for i in range(40))
        + "".join(f"  - {{center: [{-80.0 + 4.0 * i}, -30.0], radius: 0.5}}\n" for i in range(40))
        + "start: [-90.0, 0.0]\ngoal: [90.0, 0.0]\ngoal_tolerance: 0.5\n",
        ["plan", "{scen}"],
        None,
        "obstacles: the navigation function's normalization",
    ),
    "scheduler not an address": (
        None,
        ["montecarlo", "paper_fig2", "--scheduler", "not a url", "--runs", "10"],
        None,
        "--scheduler: not a scheduler address",
    ),
}


def _argv(case, tmp_path):
    text, argv, file_text, _ = case
    scen = tmp_path / "scenario.yaml"
    if text is not None:
        scen.write_text(text)
    plan = tmp_path / "plan.json"
    if file_text is not None:
        plan.write_text(file_text)
    (tmp_path / "adir.yaml").mkdir(exist_ok=True)
    (tmp_path / "afile").write_text("x")
    return [_fill(a, tmp_path) for a in argv]


def _fill(text: str, tmp_path) -> str:
    return text.format(
        scen=tmp_path / "scenario.yaml",
        file=tmp_path / "plan.json",
        dir=tmp_path / "adir.yaml",
        afile=tmp_path / "afile",
    )


def _tree(root) -> set:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input_one_line_exit_2(name, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    case = CASES[name]
    argv = _argv(case, tmp_path)
    before = _tree(tmp_path)
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse usage errors
        rc = exc.code
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert rc == 2, err
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert _fill(case[3], tmp_path) in lines[0], lines[0]
    assert _tree(tmp_path) == before  # nothing left behind
    assert lines[0].startswith(f"srhc {case[1][0]}: error: ")
    assert len(lines[0]) < 400, lines[0]  # never a huge value repeated back


@pytest.mark.parametrize(
    "name", ["yaml syntax error", "negative runs", "plan eps not below R", "exact with a drift"]
)
def test_bad_input_subprocess(name, tmp_path):
    case = CASES[name]
    r = subprocess.run(
        [sys.executable, "-m", "srhc_drake.cli.main", *_argv(case, tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and case[3] in lines[0], r.stderr


#: issue 25 (items 6, 7, 12): tracebacks and unbounded requests of the rate, time-penalty and
#: vehicle surface; each was a traceback, a hang, or accepted past docs/limits.md on 6e3504c
ISSUE_25 = {
    "rate 1e-300 plan": (None, ["plan", "paper_fig2", "--rate", "1e-300"], None, "--rate"),
    "rate 1e-300 montecarlo": (
        None,
        ["montecarlo", "paper_fig2", "--rate", "1e-300"],
        None,
        "--rate",
    ),
    "rates 1e-300 risk": (None, ["risk", "paper_fig2", "--rates", "1e-300"], None, "--rates"),
    "yaml rate_hz 1e-300": (
        BASE + "controller: {variant: bounded, rate_hz: 1.0e-300, u_max: 5.0}\n",
        ["plan", "{scen}"],
        None,
        "controller.rate_hz",
    ),
    "rate 1e308 plan": (None, ["plan", "paper_fig2", "--rate", "1e308"], None, "--rate"),
    "time penalty 1e300": (
        None,
        ["montecarlo", "paper_fig2", "--time-penalty", "1e300", "--runs", "10"],
        None,
        "--time-penalty",
    ),
    "tradeoff q 1e300": (
        None,
        ["tradeoff", "paper_fig2", "--q", "1e300", "--runs", "10"],
        None,
        "--q",
    ),
    "quadrotor q_v 1e300": (
        None,
        ["montecarlo", "sphere_world_3d", "--robot", "quadrotor", "--q-v", "1e300", "--runs", "2"],
        None,
        "--q-v",
    ),
    "empty yaml": ("", ["plan", "{scen}"], None, "scenario: the scenario file is empty"),
    "M 1e308": (None, ["run", "paper_fig2", "--M", "1e308"], None, "--M: must be at most 700"),
    # hangs (item 7): refused before any work
    "rate 1e9 montecarlo": (
        None,
        ["montecarlo", "paper_fig2", "--rate", "1e9", "--runs", "20"],
        None,
        "--rate",
    ),
    "rate 1e5 periods per run": (
        None,
        ["montecarlo", "paper_fig2", "--rate", "1e5", "--t-max", "1000"],
        None,
        "periods per run",
    ),
    "study periods": (
        None,
        ["montecarlo", "paper_fig2", "--rate", "1e5", "--runs", "100000"],
        None,
        "periods at worst",
    ),
    "rates 1e6 risk": (None, ["risk", "paper_fig2", "--rates", "1e6"], None, "--rates"),
    "yaml rate_hz 1e9": (
        BASE + "controller: {variant: bounded, rate_hz: 1.0e9, u_max: 5.0}\n",
        ["montecarlo", "{scen}"],
        None,
        "controller.rate_hz",
    ),
    "tradeoff runs 10**12": (
        None,
        ["tradeoff", "paper_fig2", "--runs", str(10**12)],
        None,
        "--runs",
    ),
    # item 12: a --plan file keeps the ε ≥ 10⁻⁶ R limit of docs/limits.md
    "plan eps 1e-9": (
        BASE,
        ["montecarlo", "{scen}", "--plan", "{file}", "--runs", "10"],
        '{"domains": [{"center": [0.0, 0.0], "R": 5.0, "eps": 1e-9}]}',
        "plan.domains[0].eps: must be at least",
    ),
    "tradeoff 500 q": (
        None,
        ["tradeoff", "paper_fig2", "--q", ",".join(["1"] * 500)],
        None,
        "--q: at most 100",
    ),
}


@pytest.mark.parametrize("name", list(ISSUE_25))
def test_issue_25_bad_input_one_line_exit_2(name, tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(CASES, name, ISSUE_25[name])
    test_bad_input_one_line_exit_2(name, tmp_path, capsys, monkeypatch)
