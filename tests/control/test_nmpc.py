"""The real-time-iteration NMPC on cases with a known answer: at the top at rest it does nothing and stays
there, from a push near the top it returns, it aims at the nearest upright (any turn), and its iteration
never raises the window's cost."""
import dataclasses

import numpy as np
import pytest

from flexarm.presets import PLANTS
from flexarm.control import designs
from flexarm.control.designs import build
from flexarm.benchmark.global_policy import GlobalPolicy, run_global
from flexarm._kernels.nmpc import nmpc_iteration
from flexarm.control.law import Controller, HandOverLaw, NMPCLaw
from flexarm.control.nmpc import STEPS
from flexarm.sim.loop import run_batch
from flexarm.sim.plant import Plant, PlantArrays

PENDUBOT = PLANTS["dp-c1.1"]
UP = np.array([np.pi, 0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def nmpc():
    return build("nmpc-global", "dp-c1.1", 30001)


def hold(c, x0, seconds, preset=PENDUBOT):
    """The nominal arm under the controller from x0 (no resets: the global board with none)."""
    board = GlobalPolicy(t_final=seconds, n_resets=0)
    return run_global(board, c, preset.params, preset.dt, "rk4", x0=np.asarray(x0, float))


def test_at_the_top_at_rest_it_stays(nmpc):
    res = hold(nmpc, UP, 1.0)  # not where the plan starts: the window starts from holding the top
    assert np.abs(res["xs"][-1] - UP).max() < 1e-3 and res["score"] == pytest.approx(0.998, abs=1e-9)  # t = 1 s unscored


@pytest.mark.parametrize("turns", [0, 1, -2])
def test_from_a_push_near_the_top_it_returns_to_the_nearest_upright(nmpc, turns):
    x0 = UP + np.array([2 * np.pi * turns + 0.3, -0.4, 1.0, -2.0])
    res = hold(nmpc, x0, 3.0)
    x = res["xs"][-1]
    assert abs(x[0] - (np.pi + 2 * np.pi * turns)) < 0.05 and abs(x[1]) < 0.05 and np.abs(x[2:]).max() < 0.1
    assert np.median(res["call_times"]) < 2e-3  # within the 2 ms sample


def test_an_iteration_never_raises_the_window_cost(nmpc):
    rng = np.random.default_rng(0)
    nmpc.reset()
    N = nmpc.N
    xs, us, K, *rest = nmpc._work
    for _ in range(5):
        y = UP + rng.normal(0, [0.5, 0.5, 2, 2])
        before = nmpc_iteration(y, nmpc.xw.copy(), nmpc.uw.copy(), nmpc.Kw.copy(), UP, nmpc.Q, nmpc.R, nmpc.QT,
                                nmpc.p, nmpc.dt, nmpc.method, nmpc.u_max, np.array([0.0]), xs, us, K, *rest)
        after = nmpc_iteration(y, nmpc.xw.copy(), nmpc.uw.copy(), nmpc.Kw.copy(), UP, nmpc.Q, nmpc.R, nmpc.QT,
                               nmpc.p, nmpc.dt, nmpc.method, nmpc.u_max, STEPS, xs, us, K, *rest)
        assert after <= before + 1e-9
        assert np.abs(us).max() <= nmpc.u_max + 1e-12 and us.shape == (N, 1)


def test_a_window_whose_every_rollout_diverged_starts_again_from_holding_the_top(nmpc):
    """A diverged window (what a 20 ms stage at a reset's speeds can leave) is not shifted on until its torques
    turn NaN: the call returns the top's clipped LQR torque and the window is the top's again."""
    nmpc.reset()
    nmpc.start_along_plan(10**6)  # the top's window
    nmpc.xw[5:] = np.nan  # its tail diverged
    y = UP + np.array([0.02, -0.03, 0.1, -0.2])
    u = nmpc.control(0, y)
    assert u == pytest.approx(float(np.clip(nmpc.K_top @ (y - UP), -nmpc.u_max, nmpc.u_max)[0]), abs=1e-12)
    assert np.isfinite(nmpc.xw).all() and np.isfinite(nmpc.uw).all() and np.isfinite(nmpc.Kw).all()
    assert np.array_equal(nmpc.xw, np.repeat(UP[None], nmpc.N + 1, 0))
    assert np.isfinite(nmpc.control(1, y))  # and it goes on from there


def test_the_acrobots_nmpc_holds_its_top_where_the_pendubots_final_weight_leaves_it():
    """With nmpc-global's final weight the acrobot's window prefers a bent posture over its 0.6 s and leaves the
    top from 0.05 rad off it; nmpc-acrobot's, five times heavier (all else the same), returns there."""
    from flexarm.control.designs.nmpc import NMPC_DESIGNS, build_nmpc
    from flexarm.model.angles import wrapped_error

    acrobot = PLANTS["dp-acrobot-c1.1"]
    shipped = NMPC_DESIGNS["nmpc-acrobot"]
    start = build(shipped.start, "dp-acrobot-c1.1", 5001)  # past its plan's end: its last gain is the top's LQR
    x0 = UP + np.array([0.05, 0.0, 0.0, 0.0])
    for QT, stays in ((shipped.Q_T, True), (NMPC_DESIGNS["nmpc-global"].Q_T, False)):
        c = build_nmpc(dataclasses.replace(shipped, Q_T=QT), "dp-acrobot-c1.1", 5001, start=start)
        x = hold(c, x0, 3.0, acrobot)["xs"][-1]
        assert (np.abs(wrapped_error(x, UP)).max() < 1e-2) == stays, (QT, x)


def test_the_global_design_names_its_start():
    d = designs.NMPC_DESIGNS["nmpc-global"]
    assert d.start in designs.DESIGNS and d.horizon * PENDUBOT.dt == pytest.approx(0.6)


def test_the_hand_over_keeps_the_plan_until_the_arm_leaves_it():
    from flexarm.benchmark.boards import board_row

    c = build("tvlqr-nmpc", "dp-c1.1", 5001)
    row, res = board_row("performance-v2", c, "dp-c1.1")
    assert c.handed_over_at is None  # the nominal swing-up stays on the plan: the TV-LQR's row
    ref, _ = board_row("performance-v2", build("tvlqr-robust", "dp-c1.1", 5000), "dp-c1.1")
    assert row["score"] == pytest.approx(ref["score"], abs=1e-9)
    c.reset()
    away = UP + np.array([1.0, -1.0, 0.0, 0.0])  # 1 rad off a plan that is still hanging at t = 0
    res = hold(c, away, 2.5)
    assert c.handed_over_at == 0 and np.abs(res["xs"][-1, :2] - UP[:2]).max() < 0.05


class Called(Controller):
    """A controller seen through the per-sample loop only (it declares no law)."""

    def __init__(self, inner):
        self.inner, self.dt, self.name = inner, inner.dt, "called"

    def reset(self):
        self.inner.reset()

    def control(self, k, y):
        return self.inner.control(k, y)


def batches(controller, X0, samples=401):
    """The batch of ``controller`` from X0 on three plants (noise; a mismatch and a delay; a torque response
    and a pulse), compiled and called sample by sample."""
    p = PENDUBOT.params
    plants = [Plant(params=p, dt=PENDUBOT.dt, integrator="rk4", torque_limit=PENDUBOT.torque_limit,
                    measurement_noise=(0.0, 0.0, 0.3, 0.3), seed=3),
              Plant(params=p.with_overrides(["m2=0.7"]), dt=PENDUBOT.dt, integrator="rk4", delay=3),
              Plant(params=p, dt=PENDUBOT.dt, integrator="rk4", torque_lag=0.3, pushes=((1, 0.3, 0.05, 2.0),))]
    arrays = PlantArrays.stack(plants)
    reference = (np.tile(UP, (samples, 1)), np.zeros((samples, 1)))
    eps = np.array([0.35, 0.35, 1.0, 1.0])
    compiled = run_batch(controller, X0, arrays, UP, eps, reference=reference)
    called = run_batch(Called(controller), X0, arrays, UP, eps, reference=reference)
    assert compiled[3].size == 0 and called[3].size == 3 * samples - 3  # compiled: no call was timed
    return compiled[:3], called[:3]


def test_the_compiled_law_runs_as_the_calls_sample_by_sample(nmpc):
    """The NMPC declares its law; a batch runs it in the compiled loop, bit for bit as the same controller
    called once per sample, from rest and from away from the plan."""
    assert isinstance(nmpc.law(), NMPCLaw)
    X0 = np.array([[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [2.0, -1.0, 0.5, 0.0]])
    compiled, called = batches(nmpc, X0)
    for a, b in zip(compiled, called):
        np.testing.assert_array_equal(a, b)
    assert np.abs(compiled[0][2] - X0[2]).max() > 0.1  # the runs went somewhere


def test_the_hand_over_law_runs_as_the_calls_sample_by_sample():
    """The hand-over declares the TV-LQR's and the NMPC's laws together; compiled, its runs end where the
    calls sample by sample do (to round-off: the gain's dot product is summed in another order), on the
    plan and handed over at once."""
    c = build("tvlqr-nmpc", "dp-c1.1", 5001)
    assert isinstance(c.law(), HandOverLaw)
    X0 = np.array([[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [1.5, -1.0, 0.0, 0.0]])
    compiled, called = batches(c, X0, samples=1201)
    np.testing.assert_allclose(compiled[0], called[0], atol=1e-6)
    np.testing.assert_array_equal(compiled[1], called[1])
    np.testing.assert_array_equal(compiled[2], called[2])


def test_an_nmpc_batch_without_a_reference_to_run_along_is_refused(nmpc):
    from flexarm.sim.loop import run_law_batch

    arrays = PlantArrays.stack([Plant(params=PENDUBOT.params, dt=PENDUBOT.dt, integrator="rk4")])
    with pytest.raises(ValueError, match="us_ref"):
        run_law_batch(nmpc.law(), np.zeros((1, 4)), arrays, UP, np.ones(4))
    c = build("tvlqr-nmpc", "dp-c1.1", 101)
    with pytest.raises(ValueError, match="102 samples"):
        run_law_batch(c.law(), np.zeros((1, 4)), arrays, UP, np.ones(4), us_ref=np.zeros((103, 1)))


def test_the_planned_recovery_runs_compiled_as_the_calls_sample_by_sample(nmpc):
    """The NMPC with a planned recovery declares it with its law; compiled, its runs are bit for bit those of
    the same controller called once per sample, through the recovery's phases (a run that starts where a
    reset leaves the arm is a surprise at once: there it ends elsewhere than the plain NMPC)."""
    c = build("nmpc-recover", "dp-c1.1", 30001)
    law = c.law()
    assert isinstance(law, NMPCLaw) and law.recovery.threshold == 0.3
    X0 = np.array([[0.0, 0.0, 0.0, 0.0], [np.pi + 0.87, -0.3, 7.56, -0.75], [2.0, -1.0, 0.5, 0.0]])
    compiled, called = batches(c, X0, samples=801)
    for a, b in zip(compiled, called):
        np.testing.assert_array_equal(a, b)
    plain, _ = batches(nmpc, X0, samples=801)
    assert np.abs(compiled[0][1] - plain[0][1]).max() > 1e-3  # the recovery ran


def test_more_iterations_a_sample_converge_the_window():
    """Several real-time iterations a call, each from the last one's window: from a push off the top the
    first torque settles as they grow (the window converges), and one iteration is the default's."""
    from flexarm.control.designs.nmpc import NMPC_DESIGNS, build_nmpc

    y = UP + np.array([0.4, -0.5, 1.5, -2.0])
    start = build("tvlqr-robust", "dp-c1.1", 30001)

    def torque(iterations):
        design = dataclasses.replace(NMPC_DESIGNS["nmpc-global"], iterations=iterations)
        c = build_nmpc(design, "dp-c1.1", 30001, start=start)
        assert c.law().iterations == iterations
        return c.control(0, y)

    u = {n: torque(n) for n in (1, 2, 4, 16, 17)}
    assert u[1] == build("nmpc-global", "dp-c1.1", 30001).control(0, y)
    assert abs(u[17] - u[16]) < 1e-3 * abs(u[2] - u[1]) and abs(u[2] - u[1]) > 1e-3


def test_a_recovery_interrupted_by_skipped_samples_is_dropped():
    """The recovery's phases count every sample: when a harness skips some mid-recovery (a pause), the
    recovery is dropped and the NMPC answers, a torque within the bound, not a phase read past its end."""
    c = build("nmpc-recover", "dp-c1.1", 30001)
    away = np.array([np.pi + 0.87, -0.3, 7.56, -0.75])  # where a reset leaves the arm: a surprise at once
    for gap_at in (1, 10, 100):  # in the guesses, the solve, the tracking
        c.reset()
        for k in range(gap_at):
            c.control(k, away)
        assert c._rw[0][0] != 0  # a recovery under way
        u = c.control(gap_at + 500, away)
        assert np.isfinite(u) and abs(u) <= c.u_max


def test_measurement_noise_on_the_velocities_is_no_surprise():
    """The robustness board's velocity noise at its largest (sigma 0.5 rad/s) never starts the planned
    recovery over 2 s from the top, sample by sample (the arm drifts off the top under it: the NMPC does not
    filter), while a jump of the angles as a reset leaves them does, at once."""
    from flexarm import _kernels as K

    c = build("nmpc-recover", "dp-c1.1", 30001)
    rng = np.random.default_rng(7)
    x, phases = UP.copy(), []
    for k in range(1000):
        y = x + np.r_[0.0, 0.0, rng.normal(0.0, 0.5, 2)]
        u = c.control(k, y)
        phases.append(c._rw[0][0])
        x = np.array(K.step_scalar(*x, u, c.p, c.dt, c.method))
    assert not any(phases)
    c.control(1000, x + np.array([0.5, -0.4, 0.0, 0.0]))
    assert c._rw[0][0] != 0
