"""The sampled-data design in a :class:`~srhc_drake.world.World` of any shapes (issue 23 item 6).

The design of :mod:`srhc_drake.sampled.design` with the world's certified clearance in place of
the ball distances; every number is the one of docs/sampled_data.md:

* Δ = 1/rate, v = u_max (zero drift), K = ⌈t_max/Δ⌉, the shell
  w = vΔ + max(2s√(nΔ), s² ln(10²)/(2 u_max)) (``design.shell_default``);
* the buffers: the smallest δ with J · halfspace_passage(δ) ≤ ½ risk/K (J the world's obstacles,
  each convex: from a sample at distance ≥ δ of a convex set, the set lies beyond a half-plane at
  distance ≥ δ, so the Bachelier–Lévy bound of the ball scenes holds unchanged), and the
  smallest δ_W with ball_exit_bound(δ_W) ≤ ½ risk/K (the workspace boundary, any shape: the
  path must move δ_W from the sample to reach it). With sensing (radius ρ > 0) δ is the
  smallest with ball_exit_bound(δ) ≤ ½ risk/K (one term for every obstacle, known or not);
* the plan (given: the caller plans in the world padded by the footprint and δ + w) is checked
  against the world's certified clearance parts: for every domain

      R_i + w + δ   + ρ_f ≤ gap_O(x_i) − ε_c,     R_i + w + δ_W + ρ_f ≤ gap_W(x_i) − ε_c,

  (ρ_f the footprint radius, ε_c the clearance's error bound; a map world, whose clearance
  to the occupied, unknown and outside cells is one number, takes it for both gaps), so a sample anywhere in the
  recovery ball B̄(x_i, R_i + w) keeps δ from every obstacle inflated by the footprint and δ_W
  from the workspace boundary shrunk by it: the per-period bound ``step_risk`` =
  period_risk(J × δ, δ_W) and ``risk_bound`` = min(1, K · step_risk) hold as in the ball scenes
  (for P(collision and every sample covered); the engine reports the runs with an uncovered
  sample);
* per domain the law: with ``time_penalty`` q = 0 the bounded law's M_i with sup‖u_M‖ = u_max
  and the shell rate λ_i (``design.domain_laws``); with q > 0 the time-penalised exact law
  u = a ∇ log ψ, (L − q)ψ = 0 (docs/time_penalty.md, its law table ``time_penalty.penalised_tables``)
  saturated at u_max (the design's own command,
  :func:`srhc_drake.sampled.commands.sampled_control_row_q`, on law tables built with M = 0, the
  exact law; the tables are the design's ``law_tables``), M_i = 0 in ``law_params`` and λ_i of
  the pull u_max (``shell_drift_rate(R_i, u_max)``). The risk bounds above hold for *any* held command with ‖u‖ ≤ u_max, so they are unchanged; the law only sets
  how fast the runs arrive (the bounded law without a time penalty crosses a BARN world in
  minutes: s = 0.1 diffuses slowly, and every run of BARN world 0 at 100 Hz timed out at 100 s).

:func:`rate_buffers` gives (w, δ, δ_W) of a rate alone, so a planner can pad the world before it
plans; :func:`design_for_world` builds the :class:`~srhc_drake.sampled.design.SampledDesign`.
:func:`design_at_rate` is the design of a *scenario* at a rate (what ``srhc plan / run /
montecarlo --rate HZ --u-max U`` call): a world scenario (shapes, scene file, map) is padded by
p = max(δ + w, δ_W + w) (``Scenario.inflated(p)``: its clearance is the world's less p, on top
of the scenario's own ``world.pad`` footprint), planned there with the geodesic planner
(``plan_selection.plan_scenario``: R_i + margin ≤ ĉ(x_i) − p) and then :func:`design_for_world`
with the scenario's σ = s·I, t_max, risk and time penalty; the design's ``plan`` is that Plan and
its ``world_shapes`` the true world, which the batch engine checks the collisions against. A
ball scenario gets :func:`srhc_drake.sampled.design.design_for_rate`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

import numpy as np
import numpy.typing as npt

from srhc_drake.core.checks import positive
from srhc_drake.core.errors import InputError, PlanningError
from srhc_drake.sampled import design as sd

if TYPE_CHECKING:
    from srhc_drake.core.geometry import Domain
    from srhc_drake.planning.plan import Plan
    from srhc_drake.planning.sensing import SensingPlan
    from srhc_drake.scenario.model import Scenario
    from srhc_drake.world.clearance import World

__all__ = [
    "WorldPlan",
    "rate_buffers",
    "design_for_world",
    "design_at_rate",
    "world_design_dict",
]


@dataclass(frozen=True)
class WorldPlan:
    """The domains of a plan in a World, with its start (what ``SampledDesign.plan`` reads)."""

    domains: tuple
    start: np.ndarray
    n: int


def _rate(world, rate_hz, u_max, s, t_max, sensing) -> sd.RateSetup:
    rate_hz = positive("rate_hz", rate_hz)
    u_max = positive("u_max", u_max)
    s = positive("s", s)
    T = positive("t_max", t_max)
    dt = 1.0 / rate_hz
    return sd.RateSetup(
        rate_hz=rate_hz, u_max=u_max, dt=dt, T=T, K=int(math.ceil(T / dt - 1e-9)),
        n=int(world.dim), s=float(s), s2=float(s) ** 2, b=0.0, J=len(world.obstacles),
        rho=float(sensing),
    )  # fmt: skip


def rate_buffers(
    world: World,
    *,
    rate_hz: float,
    u_max: float,
    s: float,
    t_max: float,
    risk: float = 1e-3,
    sensing: float = 0.0,
    shell: float | None = None,
) -> dict:
    """The shell w and the buffers δ (obstacles), δ_W (workspace) of the design at this rate
    (module docstring), with K and the pads δ + w, δ_W + w the plan must keep beyond its outer
    spheres (besides the footprint)."""
    c = _rate(world, rate_hz, u_max, s, t_max, sensing)
    risk = positive("risk", risk)
    w = sd.shell_default(c) if shell is None else float(shell)
    if not (math.isfinite(w) and w >= 0):
        raise InputError("shell", f"must be a non-negative number, got {shell}")
    delta, delta_w = sd.design_buffers(c, 0.5 * risk / c.K)
    return {
        "rate_hz": c.rate_hz,
        "period": c.dt,
        "periods": c.K,
        "shell": float(w),
        "buffer": float(delta),
        "buffer_workspace": float(delta_w),
        "pad_obstacles": float(delta + w),
        "pad_workspace": float(delta_w + w),
    }


def design_for_world(
    world: World,
    domains: Sequence[Domain],
    start: npt.ArrayLike,
    *,
    rate_hz: float,
    u_max: float,
    s: float,
    t_max: float,
    risk: float = 1e-3,
    footprint: float = 0.0,
    sensing: float = 0.0,
    shell: float | None = None,
    name: str = "world",
    time_penalty: float = 0.0,
) -> sd.SampledDesign:
    """The :class:`~srhc_drake.sampled.design.SampledDesign` of ``domains`` (planned in
    ``world``, from ``start``) at ``rate_hz`` with ‖u‖ ≤ ``u_max``, σ = s·I, zero drift and a disc
    ``footprint``: the buffers of :func:`rate_buffers`, the plan checked against the world's
    clearance parts (PlanningError naming the first domain that does not keep them), the laws
    (module docstring). With ``time_penalty`` q > 0 the law tables are in
    ``design.law_tables`` (exact, M = 0) and ``design.time_penalty`` is q."""
    c = _rate(world, rate_hz, u_max, s, t_max, sensing)
    b = rate_buffers(
        world, rate_hz=rate_hz, u_max=u_max, s=s, t_max=t_max, risk=risk, sensing=sensing,
        shell=shell,
    )  # fmt: skip
    w, delta, delta_w = b["shell"], b["buffer"], b["buffer_workspace"]
    fp = float(footprint)
    if not (math.isfinite(fp) and fp >= 0):
        raise InputError("footprint", f"must be a number >= 0, got {footprint!r}")
    doms = tuple(domains)
    if not doms:
        raise InputError("domains", "the plan has no domain")
    C = np.array([d.center for d in doms], float)
    Rr = np.array([d.R for d in doms], float)
    if hasattr(world, "clearance_parts"):
        go, gw, _ = world.clearance_parts(C)
    else:  # a map world: one clearance to the occupied, unknown and outside cells, kept by both
        go = gw = np.asarray(world.clearance(C), float)
    err = float(world.error_bound_at(C).max())
    need_o = Rr + w + delta + fp
    need_w = Rr + w + delta_w + fp
    bad = np.flatnonzero((need_o > go - err) | (need_w > gw - err))
    if bad.size:
        i = int(bad[0])
        raise PlanningError(
            f"at {c.rate_hz:g} Hz domain {i + 1} keeps {min(go[i], gw[i]) - Rr[i] - fp:.3g} m "
            f"beyond its outer sphere (footprint {fp:g} m aside); the design needs "
            f"w + δ = {w + delta:.3g} (shell {w:.3g}, buffer {delta:.3g}) from the obstacles and "
            f"w + δ_W = {w + delta_w:.3g} from the workspace boundary",
            condition="(14)",
        )
    plan = WorldPlan(domains=doms, start=np.asarray(start, float), n=c.n)
    step = sd.step_risk(c, delta, delta_w)
    bound = float(min(1.0, c.K * step))
    q = float(time_penalty)
    if not (math.isfinite(q) and q >= 0):
        raise InputError("time_penalty", f"must be a number >= 0, got {time_penalty!r}")
    tables = None
    if q > 0:
        from srhc_drake.exitlaw.time_penalty import penalised_tables

        Ms = [0.0] * len(doms)
        pout = [math.nan] * len(doms)
        rows = [[*d.center.tolist(), d.eps, d.R, c.s2, 0.0, c.u_max, d.R + w] for d in doms]
        lams = [sd.shell_drift_rate(d.R, c.u_max, s2=c.s2, dt=c.dt, n=c.n) for d in doms]
        tabs = penalised_tables([d.eps for d in doms], [d.R for d in doms], c.n, c.s2, q)
        tables = np.ascontiguousarray(tabs)
    else:
        Ms, pout, rows, lams, _ = sd.domain_laws(plan, c, w)
    return sd.SampledDesign(
        scenario_name=str(name),
        rate_hz=c.rate_hz,
        period=c.dt,
        u_max=c.u_max,
        buffer=float(delta),
        buffer_workspace=float(delta_w),
        shell=float(w),
        M=tuple(Ms),
        plan=cast("Plan", plan),  # a WorldPlan has what a design reads of a Plan
        step_risk=float(step),
        risk_bound=bound,
        periods=c.K,
        t_max=c.T,
        s2=c.s2,
        drift_speed=0.0,
        outer_exit=tuple(pout),
        shell_rate=tuple(lams),
        risk_target=float(risk),
        feasible=bool(bound <= risk * (1 + 1e-9)),
        time_penalty=q,
        law_tables=tables,
        law_params=np.ascontiguousarray(np.array(rows, float)),
        shell_default=float(w),
    )


def world_design_dict(design: sd.SampledDesign) -> dict:
    """The numbers of a World design, JSON-ready (``SampledDesign.to_dict`` without the radial
    chain's unconditional bound, which reads ball geometry)."""
    return {
        "rate_hz": design.rate_hz,
        "period": design.period,
        "u_max": design.u_max,
        "buffer": design.buffer,
        "buffer_workspace": design.buffer_workspace,
        "shell": design.shell,
        "M": list(design.M),
        "step_risk": design.step_risk,
        "risk_bound": design.risk_bound,
        "periods": design.periods,
        "t_max": design.t_max,
        "risk_target": design.risk_target,
        "feasible": design.feasible,
        "outer_exit_continuous": list(design.outer_exit),
        "shell_rate": list(design.shell_rate),
        "time_penalty": design.time_penalty,
    }


def design_at_rate(
    scenario: Scenario,
    rate_hz: float,
    u_max: float,
    *,
    plan: Plan | SensingPlan | None = None,
    risk: float = 1e-3,
    t_max: float | None = None,
    shell: float | None = None,
    seed: int | None = None,
    q: float | None = None,
) -> sd.SampledDesign:
    """The sampled-data design of ``scenario`` at ``rate_hz`` with ‖u‖ ≤ ``u_max``: a ball
    scenario's :func:`srhc_drake.sampled.design.design_for_rate`; a world scenario's World design
    (module docstring): the scenario padded by p = max(δ + w, δ_W + w), planned there (or ``plan``,
    checked), :func:`design_for_world` against the true world (``world_shapes``). t_max defaults
    to ``scenario.simulation.t_max``, ``q`` to ``scenario.controller.time_penalty``. InputError for
    what the World design does not model (sensing, a drift, an anisotropic σ); PlanningError when
    the padded world does not plan or a domain does not keep the buffers."""
    from srhc_drake.scenario.world_settings import has_world, scenario_world

    if not has_world(scenario):
        return sd.design_for_rate(
            scenario, rate_hz, u_max, plan=plan, risk=risk, t_max=t_max, shell=shell, seed=seed,
            q=q,
        )  # fmt: skip
    from srhc_drake.exitlaw.time_penalty import check_time_penalty
    from srhc_drake.planning.plan_selection import plan_scenario

    if scenario.sensing.radius > 0:
        raise InputError("sensing.radius", "a World design at a rate has no sensing")
    if scenario.has_drift():
        raise InputError("drift", "a World design at a rate has zero drift")
    sig = np.asarray(scenario.sigma_matrix(), float)
    a = sig @ sig.T
    s2 = float(a[0, 0])
    if not np.allclose(a, s2 * np.eye(a.shape[0]), rtol=1e-12, atol=1e-14):
        raise InputError("sigma", "a World design at a rate needs σ = s·I")
    s = math.sqrt(s2)
    T = float(scenario.simulation.t_max if t_max is None else t_max)
    q = check_time_penalty(
        getattr(scenario.controller, "time_penalty", 0.0) if q is None else q, "time_penalty"
    )
    world = cast("World", scenario_world(scenario))
    b = rate_buffers(
        world, rate_hz=rate_hz, u_max=u_max, s=s, t_max=T, risk=risk, shell=shell
    )  # fmt: skip
    pad = max(b["pad_obstacles"], b["pad_workspace"])
    if plan is None:
        what = f"at {b['rate_hz']:g} Hz the world padded by max(w + δ, w + δ_W) = {pad:.3g}"
        try:
            plan = plan_scenario(scenario.inflated(pad), seed=seed)
        except (InputError, PlanningError) as exc:
            raise PlanningError(f"{what} does not plan: {exc}", condition="(14)") from None
    des = design_for_world(
        world, plan.domains, scenario.start_array, rate_hz=rate_hz, u_max=u_max, s=s, t_max=T,
        risk=risk, shell=shell, name=str(scenario.name), time_penalty=q,
    )  # fmt: skip
    return dataclasses.replace(des, plan=plan, world_shapes=world)
