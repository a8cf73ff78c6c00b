"""One MPC step at N = 5 and N = 50 for every solver (Riccati, the compiled active-set QP, OSQP, cvxpy),
the window QPs alone for the active-set solver, DAQP, proxsuite and OSQP, and TV-LQR on P2.

Run: pip install -e '.[bench]' && python bench/bench_mpc.py
Steps are timed along 2000 consecutive samples of the swing-up (P2) from states 0.01 off the plan, so
the QP solvers warm-start as in closed loop; medians and 99th percentiles in µs, and each constrained
solver's largest input difference from OSQP's. ``mpc_rows()`` returns issue #14's row for bench/run_all.py.
"""
import statistics
import time

import numpy as np

from flexarm.app.pipeline import run_track
from flexarm.ocp.plans import solve_plan
from flexarm.app.presets import P3
from flexarm.ocp.plans import P2
from flexarm.control import MPCOptions, make_mpc
from flexarm._kernels.mpc import qp_work, window_qp
from flexarm._kernels.qp import solve_least_distance

SAMPLES = range(7000, 9000)  # consecutive: warm starts as in closed loop


def _states(sol, seed=1):
    rng = np.random.default_rng(seed)
    return [sol.xs[t] + rng.normal(0, 0.01, 4) for t in SAMPLES]


def step_times(ctrl, sol, samples, states):
    times, us = [], []
    for t, y in zip(samples, states):
        t0 = time.perf_counter()
        us.append(ctrl.control(t, y))
        times.append(time.perf_counter() - t0)
    return np.array(times), np.array(us)


def mpc_steps(model, sol, N, solvers=("riccati", "active-set", "osqp", "cvxpy")):
    """{solver: (median, p99 [s], inputs)} of one MPC step along SAMPLES."""
    bound = 1.2 * np.max(np.abs(sol.us))
    states = _states(sol)
    out = {}
    for solver in solvers:
        opts = MPCOptions(horizon=N, solver=solver, u_max=None if solver == "riccati" else bound,
                          shortcut=False, eps=1e-9)  # OSQP always solves the QP: its true cost
        ctrl = make_mpc(model, sol.xs, sol.us, opts)
        samples = SAMPLES if solver != "cvxpy" else SAMPLES[:60]
        step_times(ctrl, sol, samples[:3], states[:3])  # set-up, first solves, compilation
        ctrl.reset()
        times, us = step_times(ctrl, sol, samples, states)
        out[solver] = (statistics.median(times), float(np.percentile(times, 99)), us)
    return out


def window_qps(model, sol, N):
    """The window QPs (M, lo, hi) along SAMPLES whose unconstrained optimum breaks a bound."""
    ctrl = make_mpc(model, sol.xs, sol.us, MPCOptions(horizon=N, solver="active-set", u_max=1.2 * np.max(np.abs(sol.us))))
    As, Bs, Q, R, P_end, N, u_max, v_max, _, _ = ctrl.law().args
    ws = qp_work(N)
    qps = []
    for t, y in zip(SAMPLES, _states(sol)):
        M, lo, hi = window_qp(As, Bs, Q, R, P_end, sol.xs, ctrl.us_ref, t, N, y, u_max, v_max, ws)
        if np.any(lo > 0) or np.any(hi < 0):
            qps.append((np.array(M), np.array(lo), np.array(hi)))
    return qps


def qp_solvers():
    """{name: solve(M, lo, hi) -> w} for the dense QP solvers that are installed."""
    out = {}

    def active_set(M, lo, hi):
        w = np.empty(M.shape[1])
        solve_least_distance(M, lo, hi, w, np.zeros(M.shape[0] + M.shape[1], dtype=np.int64), 0)
        return w
    out["active-set (cold)"] = active_set
    try:
        import daqp

        def daqp_solve(M, lo, hi):
            n = M.shape[1]
            return daqp.solve(np.eye(n), np.zeros(n), M, hi, lo, np.zeros(len(lo), dtype=np.intc))[0]
        out["DAQP"] = daqp_solve
    except ImportError:
        pass
    try:
        import proxsuite

        def prox_solve(M, lo, hi):
            n = M.shape[1]
            r = proxsuite.proxqp.dense.solve(H=np.eye(n), g=np.zeros(n), C=M, l=lo, u=hi, eps_abs=1e-9)
            return r.x
        out["proxsuite"] = prox_solve
    except ImportError:
        pass
    import osqp
    import scipy.sparse as sp

    def osqp_solve(M, lo, hi):
        s = osqp.OSQP()
        s.setup(P=sp.identity(M.shape[1], format="csc"), q=np.zeros(M.shape[1]), A=sp.csc_matrix(M), l=lo, u=hi,
                eps_abs=1e-9, eps_rel=1e-9, polishing=True, verbose=False, max_iter=20000)
        return s.solve().x
    out["OSQP (set up each time)"] = osqp_solve
    return out


