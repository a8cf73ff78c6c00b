"""One MPC step at N = 5 and N = 50 for the three solvers (Riccati, OSQP, cvxpy), and TV-LQR on P2.

Run: python bench/bench_mpc.py   (medians over many samples along the swing-up, and the ratios)
"""
import statistics
import time

import numpy as np

from flexarm.control import MPCOptions, make_mpc
from flexarm.app.presets import P2, P3
from flexarm.app.pipeline import run_track, solve_plan


def step_times(ctrl, sol, samples, rng):
    times = []
    for t in samples:
        y = sol.xs[t] + rng.normal(0, 0.01, 4)
        t0 = time.perf_counter()
        ctrl.control(t, y)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), float(np.percentile(times, 99))


def main():
    problem, sol = solve_plan(P2)
    model = problem.model
    bound = 1.2 * np.max(np.abs(sol.us))
    rows = []
    for N in (5, 50):
        for solver, count in (("riccati", 4000), ("osqp", 2000), ("cvxpy", 60)):
            opts = MPCOptions(horizon=N, solver=solver, u_max=None if solver == "riccati" else bound,
                              shortcut=False)  # always solve the QP: its true cost
            ctrl = make_mpc(model, sol.xs, sol.us, opts)
            samples = range(7000, 7000 + count)  # consecutive samples: warm starts as in closed loop
            step_times(ctrl, sol, samples[:5], np.random.default_rng(0))  # set-up, first solves
            med, p99 = step_times(ctrl, sol, samples, np.random.default_rng(1))
            rows.append((N, solver, med, p99))
    print("one MPC step along the swing-up (P2), median and 99th percentile [µs]; osqp, cvxpy with |u| ≤ 1.2 max|u*|")
    print(f"{'N':>3} {'solver':<8} {'median':>10} {'p99':>10} {'vs cvxpy':>9}")
    for N, solver, med, p99 in rows:
        cvx = next(m for n, s, m, _ in rows if n == N and s == "cvxpy")
        print(f"{N:>3} {solver:<8} {med * 1e6:>10.1f} {p99 * 1e6:>10.1f} {cvx / med:>8.0f}×")
    t0 = time.perf_counter()
    trace = run_track(P3, model, sol.xs, sol.us)
    print(f"TV-LQR on P2 (gains + 20000-sample closed loop): {(time.perf_counter() - t0) * 1e3:.1f} ms, "
          f"{trace.status}")


if __name__ == "__main__":
    main()
