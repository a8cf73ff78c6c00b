"""The board controllers' estimator on cases with a known answer: off at its neutral settings, exact on
the nominal model without noise (whatever the filter gain), exact delay compensation when the assumed
delay is the true one, and a smaller error than the measurement's under velocity noise."""
import numpy as np
import pytest

from flexarm.presets import PLANTS
from flexarm._kernels.estimator import estimate, estimator_work
from flexarm.control.law import Estimator
from flexarm.model.arm import TwoLinkArm
from flexarm.model.discretize import discretize

PENDUBOT = PLANTS["dp-c1.1"]
P = PENDUBOT.params.joint_params().vector()


@pytest.fixture(scope="module")
def run():
    """A nominal run under random commands: states (N+1, 4) and the commands (N,)."""
    model = discretize(TwoLinkArm(PENDUBOT.params), PENDUBOT.dt, "rk4")
    cmd = np.random.default_rng(0).uniform(-2, 2, 400)
    xs = model.rollout(np.array([0.3, -0.2, 0.0, 0.0]), cmd[:, None])
    return xs, cmd


def track(xs, cmd, alpha, pred, measured, max_delay=0, beta=0.0):
    est = Estimator(P, alpha, pred, max_delay, beta=beta)
    ws, z, out = estimator_work(max_delay), np.zeros(4), []
    for t in range(len(cmd)):
        estimate(measured[t], t, cmd, ws, est.args, PENDUBOT.dt, 1, z)
        out.append(z.copy())
    return np.array(out)


def test_neutral_settings_pass_the_measurement_through(run):
    xs, cmd = run
    y = xs[:-1] + 0.1
    assert np.array_equal(track(xs, cmd, 1.0, 0, y), y)
    assert Estimator(P).neutral and not any(Estimator(P, **kw).neutral for kw in
                                            ({"alpha": 0.5}, {"beta": 0.1}, {"pred": 1}, {"max_delay": 2}))


@pytest.mark.parametrize("alpha, beta", [(0.05, 0.0), (0.3, 0.0), (0.9, 0.0), (0.3, 0.5), (0.05, 1.0), (1.0, 1.0)])
def test_the_filter_is_exact_on_the_nominal_model(run, alpha, beta):
    xs, cmd = run
    assert np.allclose(track(xs, cmd, alpha, 0, xs[:-1], beta=beta), xs[:-1], atol=1e-10)


