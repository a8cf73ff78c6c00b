"""The swing-up NMPC's call beside a tight C of the same work (reference/nmpc_rti.c), and its call times as a
harness sees them.

Run: python bench/bench_nmpc.py [--runs 3] [--calls 6000]

Both sides replay the states of a global-board run (seed 333) in order, each call one real-time iteration on
the window (rollout, RK4 Jacobians, box-constrained Riccati step, line search, shift), from a reset: flexarm's
compiled call (``nmpc_control``) in a compiled loop, the C one in a C loop, timed as a whole and interleaved
so that the machine's noise slows both alike. The C built with -ffp-contract=off must give the same torques
to the last bit (the same arithmetic); the -O3 and -ffast-math builds are timed, and the ratio is taken
against the faster. Two grids: ``nmpc-global``'s 30 stages of 10 samples and 300 stages of one sample (its
grid before). Then the RK4 linearization alone, per stage, and the per-call times through
``make_controller(...)(t, x)`` (p50, p99, max, calls over the 2 ms sample), idle and with one CPU-bound
process beside it, each run followed by the C reference's calls over the same states, each timed in C: a call
over 2 ms there is the machine's (a process preempted, the VM descheduled), not the work's.
"""
import argparse
import ctypes
import dataclasses
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).parent))
import creference  # noqa: E402
from creference import in_turn, pointer  # noqa: E402

from flexarm._kernels.layout import RK4  # noqa: E402
from flexarm._kernels.nmpc import nmpc_control  # noqa: E402
from flexarm._kernels.trajectories import rk4_linearize_smooth  # noqa: E402
from flexarm.benchmark.boards import call_times  # noqa: E402
from flexarm.benchmark.global_policy import GlobalPolicy, run_global  # noqa: E402
from flexarm.control.designs.margin import DESIGNS, build  # noqa: E402
from flexarm.control.designs.nmpc import NMPC_DESIGNS, build_nmpc  # noqa: E402
from flexarm.control.nmpc import STEPS, UPRIGHT_STATE  # noqa: E402
from flexarm.presets import PLANTS  # noqa: E402

PRESET = "dp-c1.1"
SOURCE = "nmpc_rti.c"
_D, _P = ctypes.c_double, ctypes.c_void_p


class _NMPC(ctypes.Structure):
    """nmpc_t of reference/nmpc_rti.c."""
    _fields_ = ([(n, ctypes.c_int) for n in ("N", "m", "T", "n_steps", "first_lower", "first")]
                + [(n, _D) for n in ("dt", "u_max", "R")]
                + [(n, _P) for n in ("p", "Q", "QT", "plan_xs", "plan_us", "plan_K", "K_top", "upright", "steps",
                                     "xw", "uw", "Kw", "xa", "ua", "xb", "ub", "K", "sig", "A", "B")])


class CNMPC:
    """The C reference of one SwingUpNMPC (its numbers, its own window and work arrays)."""

    def __init__(self, lib, c):
        if c.method != RK4 or c.p[8] != 0.0 or c.p[9] != 0.0 or c.iterations != 1:
            raise ValueError("the C reference is written for one iteration a call, RK4, an arm without Coulomb friction")
        N = c.N
        self.lib, self.arrays = lib, {
            "p": c.p, "Q": c.Q, "QT": c.QT, "plan_xs": c.plan_xs, "plan_us": np.ascontiguousarray(c.plan_us[:, 0]),
            "plan_K": np.ascontiguousarray(c.plan_K[:, 0, :]), "K_top": c.K_top, "upright": UPRIGHT_STATE,
            "steps": STEPS, "xw": np.empty((N + 1, 4)), "uw": np.empty(N), "Kw": np.empty((N, 4)),
            "xa": np.empty((N + 1, 4)), "ua": np.empty(N), "xb": np.empty((N + 1, 4)), "ub": np.empty(N),
            "K": np.empty((N, 4)), "sig": np.empty(N), "A": np.empty((N, 4, 4)), "B": np.empty((N, 4))}
        self.s = _NMPC(N=N, m=c.m, T=c.plan_K.shape[0], n_steps=len(STEPS), first_lower=int(c.first_lower), first=1,
                       dt=c.dt * c.m, u_max=c.u_max, R=c.R,
                       **{k: pointer(np.ascontiguousarray(v)) for k, v in self.arrays.items()})
        lib.fx_nmpc_replay.restype = lib.fx_nmpc_replay_timed.restype = None

    def replay(self, ys, out):
        self.lib.fx_nmpc_replay(ctypes.byref(self.s), len(ys), pointer(ys), pointer(out))

    def call_times(self, ys) -> np.ndarray:
        """Each call's seconds over the states ys, timed in C by the monotonic clock."""
        out, seconds = np.empty(len(ys)), np.empty(len(ys))
        self.lib.fx_nmpc_replay_timed(ctypes.byref(self.s), len(ys), pointer(ys), pointer(out), pointer(seconds))
        return seconds


