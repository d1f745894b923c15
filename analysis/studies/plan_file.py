"""A plan read from a JSON file (``--plan``): the ``srhc plan --json`` document, or a
hand-written list of domains, each checked, completed from the scenario."""

from __future__ import annotations

import json
import math

from srhc_drake.core.errors import InputError

__all__ = [
    "load_plan",
]


# ------------------------------------------------------------------ hand-written plans
def _plan_number(field: str, v, *, positive: bool) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise InputError(field, f"must be a number, got {v!r}")
    v = float(v)
    if not math.isfinite(v):
        raise InputError(field, "must be finite (no NaN or infinity)")
    if positive and v <= 0:
        raise InputError(field, f"must be positive, got {v:g}")
    return v


def load_plan(path, scenario):
    """A plan from a JSON file: the ``srhc plan --json`` document or a hand-written one with at
    least ``{"domains": [{"center": [...], "R": ..., "eps": ...}, ...]}`` (the last domain is the
    goal domain). Each domain is checked — n finite coordinates, 0 < ε < R finite — with an
    :class:`InputError` naming it (``plan.domains[3].eps``); the scenario fills in what a
    hand-written plan leaves out (start, goal, workspace, obstacles, the navigation function's k
    for the per-run verdicts)."""
    from srhc_drake.planning.domains import Plan
    from srhc_drake.scenario.model import read_text_file

    text = read_text_file(path, "--plan", limit=64 * 2**20)
    try:
        doc = json.loads(text)
    except ValueError as exc:
        raise InputError("--plan", f"not valid JSON: {exc}") from None
    except RecursionError:
        raise InputError("--plan", "JSON nested too deeply") from None
    from srhc_drake.core import limits as L

    if (
        isinstance(doc, dict)
        and isinstance(doc.get("domains"), list)
        and len(doc["domains"]) > L.MAX_DOMAINS
    ):
        raise InputError(
            "plan.domains",
            f"at most {L.MAX_DOMAINS} domains (docs/limits.md), got {len(doc['domains'])}",
        )
    if not isinstance(doc, dict):
        raise InputError("plan", "must be a JSON object with a 'domains' list")
    doms = doc.get("domains")
    if not isinstance(doms, list) or not doms:
        raise InputError("plan.domains", "must be a non-empty list of {center, R, eps}")
    n = int(scenario.n)
    for i, d in enumerate(doms):
        f = f"plan.domains[{i}]"
        if not isinstance(d, dict):
            raise InputError(f, "must be an object {center, R, eps}")
        unknown = sorted(set(d) - {"center", "R", "eps"})
        if unknown:
            raise InputError(f"{f}.{unknown[0]}", "unknown key")
        for key in ("center", "R", "eps"):
            if key not in d:
                raise InputError(f"{f}.{key}", "is missing")
        c = d["center"]
        if not isinstance(c, list) or len(c) != n:
            raise InputError(f"{f}.center", f"must have {n} numbers, got {c!r}")
        for j, x in enumerate(c):
            _plan_number(f"{f}.center[{j}]", x, positive=False)
        R = _plan_number(f"{f}.R", d["R"], positive=True)
        eps = _plan_number(f"{f}.eps", d["eps"], positive=True)
        if not eps < R:
            raise InputError(f"{f}.eps", f"must be smaller than R = {R:g}, got {eps:g}")
        # the scenario's length limits hold for a plan's domains too (docs/limits.md)
        if max(R, *(abs(float(x)) for x in c)) > L.MAX_LENGTH:
            raise InputError(f"{f}", f"|x| and R must be at most {L.MAX_LENGTH:g}")
        lo = L.MIN_RELATIVE_LENGTH * float(scenario.workspace.radius)
        if eps < lo:
            raise InputError(
                f"{f}.eps",
                f"must be at least {lo:.3g} (10⁻⁶ × the workspace radius, docs/limits.md), "
                f"got {eps:g}",
            )
    full = {"start", "goal", "goal_tolerance", "waypoints", "k", "gamma_slope", "workspace"}
    if full <= set(doc):
        try:
            return Plan.from_json_dict(doc)
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError("plan", f"cannot read the plan document: {exc}") from None
    if "k" in doc:
        k, beta = doc["k"], doc.get("beta_scale", 1.0)
        _plan_number("plan.k", k, positive=True)
        _plan_number("plan.beta_scale", beta, positive=True)
    else:
        from srhc_drake.planning.plan_selection import select_navigation

        nav, _ = select_navigation(scenario)
        k, beta = nav.k, nav.beta_scale
    centers = [d["center"] for d in doms]
    return Plan.from_json_dict(
        {
            "scenario": scenario.name,
            "start": scenario.start,
            "goal": scenario.goal,
            "goal_tolerance": scenario.goal_tolerance,
            "waypoints": [scenario.start, *centers],
            "domains": doms,
            "k": k,
            "beta_scale": beta,
            "gamma_slope": scenario.planner.gamma_slope,
            "workspace": {"center": scenario.workspace.center, "radius": scenario.workspace.radius},
            "obstacles": [{"center": o.center, "radius": o.radius} for o in scenario.obstacles],
            "seed": scenario.seed,
        }
    )
