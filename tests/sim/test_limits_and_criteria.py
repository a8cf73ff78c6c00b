"""Torque bounds inside the optimizer, other plants by preset, and the pendubot benchmark's criteria."""
import dataclasses

import numpy as np
import pytest

from flexarm.ocp.lq import solve_lq
from flexarm.benchmark.performance import benchmark_criteria
from flexarm.physics.params import ArmParams
from flexarm.app.presets import P3
from flexarm.ocp.plans import P1, P2, with_preset
from flexarm.presets import PLANTS
from flexarm.app.pipeline import run_track
from flexarm.ocp.plans import solve_plan
from flexarm.sim.trace import Trace


def test_swing_up_within_a_torque_bound_respects_it_and_ends_upright():
    _, free = solve_plan(P2)
    bound = 0.75 * np.max(np.abs(free.us))
    problem, sol = solve_plan(dataclasses.replace(P2, u_max=bound))
    assert sol.success, sol.message
    assert np.max(np.abs(sol.us)) <= bound + 1e-9
    assert np.max(np.abs(sol.us)) > bound - 1e-6  # active: clipping the free optimum would not be this
    assert np.allclose(sol.xs[-1], [np.pi, 0, 0, 0], atol=1e-6)
    assert sol.cost > free.cost  # the bound costs something
    xs = np.array([problem.model.step(sol.xs[t], sol.us[t]) for t in range(0, problem.T - 1, 11)])
    assert np.max(np.abs(xs - sol.xs[1::11][: len(xs)])) < 1e-9  # still a trajectory of the model


def test_an_inactive_bound_changes_nothing(p1_plan):
    _, free = p1_plan
    _, boxed = solve_plan(dataclasses.replace(P1, u_max=10 * np.max(np.abs(free.us))))
    assert np.array_equal(free.us, boxed.us) and boxed.cost == free.cost


def test_soft_velocity_bound_inside_the_optimizer(p1_plan):
    _, free = p1_plan
    bound = 0.8 * np.max(np.abs(free.xs[:, 2:]))
    problem, sol = solve_plan(dataclasses.replace(P1, velocity_max=bound), figures=True)  # its iterates, below
    assert sol.success and sol.cost > free.cost
    assert np.max(np.abs(sol.xs[:, 2:])) <= 1.01 * bound  # an exterior penalty: within 1 % here
    assert np.allclose(sol.xs[-1, :2], [np.deg2rad(30), -np.deg2rad(30)], atol=0.01)
    # The penalty's gradient is consistent with its value: the Armijo slope matches the cost's derivative.
    from conftest import slope_and_derivative

    slope, derivative = slope_and_derivative(problem, sol.history[1].xs, sol.history[1].us, 1e-6)
    assert derivative == pytest.approx(slope, rel=1e-4)


def test_box_lq_clamps_the_feed_forward_and_drops_the_feedback():
    rng = np.random.default_rng(0)
    N = 30
    A = np.eye(4) + 0.05 * rng.standard_normal((N, 4, 4))
    B = rng.standard_normal((N, 4, 1))
    q, r = rng.standard_normal((N, 4)) * 10, rng.standard_normal((N, 1)) * 10
    free = solve_lq(A, B, np.eye(4), np.eye(1), np.eye(4), q=q, r=r)
    lo, hi = np.full((N, 1), -0.5), np.full((N, 1), 0.5)
    box = solve_lq(A, B, np.eye(4), np.eye(1), np.eye(4), q=q, r=r, du_bounds=(lo, hi))
    assert np.all(box.sigma >= lo) and np.all(box.sigma <= hi)
    clamped = (np.abs(box.sigma) == 0.5)[:, 0]
    assert clamped.any() and np.all(box.K[clamped] == 0)
    wide = solve_lq(A, B, np.eye(4), np.eye(1), np.eye(4), q=q, r=r, du_bounds=(lo * 1e6, hi * 1e6))
    assert np.array_equal(wide.K, free.K) and np.array_equal(wide.sigma, free.sigma)


