"""The fused Newton direction (linearization and gradients inside the Riccati sweep, the cost inside the
rollout) against the same iteration done one pass at a time, and against P1's iterates as they were
before the fusion: the same iterates to round-off, for the regularized and exact Hessians, with a torque
box and a soft velocity bound, on Euler and RK4, with Coulomb friction, and where damping is needed."""
import dataclasses

import numpy as np
import pytest

from flexarm import ArmParams
from flexarm.ocp.plans import build_problem
from flexarm.ocp.plans import P1
from flexarm.ocp.cost import TrackingCost
from flexarm.ocp.newton import NewtonOptions, _direction, solve_newton, trial_cost
from flexarm.ocp.problem import OCProblem
from test_newton import short_swing_up


class ByPasses:
    """A DiscreteModel seen only through the SolverModel protocol (no ``kernel_params``): Newton then
    takes each direction as separate passes (linearize_into, gradients, solve_lq, closed_loop_into,
    cost_of), the path before the fusion."""

    def __init__(self, model):
        self._model = model
        self.dt, self.integrator, self.params = model.dt, model.integrator, model.params

    def rollout(self, x0, us):
        return self._model.rollout(x0, us)

    def linearize_into(self, xs, us, As, Bs):
        self._model.linearize_into(xs, us, As, Bs)

    def hessians_into(self, xs, us, out):
        self._model.hessians_into(xs, us, out)

    def closed_loop_into(self, xs, us, K_, sigma, gamma, xs_new, us_new, u_max=np.inf):
        return self._model.closed_loop_into(xs, us, K_, sigma, gamma, xs_new, us_new, u_max)


def by_passes(problem: OCProblem) -> OCProblem:
    return dataclasses.replace(problem, model=ByPasses(problem.model))


def assert_same_iterates(fused, passes, rel=1e-12):
    assert fused.status is passes.status and len(fused.history) == len(passes.history)
    assert np.allclose(fused.costs, passes.costs, rtol=rel, atol=0)
    assert np.array_equal(fused.steps, passes.steps)
    assert np.allclose(fused.du_squared, passes.du_squared, rtol=1e-8, atol=1e-14 * fused.du_squared[0])
    assert fused.cost == pytest.approx(passes.cost, rel=rel)
    scale = np.abs(passes.xs).max(axis=0)
    assert np.all(np.abs(fused.xs - passes.xs).max(axis=0) <= rel * 1e2 * scale)
    assert np.abs(fused.us - passes.us).max() <= rel * 1e2 * np.abs(passes.us).max()
    assert fused.info["mu"] == pytest.approx(passes.info["mu"], rel=1e-12)


PLAIN = NewtonOptions(keep_iterates=False)


@pytest.fixture(scope="module")
def p1():
    return build_problem(P1)


def test_p1_regularized_iterates_are_those_before_the_fusion(p1):
    fused = solve_newton(p1, PLAIN)
    assert_same_iterates(fused, solve_newton(by_passes(p1), PLAIN))
    # P1's iterates computed before the fusion (same machine, the unfused kernels).
    before = [8.7418933198158443e+06, 2.7012362235128471e+03, 2.2455775368328073e+03, 2.2455771989938362e+03]
    assert np.allclose(fused.costs, before, rtol=1e-11, atol=0)
    assert np.allclose(fused.xs[-1], [5.2432587342671721e-01, -5.2327583863742444e-01, 7.2223070606188881e-05,
                                      -4.5815108963290365e-04], rtol=0, atol=1e-12)
    assert np.allclose(fused.xs[10000], [0.08731922707170303, -0.08266122688979846, 0.2713186904117187,
                                         -0.2659395987346204], rtol=0, atol=1e-12)
    assert fused.us[-2, 0] == pytest.approx(11.036244065623308, rel=1e-12)


def test_p1_exact_hessian_iterates_are_those_before_the_fusion(p1):
    opts = dataclasses.replace(PLAIN, hessian="exact")
    fused = solve_newton(p1, opts)
    assert fused.success and len(fused.history) == 11
    assert_same_iterates(fused, solve_newton(by_passes(p1), opts))
    assert fused.cost == pytest.approx(2.2455771833980475e+03, rel=1e-11)
    assert np.allclose(fused.xs[-1], [5.2432369311015969e-01, -5.2327364299128731e-01, 7.6607665612611218e-05,
                                      -4.7389941461816506e-04], rtol=0, atol=1e-12)


@pytest.mark.parametrize("hessian", ["regularized", "exact"])
def test_p1_with_a_torque_box_and_a_velocity_bound(p1, hessian):
    """Both bounds active: the box clamps the feed-forward at some stages, the soft bound adds its
    slope and curvature where |θ̇| exceeds it."""
    problem = dataclasses.replace(p1, u_max=10.0, velocity_max=0.25, velocity_penalty=1e4)
    opts = dataclasses.replace(PLAIN, hessian=hessian, max_iter=30)
    fused = solve_newton(problem, opts)
    passes = solve_newton(by_passes(problem), opts)
    assert fused.success, fused.message
    assert np.sum(np.abs(fused.us[:-1, 0]) >= 10.0 - 1e-12) > 0
    assert np.max(np.abs(fused.xs[:, 2:])) > 0.25
    assert_same_iterates(fused, passes, rel=1e-11)