@njit
def _replay(ys, first, plan_xs, plan_us, plan_K, K_top, m, upright, Q, R, QT, p, dt, method, u_max, steps,
            first_lower, iterations, xw, uw, Kw, w, out):
    for i in range(ys.shape[0]):
        out[i] = nmpc_control(ys[i], first, plan_xs, plan_us, plan_K, K_top, m, upright, Q, R, QT, p, dt, method,
                              u_max, steps, first_lower, iterations, xw, uw, Kw, w)


@njit
def _linearize_reps(reps, xs, us, p, dt, A, B):
    for _ in range(reps):
        rk4_linearize_smooth(xs, us, p, dt, A, B)


def replay(c, ys, out):
    """flexarm's compiled call over the states ys in order, from a reset, in a compiled loop."""
    c.reset()
    _replay(ys, c._first, c.plan_xs, c.plan_us, c.plan_K, c.K_top, c.m, UPRIGHT_STATE, c.Q, c.R, c.QT, c.p, c.dt,
            c.method, c.u_max, STEPS, c.first_lower, c.iterations, c.xw, c.uw, c.Kw, c._work, out)


def controllers():
    """{label: the NMPC} at the shipped grid and at one stage a sample, on the benchmark pendubot."""
    start = build(DESIGNS["tvlqr-robust"], PRESET, 30001)
    shipped = NMPC_DESIGNS["nmpc-global"]
    return {f"nmpc-global, {shipped.horizon // shipped.interval} stages of {shipped.interval} samples":
            build_nmpc(shipped, PRESET, 30001, start=start),
            f"{shipped.horizon} stages of 1 sample": build_nmpc(dataclasses.replace(shipped, interval=1), PRESET,
                                                               30001, start=start)}


def c_builds(tmp: str) -> dict:
    """The C reference built into ``tmp``: label → (library or None, how), the same-arithmetic build under
    "same" and each of creference.FLAVOURS (once a run: the rows and the timed calls share them)."""
    return {"same": creference.build(SOURCE, tmp, creference.SAME_ARITHMETIC),
            **{label: creference.build(SOURCE, tmp, extra) for label, extra in creference.FLAVOURS.items()}}


def c_rows(cs, states, runs, builds=None) -> list[tuple]:
    """The per-call rows against the C builds (``c_builds``'; built here if None), and the linearization rows:
    printed, with the checks, and returned as run_all.py's rows (work, flexarm, reference, ratio, target, met);
    none without a C compiler."""
    with tempfile.TemporaryDirectory() as tmp:
        return _c_rows(cs, states, runs, builds or c_builds(tmp))


