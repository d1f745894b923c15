"""Design for execution at a control rate: bounded input, buffer, recovery shell, risk bound.

A robot samples its state every Δ = 1/rate seconds, holds the command until the next sample
(zero-order hold) and saturates it at ``u_max``. This module turns a scenario, a rate and an input
bound into a :class:`SampledDesign` whose every number is derived in ``docs/sampled_data.md``:

* the law of each domain is the bounded law of Section VI (``exit_problem``, variant ``bounded``)
  with the penalty ``M_i`` chosen so that sup‖u_M‖ over the closed annulus equals ``u_max``
  (:func:`penalty_for_input_bound` inverts ``exit_problem.bounded_input_bound``);
* beyond the outer sphere (a sample in the *recovery shell* R_i < ‖x − x_i‖ ≤ R_i + w) the command
  is the strongest pull back toward the domain's centre that the bound allows,
  u = −u_max (x − x_i)/‖x − x_i‖ (:func:`recovery_domain`; not the law's value at r = R_i, which
  is smaller where sup‖u_M‖ lies near ε, in small domains);
* every outer sphere keeps ``buffer + shell`` from every obstacle and ``buffer_workspace + shell``
  from the workspace boundary: the plan is made in the world whose obstacles are inflated and whose
  workspace is shrunk by those amounts (``plan.obstacles`` lists the inflated radii). A sample
  anywhere in the closed recovery ball B(x_i, R_i + w) is therefore at least ``buffer`` from every
  obstacle and ``buffer_workspace`` from the workspace boundary;
* :func:`period_risk` bounds the probability that the continuous path hits an obstacle or leaves
  the workspace within one period from such a sample, for any held command with ‖u‖ ≤ u_max and
  constant drift b (exact Gaussian path): per convex (ball) obstacle the first passage of a 1-D
  Brownian motion with drift over the separating half-plane (:func:`halfspace_passage`, the
  Bachelier–Lévy formula), for the workspace boundary Doob's maximal inequality on
  exp(θ‖W‖²/2) (:func:`ball_exit_bound`);
* the per-run bound is the union over the at most K = ⌈t_max/Δ⌉ periods of a run:
  ``risk_bound = min(1, K · step_risk)``. It bounds P(collision and every sample covered), where
  a sample is *covered* when it keeps ``buffer`` from every obstacle and ``buffer_workspace``
  from the workspace boundary (every sample in a recovery ball is); the runs with an uncovered
  sample (``uncovered``) and those with a sample outside its recovery ball (``lost``) are reported
  beside it by the studies (measured, with their Clopper–Pearson intervals). :func:`sample_risk` is the
  per-period bound at a sample's actual distances; its sum over a run's samples (the *ledger*)
  has an expectation that bounds P(collision) with no condition (docs/sampled_data.md §5).

Public API (stable; used by the Drake sampled-data controller and the batch engine):

``SampledDesign``                      the frozen design (fields below)
``design_for_rate(scenario, rate_hz, u_max, *, plan=None, risk=1e-3, t_max=None, shell=None)``
``saturate(u, u_max)``                 radial projection onto ‖u‖ ≤ u_max (the one home of it)
``recovery_domain(design, index, x)``  the recovery annulus of domain ``index`` if x lies in it
``advance(design, index, x)``          domain index after switching at a sample (past every ball)
``command(design, index, x, out=None)`` the held command at a sample (law or recovery, saturated)
``design.law_params``                  (D, n + 6) array for :func:`sampled_control_point` (numba)
``period_risk``, ``sample_risk``, ``halfspace_passage``, ``ball_exit_bound``, ``penalty_for_input_bound``
``shell_drift_rate``, ``visit_escape_bound``  the recovery shell's per-visit escape bound

The numba kernels :func:`sampled_control_row` / :func:`sampled_control_point` are the single home
of the sampled command; the Drake controller and the batch engine both call them.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from srhc_drake.core.checks import positive
from srhc_drake.core.errors import InputError, PlanningError
from srhc_drake.core.geometry import boundary_gaps, law_row_radius, radial_row
from srhc_drake.core.jit import kernel
from srhc_drake.exitlaw import closed_form as ep
from srhc_drake.planning.certificate import goal_radius_needed

if TYPE_CHECKING:
    from srhc_drake.planning.certificate import PlanReport
    from srhc_drake.planning.domains import Domain, Plan
    from srhc_drake.planning.navigation import NavigationFunction
    from srhc_drake.planning.sensing import SensingPlan
    from srhc_drake.scenario.model import Scenario

__all__ = [
    "SampledDesign",
    "design_for_rate",
    "saturate",
    "recovery_domain",
    "advance",
    "command",
    "period_risk",
    "sample_risk",
    "halfspace_passage",
    "ball_exit_bound",
    "penalty_for_input_bound",
    "shell_drift_rate",
    "visit_escape_bound",
    "sampled_control_point",
    "sampled_control_row",
]

#: the largest penalty used (e^(−M) is then below the rounding of g_M)
M_CAP = 700.0


# ------------------------------------------------------------------------------- kernels
@kernel(inline=True)
def _saturate_row(U, i, u_max):
    n = U.shape[1]
    q = 0.0
    for k in range(n):
        q += U[i, k] * U[i, k]
    if q > u_max * u_max:
        f = u_max / math.sqrt(q)
        for k in range(n):
            U[i, k] *= f


@kernel(inline=True)
def sampled_control_row(X, i, c, eps, R, s2, M, u_max, U):
    """Write the sampled-data command for x = X[i] in domain (c, ε, R) with penalty M into U[i];
    return 0 inside the closed outer ball, 1 beyond it (r > R: the recovery pull).

    r ≤ R:  u = u_M(x) = s² w(r) (x − c)  (the bounded law, ``exit_problem.radial_w``);
    r > R:  u = −u_max (x − c)/r           (the strongest pull toward c the bound allows);
    then ‖u‖ ≤ u_max by radial projection (only rounding can make it act: M is chosen so that
    sup‖u_M‖ ≤ u_max). r = 0 gives u = 0.

    The shell's pull is u_max, not the law's value at the outer sphere ‖u_M(R)‖: the two agree
    when sup‖u_M‖ is attained at R, but in a small domain the supremum lies near ε and
    ‖u_M(R)‖ < u_max (on the inflated ``paper_fig2`` at u_max = 5 the first domain pulled at
    3.5), while the shell w is sized for a path pulled back at u_max (s² ln(10²)/(2 u_max),
    :func:`design_for_rate`).
    """
    r = law_row_radius(X, i, c, math.inf, True, U)
    if r == 0.0:  # the centre: U[i] = 0
        return 0
    n = X.shape[1]
    out = 0
    if r <= R:
        kappa = ep.law_offset(eps, R, n, ep.BOUNDED, M)
        scale = s2 * ep.radial_w(r, R, n, ep.BOUNDED, kappa)
    else:
        scale = -u_max / r
        out = 1
    radial_row(X, i, c, scale, U)
    _saturate_row(U, i, u_max)
    return out


@kernel
def sampled_control_point(x, params, u_out):
    """The command of :func:`sampled_control_row` for one point x (contiguous, length n) written
    into ``u_out``; ``params`` = (c_1..c_n, ε, R, s², M, u_max, R + w) (one row of
    :attr:`SampledDesign.law_params`). Returns 0 (inside), 1 (recovery shell) or 2 (lost: beyond
    the recovery ball; the recovery command is still written)."""
    n = x.shape[0]
    q = params[n:]
    code = sampled_control_row(
        x.reshape((1, n)), 0, params[:n], q[0], q[1], q[2], q[3], q[4], u_out.reshape((1, n))
    )
    if code == 1:
        r2 = 0.0
        for k in range(n):
            r2 += (x[k] - params[k]) ** 2
        if r2 > q[5] * q[5]:
            return 2
    return code


@kernel(inline=True)
def _log_upper_normal(z):
    """log Φ̄(z) = log P(N(0,1) ≥ z), accurate in both tails (z up to ~37 before erfc underflows,
    asymptotic series beyond)."""
    if z < 30.0:
        return math.log(0.5 * math.erfc(z / math.sqrt(2.0)))
    z2 = z * z
    return -0.5 * z2 - math.log(z) - 0.5 * math.log(2.0 * math.pi) + math.log1p(-1.0 / z2)


@kernel
def halfspace_passage_kernel(D, v, s2, dt):
    """P(sup_{0≤t≤Δ} (v t + s B_t) ≥ D) for a standard 1-D Brownian motion B (Bachelier–Lévy):

        Φ̄((D − vΔ)/(s√Δ)) + exp(2vD/s²) Φ̄((D + vΔ)/(s√Δ)),      D > 0;   1 for D ≤ 0.

    Increasing in v, so v = an upper bound of the drift along the normal gives an upper bound.
    """
    if D <= 0.0:
        return 1.0
    sd = math.sqrt(s2 * dt)
    a = _log_upper_normal((D - v * dt) / sd)
    b = 2.0 * v * D / s2 + _log_upper_normal((D + v * dt) / sd)
    p = math.exp(a) + math.exp(b)
    return min(1.0, p)


@kernel
def ball_exit_kernel(d, v, s2, dt, n):
    """Upper bound of P(sup_{0≤t≤Δ} ‖v t + s W_t‖ ≥ d), ‖v‖ ≤ v, W standard n-dimensional:
    with z = (d − vΔ)/(s√Δ) and z² > n, (e z²/n)^(n/2) exp(−z²/2) (Doob's inequality for the
    submartingale exp(θ‖W_t‖²/2) at the optimal θ = (1 − n/z²)/Δ); 1 otherwise."""
    a = d - v * dt
    if a <= 0.0:
        return 1.0
    z2 = a * a / (s2 * dt)
    if z2 <= n:
        return 1.0
    return min(1.0, math.exp(0.5 * n * (1.0 + math.log(z2 / n)) - 0.5 * z2))


@kernel
def sample_risk_kernel(x, obs_c, obs_r, ws_c, ws_r, v, s2, dt):
    """:func:`period_risk` at the actual distances of the sample x: Σ_j halfspace(‖x − o_j‖ − ρ_j)
    + ball_exit(R_W − ‖x − c_W‖) (ws_r ≤ 0: no workspace), at most 1."""
    n = x.shape[0]
    p = 0.0
    for j in range(obs_c.shape[0]):
        q = 0.0
        for k in range(n):
            q += (x[k] - obs_c[j, k]) ** 2
        p += halfspace_passage_kernel(math.sqrt(q) - obs_r[j], v, s2, dt)
    if ws_r > 0.0:
        q = 0.0
        for k in range(n):
            q += (x[k] - ws_c[k]) ** 2
        p += ball_exit_kernel(ws_r - math.sqrt(q), v, s2, dt, n)
    return min(1.0, p)


# ------------------------------------------------------------------------------ public math
def saturate(u: npt.ArrayLike, u_max: float) -> np.ndarray:
    """u scaled onto the ball ‖u‖ ≤ u_max (radial projection, direction kept); u: (..., n)."""
    u_max = positive("u_max", u_max)
    u = np.asarray(u, dtype=float)
    norm = np.linalg.norm(u, axis=-1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(norm > u_max, u_max / norm, 1.0)
    return u * f


def halfspace_passage(D: float, v: float, s2: float, dt: float) -> float:
    """P(a 1-D Brownian motion with drift v and variance s² per unit time, started at 0, reaches D
    within Δ) — the Bachelier–Lévy first-passage law (see :func:`halfspace_passage_kernel`)."""
    return float(halfspace_passage_kernel(float(D), float(v), float(s2), float(dt)))


def ball_exit_bound(d: float, v: float, s2: float, dt: float, n: int) -> float:
    """Doob bound on P(sup_{t≤Δ} ‖vt + sW_t‖ ≥ d) in n dimensions (see :func:`ball_exit_kernel`)."""
    return float(ball_exit_kernel(float(d), float(v), float(s2), float(dt), int(n)))


def period_risk(
    obstacle_gaps: npt.ArrayLike, workspace_gap: float, *, v: float, s2: float, dt: float, n: int
) -> float:
    """Bound on P(collision within one period) from a sample whose distance to obstacle j is at
    least ``obstacle_gaps[j]`` and to the workspace boundary at least ``workspace_gap``
    (``None``: no workspace), for a held command and constant drift with ‖b + u‖ ≤ v:

        p = Σ_j halfspace_passage(gap_j) + ball_exit_bound(workspace_gap),   at most 1.
    """
    p = sum(halfspace_passage(g, v, s2, dt) for g in np.atleast_1d(obstacle_gaps))
    if workspace_gap is not None:
        p += ball_exit_bound(workspace_gap, v, s2, dt, n)
    return float(min(1.0, p))


def sample_risk(design: SampledDesign, x: npt.ArrayLike) -> float:
    """:func:`period_risk` at the actual distances of the sample x in ``design``'s scenario."""
    x = np.ascontiguousarray(np.asarray(x, float).reshape(design.n))
    g = design.geometry
    return float(
        sample_risk_kernel(x, g[0], g[1], g[2], g[3], design.speed, design.s2, design.period)
    )


