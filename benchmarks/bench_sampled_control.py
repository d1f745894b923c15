"""Benchmark: the sampled-data exit-time controller per control sample (issue 12).

Measures, on this machine:

* **cost per sample in the simulator** — the controller
  (:class:`srhc_drake.systems.sampled_controller.SampledExitTimeController`) alone in a ``Simulator``
  of the sampled-data design (u_max = 10, two domains) with its ``x`` input fixed at a point of
  its active domain, advanced over ``samples`` control periods: every step is one periodic
  discrete update (read x, the compiled law with its bound, write the held command; the ``u`` output is the discrete state, so reading it costs no Python
  call). The simulator's own cost of a step with a periodic discrete update is measured in the
  same run with a C++ ``ZeroOrderHold`` at the same period and subtracted: the row is the
  controller's cost per sample (update + output), goal ≤ 5 µs (issue 12). Beside it the floor
  of any Python controller: an empty periodic update with the same state groups (pydrake's
  call into Python and the copies of the discrete state). Medians of ``repeats`` alternated
  blocks.
* **compiled sample step** — ``sample_step`` (energy, decision, the design's command
  ``srhc_drake.sampled.commands.sampled_control_point``) called from Python with the same arguments:
  the compiled part of the update.
* **switch** — the cost of a sample that switches domains (horizon source, record, new law),
  per switch (rare: once per domain).
* **paper_fig2 at 100 Hz** — the whole sampled diagram (noise, plant, controller, loggers):
  simulated seconds per wall second over ``runs`` seeded runs.

``run(**sizes) -> dict``: ``rows`` for ``srhc bench`` and the details.
``python benchmarks/bench_sampled_control.py [--json PATH]`` prints them.
"""

from __future__ import annotations

import argparse
import functools
import json
import statistics
import time
from types import SimpleNamespace

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import LeafSystem
from pydrake.systems.primitives import ZeroOrderHold

from srhc_drake.planning.domains import Domain
from srhc_drake.sampled.design import design_for_rate
from srhc_drake.scenario import scenario_from_yaml
from srhc_drake.systems.sampled_controller import SampledExitTimeController, sample_step

RATE = 100.0
DOMS = [Domain(center=[1.0, 0.0], R=1.5, eps=0.2), Domain(center=[2.0, 0.0], R=1.5, eps=0.1)]
X_HOLD = np.array([1.8, 0.3])


SCENE = """
name: two_domains
n: 2
workspace: {center: [0.0, 0.0], radius: 10.0}
start: [0.0, 0.0]
goal: [2.0, 0.0]
goal_tolerance: 0.1
diffusion: {kind: scalar, scale: 1.0}
"""


@functools.lru_cache(maxsize=1)
def _design():
    plan = SimpleNamespace(domains=DOMS, start=np.zeros(2), n=2)
    return design_for_rate(scenario_from_yaml(SCENE), RATE, 10.0, plan=plan)


def _controller() -> SampledExitTimeController:
    """The controller of the sampled-data design (u_max = 10) over two domains."""
    return SampledExitTimeController(2, np.eye(2), None, [0.0, 0.0], rate_hz=RATE, design=_design())


class _EmptyUpdate(LeafSystem):
    """The floor of a Python controller: a periodic discrete update that reads nothing and
    writes nothing, with the controller's input and state groups."""

    def __init__(self, like: SampledExitTimeController):
        super().__init__()
        self.x_port = self.DeclareVectorInputPort("x", 2)
        ctx = like.CreateDefaultContext()
        for g in range(ctx.num_discrete_state_groups()):
            self.DeclareDiscreteState(ctx.get_discrete_state(g).get_value().copy())
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / RATE, 0.0, self._update)

    def _update(self, context, discrete_state):
        return None


def _per_step_us(system, fix, samples: int) -> float:
    """µs per periodic step of ``system`` alone in a Simulator (input fixed by ``fix``)."""
    sim = Simulator(system)
    ctx = sim.get_mutable_context()
    fix(ctx)
    sim.Initialize()
    sim.AdvanceTo(10 / RATE)  # warm up
    t0 = time.perf_counter()
    sim.AdvanceTo((10 + samples) / RATE)
    return (time.perf_counter() - t0) / samples * 1e6