def test_the_angles_innovation_corrects_the_velocities_as_written(run):
    """v̂_t = v_pred + α (v_meas − v_pred) + β (θ_meas − θ_pred) / dt, (θ_pred, v_pred) the nominal model's step
    from the last estimate, on a measurement the model does not explain (its plain form, step by step)."""
    xs, cmd = run
    model = discretize(TwoLinkArm(PENDUBOT.params), PENDUBOT.dt, "rk4")
    measured = xs[:-1] + np.random.default_rng(2).normal(0, 0.05, (len(cmd), 4))
    alpha, beta, dt = 0.2, 0.7, PENDUBOT.dt
    z = track(xs, cmd, alpha, 0, measured, beta=beta)
    want = measured[0].copy()
    for t in range(1, 40):
        pred = model.rollout(want, cmd[t - 1:t, None])[1]
        want = np.concatenate([measured[t, :2], pred[2:] + alpha * (measured[t, 2:] - pred[2:])
                               + beta * (measured[t, :2] - pred[:2]) / dt])
        np.testing.assert_allclose(z[t], want, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("d", [1, 4, 10])
def test_a_known_delay_is_compensated_exactly(run, d):
    xs, cmd = run
    delayed = np.array([xs[max(t - d, 0)] for t in range(len(cmd))])  # x_{t-d}, x_0 before the start
    z = track(xs, cmd, 1.0, d, delayed)
    # before the start the arm was at rest at x_0 (commands 0): the prediction then differs; after, exact
    assert np.allclose(z[d:], xs[d:-1], atol=1e-10)
    assert np.abs(delayed[d:] - xs[d:-1]).max() > 1e-2  # what it would have used without it


def test_the_filter_reduces_velocity_noise(run):
    xs, cmd = run
    noisy = xs[:-1].copy()
    noisy[:, 2:] += np.random.default_rng(1).normal(0, 0.3, (len(cmd), 2))
    z = track(xs, cmd, 0.15, 0, noisy)
    err_meas = np.std(noisy[50:, 2:] - xs[50:-1, 2:])
    err_est = np.std(z[50:, 2:] - xs[50:-1, 2:])
    assert err_est < 0.4 * err_meas
    assert np.array_equal(z[:, :2], noisy[:, :2])  # the angles are taken as measured


@pytest.mark.parametrize("d", [0, 3, 9])
def test_an_unknown_delay_is_identified_and_compensated(run, d):
    xs, cmd = run
    delayed = np.array([xs[max(t - d, 0)] for t in range(len(cmd))])
    z = track(xs, cmd, 1.0, 0, delayed, max_delay=12)
    # once the commands have told the candidates apart (within 30 samples here), the estimate is the state
    assert np.allclose(z[30:], xs[30:-1], atol=1e-10)


def test_the_angles_innovation_takes_the_velocity_noise_out(run):
    """The board's noise is on the velocities: at β = 1 the measured angles' innovation over a step carries the
    velocity the model's prediction missed, and the estimate is nearly the state whatever the velocity noise."""
    xs, cmd = run
    noisy = xs[:-1].copy()
    noisy[:, 2:] += np.random.default_rng(1).normal(0, 0.3, (len(cmd), 2))
    filtered, corrected = track(xs, cmd, 0.15, 0, noisy), track(xs, cmd, 0.05, 0, noisy, beta=1.0)
    err = [np.std(z[50:, 2:] - xs[50:-1, 2:]) for z in (noisy, filtered, corrected)]
    assert err[2] < 0.2 * err[1] < 0.2 * 0.4 * err[0]


def test_velocity_noise_does_not_move_the_identified_delay(run):
    """Only the angles are read: with noisy velocities and no delay, the estimate is the fixed-delay-0 one."""
    xs, cmd = run
    noisy = xs[:-1].copy()
    noisy[:, 2:] += np.random.default_rng(2).normal(0, 0.5, (len(cmd), 2))
    assert np.array_equal(track(xs, cmd, 0.3, 0, noisy, max_delay=12), track(xs, cmd, 0.3, 0, noisy))


def test_an_estimator_refuses_a_fixed_and_an_identified_delay_together():
    with pytest.raises(ValueError, match="not both"):
        Estimator(P, 1.0, 3, 10)
    with pytest.raises(ValueError, match="max_delay"):
        Estimator(P, 1.0, 0, -1)


def test_the_identified_delay_is_held_after_its_window(run):
    """Identified over the first 100 samples (3 here), the delay is held after them though the data say 6."""
    xs, cmd = run
    d_at = lambda t: 3 if t < 100 else 6  # noqa: E731
    y = np.array([xs[max(t - d_at(t), 0)] for t in range(len(cmd))])
    est = Estimator(P, 1.0, 0, 12, identify_for=100)
    ws, z, out = estimator_work(12), np.zeros(4), []
    for t in range(len(cmd)):
        estimate(y[t], t, cmd, ws, est.args, PENDUBOT.dt, 1, z)
        out.append(z.copy())
    out = np.array(out)
    assert np.allclose(out[30:100], xs[30:100], atol=1e-10) and ws[8] == 3
    assert np.array_equal(out[100:], track(xs, cmd, 1.0, 3, y)[100:])  # compensating 3, as a fixed delay of 3


def test_the_acrobots_delay_is_identified_too():
    """The torque on joint 2 (the acrobot's motor) is read off the angles as the pendubot's on joint 1."""
    acro = PLANTS["dp-acrobot-c1.1"]
    model = discretize(TwoLinkArm(acro.params), acro.dt, "rk4")
    cmd = np.random.default_rng(4).uniform(-1, 1, 300)
    xs = model.rollout(np.array([0.2, 0.1, 0.0, 0.0]), cmd[:, None])
    delayed = np.array([xs[max(t - 6, 0)] for t in range(len(cmd))])
    est = Estimator(acro.params.joint_params().vector(), 1.0, 0, 12)
    ws, z, out = estimator_work(12), np.zeros(4), []
    for t in range(len(cmd)):
        estimate(delayed[t], t, cmd, ws, est.args, acro.dt, 1, z)
        out.append(z.copy())
    assert ws[8] == 6 and np.allclose(np.array(out)[30:], xs[30:-1], atol=1e-10)


def test_the_compiled_law_identifies_as_the_controller_called_per_sample():
    """A board design with its delay identified, on a plant with a measurement delay and velocity noise: the
    compiled run and the same controller asked once per sample give the same run."""
    from dataclasses import replace

    from flexarm.control.designs import DESIGNS, build_design
    from flexarm.control.law import Controller
    from flexarm.sim.loop import simulate
    from flexarm.sim.plant import Plant

    ctrl = build_design(replace(DESIGNS["tvlqr-rate"], alpha=0.5, max_delay=12), "dp-c1.1", 1500)

    class PerSample(Controller):  # the same controller, declaring no compiled law
        name, dt, model = "per-sample", ctrl.dt, ctrl.model

        def reset(self):
            ctrl.reset()

        def control(self, t, y):
            return ctrl.control(t, y)

        def reference(self):
            return ctrl.reference()

    plant = Plant(params=PENDUBOT.params, dt=PENDUBOT.dt, integrator="rk4", torque_limit=6.0, measurement_delay=5,
                  measurement_noise=(0.0, 0.0, 0.2, 0.2), seed=3)
    fast, slow = simulate(ctrl, np.zeros(4), plant), simulate(PerSample(), np.zeros(4), plant)
    assert fast.info["solve_time"] == "amortized" and slow.info["solve_time"] == "per step"
    np.testing.assert_allclose(fast.xs, slow.xs, rtol=0, atol=1e-12)


@pytest.mark.parametrize("kw, match", [({"identify_for": 2}, "identify_for"), ({"pred": float("inf")}, "pred"),
                                       ({"max_delay": 1.5}, "max_delay"), ({"memory": float("nan")}, "memory"),
                                       ({"beta": -0.1}, "beta"), ({"beta": 1.5}, "beta")])
def test_an_estimator_refuses_a_bad_setting(kw, match):
    with pytest.raises(ValueError, match=match):
        Estimator(P, **kw)
    with pytest.raises(ValueError, match="actuated joint"):
        Estimator(np.zeros(12), max_delay=5)


def test_a_gain_schedule_loads_its_estimator_before_its_first_call():
    """numba loads a kernel at its first call (some ms, over the boards' 2 ms sample): the controller makes
    that call when it is built, so a run's first call finds it loaded; and it starts its run afresh."""
    import subprocess
    import sys
    import textwrap

    probe = textwrap.dedent("""
        import numpy as np
        from flexarm.presets import PLANTS
        from flexarm._kernels.estimator import estimate
        from flexarm.control.designs.schedule import GOAL, schedule
        from flexarm.model.arm import TwoLinkArm
        from flexarm.model.discretize import discretize
        plant = PLANTS["dp-c1.1"]
        model = discretize(TwoLinkArm(plant.params), plant.dt, "rk4")
        before = len(estimate.signatures)
        c = schedule(model, np.repeat(GOAL[None], 5, 0), np.full((5, 1), 0.3), (10.0, 10.0, 1.0, 1.0), 1.0, 4, 6.0,
                     "t", alpha=0.5)
        loaded = len(estimate.signatures)
        print(before, loaded, float(np.abs(c._cmd).max()), float(np.abs(c._ews).max()), c.control(0, GOAL))
    """)
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["0", "1", "0.0", "0.0", "0.3"]  # the build's call (0.3 N m) left no trace
