"""The figures the CLI writes, checked from their data (artists, limits, labels, tick values),
not only that a PNG exists (issue 26, item 1)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from srhc_drake.planning.plan_selection import plan_scenario  # noqa: E402
from srhc_drake.scenario import load_scenario  # noqa: E402
from srhc_drake.viz import scene_figures  # noqa: E402


def legend_texts(ax) -> list[str]:
    legend = ax.get_legend()
    assert legend is not None
    return [t.get_text() for t in legend.get_texts()]


def circles(ax, radius: float, tol: float = 1e-6) -> list[np.ndarray]:
    """Centres of the drawn circles (lines of 181 points, patches) of the given radius."""
    from matplotlib.patches import Circle

    out = []
    for line in ax.get_lines():
        x, y = (np.asarray(a, float) for a in line.get_data())
        if x.size == 181:
            c = np.array([x[:-1].mean(), y[:-1].mean()])
            if abs(np.hypot(x[0] - c[0], y[0] - c[1]) - radius) < tol:
                out.append(c)
    for p in ax.patches:
        if isinstance(p, Circle) and abs(p.get_radius() - radius) < tol:
            out.append(np.asarray(p.center, float))
    return out


def even(values) -> bool:
    d = np.diff(np.asarray(values, float))
    return d.size >= 2 and np.allclose(d, d[0], rtol=1e-9, atol=1e-12)


def colorbar_fits(fig, ax, cax) -> None:
    fig.canvas.draw()
    a, c = ax.get_window_extent(), cax.get_window_extent()
    assert c.height == pytest.approx(a.height, rel=0.01)
    assert c.y0 == pytest.approx(a.y0, abs=2)
    ticks = [t for t in cax.get_yticks() if cax.get_ylim()[0] <= t <= cax.get_ylim()[1]]
    assert even(ticks), ticks


@pytest.fixture(scope="module")
def paper():
    sc = load_scenario("paper_fig2")
    return sc, plan_scenario(sc)


@pytest.fixture(scope="module")
def design(paper):
    from srhc_drake.sampled.design import design_for_rate

    return design_for_rate(paper[0], 100.0, 10.0)


def test_plan_figure_colour_bar_is_even_and_sized_and_legend_on_screen(paper):
    sc, plan = paper
    fig = scene_figures.plot_plan(sc, plan)
    ax, cax = fig.axes
    colorbar_fits(fig, ax, cax)
    texts = legend_texts(ax)
    assert "workspace boundary" not in texts  # the zoomed view does not reach it
    plt.close(fig)
    fig = scene_figures.plot_plan(sc, plan, zoom=False)
    assert "workspace boundary" in legend_texts(fig.axes[0])
    plt.close(fig)


def test_plan_figure_at_a_rate_shows_the_design(paper, design):
    sc, plan = paper
    d = design
    assert len(d.plan.domains) != len(plan.domains)  # the design is a different plan
    fig = scene_figures.plot_plan(sc, plan, design=d)
    ax = fig.axes[0]
    texts = " | ".join(legend_texts(ax))
    assert "obstacle buffer δ" in texts and "recovery ball R_i + w" in texts
    # every domain of the DESIGN has its outer circle and its recovery ball R_i + w
    for dom in d.plan.domains:
        got = circles(ax, dom.R) + circles(ax, dom.R + d.shell)
        assert sum(np.allclose(c, dom.center[:2], atol=1e-6) for c in got) >= 2
    for o in sc.obstacles:  # the buffer around every obstacle
        got = circles(ax, float(o.radius) + d.buffer)
        assert any(np.allclose(c, o.center, atol=1e-9) for c in got)
    assert f"{len(d.plan.domains)} domains" in ax.get_title()
    assert "100 Hz" in ax.get_title()
    # the view holds every recovery ball
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    for dom in d.plan.domains:
        r = dom.R + d.shell
        assert x0 <= dom.center[0] - r and dom.center[0] + r <= x1
        assert y0 <= dom.center[1] - r and dom.center[1] + r <= y1
    plt.close(fig)


def test_plan_cli_png_at_a_rate_differs_from_the_plain_plan(tmp_path, monkeypatch):
    """``srhc plan paper_fig2 --rate 100 --u-max 10 --png`` draws the design's figure."""
    from srhc_drake.cli.main import main

    seen = []
    real = scene_figures.plot_plan

    def spy(*a, **k):
        fig = real(*a, **k)
        seen.append((fig.axes[0].get_title(), legend_texts(fig.axes[0])))
        return fig

    monkeypatch.setattr(scene_figures, "plot_plan", spy)
    main(["plan", "paper_fig2", "--png", str(tmp_path / "a.png")])
    main(["plan", "paper_fig2", "--rate", "100", "--u-max", "10", "--png", str(tmp_path / "b.png")])
    assert (tmp_path / "a.png").read_bytes() != (tmp_path / "b.png").read_bytes()
    (ta, la), (tb, lb) = seen
    assert "Hz" not in ta and "100 Hz" in tb
    assert any("recovery ball" in t for t in lb) and not any("recovery ball" in t for t in la)


