"""The aerial study at a tiny size (analysis/aerial.py; the committed one is
results/robots_quadrotor_sphere_world_3d.json): its cells, the Clopper–Pearson interval, the
point-robot reference and the chart."""

from __future__ import annotations

from analysis.aerial import aerial_study, plot_aerial
from srhc_drake.scenario import load_scenario


def test_tiny_aerial_study(tmp_path):
    st = aerial_study(load_scenario("sphere_world_3d"), q_vs=(1.0, 10.0), winds=(1.0,), runs=1,
                      t_max=0.5, batch_runs=50)  # fmt: skip
    assert [c["q_v"] for c in st["cells"]] == [1.0, 10.0]
    assert st["cells"][0]["bandwidth"] < st["cells"][1]["bandwidth"]
    for c in st["cells"]:
        assert c["runs"] == 1 and c["collisions"] in (0, 1)
        assert 0.0 <= c["collision_ci"][0] <= c["collision_ci"][1] <= 1.0
    assert st["point_robot_batch"]["runs"] == 50
    assert plot_aerial(st, tmp_path / "a.png").stat().st_size > 1000
