import os
import platform

# Pin OpenBLAS's kernels before numpy loads it: it picks them by the CPU (a Zen 5 gets its Haswell kernels, an
# AVX-512 Intel its SkylakeX ones), whose small solves differ in the last bits, and a spinning arm's global
# board turns those bits into a different row (tests/golden.py). Haswell's need AVX2 and FMA.
if platform.machine() == "x86_64" and "OPENBLAS_CORETYPE" not in os.environ:
    with open("/proc/cpuinfo") as cpuinfo:
        if {"avx2", "fma"} <= set(cpuinfo.read().split()):
            os.environ["OPENBLAS_CORETYPE"] = "Haswell"

import pytest

import numpy as np

from flexarm import ArmParams, TwoLinkArm
from flexarm.ocp.plans import solve_plan
from flexarm.ocp.plans import P1, P2
from flexarm.ocp.newton import _direction, trial_cost


@pytest.fixture(scope="session")
def p1_plan():
    """P1: (problem, solution), solved once per session (each worker's); read only."""
    return solve_plan(P1)


@pytest.fixture(scope="session")
def p1_plan_with_figures():
    """P1 solved keeping what its figures draw (iterates, line searches), once per session; read only."""
    return solve_plan(P1, figures=True)


@pytest.fixture(scope="session")
def p2_plan():
    """P2, the report's swing-up: (problem, solution), solved once per session (each worker's); read only."""
    return solve_plan(P2)


@pytest.fixture
def arm():
    return TwoLinkArm(ArmParams())


def random_params(rng, benchmark_terms: bool = False) -> ArmParams:
    """A random valid parameter set (masses, lengths, inertias of similar scale to the report's); with
    ``benchmark_terms`` also a motor inertia, Coulomb friction and either actuated joint."""
    while True:
        l1, l2 = rng.uniform(0.2, 2.0, 2)
        extra = {}
        if benchmark_terms:
            extra = dict(Ir=rng.uniform(0, 1e-2), gr=rng.uniform(1, 10), cf1=rng.uniform(0, 0.3),
                         cf2=rng.uniform(0, 0.3), actuated=int(rng.integers(1, 3)))
        try:
            return ArmParams(m1=rng.uniform(0.2, 3), m2=rng.uniform(0.2, 3), l1=l1, l2=l2,
                             r1=rng.uniform(0.1, 1) * l1, r2=rng.uniform(0.1, 1) * l2,
                             I1=rng.uniform(0.01, 0.5), I2=rng.uniform(0.01, 0.5),
                             g=9.81, f1=rng.uniform(0, 0.5), f2=rng.uniform(0, 0.5), **extra)
        except ValueError:
            continue


def slope_and_derivative(problem, xs, us, eps):
    """(Newton's Armijo slope at the feasible (xs, us), the central difference of the true cost along
    the closed-loop update): the two must agree."""
    lq, slope, _ = _direction(problem, xs, us, exact=False)
    T = problem.T
    xs_try, us_try = np.empty((T, 4)), np.empty((T - 1, 1))
    phi = lambda g: trial_cost(problem, xs, us, lq, g, xs_try, us_try)
    return slope, (phi(eps) - phi(-eps)) / (2 * eps)


class PerSample:
    """A controller seen only as ``reset()`` and ``tau = c(t, x)``: it declares no law, so a runner or a board
    calls it once per sample (to hold a compiled law against its calls)."""

    def __init__(self, inner):
        self.inner = inner

    def reset(self):
        self.inner.reset()

    def __call__(self, t, x):
        return self.inner(t, x)