def _risk_doc(rates=(20.0, 50.0, 100.0), runs=200):
    """A ``srhc risk`` document with the keys the chart reads: the design never collides, the
    naive law collides at 20 Hz only."""
    from srhc_drake.analysis.risk_figure import zero_upper_limit
    from srhc_drake.analysis.statistics import clopper_pearson

    def freq(k):
        return {
            "count": k,
            "p": k / runs,
            "ci95": list(clopper_pearson(k, runs)),
            "upper95_one_sided": clopper_pearson(k, runs, 0.90)[1] if k else zero_upper_limit(runs),
        }

    def row(k, mode):
        f = freq(k)
        r = {
            "mode": mode,
            "rate_hz": 0.0,
            "runs": runs,
            "collisions": k,
            "collision_ci": f["ci95"],
            "collision_upper95": f["upper95_one_sided"],
            "outer_exits": freq(150),
            "recoveries": freq(120),
            "lost": freq(0),
            "uncovered": freq(1),
            "outer_terminations": 30,
            "arrival_time": {"mean": 4.0, "se": 0.1},
            "energy": {"mean": 20.0, "se": 1.0},
        }
        if mode == "design":
            r["risk_bound"] = 1e-3
            r["risk_statement"] = {
                "total_upper": 2e-2,
                "ledger": {"mean": 3e-16},
                "ledger_bounded": {"upper": 0.09},
                "collision_upper": 2e-2,
            }
        return r

    S = [row(0, "design") for _ in rates]
    N = [row(k, "naive") for k in (3, 0, 0)]
    return {
        "scenario": "paper_fig2",
        "u_max": 10.0,
        "runs": runs,
        "rates": list(rates),
        "sampled": S,
        "naive": N,
        "continuous_exact": {"arrival_time": {"mean": 3.4}, "energy": {"mean": 10.6}},
    }


def test_risk_chart_zeros_are_upper_limits_ticks_are_rates_titles_legends_outside():
    from srhc_drake.analysis.risk_figure import risk_figure, zero_upper_limit

    doc = _risk_doc()
    fig = risk_figure(doc)
    axes = fig.axes
    assert len(axes) == 4
    fig.canvas.draw()
    for a in axes:
        assert a.get_title(), "every panel has a title"
        # the x ticks are the rates, written as plain numbers
        assert list(a.get_xticks()) == [20.0, 50.0, 100.0]
        assert [t.get_text() for t in a.get_xticklabels()] == ["20", "50", "100"]
        assert not [
            t for t in a.xaxis.get_minor_ticks() if t.label1.get_visible() and t.label1.get_text()
        ]
        # the legend lies outside the data area (below the axes)
        leg = a.get_legend()
        assert leg is not None
        assert leg.get_window_extent().y1 <= a.get_window_extent().y0 + 1
    a = axes[0]
    ymin = a.get_ylim()[0]
    # nothing drawn as measured at an arbitrary floor: every y value of every line is a real
    # frequency, a limit or a bound, none ≤ 1e-7 (the old chart put zeros at 1e-8)
    measured = [ln for ln in a.get_lines() if ln.get_gid() == "measured"]
    limits = [ln for ln in a.get_lines() if ln.get_gid() == "upper_limit"]
    assert measured and limits
    ys = np.concatenate([np.asarray(ln.get_ydata(), float) for ln in measured])
    assert np.all(ys > 0) and np.allclose(sorted(ys), [3 / 200])  # only the naive 3 of 200
    ys = np.concatenate([np.asarray(ln.get_ydata(), float) for ln in limits])
    assert np.allclose(ys, zero_upper_limit(200))  # 3 design zeros + 2 naive zeros
    assert ys.size == 5
    assert ymin > 1e-7
    # no filled band from a floor
    assert not [c for c in a.collections if type(c).__name__ == "PolyCollection"]
    plt.close(fig)