def penalty_for_input_bound(eps: float, R: float, n: int, *, s: float, u_max: float) -> float:
    """The penalty M with sup‖u_M‖ = u_max over the closed annulus (Section VI), by bisection on
    ``exit_problem.bounded_input_bound``, which increases with M (‖u_M(r)‖ = s²|g'|/(g + 1/expm1(M))).

    Returns the largest M on the bisection grid whose bound is ≤ u_max (so the bound holds), or
    :data:`M_CAP` when even that penalty stays below u_max.
    """
    u_max = positive("u_max", u_max)
    if ep.bounded_input_bound(eps, R, n, s=s, M=M_CAP) <= u_max:
        return M_CAP
    lo, hi = 0.0, M_CAP
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if mid <= 0.0:
            break
        if ep.bounded_input_bound(eps, R, n, s=s, M=mid) <= u_max:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-10 * max(1.0, hi):
            break
    if lo <= 0.0:
        raise InputError("u_max", f"too small for the domain (ε = {eps:g}, R = {R:g})")
    return lo


def shell_drift_rate(R: float, u_R: float, *, s2: float, dt: float, n: int) -> float:
    """λ of the exponential supermartingale exp(λ r_k) of the sampled radial chain in the
    recovery shell (docs/sampled_data.md §6): the largest λ ≥ 0 with

        −λ u_R Δ + λ² s²Δ / (2(1 − 2β)) − (n/2) log(1 − 2β) ≤ 0,   β = λ s²Δ / (2(R − u_R Δ)),

    the log of a bound on E[exp(λ(r_{k+1} − r_k))] for every sample in the shell r_k > R with the
    held pull u = −u_R (x − c)/r (b = 0), from r' ≤ ρ + Z_∥ + ‖Z‖²/(2ρ), ρ = r − u_RΔ ≥ R − u_RΔ,
    Z ~ N(0, s²Δ I). Bisection; 0 when no λ > 0 qualifies (R ≤ u_RΔ or no pull)."""
    rho = float(R) - float(u_R) * dt
    sig2 = float(s2) * dt
    if rho <= 0 or u_R <= 0:
        return 0.0

    def ell(lam):
        beta = lam * sig2 / (2.0 * rho)
        if 2.0 * beta >= 1.0:
            return math.inf
        return (
            -lam * u_R * dt
            + lam * lam * sig2 / (2.0 * (1.0 - 2.0 * beta))
            - 0.5 * n * math.log1p(-2.0 * beta)
        )

    lo, hi = 0.0, rho / sig2  # β < ½ needs λ < ρ/(s²Δ)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if ell(mid) <= 0.0:
            lo = mid
        else:
            hi = mid
    return lo


