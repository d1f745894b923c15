"""The aerial study at a tiny size (analysis/studies/aerial.py; the committed one is
results/robots_quadrotor_sphere_world_3d.json): its cells, the Clopper–Pearson interval, the
point-robot reference on the same noise, the Drake run on the same noise, and the chart."""

from __future__ import annotations

from srhc_drake.analysis.studies.aerial import aerial_study, plot_aerial
from srhc_drake.scenario import load_scenario


def test_tiny_aerial_study(tmp_path):
    st = aerial_study(
        load_scenario("sphere_world_3d"),
        q_vs=(1.0, 10.0),
        winds=(1.0,),
        runs=8,
        t_max=1.0,
        drake_runs=1,
    )
    assert [c["q_v"] for c in st["cells"]] == [1.0, 10.0]
    assert st["cells"][0]["bandwidth"] < st["cells"][1]["bandwidth"]
    for c in st["cells"]:
        assert c["runs"] == 8 and 0 <= c["collisions"] <= 8
        assert 0.0 <= c["collision_ci"][0] <= c["collision_ci"][1] <= 1.0
        assert c["goal"] + c["timeouts"] + c["outer_ended"] + c["lost_control"] == 8
        (d,) = c["drake_same_noise"]  # Drake on batch path 0's noise: the same run
        assert d["termination"][0] == d["termination"][1]
        assert d["outer_exits"][0] == d["outer_exits"][1]
    assert st["point_robot"]["runs"] == 8
    assert plot_aerial(st, tmp_path / "a.png").stat().st_size > 1000
