"""Benchmark: speed of one Drake run of each vehicle (docs/robots.md).

* unicycle: ``paper_fig2`` inflated by ℓ + r_b = 0.45 m, exact law, receding-horizon planner,
  :class:`srhc_drake.unicycle.UnicycleVehicle` (Python plant and adapter), to the goal or
  ``t_max``;
* quadrotor: ``sphere_world_3d`` inflated by 0.25 m, bounded law, receding horizon,
  :class:`srhc_drake.quadrotor.QuadrotorVehicle` (q_v = 10, σ_w = 1: Python plant with
  QuadrotorPlant's dynamics and the LQR velocity loop), for ``t_max`` simulated seconds or until
  the run ends. Goal: ≥ 1 simulated s per wall s (issue 15).

Figures: simulated seconds per wall second of ``AdvanceTo`` plus reading the logs (median over
``runs`` seeds), and per CPU second of the process (less sensitive to a shared machine).
``run(runs=2, t_max=5.0) -> dict`` with ``rows`` for ``srhc bench``.
"""

from __future__ import annotations

import statistics
import time


def _one(robot, seed: int, t_max: float, controller=None):
    from diagrams.builder import build_navigation_diagram, simulate

    nav = build_navigation_diagram(
        robot.world, controller=controller, plant=robot.plant(), body=None
    )
    c0 = time.process_time()
    r = simulate(robot.world, seed, nav=nav, t_max=t_max)
    return r.real_time_factor, r.sim_time / max(time.process_time() - c0, 1e-9), r.sim_time


def run(*, runs: int = 2, t_max: float = 5.0) -> dict:
    from diagrams.robots import make_robot
    from srhc_drake.scenario import load_scenario

    cases = [
        ("unicycle", make_robot(load_scenario("paper_fig2"), "unicycle"), None, None),
        ("quadrotor", make_robot(load_scenario("sphere_world_3d"), "quadrotor"), "bounded", 1.0),
    ]
    rows, detail = [], {}
    for name, robot, controller, goal in cases:
        _one(robot, 0, min(t_max, 0.1), controller)  # warm-up: numba and planner caches
        res = [_one(robot, seed, t_max, controller) for seed in range(runs)]
        wall = statistics.median(r[0] for r in res)
        cpu = statistics.median(r[1] for r in res)
        detail[name] = {"rtf": [r[0] for r in res], "sim_seconds": [r[2] for r in res]}
        for what, value in (("wall", wall), ("CPU", cpu)):
            rows.append(
                {
                    "name": f"{name}: one Drake run, simulated s per {what} s",
                    "value": value,
                    "unit": "sim-s/s",
                    "paper": None,
                    "goal": goal,
                    "better": "higher",
                }
            )
    return {"rows": rows, "runs": runs, "t_max": t_max, **detail}


if __name__ == "__main__":
    for row in run()["rows"]:
        print(f"{row['name']:<60} {row['value']:.3g} {row['unit']}")