def visit_escape_bound(lam: float, w: float, r0_minus_R: float = 0.0) -> float:
    """P(a visit to the recovery shell that starts at a sample r_0 = R + r0_minus_R ends beyond
    the recovery ball R + w) ≤ exp(−λ (w − r0_minus_R)) (optional stopping of exp(λ r_k) at the
    first sample back inside or beyond the ball; docs/sampled_data.md §6), at most 1."""
    return float(min(1.0, math.exp(-float(lam) * (float(w) - float(r0_minus_R)))))


def _inverse_risk(target: float, fn: Callable[[float], float], hi: float = 100.0) -> float:
    """The smallest d ≥ 0 with fn(d) ≤ target (fn decreasing), by bisection."""
    lo = 0.0
    if fn(hi) > target:
        return math.inf
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if fn(mid) <= target:
            hi = mid
        else:
            lo = mid
    return hi


# ------------------------------------------------------------------------------ the design
@dataclass(frozen=True)
class SampledDesign:
    """Everything a sampled-data controller needs, with the numbers that certify it.

    rate_hz, period: the control rate and Δ = 1/rate. u_max: the input bound, ‖u‖ ≤ u_max.
    buffer: δ, the smallest distance from any point of a recovery ball B(x_i, R_i + shell) to any
    obstacle (the outer sphere keeps buffer + shell + clearance_margin). buffer_workspace: the same
    to the workspace boundary. shell: w, the width of the recovery shell outside each outer sphere.
    M: the bounded law's penalty per domain (sup‖u_M‖ ≤ u_max). plan: the domains (planned in the
    inflated world). step_risk: proven bound on P(collision within one period) from any sample in a
    recovery ball. risk_bound: min(1, periods · step_risk), the proven per-run bound on
    P(collision and every sample covered). periods: K = ⌈t_max/Δ⌉. t_max: the run's time limit.
    outer_exit: the bounded law's exact continuous-time probability of leaving each domain through
    its outer sphere from its entry point (Section VI; a recovery, not a collision).
    risk_target: the per-run bound asked for; feasible: whether the design meets it.
    shell_default: the shell the design asks for, vΔ + max(2s√(nΔ), s² ln(10²)/(2 u_max)) (or the
    ``shell`` given); ``shell`` is smaller when the start or the goal left no room for it
    (docs/sampled_data.md §7): more samples then fall beyond the recovery ball (lost), where
    the proven bound does not reach (§5). ``shell_shrunk`` says so.
    shell_rate: λ_i per domain (:func:`shell_drift_rate`), so that a visit to the shell of domain
    i entered at the outer sphere ends beyond the recovery ball with probability ≤ e^(−λ_i w)
    (``to_dict()["visit_escape"]``, :func:`visit_escape_bound`).
    """

    scenario_name: str
    rate_hz: float
    period: float
    u_max: float
    buffer: float
    buffer_workspace: float
    shell: float
    M: tuple[float, ...]
    plan: Plan | SensingPlan
    step_risk: float
    risk_bound: float
    periods: int
    t_max: float
    s2: float
    drift_speed: float
    outer_exit: tuple[float, ...]
    risk_target: float
    feasible: bool
    law_params: np.ndarray = dataclasses.field(repr=False, compare=False)
    shell_rate: tuple[float, ...] = ()
    geometry: tuple = dataclasses.field(repr=False, compare=False, default=())
    shell_default: float = math.nan

    @property
    def shell_shrunk(self) -> bool:
        """True when the shell was cut below :attr:`shell_default` for lack of room."""
        return bool(self.shell < self.shell_default * (1 - 1e-12))

    @property
    def n(self) -> int:
        return int(self.plan.n)

    @property
    def domains(self) -> list:
        return list(self.plan.domains)

    @property
    def speed(self) -> float:
        """v = ‖b‖ + u_max, the largest drift of the held dynamics."""
        return self.drift_speed + self.u_max

    @property
    def sensing(self) -> bool:
        """True when the plan is a sensing plan (:class:`srhc_drake.planning.sensing.SensingPlan`: unknown
        obstacles, one ``V`` per generation; docs/sensing.md, "At a control rate")."""
        return hasattr(self.plan, "generations")

    def _single_v(self, what: str) -> None:
        if self.sensing:
            raise InputError(
                "sensing.radius",
                f"{what}: a design with sensing has one V per generation; use "
                "srhc_drake.analysis.studies.sensing.certify_sensing_plan(..., sampled=True)",
            )

    def world(self, scenario: Scenario) -> Scenario:
        """The world the design plans in: ``scenario`` with every obstacle inflated by
        buffer + shell and the workspace shrunk by buffer_workspace + shell."""
        return scenario.inflated(self.buffer + self.shell, self.buffer_workspace + self.shell)

    def value_function(self, scenario: Scenario) -> NavigationFunction:
        """The V of the design's plan: the navigation function of :meth:`world` with the plan's
        k and normalization (``certificate.plan_value_function`` there), the function the planner
        placed the waypoints for. Every ε-ball and the start lie in that world's free space. The
        per-run check ``v_decrease`` of a run of this design must use it."""
        from srhc_drake.planning.certificate import plan_value_function

        self._single_v("value_function")
        return plan_value_function(self.world(scenario), self.plan)

    def certificate(self, scenario: Scenario) -> PlanReport:
        """The certificate of the design's plan: :func:`srhc_drake.planning.certificate.certify_plan`
        against ``scenario`` (its real obstacles and workspace for (5), (14)–(16), the segments)
        with ``V`` = :meth:`value_function` and ``sampled=True``, so (19s), the sampled form of
        (19) over the closed ε-balls the switch samples lie in, is proven beside (19)
        (docs/sampled_data.md §3). A ``PlanReport``."""
        from srhc_drake.planning.certificate import certify_plan

        self._single_v("certificate")
        return certify_plan(scenario, self.plan, V=self.value_function(scenario), sampled=True)

    def to_dict(self) -> dict:
        """The design as JSON-ready numbers (``srhc plan --rate``, the studies)."""
        return {
            "rate_hz": self.rate_hz,
            "period": self.period,
            "u_max": self.u_max,
            "buffer": self.buffer,
            "buffer_workspace": self.buffer_workspace,
            "shell": self.shell,
            "shell_default": self.shell_default,
            "shell_shrunk": self.shell_shrunk,
            "M": list(self.M),
            "step_risk": self.step_risk,
            "risk_bound": self.risk_bound,
            "periods": self.periods,
            "t_max": self.t_max,
            "outer_exit_continuous": list(self.outer_exit),
            "shell_rate": list(self.shell_rate),
            "visit_escape": [visit_escape_bound(lam, self.shell) for lam in self.shell_rate],
            "risk_target": self.risk_target,
            "feasible": self.feasible,
            "sensing": self.sensing,
            "domains": [d.to_dict() for d in self.plan.domains],
        }


