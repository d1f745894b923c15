"""The Monte Carlo certification of a scenario (``srhc montecarlo``): one entry point,
:func:`certify`, that picks one of three study flows and returns its typed result.

* :func:`point_study` → :class:`PointStudyResult`: the point robot in continuous time. The plan
  (:func:`srhc_drake.planning.plan_selection.plan_scenario` with the scenario's seed, or a given
  plan), its conditions (:func:`srhc_drake.analysis.checks.conditions.analyze_plan`), and ``runs``
  runs per controller variant (:func:`srhc_drake.analysis.studies.montecarlo.run_study`; durable
  and distributed through :mod:`srhc_drake.analysis.studies.durable`), the bounded sweep over M.
* :func:`rate_certification` → :class:`RateStudyResult`: at a control rate, the sampled-data
  design (:func:`srhc_drake.analysis.studies.sampled.rate_study`).
* :func:`vehicle_study` → :class:`VehicleStudyResult`: the unicycle
  (:func:`srhc_drake.analysis.studies.robots.ground_robot_study`) or the quadrotor
  (:func:`srhc_drake.engine.aerial.simulate_aerial_batch` beside the point robot).

Each result has ``to_json()`` (the JSON document, keys as docs/ name them, plus ``verdict``),
``text()`` (the printed report), ``verdict`` and ``exit_status`` under the one rule of
:mod:`srhc_drake.analysis.studies.verdict`, and ``table()``: the per-run columns that ``--table``
writes (:mod:`srhc_drake.analysis.studies.run_table`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from srhc_drake.analysis.studies.verdict import StudyResult, Verdict, judge, not_live
from srhc_drake.core import variants as _variants
from srhc_drake.core.checks import integer
from srhc_drake.core.errors import InputError
from srhc_drake.core.variants import check_time_penalty_law

if TYPE_CHECKING:
    from srhc_drake.scenario import Scenario
    from srhc_drake.scenario.settings import ControlSettings

__all__ = [
    "CONTROLLERS",
    "MonteCarloOptions",
    "PointStudyResult",
    "RateStudyResult",
    "VehicleStudyResult",
    "certify",
    "point_study",
    "rate_certification",
    "vehicle_study",
]

CONTROLLERS = (*_variants.CONTROLLERS, "all")


@dataclass(frozen=True)
class MonteCarloOptions:
    """What a Monte Carlo study runs, apart from the control settings (the flags of
    ``srhc montecarlo``; ``controller`` and ``M`` as given: comma lists, None for the scenario's)."""

    runs: int = 1000
    seed: int = 0
    engine: str = "batch"
    controller: str | None = None
    M: str | None = None
    chunk: int = 2000
    progress: bool = True
    verdicts: bool = True
    domains: bool = False
    plan: str | None = None
    out: str | None = None
    resume: bool = False
    scheduler: str | None = None
    workers: int | None = None
    batch_runs: int | None = None
    png: str | None = None

    @property
    def distributed(self) -> bool:
        return self.scheduler is not None or self.workers is not None


# ------------------------------------------------------------------ the entry point
def certify(
    scenario: Scenario, settings: ControlSettings, options: MonteCarloOptions
) -> PointStudyResult | RateStudyResult | VehicleStudyResult:
    """The study of ``srhc montecarlo`` (module docstring) for ``scenario`` under the resolved
    control ``settings`` (:class:`srhc_drake.scenario.settings.ControlSettings`); the options are
    checked first, and a flag that does not act in the chosen mode is refused."""
    from srhc_drake.core import limits as L
    from srhc_drake.planning.sensing import refuse_sensing

    o = options
    integer("--runs", o.runs)
    integer("--seed", o.seed, minimum=0)
    integer("--chunk", o.chunk)
    if o.workers is not None:
        integer("--workers", o.workers)
    L.check_int("--runs", o.runs, 1, 10**12)
    if o.workers is not None:
        import os

        cap = 4 * (os.cpu_count() or 1)
        L.check_int("--workers", o.workers, 1, cap, "4 processes per core of this machine")
    L.check_memory(
        "--runs", L.STUDY_BYTES_PER_RUN * o.runs,
        f"{o.runs} runs ({L.STUDY_BYTES_PER_RUN} B of records per run)",
    )  # fmt: skip
    if o.engine == "drake" and o.seed + o.runs - 1 > L.MAX_SEED:
        raise InputError("--runs", f"Drake run i uses seed + i, which must stay ≤ {L.MAX_SEED}")
    if o.resume and not o.out:
        raise InputError("--resume", "needs --out DIR, the directory of the study to continue")
    if o.distributed and o.engine != "batch":
        raise InputError("--scheduler", "distributed studies use the batch engine")
    scenario = settings.apply(scenario)
    refuse_sensing(scenario, "srhc montecarlo")
    if settings.rate_hz is not None:  # sampled: the worst-case work, before planning (limits.md)
        L.check_study_periods("--runs", o.runs, settings.rate_hz, settings.design_t_max)
    if settings.robot != "point":
        return vehicle_study(scenario, settings, o)
    if o.batch_runs is not None:
        raise InputError("--batch-runs", "only with --robot unicycle --engine drake")
    if settings.sampled:
        if o.engine != "batch" or o.out or o.distributed or o.plan:
            raise InputError(
                "--rate", "the sampled-data study runs the batch engine, in one process"
            )
        for name, value in (("--controller", o.controller), ("--M", o.M)):
            if value is not None:
                raise InputError(name, "at a rate the controller is the sampled-data design's")
        return rate_certification(scenario, settings, o)
    return point_study(scenario, o)


# ------------------------------------------------------------------ the point robot
def _controllers(text, scenario) -> list[str]:
    from srhc_drake.analysis.studies.montecarlo import variants_for

    if text is None:
        return [scenario.check_controller(None)]
    names = [t.strip() for t in str(text).split(",") if t.strip()]
    if not names:
        raise InputError("--controller", "needs a variant name")
    out = []
    for name in names:
        if name not in CONTROLLERS:
            raise InputError("--controller", f"unknown variant {name!r}; use one of {CONTROLLERS}")
        vs = variants_for(scenario) if name == "all" else [scenario.check_controller(name)]
        out += [v for v in vs if v not in out]
    return out


def _penalties(text, scenario) -> list[float]:
    if text is None:
        return [float(scenario.controller.M)]
    out = []
    for t in str(text).split(","):
        try:
            m = float(t)
        except ValueError:
            raise InputError("--M", f"must be numbers separated by commas, got {text!r}") from None
        if not (math.isfinite(m) and m > 0):
            raise InputError("--M", f"penalties must be positive, got {m}")
        if m > 700:
            raise InputError("--M", f"penalties must be at most 700 (e^(−M) underflows), got {m:g}")
        out.append(m)
    if len(out) > 100:
        raise InputError("--M", f"at most 100 penalties in a sweep, got {len(out)}")
    return out


@dataclass
class PointStudyResult(StudyResult):
    """The point robot's study: ``studies`` (one
    :class:`~srhc_drake.analysis.studies.montecarlo.VariantStudy` per variant and M), the plan's
    conditions ``report``."""

    studies: list = field(default_factory=list)
    report: Any = None

    @property
    def verdict(self) -> Verdict:
        v = Verdict(() if self.report.holds else ("the plan's conditions do not all hold",))
        for s in self.studies:
            bounded = s.variant == "bounded"
            checked = s.verdicts.get("checked") and s.verdicts.get("all_hold") is not None
            v += judge(
                s.label,
                runs=s.runs,
                collisions=s.collisions,
                timeouts=s.timeouts,
                outer_exits=s.outer_exits,
                outer_exits_fail=not bounded,
                # the bounded law's outer exits fail (7) by design: its verdicts are reported only
                verdict_failures=(s.runs - s.verdicts["all_hold"]) if checked and not bounded
                else None,
            )  # fmt: skip
        return v

    def table(self) -> dict:
        """The per-run columns of every variant, one row per run
        (:func:`srhc_drake.analysis.studies.run_table.study_columns`)."""
        from srhc_drake.analysis.studies.run_table import study_columns

        return study_columns(self.studies)


def _open_out(o: MonteCarloOptions, scenario, plan, variants, Ms):
    """Create (or, with --resume, check) the manifest of the whole study in --out DIR; the
    returned store holds the directory's lock until it is closed."""
    from srhc_drake.analysis.studies import chunk_store as cs

    return cs.ChunkStore(
        o.out,
        {
            "format": cs.FORMAT,
            "scenario": scenario.name,
            "scenario_hash": cs.scenario_hash(scenario),
            "plan_hash": cs.plan_hash(plan),
            # the parts by name, so that a refused resume names what differs (plan.obstacles)
            "plan_parts": cs.plan_parts(plan),
            "controllers": variants,
            "M": Ms if "bounded" in variants else None,
            "seed": o.seed,
            "runs": o.runs,
            "engine": o.engine,
            "verdicts": o.verdicts,
        },
        resume=o.resume,
    )


def _durable(o: MonteCarloOptions, scenario, plan, variants, Ms, kw):
    """The studies through srhc_drake.analysis.studies.durable: chunks streamed to
    ``--out DIR/<variant>`` (with ``--resume``), on a Dask cluster with ``--scheduler`` /
    ``--workers``."""
    from srhc_drake.analysis.studies import chunk_store as cs
    from srhc_drake.analysis.studies import durable as st
    from srhc_drake.analysis.studies import executors

    jobs = [("bounded", m) for m in Ms] if "bounded" in variants else []
    jobs = [(v, None) for v in variants if v != "bounded"] + jobs
    jobs.sort(key=lambda j: variants.index(j[0]))
    out = Path(o.out) if o.out else None
    studies, sweep = [], []
    with executors.make_executor(o.scheduler, o.workers) as ex:
        for v, m in jobs:
            label = v if m is None else f"bounded-M{m:g}"
            s = st.run_durable_study(
                scenario, plan, v, out=None if out is None else out / label,
                resume=o.resume and out is not None and (out / label / cs.MANIFEST).exists(),
                executor=ex, M=m, **kw,
            )  # fmt: skip
            studies.append(s)
            if v == "bounded":
                sweep.append(s)
    return studies, sweep


def point_study(scenario, o: MonteCarloOptions) -> PointStudyResult:
    """The point robot's study in continuous time (module docstring)."""
    from srhc_drake.analysis.checks.conditions import analyze_plan
    from srhc_drake.analysis.statistics import json_value
    from srhc_drake.analysis.studies import montecarlo as mc
    from srhc_drake.core import limits as L
    from srhc_drake.planning.plan_selection import plan_scenario

    variants = _controllers(o.controller, scenario)
    if scenario.controller.time_penalty > 0 and "paper" in variants:
        if o.controller is not None and "all" not in str(o.controller):
            check_time_penalty_law("paper", scenario.controller.time_penalty, "--time-penalty")
        variants = [v for v in variants if v != "paper"]
    Ms = _penalties(o.M, scenario)
    L.check_memory(
        "--chunk", L.CHUNK_BYTES_PER_SEGMENT * min(o.chunk, o.runs) * 64,
        f"chunks of {o.chunk} runs (of up to 64 segments, {L.CHUNK_BYTES_PER_SEGMENT} B each)",
    )  # fmt: skip
    if o.plan:
        from srhc_drake.analysis.studies.plan_file import load_plan

        plan = load_plan(o.plan, scenario)
    else:
        plan = plan_scenario(scenario)
    top = _open_out(o, scenario, plan, variants, Ms) if o.out else None
    try:
        report = analyze_plan(scenario, plan)
        lines = [
            f"scenario {scenario.name}: {len(plan.domains)} domains, k = {plan.k:g}; "
            f"plan conditions {'all hold' if report.holds else 'DO NOT all hold'}"
        ]
        if not report.holds:
            lines.append(report.table())
        kw: dict[str, Any] = dict(runs=o.runs, seed=o.seed, engine=o.engine, chunk=o.chunk,
                  progress=o.progress, verdicts=o.verdicts)  # fmt: skip
        studies, sweep = [], []
        if o.out or o.distributed:
            studies, sweep = _durable(o, scenario, plan, variants, Ms, kw)
        else:
            for v in variants:
                if v == "bounded":
                    sweep = mc.bounded_sweep(scenario, plan, Ms, **kw)
                    studies += sweep
                else:
                    studies.append(mc.run_study(scenario, plan, v, **kw))
    finally:
        if top is not None:
            top.close()
    lines.append(mc.format_table(studies))
    if o.domains:
        for s in studies:
            lines += ["", mc.format_domains(s)]
    by = {s.label: s for s in studies}
    paper_vs_exact = (
        mc.compare(by["exact"], by["paper"]) if "exact" in by and "paper" in by else None
    )
    if paper_vs_exact:
        a, e = paper_vs_exact["arrival_time"], paper_vs_exact["energy"]
        lines.append(
            f"\npaper − exact: arrival time {a['difference']:+.3f} ± {a['se']:.3f} s "
            f"(×{a['ratio']:.3f}), energy {e['difference']:+.3f} ± {e['se']:.3f} (×{e['ratio']:.3f})"
        )
    rows = mc.sweep_table(sweep) if sweep else []
    if rows:
        lines.append("\nbounded inputs (Section VI): " + sweep[0].bounded["recovery"])
        lines.append(mc.format_sweep(rows))
    figures = []
    if o.png:
        from srhc_drake.analysis.figures import save_all

        figures = save_all(o.png, scenario, plan, studies, rows)
        lines.append("figures: " + ", ".join(figures))
    doc = {
        "scenario": scenario.name,
        "engine": o.engine,
        "seed": o.seed,
        "runs": o.runs,
        "controllers": variants,
        "M": Ms,
        "plan": {
            "domains": [d.to_dict() for d in plan.domains],
            "k": plan.k,
            "seed": plan.seed,
            "conditions": report.to_dict(),
        },
        "table": json_value([s.row() for s in studies]),
        "studies": {s.label: s.to_dict() for s in studies},
        "paper_vs_exact": paper_vs_exact,
        "bounded_sweep": rows,
        "figures": figures,
    }
    return PointStudyResult(doc=doc, lines=lines, studies=studies, report=report)


# ------------------------------------------------------------------ at a control rate
@dataclass
class RateStudyResult(StudyResult):
    """The sampled-data study at one rate (``doc``: the document of
    :func:`srhc_drake.analysis.studies.sampled.rate_study`)."""

    @property
    def verdict(self) -> Verdict:
        s = self.doc["sampled"]
        v = s["verdicts"]
        return (
            judge(
                "design",
                runs=s["runs"],
                collisions=s["collisions"],
                timeouts=s.get("timeouts", 0),
                certificate=bool(self.doc["certificate"]["holds"]),
            )
            + _verdict_fails("design", v)
            + not_live("design", self.doc["design"])
        )

    columns: dict | None = None

    def table(self) -> dict:
        """One row per run of the design and of the naive law at the rate, path i of the stream
        ``seed`` (:func:`srhc_drake.analysis.studies.run_table.sampled_columns`); empty when the
        study kept none."""
        return {} if self.columns is None else self.columns


def _verdict_fails(label: str, v: dict) -> Verdict:
    """The per-run verdicts of a sampled study (``sampled_verdicts``): the runs that fail a check
    other than by a time-out (a time-out is judged as one)."""
    fails = {k: m for k, m in v.get("fails", {}).items() if m}
    if not fails:
        return Verdict()
    what = ", ".join(f"{k} {m}" for k, m in fails.items())
    return Verdict((f"{label}: per-run verdicts fail ({what} of {v['runs']} runs)",))


def rate_certification(scenario, settings, o: MonteCarloOptions) -> RateStudyResult:
    """``srhc montecarlo --rate``: the sampled-data study of
    :func:`srhc_drake.analysis.studies.sampled.rate_study` at ``settings.rate_hz`` with the
    design bound ``settings.design_u_max``."""
    from srhc_drake.analysis.studies.sampled import rate_study, risk_lines

    rate, u_max = settings.rate_hz, settings.design_u_max
    records: dict = {}
    doc = rate_study(scenario, rate, u_max, runs=o.runs, seed=o.seed,
                     t_max=settings.design_t_max, risk=settings.risk, records=records)  # fmt: skip
    s, d = doc["sampled"], doc["design"]
    lines = [
        f"scenario {scenario.name} at {rate:g} Hz, u_max = {u_max:g}: {len(d['domains'])} domains, "
        f"buffer {d['buffer']:.3f}, shell {d['shell']:.3f}, proven bound {d['risk_bound']:.3g} "
        f"per run ({d['periods']} periods × {d['step_risk']:.3g})"
        + ("" if d["feasible"] else f" — the target {d['risk_target']:g} does not fit")
    ]
    rows = [("design", s)] + ([("naive", doc["naive"])] if "naive" in doc else [])
    lines.append(
        f"{'':8} {'runs':>6} {'collisions':>10} {'CP upper':>9} {'outer':>7} {'recov.':>7} "
        f"{'lost':>6} {'uncov.':>6} {'arrival [s]':>14} {'energy':>14} {'max |u|':>9}"
    )
    for name, r in rows:
        lines.append(
            f"{name:8} {r['runs']:>6} {r['collisions']:>10} {r['collision_upper95']:>9.2g} "
            f"{r['outer_exits']['p']:>7.3f} {r['recoveries']['p']:>7.3f} {r['lost']['p']:>6.3f} "
            f"{r['uncovered']['p']:>6.3f} {r['arrival_time']['mean']:>8.3f} ± "
            f"{r['arrival_time']['se']:.3f} {r['energy']['mean']:>8.3f} ± "
            f"{r['energy']['se']:.3f} {r['u_peak']:>9.3g}"
        )
    ce = doc["continuous_exact"]
    lines.append(f"continuous exact law: arrival {ce['arrival_time']['mean']:.3f} ± "
                 f"{ce['arrival_time']['se']:.3f} s, energy {ce['energy']['mean']:.3f}")  # fmt: skip
    lines += list(risk_lines(s["risk_statement"]))
    un = d.get("unconditional")
    if un and not un.get("computed", True):  # a World design: no radial chain
        lines.append(f"unconditional (a priori): {un['reason']}")
    elif un:  # the a-priori bound of the radial chain (docs/sampled_data.md §8)
        q = float(d.get("time_penalty", 0.0))
        qs = f", time penalty q = {q:g}" if q else ""
        lines.append(
            f"unconditional (a priori, no coverage condition{qs}): "
            f"P(collision) ≤ B = {un['B']:.3g}, P(time-out) ≤ {un['timeout']:.3g}, "
            f"E[arrival] ≤ {un['mean_arrival_bound']:.3g} s"
        )
    c19 = doc["certificate"]["conditions"].get("(19s)", {})
    v = s["verdicts"]
    lines.append(
        f"certificate of the design's plan: {'holds' if doc['certificate']['holds'] else 'FAILS'} "
        f"((19s) margin {c19.get('margin')}); per-run checks (sampled): {v['all_hold']}/{v['runs']} "
        "runs pass all" + "".join(f", {k} fails in {m}" for k, m in v["fails"].items() if m)
    )
    from srhc_drake.analysis.studies.run_table import concat_columns, sampled_columns

    columns = concat_columns(sampled_columns(k, r, o.seed) for k, r in records.items())
    return RateStudyResult(doc=doc, lines=lines, columns=columns)


# ------------------------------------------------------------------ vehicles
@dataclass
class VehicleStudyResult(StudyResult):
    """A vehicle's study (``doc``: the unicycle's of ``ground_robot_study`` or the quadrotor's);
    judged on the vehicle's runs, the point robot beside it is a reference."""

    robot: str = "unicycle"

    @property
    def verdict(self) -> Verdict:
        d = self.doc
        if self.robot == "quadrotor":
            q = d["quadrotor"]
            return judge("quadrotor", runs=q["runs"], collisions=q["collisions"],
                         timeouts=q["timeouts"],
                         short_of_goal=q["runs"] - q["goal"] - q["timeouts"])  # fmt: skip
        if self.robot == "custom":
            r = d["vehicle"]
            t = r.get("terminations", {})
            return judge("vehicle", runs=r["runs"], collisions=r["collisions"],
                         timeouts=t.get("timeout", 0), outer_exits=t.get("outer", 0),
                         outer_exits_fail=d.get("controller") != "bounded")  # fmt: skip
        b = d["batch_vehicle"]
        v = judge("look-ahead point, batch", runs=b["runs"], collisions=b["collisions"],
                  timeouts=b["timeouts"],
                  # at a rate an outer crossing is a recovery; in continuous time (7) fails
                  outer_exits=b["outer_exits"], outer_exits_fail="design_vehicle" not in d)  # fmt: skip
        if "drake_vehicle" in d:
            r = d["drake_vehicle"]
            v += judge("Drake vehicle", runs=r["runs"], collisions=r["body_collisions"],
                       timeouts=r["runs"] - r["goal"])  # fmt: skip
        return v

    def to_json(self) -> dict:
        from srhc_drake.analysis.studies.robots import public

        return public(super().to_json())

    def table(self) -> dict:
        """One row per run of every group of the study (the ``_runs`` / ``_records`` the
        summaries keep: :mod:`srhc_drake.analysis.studies.run_table`), labelled in ``variant``:
        ``vehicle_batch``, ``point_batch``, ``vehicle_drake`` (the unicycle); ``quadrotor``,
        ``point`` (the quadrotor's study); ``vehicle``, ``point_robot`` (a user's vehicle)."""
        from srhc_drake.analysis.studies import run_table as rt

        d = self.doc
        if self.robot == "custom":
            return rt.concat_columns(
                rt.record_columns(k, d[k]["_records"]) for k in ("vehicle", "point_robot") if k in d
            )
        keys = ("quadrotor", "point_robot") if self.robot == "quadrotor" else (
            "batch_vehicle", "batch_point", "drake_vehicle")  # fmt: skip
        return rt.concat_columns(d[k]["_runs"] for k in keys if k in d)


def vehicle_study(scenario, settings, o: MonteCarloOptions) -> VehicleStudyResult:
    """``srhc montecarlo --robot unicycle | quadrotor`` (module docstring)."""
    from srhc_drake.diagrams.robots import robot_from_settings

    robot = robot_from_settings(scenario, settings)
    if o.out or o.plan or o.distributed:
        raise InputError("--robot", "the vehicle study runs in one process, without --out/--plan")
    if robot.name == "quadrotor":
        return _quadrotor(settings, robot, o)
    if robot.name == "custom":
        return _user_vehicle(settings, robot, o)
    return _unicycle(scenario, settings, robot, o)


def _user_vehicle(settings, robot, o: MonteCarloOptions) -> VehicleStudyResult:
    """``--robot module:factory --engine drake``: ``--runs`` Drake runs of the user's plant
    beside the point robot on the same seeds
    (:func:`srhc_drake.analysis.studies.user_vehicle.user_vehicle_study`)."""
    from srhc_drake.analysis.studies.user_vehicle import user_vehicle_study

    if o.engine != "drake":
        raise InputError("--engine", "a user's vehicle is a Drake system: use --engine drake")
    settings.refuse("rate_hz", "u_max", "risk", "t_max",
                    why="a user's vehicle runs in continuous time here")  # fmt: skip
    if settings.sampled:
        raise InputError("--rate", "a user's vehicle runs in continuous time here")
    for name, value in (("--batch-runs", o.batch_runs), ("--M", o.M)):
        if value is not None:
            raise InputError(name, "not an option of a user's vehicle study")
    ctl = o.controller
    if ctl is not None and ("," in ctl or ctl == "all"):
        raise InputError("--controller", "a user's vehicle study runs one variant")
    st = user_vehicle_study(robot.world, robot.params, runs=integer("--runs", o.runs),
                            seed=o.seed, controller=ctl)  # fmt: skip
    lines = []
    for name in ("vehicle", "point_robot"):
        r = st[name]
        at = r["arrival_time"]
        lines.append(
            f"{name:<12} {r['runs']} Drake runs ({st['controller']}): arrived {r['arrived']}, "
            f"collisions {r['collisions']}, arrival "
            + (f"{at['mean']:.3f} ± {at['se']:.3f} s" if at else "-")
            + f", min clearance {r['min_clearance']:.3g}"
        )
    return VehicleStudyResult(doc=st, lines=lines, robot="custom")


def _quadrotor(settings, robot, o: MonteCarloOptions) -> VehicleStudyResult:
    """``--runs`` paths of :func:`srhc_drake.engine.aerial.simulate_aerial_batch` (the Drake
    diagram's quadrotor, velocity loop ``--q-v``, wind ``--wind-sigma``, in the world inflated by
    the footprint margin; law ``--controller``, default bounded, whose outer exits are recovered by
    a replan; the setup of ``srhc run``: each domain's penalty capped so that ‖u‖ ≤ 4 m/s, the
    plan's 0.2 m clearance margin and the lag-tolerant recovery, ``Robot.plan_source``) until the
    goal or ``--t-max``, and the point robot on the same noise
    (``srhc_drake.analysis.studies.aerial.batch_summary``)."""
    from srhc_drake.analysis.studies.aerial import batch_summary
    from srhc_drake.core import limits as L
    from srhc_drake.core.checks import positive
    from srhc_drake.engine.aerial import simulate_aerial_batch
    from srhc_drake.scenario.settings import DESIGN_T_MAX

    if o.engine != "batch":
        raise InputError(
            "--engine", "the quadrotor's study runs on the batch simulator (python -m "
            "srhc_drake.analysis.studies.aerial for Drake runs beside it)"
        )  # fmt: skip
    settings.refuse("rate_hz", "u_max", "risk",
                    why="not a quadrotor option (its law runs in continuous time)")  # fmt: skip
    if o.batch_runs is not None:
        raise InputError("--batch-runs", "not a quadrotor option (its law runs in continuous time)")
    veh = robot.params
    if not (math.isfinite(veh.q_v) and veh.q_v > 0):
        raise InputError("--q-v", f"must be a positive number, got {veh.q_v:g}")
    if not (math.isfinite(veh.wind_sigma) and veh.wind_sigma >= 0):
        raise InputError("--wind-sigma", f"must be a non-negative number, got {veh.wind_sigma:g}")
    runs = integer("--runs", o.runs)
    # two simulations of the runs' records (events 64 × 9 B, state and counters): ≤ 2 kB a run
    L.check_memory("--runs", 4096 * runs, f"{runs} quadrotor and point runs (≤ 4 kB each)")
    t_max = positive("--t-max", DESIGN_T_MAX if settings.t_max is None else settings.t_max)
    M = None if o.M is None else positive("--M", o.M)
    world = robot.world
    variant = o.controller or "bounded"
    if variant not in ("exact", "paper", "bounded"):
        raise InputError(
            "--controller", f"the quadrotor flies exact, paper or bounded, not {variant!r}"
        )
    # the setup srhc run flies (docs/robots.md, "Vehicles that lag"): the plan with the 0.2 m
    # margin and the lag-tolerant recovery, the bounded law capped at ‖u‖ ≤ QUADROTOR_U_MAX
    rh = robot.plan_source()
    kw: dict[str, Any] = dict(variant=variant, M=M, t_max=t_max, planner=rh,
                              u_max=robot.law_bound(variant))  # fmt: skip
    b = simulate_aerial_batch(world, runs, o.seed, q_v=veh.q_v, wind_sigma=veh.wind_sigma, **kw)
    pb = simulate_aerial_batch(world, runs, o.seed, vehicle="point", **kw)
    doc = {
        "scenario": robot.scenario.name,
        "robot": "quadrotor",
        "robot_params": {
            "q_v": veh.q_v,
            "wind_sigma": veh.wind_sigma,
            "v_error_max": b.meta["v_error_max"],
            "bandwidth": b.meta["bandwidth"],
        },
        "footprint_margin": robot.scenario.workspace.radius - world.workspace.radius,
        "controller": variant,
        "M": b.meta["M"],
        "u_max": b.meta["u_max"],
        "clearance_margin": rh.settings.clearance_margin,
        "seed": int(o.seed),
        "t_max": t_max,
        "quadrotor": batch_summary(b),
        "point_robot": batch_summary(pb),
    }
    lines = [f"quadrotor on {doc['scenario']} ({variant} law, q_v = {veh.q_v:g}: bandwidth "
             f"{b.meta['bandwidth']:.3g} 1/s, σ_w = {veh.wind_sigma:g}), t_max = {t_max:g} s"]  # fmt: skip
    for name in ("quadrotor", "point_robot"):
        r = doc[name]
        lo, hi = r["collision_ci"]
        lines.append(
            f"  {name:<12} {r['runs']} runs, collisions {r['collisions']} [{lo:.2g}, {hi:.2g}], "
            f"outer exits {r['outer_exits']} ({r['recoveries_per_run']:.2f} recoveries per run, "
            f"{r['failed_recoveries']} failed), lost {r['lost_control']}, goal {r['goal']}, "
            f"time-outs {r['timeouts']}, arrival {r['arrival_mean']:.3f} s, "
            f"energy {r['energy_mean']:.3g}"
        )
    return VehicleStudyResult(doc=doc, lines=lines, robot="quadrotor")


def _unicycle(scenario, settings, robot, o: MonteCarloOptions) -> VehicleStudyResult:
    """:func:`srhc_drake.analysis.studies.robots.ground_robot_study` — the batch engine on the
    look-ahead point in the inflated world beside the point robot, and with ``--engine drake``
    also ``--runs`` Drake runs of the full vehicle (against ``--batch-runs`` batch paths, default
    10 × as many, at most 10⁴) with the KS comparison. With a rate the sampled-data design
    bounded by the robot's speed bound (``--u-max`` caps it)."""
    from srhc_drake.analysis.studies.robots import ground_robot_study, plot_study

    rate = settings.rate_hz
    if rate is None:
        settings.refuse("u_max", "risk", why="acts on the sampled-data design only: give --rate")
    u_max = None if settings.u_max is None else robot.input_bound(float(settings.u_max))
    drake = o.runs if o.engine == "drake" else 0
    batch = min(10 * o.runs, 10_000) if drake else o.runs
    if o.batch_runs is not None:
        if not drake:
            raise InputError("--batch-runs", "only with --engine drake (else --runs is the batch)")
        batch = integer("--batch-runs", o.batch_runs)
    t_max = settings.design_t_max if rate is not None else settings.t_max
    st = ground_robot_study(
        scenario, robot.params, runs=batch, seed=o.seed, drake_runs=drake,
        rate_hz=rate, u_max=u_max, t_max=t_max,
    )  # fmt: skip
    v, p = st["batch_vehicle"], st["batch_point"]
    lines = [f"unicycle on {scenario.name} (ℓ + r_b = {st['params']['footprint_margin']:g} m)"
             + (f" at {rate:g} Hz, ‖u‖ ≤ {st['design_vehicle']['u_max']:g}" if rate else "")]  # fmt: skip
    for name, r, design in (
        ("look-ahead point, batch", v, "design_vehicle"),
        ("point robot, batch", p, "design_point"),
    ):
        lo, hi = r["collision_ci"]
        lines.append(
            f"  {name:<26} {r['runs']} runs, collisions {r['collisions']} [{lo:.2g}, {hi:.2g}],"
            f" outer exits {r['outer_exits']}, time-outs {r['timeouts']}, "
            f"arrival {r['arrival_mean']:.3f} s"
        )
        if "risk_statement" in r:
            led = r["risk_statement"]["ledger"]
            lines.append(
                f"  {'':<26} runs with an uncovered sample {r['uncovered']}, collisions in "
                f"covered runs {r['collisions_covered']} (bound {st[design]['risk_bound']:.2g} "
                f"per run), ledger {led['mean']:.2g} ± {led['se']:.1g}, stated P(collision) ≤ "
                f"{r['risk_statement']['collision_upper']:.2g}"
            )
    lines.append(f"  arrival ratio {st['arrival_ratio']:.3f}")
    if "drake_vehicle" in st:
        d = st["drake_vehicle"]
        ag = st.get("agreement_arrival") or {}
        lines.append(
            f"  Drake vehicle {d['runs']} runs, body collisions {d['body_collisions']}, arrival "
            f"{d['arrival_mean']:.3f} s, KS p = {ag.get('ks_pvalue', float('nan')):.3g}"
        )
    if o.png:
        plot_study(st, Path(o.png) / "robots.png")
    return VehicleStudyResult(doc=st, lines=lines, robot="unicycle")
