"""P1 solved three ways in one run: flexarm's Newton, the same algorithm as a per-timestep NumPy loop,
and CasADi's IPOPT on the full NLP (all x_t, u_t as variables, the Euler dynamics as equalities).

Run: pip install -e '.[bench]' && python bench/bench_newton.py
Prints iterations, final cost and wall time for each, the ratios, flexarm's time per iteration and per
kernel, and the compile time (a fresh cache vs a second process reusing it).
"""
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from baseline_numpy import NumpyArm, newton as numpy_newton  # noqa: E402

from flexarm import _kernels as K  # noqa: E402
from flexarm.ocp.lq import solve_lq  # noqa: E402
from flexarm.ocp.newton import NewtonOptions, solve_newton  # noqa: E402
from flexarm.app.presets import P1# noqa: E402
from flexarm.app.pipeline import build_problem


def solve_ipopt(problem, max_iter=200):
    import casadi as ca

    p = problem.model.params
    a, b, c, d, e, f1, f2 = p.vector()
    x = ca.SX.sym("x", 4)
    u = ca.SX.sym("u")
    M = ca.vertcat(ca.horzcat(a + 2 * b * ca.cos(x[1]), c + b * ca.cos(x[1])), ca.horzcat(c + b * ca.cos(x[1]), c))
    rhs = ca.vertcat(u + b * ca.sin(x[1]) * x[3] * (x[3] + 2 * x[2]) - f1 * x[2] - d * ca.sin(x[0]) - e * ca.sin(x[0] + x[1]),
                     -b * ca.sin(x[1]) * x[2] ** 2 - f2 * x[3] - e * ca.sin(x[0] + x[1]))
    qdd = ca.solve(M, rhs)
    F = ca.Function("F", [x, u], [x + problem.dt * ca.vertcat(x[2], x[3], qdd)])
    T = problem.T
    X = ca.MX.sym("X", 4, T)
    U = ca.MX.sym("U", 1, T - 1)
    Fm = F.map(T - 1)
    xr, ur = problem.reference.xs.T, problem.reference.us[: T - 1].T
    Q, R, QT = problem.cost.Q, problem.cost.R, problem.cost.Q_T
    dX = X[:, : T - 1] - xr[:, : T - 1]
    dU = U - ur
    J = 0.5 * ca.sum2(ca.sum1(dX * ca.mtimes(Q, dX))) + 0.5 * R[0, 0] * ca.sumsqr(dU)
    dT = X[:, T - 1] - xr[:, T - 1]
    J += 0.5 * ca.mtimes(dT.T, ca.mtimes(QT, dT))
    g = ca.vertcat(ca.vec(X[:, 1:] - Fm(X[:, : T - 1], U)), X[:, 0] - problem.x0)
    nlp = {"x": ca.vertcat(ca.vec(X), ca.vec(U)), "f": J, "g": g}
    solver = ca.nlpsol("ipopt", "ipopt", nlp, {"ipopt.print_level": 0, "print_time": False,
                                                "ipopt.max_iter": max_iter, "ipopt.tol": 1e-10})
    x_init = np.concatenate([np.repeat(problem.reference.xs[:1], T, 0).ravel(),
                             np.repeat(problem.reference.us[:1], T - 1, 0).ravel()])
    t = time.perf_counter()
    res = solver(x0=x_init, lbg=0, ubg=0)
    wall = time.perf_counter() - t
    stats = solver.stats()
    return float(res["f"]), int(stats["iter_count"]), wall, stats["return_status"]