def design_for_rate(
    scenario: Scenario,
    rate_hz: float,
    u_max: float,
    *,
    plan: Plan | SensingPlan | None = None,
    risk: float = 1e-3,
    t_max: float | None = None,
    shell: float | None = None,
    seed: int | None = None,
) -> SampledDesign:
    """The sampled-data design of ``scenario`` at ``rate_hz`` with ‖u‖ ≤ ``u_max``.

    Steps (docs/sampled_data.md): Δ = 1/rate, v = ‖b‖ + u_max, K = ⌈t_max/Δ⌉ (t_max defaults to
    ``scenario.simulation.t_max``); the shell w defaults to vΔ + max(2s√(nΔ), s² ln(10²)/(2 u_max))
    (the reach of one period, or the depth past the outer sphere that a path pulled back at u_max
    exceeds with probability 10⁻², the larger); the buffers are the smallest δ, δ_W with J · halfspace_passage(δ) ≤ ½ risk/K and
    ball_exit_bound(δ_W) ≤ ½ risk/K (J obstacles). When the start or the goal cannot keep those
    buffers (their distance to the obstacles, less the clearance margin and the shell), the shell
    first shrinks down to vΔ + s√(nΔ), then the buffers are cut to what fits (``feasible`` is then
    False and the bound is the one of the smaller buffers). The plan is
    :func:`srhc_drake.planning.plan_selection.plan_scenario` in the world with obstacles inflated by δ + w
    and the workspace shrunk by δ_W + w (or ``plan`` when given: its domains are checked against
    the buffers). With sensing (``scenario.sensing.radius > 0``) it is the sensing receding
    horizon replayed with those pads, every ``B(x_i, R_i + w + δ)`` inside a sensed ball
    (:func:`_sensing_plan`, docs/sensing.md Proposition 2), and nothing the robot does not know
    enters the design: δ is the smallest with ball_exit_bound(δ) ≤ ½ risk/K (one term for all
    obstacles, whose number is not known; the step bound is ball_exit_bound(δ) +
    ball_exit_bound(δ_W)), and the room at the start counts only the obstacles sensed there
    (none within ρ: ρ) and none at the goal. M_i from :func:`penalty_for_input_bound`.
    """
    from srhc_drake.planning.plan_selection import plan_scenario

    rate_hz = positive("rate_hz", rate_hz)
    u_max = positive("u_max", u_max)
    risk = positive("risk", risk)
    s_iso = scenario.isotropic_scale()
    if s_iso is None or scenario.has_drift():
        raise InputError(
            "controller.rate_hz",
            "the sampled-data design uses the bounded closed-form law: it needs zero drift and σ = s·I",
        )
    dt = 1.0 / rate_hz
    T = positive("t_max", scenario.simulation.t_max if t_max is None else t_max)
    K = int(math.ceil(T / dt - 1e-9))
    n = int(scenario.n)
    s = float(s_iso)
    s2 = s * s
    b = float(np.linalg.norm(scenario.drift_offset()))
    v = b + u_max
    J = len(scenario.obstacles)
    # the reach of one period, or (at high rates, where the samples follow the path) the held
    # displacement plus the depth past the outer sphere that a path pulled back at u_max exceeds
    # with probability 10⁻² (exp(−2 u_max y/s²) for a drifted Brownian motion), the larger
    w_default = v * dt + max(2.0 * s * math.sqrt(n * dt), s2 * math.log(1e2) / (2.0 * u_max))
    w = float(w_default) if shell is None else float(shell)
    w_asked = w
    if not (math.isfinite(w) and w >= 0):
        raise InputError("shell", f"must be a non-negative number, got {shell}")
    share = 0.5 * risk / K
    rho = float(scenario.sensing.radius)
    if rho > 0:
        # sensing: the robot does not know how many obstacles there are, so one term covers
        # them all (every obstacle lies beyond δ from a covered sample: reaching one needs
        # ‖x(t) − x_k‖ ≥ δ, the ball-exit bound; docs/sensing.md, "At a control rate")
        delta = _inverse_risk(share, lambda d: ball_exit_bound(d, v, s2, dt, n))
    else:
        delta = _inverse_risk(share, lambda d: J * halfspace_passage(d, v, s2, dt)) if J else 0.0
    delta_w = _inverse_risk(share, lambda d: ball_exit_bound(d, v, s2, dt, n))
    m = float(scenario.planner.clearance_margin)
    feasible = True
    # room at the start (a point the first domain must contain) and at the goal (its domain must
    # contain the previous ε-ball: R_N > goal_tolerance + 2 × inclusion margin); with sensing only
    # what is known before the run: the obstacles sensed at the start (none within ρ: room ρ), the
    # workspace, and nothing of the obstacles near the goal (the planner finds out there)
    c_start_obs, c_start_ws = map(float, _gaps(scenario, scenario.start_array))
    c_goal_obs, c_goal_ws = map(float, _gaps(scenario, scenario.goal_array))
    if rho > 0:
        c_start_obs, c_goal_obs = min(c_start_obs, rho), math.inf
    im = float(scenario.planner.inclusion_margin)  # 0.05 at the default 0.01, as before
    # (15) at the goal, with room for ε_{N−1} = 0.015 and at least 0.05 beyond the tolerance
    need_goal = goal_radius_needed(float(scenario.goal_tolerance), im, eps=0.015, floor=0.05) + m
    room_obs = min(c_start_obs - m - 0.02, c_goal_obs - need_goal) - w
    room_ws = min(c_start_ws - m - 0.02, c_goal_ws - need_goal) - w
    if plan is None and shell is None and (delta > room_obs or delta_w > room_ws):
        # not enough room: the shell shrinks first, down to w_min = vΔ + s√(nΔ)
        w_min = float(v * dt + s * math.sqrt(n * dt))
        w_new = max(w_min, w - max(delta - room_obs, delta_w - room_ws, 0.0))
        room_obs += w - w_new
        room_ws += w - w_new
        w = w_new
    if plan is None and (delta > room_obs or delta_w > room_ws):
        feasible = False
        if room_obs <= 0 or room_ws <= 0:
            raise PlanningError(
                f"at {rate_hz:g} Hz the recovery shell w = {w:.3g} leaves no room for a buffer "
                f"at the start or the goal (room to the obstacles {room_obs + w:.3g}, to the "
                f"workspace boundary {room_ws + w:.3g}; the goal needs goal_tolerance + "
                f"max(0.05, 2 × planner.inclusion_margin + 0.03) + clearance_margin = "
                f"{need_goal:.3g} from both)",
                condition="(14)",
            )
        delta = min(delta, room_obs) if J or rho > 0 else 0.0
        delta_w = min(delta_w, room_ws)
    if plan is None and rho > 0:
        plan = _sensing_plan(scenario, delta + w, delta_w + w)
    elif plan is None:
        try:
            world = scenario.inflated(delta + w, delta_w + w)
        except InputError as exc:  # e.g. a grown obstacle no longer inside the shrunk workspace
            raise PlanningError(
                f"at {rate_hz:g} Hz with ‖u‖ ≤ {u_max:g} the design's world (obstacles grown by "
                f"δ + w = {delta + w:.3g}, workspace shrunk by δ_W + w = {delta_w + w:.3g}) is "
                f"not a valid scene: {exc}",
                condition="(14)",
            ) from None
        plan = plan_scenario(world, seed=seed)
    else:
        _check_plan_buffers(scenario, plan, delta + w, delta_w + w)
    if rho > 0:  # every obstacle, known or not, beyond δ; the workspace boundary beyond δ_W
        step = min(
            1.0, ball_exit_bound(delta, v, s2, dt, n) + ball_exit_bound(delta_w, v, s2, dt, n)
        )
    else:
        step = (
            period_risk([delta] * J, delta_w, v=v, s2=s2, dt=dt, n=n)
            if J
            else period_risk([], delta_w, v=v, s2=s2, dt=dt, n=n)
        )
    bound = float(min(1.0, K * step))
    feasible = feasible and bound <= risk * (1 + 1e-9)
    Ms, pout, rows, lams = [], [], [], []
    prev = np.asarray(plan.start, float)
    for d in plan.domains:
        Mi = penalty_for_input_bound(d.eps, d.R, n, s=s, u_max=u_max)
        Ms.append(float(Mi))
        e1 = np.r_[1.0, np.zeros(n - 1)]
        x_entry = prev if np.linalg.norm(prev - d.center) > d.eps else d.center + d.eps * e1
        pout.append(
            float(
                ep.bounded_outer_exit_probability(np.atleast_1d(x_entry), d.center, d.eps, d.R, Mi)
            )
        )
        rows.append([*d.center.tolist(), d.eps, d.R, s2, Mi, u_max, d.R + w])
        u_R = np.empty(n)
        sampled_control_point(d.center + d.R * (1 + 1e-12) * e1, np.array(rows[-1]), u_R)
        lams.append(shell_drift_rate(d.R, float(np.linalg.norm(u_R)), s2=s2, dt=dt, n=n))
        prev = d.center + d.eps * e1
    geometry = (
        np.ascontiguousarray(scenario.obstacle_centers.reshape(-1, n)),
        np.ascontiguousarray(scenario.obstacle_radii),
        np.ascontiguousarray(scenario.workspace_center),
        float(scenario.workspace.radius),
    )
    return SampledDesign(
        scenario_name=str(scenario.name),
        rate_hz=rate_hz,
        period=dt,
        u_max=u_max,
        buffer=float(delta),
        buffer_workspace=float(delta_w),
        shell=w,
        M=tuple(Ms),
        plan=plan,
        step_risk=float(step),
        risk_bound=bound,
        periods=K,
        t_max=T,
        s2=s2,
        drift_speed=b,
        outer_exit=tuple(pout),
        shell_rate=tuple(lams),
        risk_target=risk,
        feasible=bool(feasible),
        geometry=geometry,
        law_params=np.ascontiguousarray(np.array(rows, float)),
        shell_default=w_asked,
    )


