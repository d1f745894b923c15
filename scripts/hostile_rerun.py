"""Rerun issue 25's "Why" list as a hostile user would, and classify every outcome.

Each case is one ``srhc`` command line (some after setup steps), run as a subprocess in its own
temporary directory with a wall-clock limit. Its outcome is classified as

* ``traceback``  — "Traceback (most recent call last)" on stderr, or a death by a signal
  (an abort, a segfault) other than the one the case sent;
* ``hang``       — still running at its limit (killed);
* ``wrong exit`` — an exit status outside the case's expected set (docs/exit_status.md:
  0 holds, 1 a verdict failed, 2 bad input, 3 interrupted / resource lost), or a refusal (exit 2)
  with more than one line on stderr;
* ``silently wrong`` — the exit status is right but the result is not (a check of the case on
  its stdout / stderr / files, e.g. "certified: True" for a goal walled off);
* ``ok``.

Usage (from the repository root)::

    PYTHONPATH=. python scripts/hostile_rerun.py [--only CATEGORY ...] [--json OUT.json]
    PYTHONPATH=. python scripts/hostile_rerun.py --acceptance   # the two vehicle runs, seeds 0-9

``--acceptance`` runs ``srhc run sphere_world_3d --robot quadrotor`` and ``srhc run paper_fig2
--robot unicycle --v-max 2`` on seeds 0-9 and reports, per run, the exit status, whether the goal
was reached, the recoveries and the failed per-run verdicts.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "srhc_drake" / "scenario" / "scenarios"
PY = sys.executable


@dataclass
class Case:
    """One command of the rerun: ``argv`` after ``setup`` (callable(workdir) -> None, may run
    other commands), expected exit statuses, wall-clock limit, an optional check
    (callable(rc, out, err, workdir) -> a message when the result is silently wrong), an optional
    signal sent after ``signal_after`` seconds (then ``limit_s`` counts from the signal)."""

    name: str
    category: str
    argv: list
    expect: tuple = (2,)
    limit_s: float = 60.0
    setup: object = None
    check: object = None
    send: int | None = None
    signal_after: float = 0.0
    env: dict = field(default_factory=dict)


def srhc(*argv, cwd, timeout=600, env=None) -> subprocess.CompletedProcess:
    """Run ``srhc argv`` (a setup step); raises when it fails to give 0 or 1."""
    p = subprocess.run([PY, "-m", "srhc_drake.cli", *map(str, argv)], cwd=cwd, env=_env(env),
                       capture_output=True, text=True, timeout=timeout)  # fmt: skip
    if p.returncode not in (0, 1):
        raise RuntimeError(f"setup step {argv} gave {p.returncode}: {p.stderr.strip()[-300:]}")
    return p


def _env(extra=None) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env.setdefault("NUMBA_CACHE_DIR", str(Path(tempfile.gettempdir()) / "numba-hostile-rerun"))
    env.update(extra or {})
    return env


def _yaml(name: str, **edits) -> str:
    """A shipped scene's YAML with top-level keys replaced (``edits``: key -> YAML text)."""
    lines = (SCENES / f"{name}.yaml").read_text().splitlines()
    out = [ln for ln in lines if not any(ln.startswith(k + ":") for k in edits)]
    out += [f"{k}: {v}" for k, v in edits.items()]
    return "\n".join(out) + "\n"


def _write(rel: str, text: str):
    def setup(wd: Path):
        (wd / rel).write_text(text)

    return setup


def _report(wd: Path, sub: str) -> dict:
    try:
        return json.loads((wd / sub / "report.json").read_text())
    except (OSError, ValueError):
        return {}


def _needs(*words, where="out"):
    """A check: every word appears in stdout (``where="out"``) or stderr."""

    def check(rc, out, err, wd):
        text = out if where == "out" else err
        missing = [w for w in words if w not in text]
        return f"missing {missing}" if missing else None

    return check


def _lacks(*words, where="out"):
    def check(rc, out, err, wd):
        text = out if where == "out" else err
        found = [w for w in words if w in text]
        return f"says {found}" if found else None

    return check


def _reached(sub: str):
    """A check of ``srhc run --out sub``: exit 0 must mean the goal reached; report the rest."""

    def check(rc, out, err, wd):
        r = _report(wd, sub)
        if not r:
            return None if rc == 2 else "no report.json"
        if rc == 0 and not r.get("reached_goal"):
            return "exit 0 but the goal was not reached"
        if r.get("collided") and rc == 0:
            return "exit 0 after a collision"
        return None

    return check


