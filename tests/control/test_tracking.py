"""Tracking by TV-LQR and MPC (problems.md P3, P4) and the true-plant simulator."""
import dataclasses

import numpy as np
import pytest

from flexarm.control.law import Controller

from flexarm.control import TVLQR, CvxpyMPC, LQMPC, MPCOptions, OSQPMPC
from flexarm.model.angles import wrapped_error
from flexarm.sim.goal import RunStatus
from flexarm.sim.metrics import tracking_metrics
from flexarm.app.presets import P3, P3_LARGE, P4
from flexarm.app.pipeline import build_controller, run_track
from flexarm.sim.loop import simulate
from flexarm.sim.plant import Plant
from flexarm.sim.trace import Trace

UPRIGHT = np.array([np.pi, 0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def p2(p2_plan):
    problem, sol = p2_plan
    assert sol.success
    return problem.model, sol


@pytest.mark.parametrize("cfg", [P3, P3_LARGE], ids=["small", "large"])
def test_tvlqr_holds_the_swing_up_from_both_perturbations(p2, cfg):
    model, sol = p2
    trace = run_track(cfg, model, sol.xs, sol.us)
    assert trace.ok
    assert np.max(np.abs(trace.xs[-1] - sol.xs[-1])) < 1e-3
    err = np.abs(trace.xs - trace.xs_ref)
    assert err[0, :2].max() >= 0.3 and err[-2000:].max() < 1e-3  # the error goes to zero


def test_mpc_with_the_reports_horizon_holds_the_swing_up(p2):
    model, sol = p2
    trace = run_track(P4, model, sol.xs, sol.us)
    assert trace.ok and np.max(np.abs(trace.xs[-1] - UPRIGHT)) < 1e-2


def test_the_reports_terminal_weight_loses_the_swing_up(p2):
    """problems.md: the report's MPC (terminal Q_T = Q, N = 5) lost the swing-up under this perturbation."""
    model, sol = p2
    trace = run_track(dataclasses.replace(P4, mpc=dataclasses.replace(P4.mpc, terminal="Q_T")), model, sol.xs, sol.us)
    assert np.max(np.abs(wrapped_error(trace.xs[-1], UPRIGHT))) > 0.35 or trace.stopped_at >= 0
    assert not trace.ok and trace.status in (RunStatus.MISSED, RunStatus.DIVERGED)
    assert tracking_metrics(trace)["status"] != "success"


def test_constrained_mpc_holds_the_swing_up_within_its_torque_bound(p2):
    model, sol = p2
    bound = 1.2 * np.max(np.abs(sol.us))
    trace = run_track(dataclasses.replace(P4, mpc=dataclasses.replace(P4.mpc, solver="osqp", u_max=bound)), model, sol.xs, sol.us)
    assert trace.ok and np.max(np.abs(trace.xs[-1] - UPRIGHT)) < 1e-2
    assert np.max(np.abs(trace.us)) <= bound  # exactly: the solver's input is clipped as an actuator would
    assert np.max(np.abs(trace.us)) > 0.99 * bound  # the bound was active: this is no unconstrained run


def test_three_mpc_solvers_agree_without_active_constraints(p2):
    model, sol = p2
    opts = MPCOptions(horizon=8)
    ctrls = [LQMPC(model, sol.xs, sol.us, opts), OSQPMPC(model, sol.xs, sol.us, dataclasses.replace(opts, solver="osqp")),
             CvxpyMPC(model, sol.xs, sol.us, dataclasses.replace(opts, solver="cvxpy"))]
    rng = np.random.default_rng(0)
    for t in (0, 7600, 8000, 8470, 15000, 19995):
        y = sol.xs[t] + rng.normal(0, 0.05, 4)
        u = [c.control(t, y) for c in ctrls]
        tol = 1e-6 * max(1.0, abs(u[0]))  # 1e-6, relative where |u| > 1 N m
        assert abs(u[1] - u[0]) < tol and abs(u[2] - u[0]) < tol


def test_condensed_window_predicts_the_pre_stabilized_inputs_and_velocities():
    """g + G v and vg + V v equal a direct simulation of Δx_{s+1} = A Δx + B (K Δx + v)."""
    from flexarm._kernels.mpc import condense_window

    rng = np.random.default_rng(4)
    n = 6
    A = np.eye(4) + 0.1 * rng.standard_normal((n, 4, 4))
    B = rng.standard_normal((n, 4, 1))
    K = rng.standard_normal((n, 1, 4))
    dx, v = rng.standard_normal(4), rng.standard_normal(n)
    G, g, V, vg = np.zeros((n, n)), np.zeros(n), np.zeros((2 * n, n)), np.zeros(2 * n)  # zero above the diagonal
    condense_window(A, B, K, dx, G, g, V, vg, np.empty((n, 4, 4)))
    x, du, vel = dx.copy(), [], []
    for s in range(n):
        u = K[s, 0] @ x + v[s]
        x = A[s] @ x + B[s, :, 0] * u
        du.append(u)
        vel += [x[2], x[3]]
    assert np.allclose(g + G @ v, du, rtol=1e-12) and np.allclose(vg + V @ v, vel, rtol=1e-12)


def test_osqp_window_predicts_the_riccati_windows_inputs(p2):
    """The QP's free response g is the input sequence of the window's own Riccati policy (a doubled
    feedback here once made later-stage bounds act on inputs 12 N m off)."""
    model, sol = p2
    osq = OSQPMPC(model, sol.xs, sol.us, MPCOptions(horizon=30, u_max=38.0, solver="osqp"))
    t, y = 7900, sol.xs[7900] + 0.01
    osq.control(t, y)
    g, K = osq._solvers[30]["g"], osq._K[:30]
    x, pred = y - sol.xs[t], []
    for s in range(30):
        pred.append(K[s, 0] @ x)
        x = osq.As[t + s] @ x + osq.Bs[t + s, :, 0] * pred[-1]
    assert np.allclose(g, pred, rtol=1e-10, atol=1e-10)


def test_osqp_and_cvxpy_agree_with_active_bounds(p2):
    """Two independent formulations of the constrained window QP: the same first input where the torque
    bound is active over the window."""
    model, sol = p2
    opts = MPCOptions(horizon=8, u_max=30.0)
    osq = OSQPMPC(model, sol.xs, sol.us, dataclasses.replace(opts, solver="osqp", eps=1e-10))
    cvx = CvxpyMPC(model, sol.xs, sol.us, dataclasses.replace(opts, solver="cvxpy", eps=1e-10))
    free = LQMPC(model, sol.xs, sol.us, MPCOptions(horizon=8))
    for t, d in ((0, [0.1, -0.1, 0, 0]), (7700, [0.05, 0.0, 0.3, -0.2]), (8300, [-0.02, 0.03, 0.1, 0.1])):
        y = sol.xs[t] + np.array(d)
        u_osqp, u_cvx = osq.control(t, y), cvx.control(t, y)
        assert abs(free.control(t, y)) > 30.0  # the bound matters here
        assert abs(u_osqp) <= 30.0 + 1e-6
        assert u_osqp == pytest.approx(u_cvx, abs=1e-4)


def test_mpc_with_the_tvlqr_terminal_cost_is_tvlqr(p2):
    """By dynamic programming, the window LQ with the TV-LQR cost-to-go as terminal weight has the
    TV-LQR's first gain: the two controllers give the same input."""
    model, sol = p2
    opts = MPCOptions(horizon=5, Q=(1e4, 1e4, 100.0, 100.0), R=1.0)
    mpc = LQMPC(model, sol.xs, sol.us, opts)
    lqr = TVLQR(model, sol.xs, sol.us, np.diag(opts.Q), 1.0, np.diag(opts.Q))
    rng = np.random.default_rng(1)
    for t in (0, 8000, 12000):
        y = sol.xs[t] + rng.normal(0, 0.1, 4)
        assert mpc.control(t, y) == pytest.approx(lqr.control(t, y), rel=1e-9, abs=1e-9)


def test_real_time_iteration_holds_a_large_perturbation(p2):
    model, sol = p2
    cfg = dataclasses.replace(P4, mpc=dataclasses.replace(P4.mpc, relinearize=True), delta=(0.5, -0.6, 0.2, 0.2))
    trace = run_track(cfg, model, sol.xs, sol.us)
    assert trace.ok and np.max(np.abs(trace.xs[-1] - UPRIGHT)) < 1e-2


class _PerSample(Controller):
    """A TV-LQR seen through the generic per-sample loop (it declares no compiled law)."""

    def __init__(self, lqr):
        self.lqr, self.name, self.dt, self.model = lqr, "tvlqr-loop", lqr.dt, lqr.model

    def control(self, t, y):
        return self.lqr.control(t, y)

    def reference(self):
        return self.lqr.reference()


def test_compiled_and_per_sample_loops_agree_on_a_noisy_delayed_saturated_plant(p2):
    model, sol = p2
    lqr = build_controller(P3, model, sol.xs, sol.us)
    plant = Plant(params=model.params.with_overrides(["m2=1.6"]), substeps=2, measurement_noise=(1e-3, 1e-3, 1e-2, 1e-2),
                  process_noise=(0, 0, 1e-4, 1e-4), torque_limit=60.0, delay=2, seed=7)
    x0 = sol.xs[0] + np.array([0.1, -0.1, 0, 0])
    a, b = simulate(lqr, x0, plant), simulate(_PerSample(lqr), x0, plant)
    assert a.status == b.status
    assert np.allclose(a.xs, b.xs, rtol=0, atol=1e-10, equal_nan=True)
    assert np.max(np.abs(a.us[:-1])) <= 60.0


def test_delay_applies_the_command_k_samples_late(p2):
    model, sol = p2
    lqr = build_controller(P3, model, sol.xs, sol.us)
    trace = simulate(_PerSample(lqr), sol.xs[0] + np.array([0.2, 0, 0, 0]), Plant(delay=3))
    assert np.allclose(trace.us[:3, 0], sol.us[:3, 0])
    expected = lqr.control(0, trace.xs[0])
    assert trace.us[3, 0] == pytest.approx(expected, rel=1e-12)


def test_divergence_is_reported_not_raised(p2):
    model, sol = p2
    lqr = build_controller(P3, model, sol.xs, sol.us)
    trace = simulate(lqr, sol.xs[0], Plant(torque_limit=0.5))  # far too weak to swing up or hold
    assert trace.status == "diverged" or np.max(np.abs(trace.xs[-1] - UPRIGHT)) > 1.0
    weird = Plant(params=model.params.with_overrides(["m2=50", "I2=50"]), max_speed=5.0)
    trace = simulate(lqr, sol.xs[0] + 0.5, weird)
    assert trace.status == "diverged" and trace.stopped_at > 0
    assert np.all(np.isnan(trace.xs[trace.stopped_at + 1:]))
    m = tracking_metrics(trace)
    assert m["status"] == "diverged" and m["final_error"] == np.inf


def test_noise_is_reproducible_by_seed(p2):
    model, sol = p2
    lqr = build_controller(P3, model, sol.xs, sol.us)
    runs = [simulate(lqr, sol.xs[0], Plant(measurement_noise=(0.01,) * 4, seed=s)) for s in (1, 1, 2)]
    assert np.array_equal(runs[0].xs, runs[1].xs) and not np.array_equal(runs[0].xs, runs[2].xs)


def test_tracking_p1_too(p1_plan):
    problem, sol = p1_plan
    for cfg in (P3, P4):
        trace = run_track(cfg, problem.model, sol.xs, sol.us)
        assert trace.ok and np.max(np.abs(trace.xs[-1] - sol.xs[-1])) < 1e-3


def test_metrics_on_a_hand_made_trace():
    time = np.arange(4) * 0.5
    xs_ref = np.zeros((4, 4))
    xs = np.zeros((4, 4))
    xs[:, 0] = [1.0, -1.0, 1.0 + 2 * np.pi, -1.0 - 4 * np.pi]  # whole turns are no error: angles wrap
    us = np.array([[1.0], [-2.0], [3.0], [3.0]])
    tr = Trace(time=time, xs=xs, us=us, xs_ref=xs_ref, us_ref=np.zeros((4, 1)),
               solve_time=np.array([1e-6, 2e-6, 3e-6]), controller="x")
    m = tracking_metrics(tr)
    assert m["rms_error"] == pytest.approx([1.0, 0, 0, 0])
    assert m["final_error"] == pytest.approx(1.0)
    assert m["max_abs_u"] == 3.0
    assert m["control_effort"] == pytest.approx((1 + 4 + 9) * 0.5)
    assert m["step_time_median_s"] == pytest.approx(2e-6)


def test_trace_round_trip(p2, tmp_path):
    model, sol = p2
    trace = run_track(P3, model, sol.xs, sol.us)
    trace.save(tmp_path / "trace.npz")
    back = Trace.load(tmp_path / "trace.npz")
    assert np.array_equal(back.xs, trace.xs) and back.controller == "tvlqr" and back.status == "success"
    with np.load(tmp_path / "trace.npz") as z:
        assert {"time", "xs", "us", "xs_ref", "us_ref", "solve_time"} <= set(z.files)


def test_bad_plant_settings_are_named():
    with pytest.raises(ValueError, match="substeps"):
        Plant(substeps=0)
    with pytest.raises(ValueError, match="measurement_noise"):
        Plant(measurement_noise=(1, 2))
    with pytest.raises(ValueError, match="horizon"):
        MPCOptions(horizon=0)
    with pytest.raises(ValueError, match="relinearize"):
        MPCOptions(relinearize=True, solver="osqp")


def test_lq_mpc_runs_as_its_gain_schedule_in_the_compiled_loop(p2):
    """LQ-MPC declares its gain law, so simulate() runs it compiled: the same run as per sample."""
    model, sol = p2
    mpc = build_controller(P4, model, sol.xs, sol.us)
    fast = simulate(mpc, sol.xs[0] + np.array(P4.delta))
    slow = simulate(_PerSample(mpc), sol.xs[0] + np.array(P4.delta))
    assert fast.info["solve_time"] == "amortized" and slow.info["solve_time"] == "per step"
    np.testing.assert_allclose(fast.xs, slow.xs, rtol=0, atol=1e-9)


def test_a_reference_longer_than_the_declared_law_is_refused(p2):
    """A compiled law runs along its own reference: a run longer than it would read past its gains."""
    model, sol = p2
    lqr = TVLQR(model, sol.xs[:50], sol.us[:49], np.eye(4), 1.0, np.eye(4))
    longer = (np.repeat(sol.xs[:1], 500, 0), np.zeros((500, 1)))
    with pytest.raises(ValueError, match="covers 50 samples, fewer than the run's 500"):
        simulate(lqr, sol.xs[0], reference=longer)
