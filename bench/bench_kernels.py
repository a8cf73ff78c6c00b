"""Rollout and linearization at T = 20000: flexarm's compiled kernels vs a per-timestep NumPy loop.

Run: python bench/bench_kernels.py   (prints medians and the ratio; target ≥ 300×)
"""
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from baseline_numpy import NumpyArm  # noqa: E402

from flexarm import ArmParams, TwoLinkArm, euler  # noqa: E402


def median_time(fn, repeats):
    fn()  # warm (loads the compiled cache)
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main(T=20000):
    params = ArmParams()
    dm = euler(TwoLinkArm(params), 1e-3)
    base = NumpyArm(params, 1e-3)
    rng = np.random.default_rng(0)
    us = rng.uniform(-5, 5, (T - 1, 1))
    x0 = np.array([0.1, -0.1, 0.0, 0.0])
    xs = dm.rollout(x0, us)
    assert np.allclose(base.rollout(x0, us[:200]), xs[:201], atol=1e-12)
    rows = []
    for name, fast, slow in (
        ("rollout", lambda: dm.rollout(x0, us), lambda: base.rollout(x0, us)),
        ("linearize", lambda: dm.linearize(xs, us), lambda: base.linearize(xs, us)),
    ):
        t_fast, t_slow = median_time(fast, 50), median_time(slow, 3)
        rows.append((name, t_fast, t_slow))
    print(f"T = {T} samples, Euler, dt = 1e-3")
    print(f"{'kernel':<10} {'flexarm [ms]':>13} {'numpy loop [ms]':>16} {'ratio':>8}")
    for name, t_fast, t_slow in rows:
        print(f"{name:<10} {t_fast * 1e3:>13.3f} {t_slow * 1e3:>16.1f} {t_slow / t_fast:>7.0f}×")
    return rows


if __name__ == "__main__":
    main()
