import numpy as np
import pytest

from flexarm import ArmParams, ShapeError, TwoLinkArm, discretize, euler, rk4
from conftest import random_params


def _fd(fun, z, eps=1e-6):
    return np.stack([(fun(z + eps * e) - fun(z - eps * e)) / (2 * eps) for e in np.eye(len(z))], axis=-1)


@pytest.mark.parametrize("make", [euler, rk4])
def test_step_jacobians_and_hessian_match_finite_differences(make):
    rng = np.random.default_rng(3)
    for _ in range(25):
        dm = make(TwoLinkArm(random_params(rng, benchmark_terms=bool(rng.integers(2)))), dt=rng.uniform(1e-3, 2e-2))
        z = np.r_[rng.uniform(-np.pi, np.pi, 2), rng.uniform(-5, 5, 2), rng.uniform(-20, 20)]
        A, B = dm.jacobians(z[:4], z[4])
        assert np.allclose(np.hstack([A, B]), _fd(lambda w: dm.step(w[:4], w[4]), z), rtol=1e-6, atol=1e-8)
        H = dm.hessian(z[:4], z[4])
        assert np.allclose(H, _fd(lambda w: np.hstack(dm.jacobians(w[:4], w[4])), z), rtol=1e-5, atol=1e-8)


def test_euler_step_is_the_reports_formula(arm):
    dm = euler(arm, dt=1e-3)
    x, u = np.array([0.1, -0.2, 0.3, 0.4]), 2.0
    assert np.allclose(dm.step(x, u), x + 1e-3 * arm.f(x, u), rtol=0, atol=1e-15)
    A, B = dm.jacobians(x, u)
    Ac, Bc = arm.jacobians(x, u)
    assert np.allclose(A, np.eye(4) + 1e-3 * Ac, rtol=0, atol=1e-15) and np.allclose(B, 1e-3 * Bc, rtol=0, atol=1e-18)


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_rollout_and_linearize_match_per_step_calls(arm, integrator):
    dm = discretize(arm, 1e-3, integrator)
    rng = np.random.default_rng(4)
    us = rng.uniform(-5, 5, (200, 1))
    xs = dm.rollout([0.1, 0.2, 0.0, 0.0], us)
    assert xs.shape == (201, 4)
    x = np.array([0.1, 0.2, 0.0, 0.0])
    for t in range(200):
        x = dm.step(x, us[t])
        assert np.allclose(xs[t + 1], x, rtol=0, atol=1e-14)
    As, Bs = dm.linearize(xs, us)
    assert As.shape == (200, 4, 4) and Bs.shape == (200, 4, 1)
    for t in (0, 57, 199):
        A, B = dm.jacobians(xs[t], us[t])
        assert np.allclose(As[t], A) and np.allclose(Bs[t], B)


def test_rk4_is_fourth_order_and_euler_first(arm):
    x0 = np.array([0.5, -0.3, 0.0, 0.0])
    ref = rk4(arm, 1e-5).rollout(x0, np.zeros((2000, 1)))[-1]  # 0.02 s
    err = {}
    for name, make in (("euler", euler), ("rk4", rk4)):
        e = [np.linalg.norm(make(arm, 0.02 / n).rollout(x0, np.zeros((n, 1)))[-1] - ref) for n in (4, 8)]
        err[name] = e[0] / e[1]
    assert 1.7 < err["euler"] < 2.3
    assert 12 < err["rk4"] < 20


def test_energy_conservation_without_friction():
    arm = TwoLinkArm(ArmParams(f1=0.0, f2=0.0))
    x0 = np.array([1.0, -0.5, 0.0, 0.0])
    drifts = {}
    for name, make in (("euler", euler), ("rk4", rk4)):
        for dt in (2e-3, 1e-3):
            xs = make(arm, dt).rollout(x0, np.zeros((int(2.0 / dt), 1)))
            drifts[name, dt] = abs(arm.energy(xs[-1]) - arm.energy(x0))
    # Euler drifts O(dt): halving dt about halves the drift; RK4 is orders of magnitude better.
    assert 1.6 < drifts["euler", 2e-3] / drifts["euler", 1e-3] < 2.4
    assert drifts["rk4", 1e-3] < 1e-6 * drifts["euler", 1e-3] * 1e3
    assert drifts["rk4", 1e-3] < 1e-8


def test_energy_never_increases_with_friction(arm):
    xs = rk4(arm, 1e-3).rollout([2.0, -1.0, 1.0, 0.0], np.zeros((5000, 1)))
    E = arm.energy(xs)
    assert np.all(np.diff(E) <= 1e-10)
    assert E[-1] < E[0] - 0.1


def test_bad_inputs_are_refused(arm):
    dm = euler(arm)
    with pytest.raises(ValueError, match="dt must be a positive"):
        euler(arm, dt=-1.0)
    with pytest.raises(ValueError, match="integrator must be"):
        discretize(arm, 1e-3, "midpoint")
    with pytest.raises(ShapeError, match=r"\(N, 1\)"):
        dm.rollout([0, 0, 0, 0], np.zeros((5, 2)))
    with pytest.raises(ShapeError, match="row 3"):
        dm.rollout([0, 0, 0, 0], np.r_[np.zeros(3), np.nan, 0.0])
    with pytest.raises(ShapeError, match="x0"):
        dm.rollout([0, 0, 0], np.zeros((5, 1)))
    with pytest.raises(ShapeError, match="len\\(us\\)"):
        dm.linearize(np.zeros((10, 4)), np.zeros((5, 1)))


def test_the_fused_rk4_linearization_is_the_step_jacobians():
    """The NMPC's fused RK4 linearization (one generated call a stage for the accelerations and their
    Jacobian) gives the step Jacobians to round-off, on random arms without Coulomb friction, both
    actuated joints, at a sample's step and at a shooting stage's ten."""
    from flexarm._kernels.trajectories import rk4_linearize_smooth

    rng = np.random.default_rng(7)
    for _ in range(10):
        params = random_params(rng, benchmark_terms=True).with_overrides(["cf1=0", "cf2=0"])
        dm = rk4(TwoLinkArm(params), dt=rng.choice([2e-3, 2e-2]))
        xs = np.c_[rng.uniform(-np.pi, np.pi, (31, 2)), rng.uniform(-8, 8, (31, 2))]
        us = rng.uniform(-6, 6, (30, 1))
        As, Bs = np.empty((30, 4, 4)), np.empty((30, 4, 1))
        rk4_linearize_smooth(xs, us, params.joint_params().vector(), dm.dt, As, Bs)
        A_ref, B_ref = dm.linearize(xs, us)
        np.testing.assert_allclose(As, A_ref, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(Bs, B_ref, rtol=1e-12, atol=1e-15)