def _sensing_plan(scenario: Scenario, pad_obs: float, pad_ws: float) -> SensingPlan:
    """The domains of a design with sensing (docs/sensing.md, "At a control rate"): the sensing
    receding horizon replayed (:func:`srhc_drake.planning.sensing.plan_with_sensing`) in the known world
    with the obstacles inflated by ``pad_obs`` = δ + w and the workspace shrunk by ``pad_ws`` =
    δ_W + w, every ``B(x_i, R_i + pad_obs)`` inside a sensed ball. The recovery ball
    ``B̄(x_i, R_i + w)`` then keeps δ from every obstacle, known or not, and δ_W from ∂W. A
    :class:`~srhc_drake.planning.sensing.SensingPlan`; PlanningError if it does not reach the goal."""
    from srhc_drake.planning.sensing import plan_with_sensing

    what = (
        f"the sampled-data design with sensing (obstacles padded by δ + w = {pad_obs:.3g}, "
        f"workspace by δ_W + w = {pad_ws:.3g})"
    )
    try:
        sp = plan_with_sensing(scenario, pad=(pad_obs, pad_ws))
    except PlanningError as exc:
        raise PlanningError(
            f"{what}: {exc}", waypoint=exc.waypoint, condition=exc.condition
        ) from None
    if not sp.reached_goal:
        raise PlanningError(f"{what}: {sp.stop}", condition="sensing")
    return sp