def run(samples: int = 20_000, repeats: int = 7, switches: int = 2_000, runs: int = 3) -> dict:
    ctrl = _controller()
    zoh = ZeroOrderHold(1.0 / RATE, 2)
    empty = _EmptyUpdate(ctrl)
    ctrl_us, base_us, empty_us = [], [], []
    for _ in range(repeats):
        ctrl_us.append(_per_step_us(ctrl, lambda c: ctrl.x_port.FixValue(c, X_HOLD), samples))
        base_us.append(
            _per_step_us(zoh, lambda c: zoh.get_input_port().FixValue(c, X_HOLD), samples)
        )
        empty_us.append(_per_step_us(empty, lambda c: empty.x_port.FixValue(c, X_HOLD), samples))
    per_sample = statistics.median(np.subtract(ctrl_us, base_us))
    floor = statistics.median(np.subtract(empty_us, base_us))

    # the compiled part, called from Python
    ctx = ctrl.CreateDefaultContext()
    mode = ctx.get_discrete_state(1).get_value().copy()
    cmd = np.zeros(2)
    blocks = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for k in range(samples):
            sample_step(X_HOLD, k * 0.01, cmd, mode)
        blocks.append((time.perf_counter() - t0) / samples * 1e6)
    kernel = statistics.median(blocks)

    # a switching sample: D_1 -> D_2 (the goal domain), from a fresh context each time
    c2 = _controller()
    ctx2 = c2.CreateDefaultContext()
    c2.x_port.FixValue(ctx2, np.array([1.1, 0.0]))
    t0 = time.perf_counter()
    for k in range(switches):
        ctx2.SetTime(k * 1e-3)  # a new time: the cached update is recomputed
        c2.EvalUniquePeriodicDiscreteUpdate(ctx2)
    switch_us = (time.perf_counter() - t0) / switches * 1e6

    # the whole sampled diagram on paper_fig2
    from srhc_drake.diagrams.sampled import build_sampled_diagram, simulate_sampled
    from srhc_drake.scenario import load_scenario

    sc = load_scenario("paper_fig2")
    nav = build_sampled_diagram(sc, rate_hz=RATE, u_max=10.0)
    simulate_sampled(sc, 0, nav=nav, t_max=1.0)
    sim_s = wall_s = 0.0
    for seed in range(runs):
        r = simulate_sampled(sc, seed, nav=nav, t_max=30.0)
        sim_s += r.sim_time
        wall_s += r.wall_time
    rtf = sim_s / wall_s
    rows = [
        {
            "name": "sampled controller per sample in the simulator (update + output)",
            "value": per_sample,
            "unit": "µs",
            "paper": None,
            "goal": 5.0,
            "better": "lower",
        },
        {
            "name": "  simulator step with a periodic update (C++ ZeroOrderHold, subtracted)",
            "value": statistics.median(base_us),
            "unit": "µs",
            "paper": None,
            "goal": None,
            "better": "lower",
        },
        {
            "name": "  floor: an empty Python periodic update with the same state (subtracted ZOH)",
            "value": floor,
            "unit": "µs",
            "paper": None,
            "goal": None,
            "better": "lower",
        },
        {
            "name": "  compiled sample_step from Python",
            "value": kernel,
            "unit": "µs",
            "paper": None,
            "goal": None,
            "better": "lower",
        },
        {
            "name": "sampled controller, a switching sample (EvalUniquePeriodicDiscreteUpdate)",
            "value": switch_us,
            "unit": "µs",
            "paper": None,
            "goal": None,
            "better": "lower",
        },
        {
            "name": "sampled diagram paper_fig2 at 100 Hz, real-time factor",
            "value": rtf,
            "unit": "sim-s/s",
            "paper": None,
            "goal": None,
            "better": "higher",
        },
    ]
    return {
        "rows": rows,
        "rate_hz": RATE,
        "samples": samples,
        "controller_step_us": ctrl_us,
        "baseline_step_us": base_us,
        "empty_update_step_us": empty_us,
        "per_sample_us": per_sample,
        "empty_update_us": floor,
        "kernel_us": kernel,
        "switch_us": switch_us,
        "real_time_factor": rtf,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--samples", type=int, default=20_000)
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--json", metavar="PATH")
    a = p.parse_args()
    out = run(samples=a.samples, repeats=a.repeats)
    for r in out["rows"]:
        print(f"{r['name']:<74} {r['value']:>10.4g} {r['unit']:<7} goal {r.get('goal') or ''}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
