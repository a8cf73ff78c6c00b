"""1000 closed-loop runs of the swing-up (TV-LQR, each with its own velocity-noise seed): the batched
kernel against the same runs one by one through simulate(), in one run; and LQ-MPC batched (its gain
schedule) against simulate()'s per-sample loop on a sample of the runs.

Run: python bench/bench_robustness.py
"""
import time

import numpy as np

from flexarm.control import LQMPC
from flexarm.app.presets import P3, P4
from flexarm.ocp.plans import P2
from flexarm.app.pipeline import build_controller
from flexarm.ocp.plans import solve_plan
from flexarm.sim.loop import run_law_batch, simulate
from flexarm.sim.plant import Plant, PlantArrays


def batched(law, plants, X0, goal, eps):
    return run_law_batch(law, X0, PlantArrays.stack(plants), goal, eps)[0]


def main(R=1000, mpc_sample=20):
    problem, sol = solve_plan(P2)
    model = problem.model
    plants = [Plant(measurement_noise=(0, 0, 0.05, 0.05), seed=s + 1) for s in range(R)]
    X0 = np.repeat(sol.xs[:1], R, axis=0)
    goal, eps = sol.xs[-1].copy(), np.array([0.35, 0.35, 1.0, 1.0])
    lqr = build_controller(P3, model, sol.xs, sol.us)
    batched(lqr.law(), plants[:4], X0[:4], goal, eps)  # load the compiled kernels
    simulate(lqr, X0[0], plants[0])
    t = time.perf_counter()
    fast = batched(lqr.law(), plants, X0, goal, eps)
    t_batch = time.perf_counter() - t
    t = time.perf_counter()
    slow = np.array([simulate(lqr, X0[i], plants[i]).xs[-1] for i in range(R)])
    t_single = time.perf_counter() - t
    assert np.allclose(fast, slow, rtol=0, atol=1e-12)
    print(f"TV-LQR, {R} swing-up runs of {sol.xs.shape[0]} samples:")
    print(f"  batched kernel   {t_batch:8.3f} s   ({t_batch / R * 1e3:.3f} ms per run)")
    print(f"  one by one       {t_single:8.3f} s   ({t_single / R * 1e3:.3f} ms per run)   ratio {t_single / t_batch:.1f}×")
    mpc = LQMPC(model, sol.xs, sol.us, P4.mpc)
    t = time.perf_counter()
    batched(mpc.law(), plants, X0, goal, eps)
    t_batch = time.perf_counter() - t
    t = time.perf_counter()
    for i in range(mpc_sample):
        simulate(mpc, X0[i], plants[i])
    t_one = (time.perf_counter() - t) / mpc_sample
    print(f"LQ-MPC (N = 5), {R} runs: batched {t_batch:.3f} s; per-sample loop {t_one:.3f} s per run "
          f"(timed on {mpc_sample} runs) → {t_one * R:.0f} s for {R}, ratio {t_one * R / t_batch:.0f}×")


if __name__ == "__main__":
    main()