def qp_table(qps):
    """{solver: (median, p99 [s], max |w − w_active-set|)} over the window QPs."""
    solvers = qp_solvers()
    ref = [solvers["active-set (cold)"](*qp) for qp in qps]
    out = {}
    for name, solve in solvers.items():
        solve(*qps[0])
        times, err = [], 0.0
        for qp, w_ref in zip(qps, ref):
            t0 = time.perf_counter()
            w = solve(*qp)
            times.append(time.perf_counter() - t0)
            err = max(err, float(np.max(np.abs(np.asarray(w) - w_ref))))
        out[name] = (statistics.median(times), float(np.percentile(times, 99)), err)
    return out


def mpc_rows(model=None, sol=None):
    """Issue #14's row: the constrained MPC step at N = 50 with the |u| bound, p99 ≤ 100 µs and the same
    inputs as OSQP to 1e-6: [(work, now, reference, ratio, target, met)]."""
    if sol is None:
        problem, sol = solve_plan(P2)
        model = problem.model
    steps = mpc_steps(model, sol, 50, ("active-set", "osqp"))
    (med, p99, u), (omed, op99, ou) = steps["active-set"], steps["osqp"]
    diff = float(np.max(np.abs(u - ou)))
    return [("constrained MPC step, N = 50, |u| bound: median / p99",
             f"{med * 1e6:.0f} / {p99 * 1e6:.0f} µs (|Δu| vs OSQP {diff:.1e})",
             f"OSQP {omed * 1e6:.0f} / {op99 * 1e6:.0f} µs", f"{op99 / p99:.0f}× (p99)", "p99 ≤ 100 µs, |Δu| ≤ 1e-6",
             p99 <= 100e-6 and diff <= 1e-6)]


def main():
    problem, sol = solve_plan(P2)
    model = problem.model
    print("one MPC step along the swing-up (P2), median and 99th percentile [µs]; the QP solvers with |u| ≤ 1.2 max|u*|")
    print(f"{'N':>3} {'solver':<11} {'median':>9} {'p99':>9} {'vs cvxpy':>9} {'max |Δu| vs OSQP':>17}")
    for N in (5, 50):
        steps = mpc_steps(model, sol, N)
        cvx = steps["cvxpy"][0]
        for solver, (med, p99, u) in steps.items():
            n = len(u)
            diff = "" if solver == "riccati" else f"{np.max(np.abs(u - steps['osqp'][2][:n])):.1e}"
            print(f"{N:>3} {solver:<11} {med * 1e6:>9.1f} {p99 * 1e6:>9.1f} {cvx / med:>8.0f}× {diff:>17}")
    for N in (5, 50):
        qps = window_qps(model, sol, N)
        print(f"\nthe window QP alone, N = {N}: {len(qps)} windows along the samples with a bound active "
              "(no warm start for any solver) [µs]")
        print(f"{'solver':<24} {'median':>9} {'p99':>9} {'max |Δw| vs active-set':>23}")
        for name, (med, p99, err) in qp_table(qps).items():
            print(f"{name:<24} {med * 1e6:>9.1f} {p99 * 1e6:>9.1f} {err:>23.1e}")
    t0 = time.perf_counter()
    trace = run_track(P3, model, sol.xs, sol.us)
    print(f"\nTV-LQR on P2 (gains + 20000-sample closed loop): {(time.perf_counter() - t0) * 1e3:.1f} ms, "
          f"{trace.status}")
    for row in mpc_rows(model, sol):
        print(" | ".join(str(c) for c in row))


if __name__ == "__main__":
    main()