def _gaps(scenario, x):
    """:func:`~srhc_drake.core.geometry.boundary_gaps` (to the obstacles, to ∂W) of the scenario at the
    points x (..., n)."""
    return boundary_gaps(
        x,
        scenario.obstacle_centers,
        scenario.obstacle_radii,
        scenario.workspace_center,
        scenario.workspace.radius,
    )


def _check_plan_buffers(
    scenario: Scenario, plan: Plan | SensingPlan, pad_obs: float, pad_ws: float
) -> None:
    G = _gaps(scenario, np.array([d.center for d in plan.domains]))
    for i, (d, go, gw) in enumerate(zip(plan.domains, *G, strict=True)):
        if go - d.R < pad_obs - 1e-12 or gw - d.R < pad_ws - 1e-12:
            raise InputError(
                "plan",
                f"domain {i + 1} keeps {min(go, gw) - d.R:.4g} from the obstacles/workspace; the "
                f"design needs {pad_obs:.4g} (buffer + shell) — plan with design_for_rate(plan=None)",
            )


# ------------------------------------------------------------------------- per-sample rules
def _point(design: SampledDesign, x: npt.ArrayLike) -> np.ndarray:
    x = np.ascontiguousarray(np.asarray(x, dtype=float).reshape(-1))
    if x.shape != (design.n,) or not np.all(np.isfinite(x)):
        raise InputError("x", f"must be a finite vector of length {design.n}")
    return x