# ------------------------------------------------------------------------------ setups
def _plan_json(wd: Path, name="plan.json", scene="paper_fig2", edit=None):
    srhc("plan", scene, "--json", name, cwd=wd)
    if edit is not None:
        doc = json.loads((wd / name).read_text())
        edit(doc)
        (wd / name).write_text(json.dumps(doc))


def _setup_resume_emptied(wd: Path):
    _plan_json(wd)
    srhc("montecarlo", "paper_fig2", "--runs", "20", "--chunk", "10", "--out", "st",
         "--plan", "plan.json", cwd=wd)  # fmt: skip
    _plan_json(wd, "empty.json", edit=lambda d: d.update(obstacles=[]))


def _setup_resume_other_flag(wd: Path):
    srhc("montecarlo", "paper_fig2", "--runs", "20", "--chunk", "10", "--out", "st", cwd=wd)


def _setup_many_domains(wd: Path):
    _plan_json(wd)
    doc = json.loads((wd / "plan.json").read_text())
    key = "domains"
    doms = doc[key]
    doc[key] = (doms * (10**5 // len(doms) + 1))[: 10**5]
    (wd / "big.json").write_text(json.dumps(doc))


def _setup_tiny_eps(wd: Path):
    def edit(d):
        d["domains"][0]["eps"] = 1e-12

    _plan_json(wd, "tiny.json", edit=edit)


def _setup_vehicle(wd: Path):
    import re

    text = (ROOT / "docs" / "robots.md").read_text()
    section = text[text.index("### A `LinearSystem` as it is") :]
    factory = re.findall(r"```python\n(.*?)```", section, flags=re.S)[0]
    (wd / "my_vehicle.py").write_text(factory)


def _setup_damaged_cache(kind: str):
    def setup(wd: Path):
        import shutil

        src = Path(_env()["NUMBA_CACHE_DIR"])
        # warm the shared cache first, then damage a copy of it
        srhc("montecarlo", "paper_fig2", "--runs", "10", "--quiet", cwd=wd)
        dst = wd / "cache"
        shutil.copytree(src, dst)
        # the cache of this code version: the digest directory whose manifest is the newest
        # (the others belong to other versions of the kernels and are never loaded)
        man = max(dst.rglob("srhc-cache-manifest.json"), key=lambda p: p.stat().st_mtime)
        listed = json.loads(man.read_text())
        files = [man.parent / rel for rel in listed if rel.endswith(f".{kind}")]
        files = [f for f in files if f.exists()]
        if not files:
            raise RuntimeError(f"no *.{kind} in the numba cache")
        target = max(files, key=lambda p: p.stat().st_size)
        data = bytearray(target.read_bytes())
        if kind == "nbc":
            data[len(data) // 2] ^= 0x10
        else:
            data[:] = b"garbage" * 8
        target.write_bytes(bytes(data))

    return setup


def _one_warning(rc, out, err, wd):
    lines = [ln for ln in err.strip().splitlines() if ln]
    if len(lines) != 1 or "numba cache" not in lines[0]:
        return f"stderr is not the one warning line: {lines[:3]}"
    return None


def _not_v_decrease(rc, out, err, wd):
    if "v_decrease" in out and "time-out" not in out:
        return "time-outs reported as v_decrease"
    said = any(w in out for w in ("time-out", "timeout", "timed out"))
    return None if said else "no time-out reported"


def _arrival_differs(rc, out, err, wd):
    if rc == 0:
        return "exit 0 with a speed limit of 1e-5 m/s"
    return None


# ------------------------------------------------------------------------------ the cases
def cases() -> list[Case]:
    C = []
    mc = ["montecarlo"]
    # 1. vehicles
    C += [
        Case("quadrotor seed 1", "1 vehicles", ["run", "sphere_world_3d", "--robot", "quadrotor",
             "--seed", "1", "--out", "q", "--progress", "off"], (0, 1), 300, check=_reached("q")),
        Case("unicycle --v-max 5", "1 vehicles", ["run", "paper_fig2", "--robot", "unicycle",
             "--v-max", "5", "--out", "u", "--progress", "off"], (0, 1), 300, check=_reached("u")),
        Case("unicycle --v-max 2", "1 vehicles", ["run", "paper_fig2", "--robot", "unicycle",
             "--v-max", "2", "--out", "u", "--progress", "off"], (0, 1), 300, check=_reached("u")),
        Case("unicycle --v-max 1e-9", "1 vehicles", ["run", "paper_fig2", "--robot", "unicycle",
             "--v-max", "1e-9", "--out", "u"], (2,)),
        Case("montecarlo drake unicycle --v-max 0.5", "1 vehicles", [*mc, "paper_fig2", "--robot",
             "unicycle", "--engine", "drake", "--v-max", "0.5", "--runs", "2", "--quiet"], (0, 1),
             400),
        Case("own vehicle, default exact law", "1 vehicles", ["run", "paper_fig2", "--robot",
             "my_vehicle.py:double_integrator", "--out", "v", "--progress", "off"], (0, 1, 2), 300,
             setup=_setup_vehicle,
             check=lambda rc, o, e, wd: None if rc != 2 or "bounded" in e else "no hint"),
    ]  # fmt: skip
    # 2. studies that exit 0 when they failed
    C += [
        Case("unicycle rate 50 u-max 1e-6", "2 verdicts", [*mc, "paper_fig2", "--robot",
             "unicycle", "--rate", "50", "--u-max", "1e-6", "--runs", "200", "--quiet"], (1, 2),
             120),
        Case("quadrotor wind 50", "2 verdicts", [*mc, "sphere_world_3d", "--robot", "quadrotor",
             "--wind-sigma", "50", "--runs", "20", "--quiet"], (1,), 240),
        Case("sensing at a rate, runs time out", "2 verdicts", ["sensing", "timeout.yaml",
             "--runs", "200"], (1, 2), 240,
             setup=_write("timeout.yaml", _yaml("sensing_wall_rate_2d",
                                                simulation="{t_max: 0.5}"))),
        Case("time-outs named time-outs", "2 verdicts", [*mc, "short.yaml", "--runs", "200",
             "--quiet"], (1,), 120, setup=_write("short.yaml", _yaml("paper_fig2",
                                                 simulation="{t_max: 1.0}")),
             check=_not_v_decrease),
    ]  # fmt: skip
    # 3. the unicycle batch honours --v-max
    C += [
        Case("unicycle batch --v-max 1e-5", "3 v-max", [*mc, "paper_fig2", "--robot", "unicycle",
             "--v-max", "1e-5", "--runs", "20", "--quiet"], (1, 2), 120, check=_arrival_differs),
    ]  # fmt: skip
    # 4. a resume that mixes two plans
    C += [
        Case("resume with emptied obstacles", "4 identity", [*mc, "paper_fig2", "--runs", "20",
             "--chunk", "10", "--out", "st", "--plan", "empty.json", "--resume"], (2,), 120,
             setup=_setup_resume_emptied, check=_needs("plan.obstacles", where="err")),
        Case("resume with another controller", "4 identity", [*mc, "paper_fig2", "--runs", "20",
             "--chunk", "10", "--out", "st", "--controller", "bounded", "--resume"], (2,), 120,
             setup=_setup_resume_other_flag),
    ]  # fmt: skip
    # 6. tracebacks
    tb = "6 tracebacks"
    C += [
        Case("plan --rate 1e-300", tb, ["plan", "paper_fig2", "--rate", "1e-300"]),
        Case("montecarlo --rate 1e-300", tb, [*mc, "paper_fig2", "--rate", "1e-300", "--runs", "5"]),
        Case("risk --rates 1e-300", tb, ["risk", "paper_fig2", "--rates", "1e-300", "--runs", "5"]),
        Case("YAML rate_hz 1e-300", tb, [*mc, "r.yaml", "--runs", "5"],
             setup=_write("r.yaml", _yaml("paper_fig2", controller="{variant: bounded, M: 5, "
                                          "rate_hz: 1.0e-300, u_max: 10}"))),
        Case("plan --rate 1e308", tb, ["plan", "paper_fig2", "--rate", "1e308"]),
        Case("--time-penalty 1e300", tb, [*mc, "paper_fig2", "--time-penalty", "1e300",
                                          "--runs", "5"]),
        Case("tradeoff --q 1e300", tb, ["tradeoff", "paper_fig2", "--q", "1e300", "--runs", "5"]),
        Case("quadrotor --q-v 1e300", tb, ["run", "sphere_world_3d", "--robot", "quadrotor",
                                           "--q-v", "1e300", "--out", "q"]),
        Case("empty YAML", tb, ["plan", "empty.yaml"], setup=_write("empty.yaml", "")),
        Case("risk without --t-max", tb, ["risk", "paper_fig2", "--runs", "1000000000"]),
    ]  # fmt: skip
    # 7. hangs
    hg = "7 hangs"
    C += [
        Case("montecarlo --rate 1e6", hg, [*mc, "paper_fig2", "--rate", "1e6", "--runs", "20"]),
        Case("montecarlo --rate 1e9", hg, [*mc, "paper_fig2", "--rate", "1e9", "--u-max", "10",
                                           "--runs", "20"]),
        Case("run --rate 1e9", hg, ["run", "paper_fig2", "--rate", "1e9", "--out", "r"]),
        Case("risk --rates 1e6", hg, ["risk", "paper_fig2", "--rates", "1e6", "--runs", "5"]),
        Case("YAML rate_hz 1e9", hg, [*mc, "r.yaml", "--runs", "5"],
             setup=_write("r.yaml", _yaml("paper_fig2", controller="{variant: bounded, M: 5, "
                                          "rate_hz: 1.0e9, u_max: 10}"))),
        Case("tradeoff --runs 1e12", hg, ["tradeoff", "paper_fig2", "--runs", "1000000000000"]),
        Case("tradeoff 500 q values", hg, ["tradeoff", "paper_fig2", "--runs", "10", "--q",
                                           ",".join(f"{0.01 * (i + 1):g}" for i in range(500))]),
        Case("--plan with 1e5 domains", hg, [*mc, "paper_fig2", "--plan", "big.json",
                                             "--runs", "5"], setup=_setup_many_domains),
        Case("SIGTERM a 1e5 Hz study", hg, [*mc, "paper_fig2", "--rate", "1e5", "--u-max", "10",
                                            "--runs", "20", "--quiet"], (3,), 20,
             send=signal.SIGTERM, signal_after=8.0),
        Case("SIGINT a 1e5 Hz study", hg, [*mc, "paper_fig2", "--rate", "1e5", "--u-max", "10",
                                           "--runs", "20", "--quiet"], (3,), 20,
             send=signal.SIGINT, signal_after=8.0),
    ]  # fmt: skip
    # 8. flags that were silently ignored
    fl = "8 flags"
    C += [
        Case("montecarlo --u-max without a rate", fl, [*mc, "paper_fig2", "--u-max", "5",
                                                       "--runs", "5"]),
        Case("plan --u-max without a rate", fl, ["plan", "paper_fig2", "--u-max", "5"]),
        Case("plan --risk without a rate", fl, ["plan", "paper_fig2", "--risk", "0.1"]),
        Case("plan --t-max without a rate", fl, ["plan", "paper_fig2", "--t-max", "5"]),
        Case("--risk 2", fl, ["plan", "paper_fig2", "--rate", "100", "--risk", "2"]),
        Case("--risk 5", fl, ["plan", "paper_fig2", "--rate", "100", "--risk", "5"]),
        Case("point robot --look-ahead", fl, [*mc, "paper_fig2", "--look-ahead", "0.3",
                                              "--runs", "5"]),
        Case("point robot --q-v", fl, [*mc, "paper_fig2", "--q-v", "10", "--runs", "5"]),
        Case("tradeoff on a sensing scene", fl, ["tradeoff", "sensing_pocket_2d", "--runs", "5"]),
        Case("tradeoff with controller.rate_hz", fl, ["tradeoff", "r.yaml", "--runs", "5"],
             setup=_write("r.yaml", _yaml("paper_fig2", controller="{variant: bounded, M: 5, "
                                          "rate_hz: 100, u_max: 10}"))),
        Case("--run 100 (an abbreviation)", fl, [*mc, "paper_fig2", "--run", "100"]),
        Case("quadrotor --look-ahead", fl, [*mc, "sphere_world_3d", "--robot", "quadrotor",
                                            "--look-ahead", "0.3", "--runs", "5"]),
        Case("unicycle --wind-sigma", fl, [*mc, "paper_fig2", "--robot", "unicycle",
                                           "--wind-sigma", "1", "--runs", "5"]),
    ]  # fmt: skip
    # 10. a damaged numba cache
    C += [
        Case("a flipped bit in *.nbc", "10 numba cache", [*mc, "paper_fig2", "--runs", "10",
             "--quiet"], (0, 1), 300, setup=_setup_damaged_cache("nbc"), check=_one_warning,
             env={"NUMBA_CACHE_DIR": "cache"}),
        Case("garbage in *.nbi", "10 numba cache", [*mc, "paper_fig2", "--runs", "10",
             "--quiet"], (0, 1), 300, setup=_setup_damaged_cache("nbi"), check=_one_warning,
             env={"NUMBA_CACHE_DIR": "cache"}),
    ]  # fmt: skip
    # 11. rate defaults, keep_in_disc
    C += [
        Case("unicycle --rate 100 without --u-max", "11 defaults", ["run", "paper_fig2",
             "--robot", "unicycle", "--rate", "100", "--out", "u"]),
        Case("keep_in_disc at a rate", "11 defaults", ["plan", "keep_in_disc", "--rate", "50",
             "--u-max", "10"], check=_needs("the goal is 0.1 from the workspace boundary",
                                            where="err")),
    ]  # fmt: skip
    # 12. smaller
    sm = "12 smaller"
    C += [
        Case("--M 1e308", sm, ["run", "paper_fig2", "--controller", "bounded", "--M", "1e308",
                               "--out", "r"]),
        Case("--plan with ε = 1e-12", sm, [*mc, "paper_fig2", "--plan", "tiny.json",
                                           "--runs", "5"], setup=_setup_tiny_eps),
        Case("SIGHUP a 1e5 Hz study", sm, [*mc, "paper_fig2", "--rate", "1e5", "--u-max", "10",
                                           "--runs", "20", "--quiet"], (3,), 20,
             send=signal.SIGHUP, signal_after=8.0,
             check=lambda rc, o, e, wd: None if e.strip() else "no message"),
        Case("a goal walled off", sm, ["sensing", "walled.yaml", "--runs", "20"], (1,), 240,
             setup=_write("walled.yaml", _walled_yaml()),
             check=lambda rc, o, e, wd: "says certified: True" if "certified: True" in o else
             _needs("NOT certified")(rc, o, e, wd)),
        Case("sphere_world_3d --rate 50: goal clearance", sm, ["plan", "sphere_world_3d",
             "--rate", "50", "--u-max", "10"], (2,),
             check=_needs("the goal's clearance is 1.33 in the scene", where="err")),
    ]  # fmt: skip
    return C


def _walled_yaml() -> str:
    ring = "\n".join(
        f"  - {{center: [{3 + 1.3 * math.cos(a):.3f}, {1.3 * math.sin(a):.3f}], radius: 0.45}}"
        for a in (2 * math.pi * k / 14 for k in range(14))
    )
    return (
        "name: walled\nn: 2\nworkspace: {center: [0.0, 0.0], radius: 6.0}\nobstacles:\n"
        f"{ring}\nstart: [-3.0, 0.0]\ngoal: [3.0, 0.0]\ngoal_tolerance: 0.2\n"
        "drift: {kind: zero}\ndiffusion: {kind: scalar, scale: 1.0}\n"
        "planner: {spacing: 1.0, inclusion_margin: 0.07}\ncontroller: {variant: exact, M: 5.0}\n"
        "sensing: {radius: 3.0}\nseed: 0\n"
    )


# ------------------------------------------------------------------------------ running
def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def run_case(c: Case) -> dict:
    with tempfile.TemporaryDirectory(prefix="hostile-") as tmp:
        wd = Path(tmp)
        env = {k: (str(wd / v) if k == "NUMBA_CACHE_DIR" else v) for k, v in c.env.items()}
        try:
            if c.setup is not None:
                c.setup(wd)
        except Exception as exc:  # noqa: BLE001 - a setup that fails is reported, not raised
            return dict(name=c.name, category=c.category, outcome="setup failed", rc=None,
                        wall=0.0, detail=str(exc)[-300:])  # fmt: skip
        t0 = time.monotonic()
        # SIGINT as a terminal's Ctrl-C finds it: a job started in the background of a
        # non-interactive shell inherits SIGINT ignored, and Python then installs no handler
        p = subprocess.Popen([PY, "-m", "srhc_drake.cli", *c.argv], cwd=wd, env=_env(env),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             preexec_fn=_default_sigint)  # fmt: skip
        hang = False
        try:
            if c.send is not None:
                try:
                    out, err = p.communicate(timeout=c.signal_after)
                except subprocess.TimeoutExpired:
                    p.send_signal(c.send)
                    out, err = p.communicate(timeout=c.limit_s)
            else:
                out, err = p.communicate(timeout=c.limit_s)
        except subprocess.TimeoutExpired:
            hang = True
            p.kill()
            out, err = p.communicate()
        wall = time.monotonic() - t0
        rc = p.returncode
        detail = ""
        if hang:
            outcome = "hang"
        elif "Traceback (most recent call last)" in err or (rc is not None and rc < 0):
            outcome, detail = "traceback", err.strip()[-400:]
        elif rc not in c.expect:
            outcome, detail = "wrong exit", f"exit {rc}, expected {c.expect}: {err.strip()[-300:]}"
        elif rc == 2 and len(err.strip().splitlines()) != 1:
            outcome, detail = "wrong exit", f"exit 2 with {len(err.strip().splitlines())} lines"
        else:
            msg = c.check(rc, out, err, wd) if c.check is not None else None
            outcome, detail = ("silently wrong", msg) if msg else ("ok", err.strip()[-200:])
        return dict(name=c.name, category=c.category, outcome=outcome, rc=rc,
                    wall=round(wall, 1), detail=detail)  # fmt: skip


def acceptance(seeds=range(10)) -> list[dict]:
    rows = []
    runs = [("quadrotor", ["run", "sphere_world_3d", "--robot", "quadrotor"]),
            ("unicycle --v-max 2", ["run", "paper_fig2", "--robot", "unicycle", "--v-max", "2"])]  # fmt: skip
    for label, argv in runs:
        for s in seeds:
            with tempfile.TemporaryDirectory(prefix="accept-") as tmp:
                t0 = time.monotonic()
                p = subprocess.run([PY, "-m", "srhc_drake.cli", *argv, "--seed", str(s), "--out",
                                    "r", "--progress", "off"], cwd=tmp, env=_env(),
                                   capture_output=True, text=True, timeout=600)  # fmt: skip
                r = _report(Path(tmp), "r")
                v = r.get("verdicts") or {}
                row = dict(run=label, seed=s, rc=p.returncode, wall=round(time.monotonic() - t0, 1),
                           reached_goal=r.get("reached_goal"), collided=r.get("collided"),
                           recoveries=r.get("recoveries"), failed=v.get("failed"),
                           traceback="Traceback" in p.stderr)  # fmt: skip
                rows.append(row)
                print(json.dumps(row), flush=True)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0], allow_abbrev=False)
    ap.add_argument("--only", nargs="*", help="categories (their leading number) or case names")
    ap.add_argument("--json", help="write the outcomes here")
    ap.add_argument("--acceptance", action="store_true", help="the vehicle runs, seeds 0-9")
    a = ap.parse_args(argv)
    if a.acceptance:
        rows = acceptance()
        if a.json:
            Path(a.json).write_text(json.dumps(rows, indent=1))
        bad = [r for r in rows if not r["reached_goal"] or r["traceback"] or r["collided"]]
        print(f"{len(rows) - len(bad)}/{len(rows)} runs reached the goal without a collision; "
              f"exit 1 (a per-run verdict): {sum(r['rc'] == 1 for r in rows)}")  # fmt: skip
        return 1 if bad else 0
    sel = cases()
    if a.only:
        sel = [c for c in sel if c.category.split()[0] in a.only or c.name in a.only]
    rows = []
    for c in sel:
        row = run_case(c)
        rows.append(row)
        print(f"{row['outcome']:<15} {row['rc']!s:>4} {row['wall']:>6.1f}s  [{c.category}] "
              f"{c.name}" + (f"  -- {row['detail']}" if row["outcome"] != "ok" else ""),
              flush=True)  # fmt: skip
    counts = {k: sum(r["outcome"] == k for r in rows) for k in
              ("traceback", "hang", "wrong exit", "silently wrong", "setup failed", "ok")}  # fmt: skip
    print("counts: " + ", ".join(f"{k} {v}" for k, v in counts.items()) + f" (of {len(rows)})")
    if a.json:
        Path(a.json).write_text(json.dumps(dict(counts=counts, cases=rows), indent=1))
    return 0 if counts["ok"] == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
