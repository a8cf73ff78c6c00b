"""The batched runner: runs dealt round the threads give each run what it gives alone."""
import numba
import numpy as np
import pytest

from flexarm.control import TVLQR
from flexarm.sim.loop import dealt, run_law_batch
from flexarm.sim.plant import Plant, PlantArrays


def test_runs_are_dealt_round_the_threads():
    assert dealt(7, 2).tolist() == [0, 2, 4, 6, 1, 3, 5]
    assert dealt(5, 1).tolist() == [0, 1, 2, 3, 4]
    for R, threads in [(0, 2), (1, 4), (10, 3), (722, 2)]:
        assert sorted(dealt(R, threads).tolist()) == list(range(R))


@pytest.mark.parametrize("threads", [1, 2])
def test_a_batchs_runs_are_each_runs_alone_in_its_order(p1_plan, threads):
    problem, sol = p1_plan
    model = problem.model
    lqr = TVLQR(model, sol.xs, sol.us, np.diag([1e4, 1e4, 100, 100]), 1.0, np.diag([1e4, 1e4, 100, 100]))
    rng = np.random.default_rng(5)
    plants = [Plant(params=model.params, dt=model.dt, measurement_noise=(0, 0, 0.05, 0.05), seed=s, delay=s % 3)
              for s in range(7)]
    X0 = sol.xs[0] + rng.normal(0, [0.2, 0.2, 0.0, 0.0], (7, 4))
    goal, eps = sol.xs[-1], np.array([0.05, 0.05, 0.5, 0.5])
    previous = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        final, stopped, reached = run_law_batch(lqr.law(), X0, PlantArrays.stack(plants), goal, eps)
    finally:
        numba.set_num_threads(previous)
    for r in range(7):
        f, s, h = run_law_batch(lqr.law(), X0[r:r + 1], PlantArrays.stack(plants[r:r + 1]), goal, eps)
        assert np.array_equal(final[r], f[0]) and stopped[r] == s[0] and reached[r] == h[0]
    assert len({tuple(f) for f in final}) == 7  # each run its own: an order mixed up would show
