"""Benchmark: speed of one Drake run of each vehicle (docs/robots.md).

* unicycle: ``paper_fig2`` inflated by ℓ + r_b = 0.45 m, exact law, receding-horizon planner,
  :class:`srhc_drake.robots.unicycle.UnicycleVehicle` (Python plant and adapter), to the goal or
  ``t_max``;
* quadrotor: ``sphere_world_3d`` inflated by 0.25 m, bounded law, receding horizon,
  :class:`srhc_drake.robots.quadrotor.QuadrotorVehicle` (q_v = 10, σ_w = 1: Python plant with
  QuadrotorPlant's dynamics and the LQR velocity loop), for ``t_max`` simulated seconds or until
  the run ends. Goal: ≥ 1 simulated s per wall s (issue 15);
* quadrotor, batch: :func:`srhc_drake.engine.aerial.simulate_aerial_batch`, the same vehicle,
  law and plan with recoveries, ``batch_runs`` runs of ``batch_t_max`` s (after a warm-up call
  that compiles): runs per wall second and simulated s per wall second (numba threads; the
  recovery replans run in Python).

Figures: simulated seconds per wall second of ``AdvanceTo`` plus reading the logs (median over
``runs`` seeds), and per CPU second of the process (less sensitive to a shared machine).
``run(runs=2, t_max=5.0, batch_runs=200, batch_t_max=20.0) -> dict`` with ``rows`` for
``srhc bench``.
"""

from __future__ import annotations

import statistics
import time


def _one(robot, seed: int, t_max: float, controller=None):
    from srhc_drake.diagrams.builder import build_navigation_diagram, simulate

    nav = build_navigation_diagram(
        robot.world, controller=controller, plant=robot.plant(), body=None
    )
    c0 = time.process_time()
    r = simulate(robot.world, seed, nav=nav, t_max=t_max)
    return r.real_time_factor, r.sim_time / max(time.process_time() - c0, 1e-9), r.sim_time


def _batch(batch_runs: int, batch_t_max: float) -> tuple[list[dict], dict]:
    from srhc_drake.diagrams.robots import QUADROTOR_MARGIN
    from srhc_drake.engine.aerial import simulate_aerial_batch
    from srhc_drake.planning.receding_horizon import RecedingHorizon
    from srhc_drake.scenario import load_scenario

    world = load_scenario("sphere_world_3d").inflated(QUADROTOR_MARGIN)
    rh = RecedingHorizon(world)
    simulate_aerial_batch(world, 2, 0, t_max=0.05, planner=rh)  # warm-up: compiles the kernels
    t0 = time.perf_counter()
    b = simulate_aerial_batch(world, batch_runs, 0, t_max=batch_t_max, planner=rh)
    wall = time.perf_counter() - t0
    rows = [
        {
            "name": "quadrotor, batch: runs per wall s",
            "value": batch_runs / wall,
            "unit": "runs/s",
            "paper": None,
            "goal": None,
            "better": "higher",
        },
        {
            "name": "quadrotor, batch: simulated s per wall s",
            "value": float(b.t_end.sum()) / wall,
            "unit": "sim-s/s",
            "paper": None,
            "goal": None,
            "better": "higher",
        },
    ]
    detail = {
        "runs": batch_runs,
        "t_max": batch_t_max,
        "wall_seconds": wall,
        "recoveries": int(b.recoveries.sum()),
        "goal": int(b.goal.sum()),
        "threads": b.meta["threads"],
    }
    return rows, detail


def run(
    *, runs: int = 2, t_max: float = 5.0, batch_runs: int = 200, batch_t_max: float = 20.0
) -> dict:
    from srhc_drake.diagrams.robots import make_robot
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
    batch_rows, detail["quadrotor_batch"] = _batch(batch_runs, batch_t_max)
    rows += batch_rows
    return {"rows": rows, "runs": runs, "t_max": t_max, **detail}


if __name__ == "__main__":
    for row in run()["rows"]:
        print(f"{row['name']:<60} {row['value']:.3g} {row['unit']}")