def test_joint_inertia_conversion_round_trips():
    J1, J2 = 0.031887199591513114, 0.05086984812807257
    p = ArmParams.from_joint_inertias(J1, J2, m1=0.5234602302310271, m2=0.6255677234174437, l1=0.2, l2=0.3,
                                      r1=0.2, r2=0.25569305436052964)
    assert p.I1 == pytest.approx(J1 - 0.5234602302310271 * 0.2**2, rel=1e-15)
    assert p.joint_inertias() == pytest.approx((J1, J2), rel=1e-15)
    with pytest.raises(ValueError, match="J1"):
        ArmParams.from_joint_inertias(0.01, J2, m1=0.5234602302310271, m2=0.6255677234174437, l1=0.2, l2=0.3,
                                      r1=0.2, r2=0.25569305436052964)


def test_benchmark_pendubot_swings_up_within_its_limit_and_tvlqr_holds_it():
    cfg = with_preset(P2, "dp-c1.1")
    assert cfg.u_max == 6.0 and cfg.integrator == "rk4" and cfg.dt == 0.002 and cfg.T == 5001
    problem, sol = solve_plan(cfg)
    assert sol.success, sol.message
    assert np.max(np.abs(sol.us)) <= 6.0 + 1e-9
    assert np.allclose(sol.xs[-1], [np.pi, 0, 0, 0], atol=1e-6)
    track = dataclasses.replace(P3, delta=(0.0, 0.0, 0.0, 0.0), torque_limit=6.0)
    trace = run_track(track, problem.model, sol.xs, sol.us)
    assert trace.ok and np.max(np.abs(trace.us)) <= 6.0
    c = benchmark_criteria(trace, cfg.params.l1, cfg.params.l2)
    assert c["success"] and 0 < c["swingup_time"] < 5.0 and 0 < c["score"] < 1


def test_presets_are_valid():
    assert set(PLANTS) >= {"report", "dp-c1.1"}
    assert PLANTS["report"].params == ArmParams()
    with pytest.raises(ValueError, match="unknown preset"):
        with_preset(P1, "acrobot")


def hand_trace(xs, us, dt=0.5, diverged_at=-1):
    T = len(xs)
    return Trace(time=np.arange(T) * dt, xs=np.array(xs, float), us=np.array(us, float)[:, None],
                 xs_ref=np.zeros((T, 4)), us_ref=np.zeros((T, 1)), solve_time=np.zeros(T - 1),
                 controller="x", stopped_at=diverged_at)


def test_each_criterion_on_a_hand_computed_trace():
    up = [np.pi, 0.0, 0.0, 0.0]
    xs = [[0, 0, 0, 0], [1.0, 0, 1.0, 0], [np.pi, 0, 0, 2.0], up, up]
    us = [2.0, -1.0, 3.0, 0.0, 0.0]  # the suite scores the first n of n + 1 rows: the last enters nothing
    c = benchmark_criteria(hand_trace(xs, us), 0.2, 0.3)
    assert c["swingup_time"] == 1.0 and c["success"]       # tip above 0.45 from sample 2 (t = 1 s) on
    assert c["max_torque"] == 3.0
    assert c["energy"] == pytest.approx(abs(1.0 * 2) + abs((np.pi - 1) * -1) + 0 + 0)
    assert c["integrated_torque"] == pytest.approx((2 + 1 + 3 + 0) * 0.5)
    assert c["torque_cost"] == pytest.approx((4 + 1 + 9) * 0.5)
    assert c["torque_smoothness"] == pytest.approx(np.std([-3.0, 4.0, -3.0]))  # the suite's: every scored row's Δ
    assert c["velocity_cost"] == pytest.approx((0 + 1 + 4 + 0) * 0.5)
    norms = {"swingup_time": 20, "energy": 60, "torque_cost": 20, "torque_smoothness": 0.1, "velocity_cost": 400}
    expected = 1 - np.mean([np.tanh(np.pi * c[k] / n) for k, n in norms.items()])
    assert c["score"] == pytest.approx(expected)


