"""The generated dynamics beyond the pendubot's accelerations, against the arm's own M, C, F, G: torques
on both joints, the inverse dynamics and its partial form; and the one step the plant's pushes take."""
import dataclasses

import numpy as np

from flexarm import TwoLinkArm
from flexarm import _kernels as K
from flexarm.physics._generated import accel, accel_torques, inverse_dynamics, partial_inverse_dynamics
from flexarm._kernels.plant import plant_step
from conftest import random_params


def _cases(n, seed):
    """n random (arm, state (4,), pair of torques or accelerations (2,))."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        arm = TwoLinkArm(random_params(rng, benchmark_terms=bool(rng.integers(2))))
        yield arm, np.r_[rng.uniform(-np.pi, np.pi, 2), rng.uniform(-5, 5, 2)], rng.uniform(-20, 20, 2)


def _lagrange(arm, x, qdd):
    """τ = M θ̈ + C + F θ̇ + G from the arm's terms (written independently of the generator)."""
    return arm.mass_matrix(x[1]) @ qdd + arm.coriolis(x) + arm.friction(x) + arm.gravity(x[:2])


def _f_dense(arm, x, tau):
    """ẋ under torques tau (2,) by a dense solve with the arm's mass matrix."""
    rhs = tau - arm.coriolis(x) - arm.friction(x) - arm.gravity(x[:2])
    return np.r_[x[2:], np.linalg.solve(arm.mass_matrix(x[1]), rhs)]


def test_inverse_dynamics_is_the_euler_lagrange_equation_and_inverts_the_forward_dynamics():
    for arm, x, v in _cases(200, 0):
        p = arm.p
        tau = np.array(inverse_dynamics(*x, *v, p))  # v as accelerations
        assert np.allclose(tau, _lagrange(arm, x, v), rtol=1e-12, atol=1e-10)
        assert np.allclose(accel_torques(*x, *tau, p), v, rtol=1e-9, atol=1e-9)
        qdd = np.array(accel_torques(*x, *v, p))     # v as torques
        assert np.allclose(inverse_dynamics(*x, *qdd, p), v, rtol=1e-9, atol=1e-9)


def test_the_input_drives_the_actuated_joint_and_a_push_adds_its_dense_solve():
    for arm, x, (u, tau2) in _cases(200, 1):
        p = arm.p
        base = arm.f(x, u)[2:]  # with Coulomb friction where the arm has it
        driven = arm.actuation() * u
        assert np.allclose(accel_torques(*x, *driven, p), base, rtol=1e-12, atol=1e-10)
        smooth = p.copy()
        smooth[8:10] = 0.0  # accel is the arm without Coulomb friction
        assert np.allclose(accel(*x, u, smooth), accel_torques(*x, *driven, smooth), rtol=1e-12, atol=1e-10)
        extra = np.linalg.solve(arm.mass_matrix(x[1]), [0.0, tau2])
        assert np.allclose(np.array(accel_torques(*x, *(driven + [0.0, tau2]), p)) - base, extra, rtol=1e-9,
                           atol=1e-9)


def test_partial_inverse_dynamics_gives_the_asked_acceleration_under_its_torque():
    for arm, x, (qdd1, tau2) in _cases(200, 2):
        p = arm.p
        qdd2, tau1 = partial_inverse_dynamics(*x, qdd1, tau2, p)
        assert np.allclose(accel_torques(*x, tau1, tau2, p), [qdd1, qdd2], rtol=1e-9, atol=1e-9)
        assert np.allclose(_lagrange(arm, x, np.array([qdd1, qdd2])), [tau1, tau2], rtol=1e-12, atol=1e-10)


def test_the_step_with_a_torque_on_joint_2_is_euler_and_rk4_of_the_dense_dynamics():
    for arm, x, (u, tau2) in _cases(30, 3):
        p, dt = arm.p, 1e-2
        tau = arm.actuation() * u + [0.0, tau2]
        k1 = _f_dense(arm, x, tau)
        assert np.allclose(K.step_scalar(*x, u, p, dt, K.EULER, (0.0, tau2)), x + dt * k1, rtol=1e-12, atol=1e-12)
        k2 = _f_dense(arm, x + 0.5 * dt * k1, tau)
        k3 = _f_dense(arm, x + 0.5 * dt * k2, tau)
        k4 = _f_dense(arm, x + dt * k3, tau)
        rk4 = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        assert np.allclose(K.step_scalar(*x, u, p, dt, K.RK4, (0.0, tau2)), rk4, rtol=1e-11, atol=1e-11)


def test_the_plant_takes_the_models_step_with_and_without_a_push():
    for arm, x, (u, tau2) in _cases(20, 4):
        p = arm.p
        for method in (K.EULER, K.RK4):
            for push in ((0.0, 0.0), (0.3 * tau2, tau2)):
                y = x.copy()
                plant_step(y, u, *push, p, 1e-3, method, 3)
                z = x
                for _ in range(3):
                    free = push[1] == 0.0 and K.coulomb_free(p)  # the model's own step, else every term
                    z = K.step_scalar(*z, u, p, 1e-3 / 3, method, None if free else push)
                assert np.allclose(y, z, rtol=1e-15, atol=1e-15)


def test_rollouts_keep_coulomb_friction_where_the_arm_has_it():
    """The rollouts compile a loop without Coulomb friction's arctans for the arms that have none; an arm
    with it gets every term: its rollout is its own steps, and differs from the friction-free arm's."""
    from flexarm import discretize

    arm = TwoLinkArm(random_params(np.random.default_rng(5), benchmark_terms=True))
    assert not K.coulomb_free(arm.p)
    dm = discretize(arm, 1e-3, "rk4")
    us = np.full((50, 1), 0.7)
    xs = dm.rollout(np.array([0.3, -0.2, 1.0, -1.0]), us)
    x = xs[0]
    for t in range(50):
        x = dm.step(x, us[t])
    assert np.allclose(xs[-1], x, rtol=1e-13, atol=1e-13)
    plain = dataclasses.replace(arm.params, cf1=0.0, cf2=0.0)
    assert not np.allclose(discretize(TwoLinkArm(plain), 1e-3, "rk4").rollout(xs[0], us)[-1], xs[-1], atol=1e-6)
