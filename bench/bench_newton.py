"""P1 solved by flexarm's Newton beside a tight C reference of the same iteration, a per-timestep NumPy
loop, and CasADi's IPOPT on the full NLP (all x_t, u_t as variables, the Euler dynamics as equalities).

Run: pip install -e '.[bench]' && python bench/bench_newton.py   (``--c-only``: the C comparison alone)

First the table of issue #14: flexarm against ``reference/newton_p1.c`` (built here with the system's
``cc -O3 -march=native``, with and without ``-ffast-math``, when there is one, skipped with a line saying so
otherwise; each ratio is to the faster build), which must reach the same optimal cost; the work split into its passes, one whole direction, the whole solve and
``solve_plan(P1)``, medians of many repetitions, every side timed in turn in each round so that their ratio
holds on a noisy machine. :func:`c_reference_rows` returns that table for other scripts. Then iterations, final
cost and wall time for the other solvers, flexarm's time per kernel, and the compile time (a fresh cache
vs a second process reusing it).
"""
import os

# Neither side calls BLAS in the timed work, but an OpenBLAS worker woken by any numpy call of the
# process spins on the cores both sides share (4-fold slower whole solves seen on this 2-core machine).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import ctypes  # noqa: E402
import dataclasses  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import creference  # noqa: E402
from baseline_numpy import NumpyArm, newton as numpy_newton  # noqa: E402
from creference import in_turn, pointer  # noqa: E402

from flexarm import _kernels as K  # noqa: E402
from flexarm._kernels.riccati import newton_backward, newton_forward  # noqa: E402
from flexarm.ocp.plans import P1, build_problem, solve_plan  # noqa: E402
from flexarm.ocp.lq import solve_lq  # noqa: E402
from flexarm.ocp.newton import _Damping, _direction, _Workspace, solve_newton, trial_cost  # noqa: E402

SOURCE = "newton_p1.c"
PLAIN = dataclasses.replace(P1.newton, keep_iterates=False, armijo_curve_points=0)
"""P1's Newton options as ``solve_plan(P1)`` runs them (no figure data)."""


class _Arm(ctypes.Structure):
    _fields_ = [(name, ctypes.c_double) for name in ("a", "b", "c", "d", "e", "f1", "f2", "dt")]


class CReference:
    """The C reference on one OCProblem (P1's sizes), its arrays preallocated as the kernels' are."""

    def __init__(self, lib: ctypes.CDLL, problem):
        self.lib, self.problem = lib, problem
        p = problem.model.params
        self.arm = _Arm(p.a, p.b, p.c, p.d, p.e, p.f1, p.f2, problem.dt)
        self.T = T = problem.T
        self.N = N = T - 1
        ref = problem.reference
        c = lambda a: np.ascontiguousarray(a, dtype=float)
        self.xr, self.ur = c(ref.xs), c(ref.us[:, 0])
        self.Q, self.QT = c(problem.cost.Q), c(problem.cost.Q_T)
        self.R = float(problem.cost.R[0, 0])
        self.J, self.q, self.r = np.empty((N, 10)), np.empty((N, 4)), np.empty(N)
        self.qT, self.K, self.sig = np.empty(4), np.empty((N, 4)), np.empty(N)
        self.xs_new, self.us_new = np.empty((T, 4)), np.empty(N)
        for name, res in (("fx_backward", ctypes.c_int), ("fx_forward", ctypes.c_double),
                          ("fx_rollout", ctypes.c_double), ("fx_solve", ctypes.c_int)):
            getattr(lib, name).restype = res

    def solve(self, tol=PLAIN.tol, max_iter=PLAIN.max_iter):
        """The whole solve: (directions, costs per direction, xs (T, 4), us (T-1,)); directions < 0: failed."""
        xs, us, costs = np.empty((self.T, 4)), np.empty(self.N), np.empty(max_iter)
        a, p = PLAIN.armijo, pointer
        n = self.lib.fx_solve(ctypes.byref(self.arm), self.T, p(self.xr), p(self.ur), p(self.Q), ctypes.c_double(self.R),
                              p(self.QT), ctypes.c_double(tol), ctypes.c_double(a.beta), ctypes.c_double(a.c), max_iter,
                              a.max_trials, p(xs), p(us), p(costs))
        return n, costs[: abs(n)], xs, us

    def backward(self, xs, us):
        """The backward pass with the linearization and the cost gradients in it."""
        p = pointer
        bad = self.lib.fx_backward(ctypes.byref(self.arm), self.N, p(xs), p(us), p(self.xr), p(self.ur), p(self.Q),
                                   ctypes.c_double(self.R), p(self.QT), p(self.J), p(self.q), p(self.r), p(self.qT),
                                   p(self.K), p(self.sig))
        if bad >= 0:
            raise ValueError(f"C reference: Q_uu not positive at stage {bad}")

    def forward(self):
        """The policy's forward pass: (Σ Δu², slope)."""
        p, slope = pointer, ctypes.c_double()
        descent = self.lib.fx_forward(self.N, ctypes.c_double(self.arm.dt), p(self.J), p(self.K), p(self.sig),
                                      p(self.q), p(self.r), p(self.qT), ctypes.byref(slope))
        return descent, slope.value

    def rollout(self, xs, us, gamma):
        p = pointer
        return self.lib.fx_rollout(ctypes.byref(self.arm), self.N, p(xs), p(us), p(self.K), p(self.sig),
                                   ctypes.c_double(gamma), p(self.xr), p(self.ur), p(self.Q), ctypes.c_double(self.R),
                                   p(self.QT), p(self.xs_new), p(self.us_new))

    def direction(self, xs, us):
        """One Newton direction with one Armijo trial, as the solve does it."""
        self.backward(xs, us)
        self.forward()
        return self.rollout(xs, us, 1.0)


