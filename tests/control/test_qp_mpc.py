"""The compiled constrained MPC: the dual active-set QP solver against OSQP and the KKT conditions,
the MPC's inputs against OSQP's on the same windows with active bounds, and its batched kernel against
its per-sample law."""
import dataclasses

import numpy as np
import pytest

from flexarm.control import MPCOptions, make_mpc
from flexarm._kernels.qp import INFEASIBLE, SOLVED, solve_least_distance
from flexarm.errors import SolverError
from flexarm.sim.loop import run_law_batch, simulate
from flexarm.sim.plant import Plant, PlantArrays


def _random_qp(rng, n, m):
    """A feasible least-distance QP: bounds around M w0, some one-sided."""
    M = rng.normal(size=(m, n))
    c = M @ rng.normal(size=n) * 2
    lo, hi = c - rng.uniform(0.1, 2, m), c + rng.uniform(0.1, 2, m)
    lo[rng.random(m) < 0.2] = -np.inf
    hi[rng.random(m) < 0.1] = np.inf
    return M, lo, hi


def _osqp(M, lo, hi):
    import osqp
    import scipy.sparse as sp

    s = osqp.OSQP()
    s.setup(P=sp.identity(M.shape[1], format="csc"), q=np.zeros(M.shape[1]), A=sp.csc_matrix(M), l=lo, u=hi,
            eps_abs=1e-11, eps_rel=1e-11, max_iter=200000, polishing=True, verbose=False)
    return s.solve()


def test_solver_meets_kkt_and_equals_osqp_on_random_problems():
    rng = np.random.default_rng(0)
    for _ in range(60):
        n, m = int(rng.integers(1, 25)), int(rng.integers(1, 50))
        M, lo, hi = _random_qp(rng, n, m)
        w, active = np.empty(n), np.zeros(m + n, dtype=np.int64)
        status, k, _ = solve_least_distance(M, lo, hi, w, active, 0)
        assert status == SOLVED
        Mw = M @ w
        assert np.all(Mw >= lo - 1e-9) and np.all(Mw <= hi + 1e-9)  # primal feasible
        # stationarity w = Σ λ_i s_i M_i with λ ≥ 0 over the active bounds, each of which holds with equality
        rows, signs = np.abs(active[:k]) - 1, np.sign(active[:k])
        lam = np.linalg.lstsq((signs[:, None] * M[rows]).T, w, rcond=None)[0]
        assert np.allclose((signs[:, None] * M[rows]).T @ lam, w, atol=1e-9) and np.all(lam >= -1e-9)
        assert np.allclose(Mw[rows], np.where(signs > 0, lo[rows], hi[rows]), atol=1e-9)
        ref = _osqp(M, lo, hi)
        assert ref.info.status == "solved"
        assert np.abs(w - ref.x).max() < 1e-7


def test_a_warm_start_from_the_solution_adds_no_bound_and_a_wrong_one_is_repaired():
    rng = np.random.default_rng(1)
    M, lo, hi = _random_qp(rng, 10, 30)
    w, active = np.empty(10), np.zeros(40, dtype=np.int64)
    _, k, added = solve_least_distance(M, lo, hi, w, active, 0)
    assert k > 0 and added > 0
    w2, again = np.empty(10), active.copy()
    status, k2, added2 = solve_least_distance(M, lo, hi, w2, again, k)
    assert status == SOLVED and added2 == 0 and k2 == k and np.abs(w2 - w).max() < 1e-12
    wrong = np.array([-(i + 1) for i in range(10)] + [0] * 30, dtype=np.int64)  # every upper bound of rows 0..9
    w3 = np.empty(10)
    status, _, _ = solve_least_distance(M, lo, hi, w3, wrong, 10)
    assert status == SOLVED and np.abs(w3 - w).max() < 1e-9


def test_infeasible_bounds_are_reported():
    M = np.array([[1.0], [1.0]])
    lo, hi = np.array([1.0, -np.inf]), np.array([np.inf, 0.0])  # w ≥ 1 and w ≤ 0
    status, _, _ = solve_least_distance(M, lo, hi, np.empty(1), np.zeros(2, dtype=np.int64), 0)
    assert status == INFEASIBLE


@pytest.fixture(scope="module")
def p2(p2_plan):
    problem, sol = p2_plan
    return problem.model, sol


@pytest.mark.parametrize("N, velocity_max", [(5, None), (50, None), (20, 8.0)])
def test_active_set_mpc_equals_osqp_on_windows_with_active_bounds(p2, N, velocity_max):
    """The same inputs as OSQP to 1e-6 along consecutive samples (warm starts) where the torque bound is
    active over the window, and where the velocity bound is."""
    model, sol = p2
    opts = MPCOptions(horizon=N, u_max=1.2 * np.max(np.abs(sol.us)), velocity_max=velocity_max, eps=1e-10,
                      shortcut=False)
    qp, osq = (make_mpc(model, sol.xs, sol.us, dataclasses.replace(opts, solver=s)) for s in ("active-set", "osqp"))
    rng = np.random.default_rng(2)
    active = 0
    for t in range(7700, 7900, 2 if N == 50 else 1):
        y = sol.xs[t] + rng.normal(0, [0.05, 0.05, 0.3, 0.3])
        u_qp, u_osqp = qp.control(t, y), osq.control(t, y)
        assert abs(u_qp - u_osqp) < 1e-6 * max(1.0, abs(u_osqp))
        active += qp.work.state[0] > 0
    assert active > 20  # bounds were active in many windows: this is no unconstrained comparison


def test_active_set_mpc_holds_the_swing_up_and_its_batched_kernel_equals_its_per_sample_law(p2):
    model, sol = p2
    bound = 1.2 * np.max(np.abs(sol.us))
    ctrl = make_mpc(model, sol.xs, sol.us, MPCOptions(horizon=5, Q=(1e4, 1e4, 100, 100), R=1e-3, u_max=bound,
                                                      solver="active-set"))
    x0 = sol.xs[0] + np.array([0.1, -0.1, 0.0, 0.0])
    plant = Plant(params=model.params, dt=model.dt, measurement_noise=(0, 0, 0.05, 0.05), seed=3, delay=1)
    trace = simulate(ctrl, x0, plant)
    assert trace.ok and bound * 0.99 < np.max(np.abs(trace.us)) <= bound * (1 + 1e-12)
    a = PlantArrays.stack([plant, plant])
    X0 = np.array([x0, x0 + [0.05, 0.0, 0.0, 0.0]])
    final, stopped, reached = run_law_batch(ctrl.law(), X0, a, sol.xs[-1], np.array([0.35, 0.35, 1.0, 1.0]))
    assert stopped[0] == -1 and np.allclose(final[0], trace.xs[-1], rtol=0, atol=1e-10)


def test_an_infeasible_window_ends_the_run_as_a_failed_solver(p2):
    model, sol = p2
    ctrl = make_mpc(model, sol.xs, sol.us, MPCOptions(horizon=10, u_max=0.5, velocity_max=0.1, solver="active-set"))
    with pytest.raises(SolverError, match="infeasible"):
        ctrl.control(7800, sol.xs[7800])
    trace = simulate(ctrl, sol.xs[0])
    assert trace.status.value == "solver_failed" and "infeasible" in trace.message
