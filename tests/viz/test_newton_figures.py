"""Figure data on request: a plan solved without it is the same solve, minus the snapshots and the
Armijo curve samples (which cost one rollout each)."""
import dataclasses

import numpy as np
import pytest

from golden import P1_COST

from flexarm.ocp.plans import solve_plan
from flexarm.ocp.plans import P1


@pytest.fixture(scope="module")
def both(p1_plan, p1_plan_with_figures):
    return p1_plan[1], p1_plan_with_figures[1]


def test_a_plan_without_figures_is_the_same_solve(both):
    plain, drawn = both
    assert plain.success and drawn.success
    assert plain.cost == pytest.approx(P1_COST, rel=1e-6)
    assert plain.cost == drawn.cost and plain.nit == drawn.nit and len(plain.history) == len(drawn.history)
    assert np.array_equal(plain.costs, drawn.costs) and np.array_equal(plain.steps, drawn.steps)
    assert np.array_equal(plain.xs, drawn.xs) and np.array_equal(plain.us, drawn.us)
    assert np.allclose(plain.xs[-1], [np.deg2rad(30), -np.deg2rad(30), 0, 0], atol=5e-3)
    for a, b in zip(plain.history, drawn.history):
        if a.armijo is not None:
            assert np.array_equal(a.armijo.steps_tried, b.armijo.steps_tried)
            assert np.array_equal(a.armijo.costs_tried, b.armijo.costs_tried)


def test_only_a_plan_for_figures_keeps_iterates_and_samples_the_line_searches(both):
    plain, drawn = both
    searched = [h for h in plain.history if h.armijo is not None]
    assert searched
    assert all(h.armijo.curve_steps is None and h.armijo.curve_costs is None for h in searched)
    assert all(h.xs is None and h.us is None for h in plain.history)
    points = P1.newton.armijo_curve_points
    assert points > 0
    for h in drawn.history:
        assert h.xs is not None and h.xs.shape == (P1.T, 4) and h.us.shape == (P1.T, 1)
        if h.armijo is not None:
            assert h.armijo.curve_steps.shape == (points,) and np.all(np.isfinite(h.armijo.curve_costs))
            assert h.armijo.curve_costs[0] == h.armijo.phi0


def test_figures_follow_the_config(both):
    """figures=True collects what cfg.newton asks for, and nothing it does not."""
    cfg = dataclasses.replace(P1, newton=dataclasses.replace(P1.newton, armijo_curve_points=0, keep_iterates=False))
    _, sol = solve_plan(cfg, figures=True)
    assert sol.cost == both[0].cost
    assert all(h.xs is None and (h.armijo is None or h.armijo.curve_steps is None) for h in sol.history)


def test_stacked_figures_keep_every_text_inside_and_off_the_next_panel():
    """The stacked-panel figures have fixed margins (no layout engine): with wide tick labels, an
    offset text and long labels, every text stays inside the figure, and no panel's texts reach into
    the panel above."""
    from types import SimpleNamespace

    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from flexarm.viz import plotting

    t = np.linspace(0.0, 10.0, 501)
    xs = np.c_[-12345.6 * np.sin(t), 2.5e-4 * np.cos(t), 1e6 + 30 * np.sin(t), -np.cos(t)]
    us = (-40000.0 * np.sin(3 * t))[:-1, None]
    trace = SimpleNamespace(controller="tvlqr", solver="riccati", time=t, xs=xs, xs_ref=0.9 * xs, us=us,
                            us_ref=0.8 * us)
    figures = [plotting.tracking(trace), plotting.tracking_errors(trace),
               plotting.board_timeseries(t, xs, np.c_[np.r_[us[:, 0], 0.0], np.zeros(len(t))], 6.0, title="board")]
    for fig in figures:
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        box = fig.bbox
        renderer = canvas.get_renderer()
        drawn = [ax.get_tightbbox(renderer) for ax in fig.axes] + [  # an axes' drawn ticks, labels, legend
            t.get_window_extent(renderer) for t in fig.texts if t.get_text()]
        for e in drawn:
            assert box.x0 - 1 <= e.x0 and e.x1 <= box.x1 + 1 and box.y0 - 1 <= e.y0 and e.y1 <= box.y1 + 1
        axes = fig.axes
        for upper, lower in zip(axes, axes[1:]):  # stacked top to bottom
            assert lower.get_tightbbox(renderer).y1 <= upper.get_window_extent(renderer).y0 + 1, lower.get_ylabel()