@dataclasses.dataclass(frozen=True)
class Row:
    """One row of the table: the work, flexarm's median and each C build's [ms], the ratio to the faster
    build and the ratio aimed at (None: no target)."""

    work: str
    flexarm_ms: float
    reference_ms: dict[str, float]
    target: float | None = None

    @property
    def ratio(self) -> float:
        return self.flexarm_ms / min(self.reference_ms.values())

    @property
    def met(self) -> bool | None:
        return None if self.target is None else self.ratio <= self.target


@dataclasses.dataclass(frozen=True)
class Comparison:
    """The C comparison: its rows (empty when skipped) and the lines to print before them (how the
    reference was built, or why it was skipped, and the cost check)."""

    rows: tuple[Row, ...]
    notes: tuple[str, ...]

    def lines(self) -> list[str]:
        out = list(self.notes)
        if self.rows:
            builds = list(self.rows[0].reference_ms)
            out.append(f"{'work':<56} | {'flexarm':>9} | " + " | ".join(f"{b:>15}" for b in builds)
                       + " | ratio to the faster | target")
            for r in self.rows:
                target = "" if r.target is None else f"≤ {r.target:g}×  {'met' if r.met else 'NOT MET'}"
                out.append(f"{r.work:<56} | {r.flexarm_ms:>6.3f} ms | "
                           + " | ".join(f"{r.reference_ms[b]:>12.3f} ms" for b in builds)
                           + f" | {r.ratio:>19.2f}× | {target}")
        return out


def c_reference_rows(repeats: int = 200) -> Comparison:
    """flexarm against the C reference on P1, built with and without -ffast-math: the optimal costs (which
    must agree, else ValueError) and the timed rows, ``repeats`` pairs for each pass (a fifth of it for the
    whole solves)."""
    with tempfile.TemporaryDirectory() as tmp:
        builds = {label: creference.build(SOURCE, tmp, extra) for label, extra in creference.FLAVOURS.items()}
        missing = [how for lib, how in builds.values() if lib is None]
        if missing:
            return Comparison((), (missing[0],))
        problem = build_problem(P1)
        sol = solve_newton(problem, PLAIN)
        refs, notes = {}, [f"C reference: {SOURCE} built with " + "; ".join(how for _, how in builds.values())]
        for label, (lib, _) in builds.items():
            ref = CReference(lib, problem)
            n, costs, xs_c, _ = ref.solve()
            rel = abs(costs[-1] - sol.cost) / sol.cost
            notes.append(f"P1 optimal cost: flexarm {sol.cost:.10f} ({len(sol.history)} directions), C {label} "
                         f"{costs[-1]:.10f} ({n} directions); relative difference {rel:.1e}, final states differ "
                         f"by {np.abs(xs_c[-1] - sol.xs[-1]).max():.1e}")
            if n <= 0 or not sol.success or rel > 1e-9 or n != len(sol.history):
                raise ValueError("the C reference and flexarm disagree on P1:\n" + "\n".join(notes))
            refs[label] = ref
        rows = _timed_rows(problem, refs, repeats)
    return Comparison(tuple(rows), tuple(notes))