def kernel_times(problem, sol, repeats=30):
    T = problem.T
    p, dt = problem.model.params.vector(), problem.dt
    xs, us = sol.xs, np.ascontiguousarray(sol.us[: T - 1])
    def med(fn):
        fn()
        ts = []
        for _ in range(repeats):
            t = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t)
        return statistics.median(ts)
    As, Bs = K.linearize(xs, us, p, dt, 0)
    q, r, qT = problem.gradients(xs, us)
    Qs, Rs = problem.weights
    lq = solve_lq(As, Bs, Qs, Rs, problem.cost.Q_T, q=q, r=r, q_T=qT)
    xn, un = np.empty_like(xs), np.empty_like(us)
    return {
        "linearization": med(lambda: K.linearize(xs, us, p, dt, 0)),
        "cost gradients": med(lambda: problem.gradients(xs, us)),
        "backward pass (Riccati + forward Δx)": med(lambda: solve_lq(As, Bs, Qs, Rs, problem.cost.Q_T, q=q, r=r, q_T=qT)),
        "closed-loop rollout (one Armijo trial)": med(lambda: problem.model.closed_loop_into(xs, us, lq.K, lq.sigma, 0.5, xn, un)),
        "cost": med(lambda: problem.cost_of(xs, us)),
    }


def compile_times():
    """Seconds to import flexarm and solve a tiny P1 in a fresh process: once with an empty numba cache
    (compiles everything), once more reusing it."""
    code = ("import time; t=time.perf_counter(); import dataclasses; from flexarm.app.presets import P1; from flexarm.app.pipeline import solve_plan; "
            "solve_plan(dataclasses.replace(P1, T=300, n_before=100, n_transition=100)); print(time.perf_counter()-t)")
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        out = [float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                    check=True).stdout.split()[-1]) for _ in range(2)]
    return out


def main():
    problem = build_problem(P1)
    opts = NewtonOptions(keep_iterates=False)
    solve_newton(problem, opts)  # warm: loads the compiled kernels
    walls = []
    for _ in range(15):
        t = time.perf_counter()
        sol = solve_newton(problem, opts)
        walls.append(time.perf_counter() - t)
    t_fast = statistics.median(walls)  # median of 7 whole solves
    n_fast = len(sol.history)

    arm = NumpyArm(problem.model.params, problem.dt)
    ref = problem.reference
    t = time.perf_counter()
    _, _, costs = numpy_newton(arm, ref.xs, ref.us, problem.cost.Q, problem.cost.R, problem.cost.Q_T, problem.x0)
    t_slow = time.perf_counter() - t
    n_slow = len(costs)
    # The baseline records the cost at each direction; its final cost is the last one.
    J_slow = costs[-1]

    try:
        J_ip, n_ip, t_ip, status_ip = solve_ipopt(problem)
    except ImportError:
        J_ip = n_ip = t_ip = status_ip = None

    print(f"P1: T = {problem.T}, regularized Newton, tol 1e-5 (directions include the final one; "
          f"flexarm's wall time is the median of 15 solves, the others' a single one)")
    print(f"{'solver':<22} {'directions':>10} {'final cost':>20} {'wall [s]':>10} {'per direction [ms]':>19}")
    print(f"{'flexarm':<22} {n_fast:>10} {sol.cost:>20.10f} {t_fast:>10.4f} {t_fast / n_fast * 1e3:>19.3f}")
    print(f"{'numpy per-timestep':<22} {n_slow:>10} {J_slow:>20.10f} {t_slow:>10.3f} {t_slow / n_slow * 1e3:>19.1f}")
    if J_ip is not None:
        print(f"{'casadi ipopt':<22} {n_ip:>10} {J_ip:>20.10f} {t_ip:>10.3f} {'':>19}   ({status_ip})")
    print(f"per-direction speed-up vs numpy: {(t_slow / n_slow) / (t_fast / n_fast):.0f}×")
    if J_ip is not None:
        print(f"whole-solve speed-up vs IPOPT: {t_ip / t_fast:.0f}×;  "
              f"cost difference vs IPOPT: {abs(sol.cost - J_ip) / J_ip:.2e} relative")
    print(f"cost difference vs numpy: {abs(sol.cost - J_slow) / J_slow:.2e} relative")
    print("flexarm kernels at T = 20000 [ms]:")
    for name, sec in kernel_times(problem, sol).items():
        print(f"  {name:<40} {sec * 1e3:8.3f}")
    cold, warm = compile_times()
    print(f"import + tiny solve in a fresh process: {cold:.1f} s with an empty numba cache, "
          f"{warm:.2f} s reusing it")


if __name__ == "__main__":
    main()