@pytest.mark.parametrize("hessian", ["regularized", "exact"])
def test_rk4_with_coulomb_friction(hessian):
    cfg = dataclasses.replace(P1, T=3000, n_before=1000, n_transition=1000, integrator="rk4",
                              params=ArmParams(cf1=0.05, cf2=0.03))
    problem = build_problem(cfg)
    opts = dataclasses.replace(PLAIN, hessian=hessian, max_iter=40)
    fused = solve_newton(problem, opts)
    assert fused.success, fused.message
    assert_same_iterates(fused, solve_newton(by_passes(problem), opts), rel=1e-11)


def test_damped_exact_steps_far_from_the_optimum():
    """The short swing-up whose exact Hessian is indefinite: the same μ schedule, the same iterates to
    round-off while it is damped hard (round-off then grows to ~1e-9 in the middle of its 37 directions,
    on both paths alike) and the same optimum."""
    problem, us_guess = short_swing_up()
    opts = NewtonOptions(hessian="exact", keep_iterates=False)
    fused = solve_newton(problem, opts, guess=(None, us_guess))
    passes = solve_newton(by_passes(problem), opts, guess=(None, us_guess))
    assert fused.success and fused.info["mu"][0] > 0
    assert fused.info["mu"] == passes.info["mu"] and np.array_equal(fused.steps, passes.steps)
    assert np.allclose(fused.costs[:20], passes.costs[:20], rtol=1e-13, atol=0)
    assert np.allclose(fused.costs, passes.costs, rtol=1e-8, atol=0)
    assert fused.cost == pytest.approx(passes.cost, rel=1e-13)
    assert np.abs(fused.xs - passes.xs).max() < 1e-10 and np.abs(fused.us - passes.us).max() < 1e-9


def test_one_fused_direction_equals_the_passes(p1):
    """At P1's first iterate: the LQ solution (gains, feed-forward, cost-to-go at t = 0, Δu), the slope and
    Σ‖Δu‖²."""
    first = solve_newton(p1, dataclasses.replace(PLAIN, max_iter=1, keep_iterates=True)).history[0]
    xs, us = first.xs, first.us[:-1]
    for exact in (False, True):
        a, sa, da = _direction(p1, xs, us, exact)
        b, sb, db = _direction(by_passes(p1), xs, us, exact)
        assert sa == pytest.approx(sb, rel=1e-12) and da == pytest.approx(db, rel=1e-12)
        assert a.P.shape == (1, 4, 4) and a.dxs.shape == (1, 4)  # the fused walk keeps t = 0 only
        for name in ("K", "sigma", "P", "p", "dus"):
            x, y = getattr(a, name), getattr(b, name)[: len(getattr(a, name))]
            assert np.abs(x - y).max() <= 1e-12 * np.abs(y).max(), name


def test_time_varying_weights_are_read_at_each_stage(p1):
    """Per-stage Q (with R constant, then per-stage too): the fused walks read stage t's weights where the
    constant ones are read once, and give the passes' direction, slope, Σ‖Δu‖² and trial cost."""
    first = solve_newton(p1, dataclasses.replace(PLAIN, max_iter=1, keep_iterates=True)).history[0]
    xs, us = first.xs, first.us[:-1]
    scale = 1.0 + np.random.default_rng(1).random(p1.T - 1)
    Qs = p1.cost.Q[None] * scale[:, None, None]
    for R in (p1.cost.R, p1.cost.R[None] * scale[::-1, None, None]):
        problem = dataclasses.replace(p1, cost=TrackingCost(Qs, R, p1.cost.Q_T))
        a, sa, da = _direction(problem, xs, us, False)
        b, sb, db = _direction(by_passes(problem), xs, us, False)
        assert sa == pytest.approx(sb, rel=1e-12) and da == pytest.approx(db, rel=1e-12)
        for name in ("K", "sigma", "dus"):
            x, y = getattr(a, name), getattr(b, name)
            assert np.abs(x - y).max() <= 1e-12 * np.abs(y).max(), name
        tries = [np.empty_like(xs), np.empty_like(us)], [np.empty_like(xs), np.empty_like(us)]
        ja = trial_cost(problem, xs, us, a, 0.5, *tries[0])
        jb = trial_cost(by_passes(problem), xs, us, a, 0.5, *tries[1])
        assert ja == pytest.approx(jb, rel=1e-12) and ja != pytest.approx(trial_cost(p1, xs, us, a, 0.5, *tries[1]))