def _timed_rows(problem, refs: dict[str, CReference], repeats: int) -> list[Row]:
    """The rows, at the first Newton iterate of P1 (the held reference sample rolled out), where every
    pass does the work it does in the solve."""
    T = problem.T
    first = solve_newton(problem, dataclasses.replace(PLAIN, max_iter=1, keep_iterates=True)).history[0]
    xs, us = first.xs, np.ascontiguousarray(first.us[: T - 1])
    us_c = np.ascontiguousarray(us[:, 0])
    kernel = problem.model.kernel_params
    work = _Workspace(T, False, kernel[2])
    damping = _Damping(1.0)
    xs_try, us_try = np.empty_like(xs), np.empty_like(us)
    lq, _, _ = _direction(problem, xs, us, False, work, damping)
    Qs, Rs = problem.weights
    vmax, rho = problem.soft_bound

    def fx_backward():
        newton_backward(xs, us, problem.reference.xs, problem.reference.us, Qs, Rs, problem.cost.Q_T, vmax, rho, 0.0,
                        problem.bound, *kernel, work.jac, work.q, work.r, work.qT, work.lq.K, work.lq.sigma,
                        work.lq.P, work.lq.p, None)

    def fx_direction():
        d, _, _ = _direction(problem, xs, us, False, work, damping)
        trial_cost(problem, xs, us, d, 1.0, xs_try, us_try)

    for ref in refs.values():
        ref.backward(xs, us_c)
    pairs = [  # (work, flexarm, C, target, share of the repeats)
        ("backward pass with linearization and cost gradients", fx_backward, lambda r: r.backward(xs, us_c), None, 1),
        ("forward pass: Δu and the slope",
         lambda: newton_forward(work.jac, kernel[1], kernel[2], lq.K, lq.sigma, work.q, work.r, work.qT, lq.dxs,
                                lq.dus),
         lambda r: r.forward(), None, 1),
        ("one rollout (closed-loop update and its cost)",
         lambda: trial_cost(problem, xs, us, lq, 1.0, xs_try, us_try), lambda r: r.rollout(xs, us_c, 1.0), None, 1),
        ("one Newton direction (all its passes, one Armijo trial)", fx_direction, lambda r: r.direction(xs, us_c),
         1.3, 2),
        ("whole P1 solve, solve_newton (4 directions)", lambda: solve_newton(problem, PLAIN), lambda r: r.solve(),
         1.5, 5),
        ("P1 as the README calls it, solve_plan(P1)", lambda: solve_plan(P1), lambda r: r.solve(), 1.5, 5),
    ]
    rows = []
    for name, fa, fb, target, share in pairs:
        ta, *tb = in_turn([fa, *(lambda r=ref: fb(r) for ref in refs.values())], max(5, repeats // share))
        rows.append(Row(name, ta * 1e3, {label: t * 1e3 for label, t in zip(refs, tb)}, target))
    return rows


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
    code = ("import time; t=time.perf_counter(); import dataclasses; from flexarm.ocp.plans import P1, solve_plan; "
            "solve_plan(dataclasses.replace(P1, T=300, n_before=100, n_transition=100)); print(time.perf_counter()-t)")
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        out = [float(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                    check=True).stdout.split()[-1]) for _ in range(2)]
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--c-only", action="store_true", help="only the comparison with the C reference")
    parser.add_argument("--repeats", type=creference.positive, default=200, help="timed pairs per pass (default 200)")
    args = parser.parse_args(argv)
    print(f"P1 (T = {P1.T}): flexarm beside the C reference, medians of interleaved repetitions")
    for line in c_reference_rows(args.repeats).lines():
        print(line)
    if args.c_only:
        return
    print()
    problem = build_problem(P1)
    opts = PLAIN
    solve_newton(problem, opts)  # warm: loads the compiled kernels
    walls = []
    for _ in range(15):
        t = time.perf_counter()
        sol = solve_newton(problem, opts)
        walls.append(time.perf_counter() - t)
    t_fast = statistics.median(walls)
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
    else:
        print("casadi is not installed (pip install -e '.[bench]'): the IPOPT row is skipped")
    print(f"cost difference vs numpy: {abs(sol.cost - J_slow) / J_slow:.2e} relative")
    print("flexarm kernels at T = 20000 [ms]:")
    for name, sec in kernel_times(problem, sol).items():
        print(f"  {name:<40} {sec * 1e3:8.3f}")
    cold, warm = compile_times()
    print(f"import + tiny solve in a fresh process: {cold:.1f} s with an empty numba cache, "
          f"{warm:.2f} s reusing it")


if __name__ == "__main__":
    main()
