"""The figures the CLI writes, checked from their data (artists, limits, labels, tick values),
not only that a PNG exists (issue 26, item 1)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from srhc_drake.planning.plan_selection import plan_scenario  # noqa: E402
from srhc_drake.scenario.model import load_scenario  # noqa: E402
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