def _index(design: SampledDesign, index: int) -> int:
    D = len(design.plan.domains)
    if isinstance(index, bool) or not isinstance(index, int | np.integer) or not 0 <= index < D:
        raise InputError("index", f"must be a domain index in [0, {D}), got {index!r}")
    return int(index)


def advance(design: SampledDesign, index: int, x: npt.ArrayLike) -> int:
    """The active domain after the sample x: while x lies in the closed ε-ball of the active domain
    (and that is not the goal domain), move to the next one, so every ball already reached is
    passed at this sample (zero-dwell segments). Returns the new index (D − 1 and x in the goal
    ball means the goal is reached: check with ``reached_goal``)."""
    index = _index(design, index)
    x = _point(design, x)
    doms = design.plan.domains
    while index < len(doms) - 1 and np.linalg.norm(x - doms[index].center) <= doms[index].eps:
        index += 1
    return index


def reached_goal(design: SampledDesign, x: npt.ArrayLike) -> bool:
    """True when the sample x lies in the goal ball (the last domain's closed ε-ball)."""
    d = design.plan.domains[-1]
    return bool(np.linalg.norm(_point(design, x) - d.center) <= d.eps)


def recovery_domain(design: SampledDesign, index: int, x: npt.ArrayLike) -> Domain | None:
    """The recovery rule for a sample x outside the active domain's closed outer ball.

    Returns the recovery annulus ``Domain(center_i, R_i + shell, eps_i)`` — same centre and
    target, outer sphere moved out by the shell; it keeps ``design.buffer`` from every obstacle —
    when x lies in its closed ball, else ``None`` (the sample is *lost*: outside its recovery
    ball; the command stays the recovery command, and the studies count the run as lost; it is
    still covered by the proof while it keeps the buffer from the obstacles). While
    the sample is in the shell the command is the strongest pull toward the centre within u_max,
    −u_max (x − x_i)/‖x − x_i‖ (:func:`command`); back inside
    ‖x − x_i‖ ≤ R_i the domain's own law applies again (no replanning, the domain sequence of
    the plan is kept).
    """
    from srhc_drake.planning.domains import Domain

    index = _index(design, index)
    x = _point(design, x)
    d = design.plan.domains[index]
    r = float(np.linalg.norm(x - d.center))
    Rr = d.R + design.shell
    return Domain(d.center, Rr, d.eps) if r <= Rr else None


def command(
    design: SampledDesign, index: int, x: npt.ArrayLike, out: np.ndarray | None = None
) -> np.ndarray:
    """The command held over the period that starts at sample x in domain ``index``
    (:func:`sampled_control_point` with that domain's row of ``law_params``)."""
    index = _index(design, index)
    x = _point(design, x)
    u = np.empty(design.n) if out is None else out
    sampled_control_point(x, design.law_params[index], u)
    return u