def test_a_run_that_falls_or_ends_early_does_not_succeed():
    up, down = [np.pi, 0, 0, 0], [0.0, 0, 0, 0]
    # the suite scores the first n of the run's n + 1 states and its swing-up time never looks at the last of
    # those: a fall in the run's last two samples goes unseen, one before them does not
    fell = benchmark_criteria(hand_trace([down, up, down, down, down], [0, 0, 0, 0, 0]), 0.2, 0.3)
    assert fell["swingup_time"] == np.inf and not fell["success"] and fell["score"] == 0
    unseen = benchmark_criteria(hand_trace([down, up, up, down, down], [0, 0, 0, 0, 0]), 0.2, 0.3)
    assert unseen["swingup_time"] == 0.5 and unseen["success"]
    early = benchmark_criteria(hand_trace([down, up, up, [np.nan] * 4], [0, 0, 0, 0], diverged_at=3), 0.2, 0.3)
    assert not early["success"] and early["score"] == 0


def test_the_acrobot_global_plant_is_the_suites_model_1_0():
    """dp-acrobot-v3 holds the numbers of the suite's design_C.1/model_1.0/model_parameters.yml (what its
    leaderboard/acrobot/simulation_v3 loads at commit 44d3cc5, torque limit [0, 6]; its main branch zeroes the
    friction, damping and motor inertia, as dp-acrobot-c1.1 has them), and its mass matrix is the suite's
    M = [[I1 + I2 + m2 l1² + 2 m2 l1 r2 c2 + gr² Ir + Ir, I2 + m2 l1 r2 c2 − gr Ir], [.., I2 + gr² Ir]]."""
    suite = dict(I1=0.031887199591513114, I2=0.05086984812807257, Ir=6.287203962819607e-05, b1=0.001, b2=0.001,
                 cf1=0.16, cf2=0.12, g=9.81, gr=6.0, l1=0.2, l2=0.3, m1=0.5234602302310271, m2=0.6255677234174437,
                 r1=0.2, r2=0.25569305436052964)  # the suite's I are about the joints
    pr = PLANTS["dp-acrobot-v3"]
    p, jp = pr.params, pr.params.joint_params()
    assert (pr.torque_limit, pr.dt, pr.integrator, p.actuated) == (6.0, 0.002, "rk4", 2)
    assert jp.J1 == pytest.approx(suite["I1"], rel=1e-15) and jp.J2 == pytest.approx(suite["I2"], rel=1e-15)
    for ours, theirs in (("f1", "b1"), ("f2", "b2"), ("cf1", "cf1"), ("cf2", "cf2"), ("Ir", "Ir"), ("gr", "gr"),
                         ("g", "g"), ("l1", "l1"), ("l2", "l2"), ("m1", "m1"), ("m2", "m2"), ("r1", "r1"), ("r2", "r2")):
        assert getattr(p, ours) == suite[theirs], ours
    s = suite
    for th2 in (0.0, 0.7, 2.5):
        c2 = np.cos(th2)
        m01 = s["I2"] + s["m2"] * s["l1"] * s["r2"] * c2 - s["gr"] * s["Ir"]
        M_suite = np.array([[s["I1"] + s["I2"] + s["m2"] * s["l1"] ** 2 + 2 * s["m2"] * s["l1"] * s["r2"] * c2
                             + s["gr"] ** 2 * s["Ir"] + s["Ir"], m01], [m01, s["I2"] + s["gr"] ** 2 * s["Ir"]]])
        M_ours = np.array([[jp.a + 2 * jp.b * c2, jp.c + jp.b * c2], [jp.c + jp.b * c2, jp.c + jp.h]])
        np.testing.assert_allclose(M_ours, M_suite, rtol=1e-14)