def _c_rows(cs, states, runs, builds) -> list[tuple]:
    out = []
    (same, how), built = builds["same"], {k: v for k, v in builds.items() if k != "same"}
    if same is None:
        print(how)
        return out
    print("C references: " + "; ".join([how] + [h for _, h in built.values()]))
    timed = {label: b for label, b in built.items() if b[0] is not None}  # a build that failed said why
    if not timed:
        return out
    print(f"{'work':<56} | {'flexarm':>9} | " + " | ".join(f"{k:>15}" for k in timed) + " | ratio to the faster")
    for label, c in cs.items():
        ys = states
        fx, cref = np.empty(len(ys)), np.empty(len(ys))
        replay(c, ys, fx)
        CNMPC(same, c).replay(ys, cref)
        diff = np.abs(fx - cref).max()
        if diff != 0.0:
            raise ValueError(f"{label}: the C of the same arithmetic differs from flexarm by {diff:.1e} N m")
        refs = [(CNMPC(lib, c), np.empty(len(ys))) for lib, _ in timed.values()]
        ta, *tbs = in_turn([lambda: replay(c, ys, fx), *(lambda r=r, o=o: r.replay(ys, o) for r, o in refs)],
                           runs)
        cols = [(ta, tb, np.abs(fx - o).max()) for tb, (_, o) in zip(tbs, refs)]
        fx_us = ta / len(ys) * 1e6
        best = min(tbs) / len(ys) * 1e6
        print(f"{'one call, ' + label:<56} | {fx_us:>6.1f} µs | "
              + " | ".join(f"{tb / len(ys) * 1e6:>6.1f} µs {d:5.0e}" for _, tb, d in cols)
              + f" | {fx_us / best:.2f}×")
        shipped = label.startswith("nmpc-global")  # its own grid: also within 60 µs
        out.append((f"one NMPC call, {label} (mean over a global-board run's states)", f"{fx_us:.1f} µs",
                    f"C {best:.1f} µs", f"{fx_us / best:.2f}×", "≤ 1.5× C" + (", ≤ 60 µs" if shipped else ""),
                    fx_us / best <= 1.5 and (fx_us <= 60.0 or not shipped)))
    print("  (µs: the mean call over the run's states; beside each C its largest torque difference [N m]; the "
          "-ffp-contract=off build gave flexarm's torques to the bit)")
    for label, c in cs.items():
        N, dt = c.N, c.dt * c.m
        xs, us = c.xw.copy(), np.ascontiguousarray(c.uw)
        A, B = np.empty((N, 4, 4)), np.empty((N, 4, 1))
        Ac, Bc = np.empty((N, 4, 4)), np.empty((N, 4))
        reps = max(1, 30000 // N)

        def fx_lin():  # reps times in one compiled loop, as the C loops in C
            _linearize_reps(reps, xs, us, c.p, dt, A, B)

        u0 = np.ascontiguousarray(us[:, 0])
        args = (reps, pointer(c.p), _D(dt), N, pointer(xs), pointer(u0), pointer(Ac), pointer(Bc))
        ta, *tbs = in_turn([fx_lin, *(lambda lib=lib: lib.fx_rk4_linearize_reps(*args)
                                      for lib, _ in timed.values())], runs)
        fx_ns = ta / (reps * N) * 1e9
        best = min(tbs) / (reps * N) * 1e9
        print(f"{'RK4 linearization, per stage, ' + label:<56} | {fx_ns:>6.0f} ns | "
              + " | ".join(f"{tb / (reps * N) * 1e9:>6.0f} ns      " for tb in tbs) + f" | {fx_ns / best:.2f}×")
        out.append((f"RK4 linearization, one stage, {label}", f"{fx_ns:.0f} ns", f"C {best:.0f} ns",
                    f"{fx_ns / best:.2f}×", "≤ 1.3× C", fx_ns / best <= 1.3))
    return out


def global_states(cs) -> np.ndarray:
    """The states of a global-board run (seed 333) of the first of ``cs``: what the benches replay."""
    pr = PLANTS[PRESET]
    return run_global(GlobalPolicy(), next(iter(cs.values())), pr.params, pr.dt, pr.integrator)["xs"]


def row(times) -> str:
    us = np.asarray(times) * 1e6
    return (f"median {np.median(us):7.1f} µs  p99 {np.percentile(us, 99):7.1f} µs  max {us.max():8.1f} µs  "
            f"over 2 ms: {int((us > 2000).sum())}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=creference.positive, default=3, help="rounds of each comparison, every side timed in turn (default 3)")
    ap.add_argument("--calls", type=creference.positive, default=6000, help="states of the run replayed against C (default 6000)")
    args = ap.parse_args()
    pr = PLANTS[PRESET]
    cs = controllers()
    states = global_states(cs)
    print(f"load {os.getloadavg()[0]:.2f}; {len(states) - 1} calls a global-board run")
    with tempfile.TemporaryDirectory() as tmp:
        builds = c_builds(tmp)
        c_rows(cs, np.ascontiguousarray(states[: args.calls]), args.runs, builds)
        print("per call through make_controller(...)(t, x), the whole run's states, each run followed by the C "
              "reference's own calls over the same states, each timed in C (-O3): what the machine does to a call "
              "that no Python touches")
        lib, how = builds["-O3"]
        if lib is None:
            print(f"  ({how})")
        ys = np.ascontiguousarray(states)
        for beside in (False, True):
            hog = subprocess.Popen([sys.executable, "-c", "while True: pass"]) if beside else None
            try:
                print("with one CPU-bound process beside" if beside else "idle")
                for label, c in cs.items():
                    for r in range(args.runs):
                        print(f"  {label:<40} run {r + 1}: {row(call_times(c, pr.dt, states))}")
                        if lib is not None:
                            print(f"  {'  its C reference':<40} run {r + 1}: {row(CNMPC(lib, c).call_times(ys))}")
            finally:
                if hog is not None:
                    hog.kill()


if __name__ == "__main__":
    main()