def test_zero_upper_limit_is_clopper_pearson():
    from srhc_drake.analysis.risk_figure import zero_upper_limit
    from srhc_drake.analysis.statistics import clopper_pearson

    for n in (10, 200, 10_000):
        assert zero_upper_limit(n) == pytest.approx(clopper_pearson(0, n, 0.90)[1], rel=1e-9)


@pytest.fixture(scope="module")
def sensing_plan():
    from srhc_drake.planning.sensing import plan_with_sensing

    sc = load_scenario("sensing_wall_2d")
    return sc, plan_with_sensing(sc)


def _check_sensing_axes(ax, sc, known):
    from matplotlib.patches import Circle

    texts = legend_texts(ax)
    assert "obstacle never sensed (unknown)" in texts
    assert "obstacle sensed (known at the end)" in texts
    assert not any("recovery" in t for t in texts)  # the run had no recovery
    assert any("earlier plan" in t for t in texts)
    obstacles = [p for p in ax.patches if isinstance(p, Circle) and getattr(p, "_srhc_group", None)]
    assert len(obstacles) == len(sc.obstacles)
    for p, k in zip(obstacles, known):
        assert bool(p.get_hatch()) == (not k)  # never-sensed ones hatched, known ones solid
    # the true start, not a replan's
    starts = [ln for ln in ax.get_lines() if ln.get_label() == "start"]
    assert len(starts) == 1
    assert np.allclose(np.ravel(starts[0].get_xydata()), sc.start)
    # the whole workspace in view
    c, r = np.asarray(sc.workspace.center), float(sc.workspace.radius)
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x0 <= c[0] - r and x1 >= c[0] + r and y0 <= c[1] - r and y1 >= c[1] + r


def test_sensing_plan_figure(sensing_plan):
    from srhc_drake.viz.sensing_figures import known_mask, plot_sensing_plan

    sc, sp = sensing_plan
    known = known_mask(sc, sp.sensed_centers, sp.sensed_radii)
    assert int(known.sum()) == int(sp.known_after[-1])  # the planner's own count
    assert 0 < known.sum() < len(known)
    fig = plot_sensing_plan(sc, sp)
    ax, cax = fig.axes
    _check_sensing_axes(ax, sc, known)
    colorbar_fits(fig, ax, cax)
    plt.close(fig)


def test_run_trajectory_figure_with_sensing(sensing_plan, tmp_path, monkeypatch):
    """``srhc run sensing_wall_2d``'s trajectory.png from a run along the sensing plan's domains
    (the figure's inputs: the Markov string's domains, the last plan, the known obstacles)."""
    from types import SimpleNamespace

    from srhc_drake.cli import run as run_cli
    from srhc_drake.viz.sensing_figures import _LastPlan, known_mask

    sc, sp = sensing_plan
    known = known_mask(sc, sp.sensed_centers, sp.sensed_radii)
    last = int(np.max(sp.generation))
    mine = [d for d, g in zip(sp.domains, sp.generation) if int(g) == last]
    plan = _LastPlan(
        mine, np.array([d.center for d in mine]), sp.generations[last].nav, mine[0].center
    )
    segs = [SimpleNamespace(center=d.center, eps=d.eps, R=d.R) for d in sp.domains]
    result = SimpleNamespace(
        x=np.array(sp.waypoints),
        variant="exact",
        seed=0,
        sim_time=25.0,
        recoveries=0,
        markov=SimpleNamespace(segments=segs, termination="goal"),
    )
    figs = []
    monkeypatch.setattr(plt, "close", lambda fig=None: figs.append(fig))
    run_cli.draw_trajectory_png(tmp_path / "t.png", sc, result, plan, known=known)
    (fig,) = figs
    ax, cax = fig.axes
    _check_sensing_axes(ax, sc, known)
    colorbar_fits(fig, ax, cax)
    assert f"{int(known.sum())} of {len(known)} obstacles sensed" in ax.get_title()
    assert (tmp_path / "t.png").stat().st_size > 0
    matplotlib.pyplot.close(fig)


def test_sensing_cli_has_png(tmp_path, monkeypatch):
    from srhc_drake.cli.main import main
    from srhc_drake.viz import sensing_figures

    seen = []
    real = sensing_figures.plot_sensing_plan
    monkeypatch.setattr(
        sensing_figures, "plot_sensing_plan", lambda *a, **k: seen.append(real(*a, **k)) or seen[-1]
    )
    main(["sensing", "sensing_wall_2d", "--runs", "20", "--png", str(tmp_path / "s.png")])
    assert (tmp_path / "s.png").stat().st_size > 0
    assert len(seen) == 1 and "20 batch runs: 0 collisions" in seen[0].axes[0].get_title()
