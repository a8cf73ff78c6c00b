"""Figure data on request: a plan solved without it is the same solve, minus the snapshots and the
Armijo curve samples (which cost one rollout each)."""
import dataclasses

import numpy as np
import pytest

from flexarm.app.pipeline import solve_plan
from flexarm.app.presets import P1


@pytest.fixture(scope="module")
def both():
    _, plain = solve_plan(P1)
    _, drawn = solve_plan(P1, figures=True)
    return plain, drawn


def test_a_plan_without_figures_is_the_same_solve(both):
    plain, drawn = both
    assert plain.success and drawn.success
    assert plain.cost == pytest.approx(2245.5772, rel=1e-6)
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
