"""The board controllers' estimator on cases with a known answer: off at its neutral settings, exact on
the nominal model without noise (whatever the filter gain), exact delay compensation when the assumed
delay is the true one, and a smaller error than the measurement's under velocity noise."""
import numpy as np
import pytest

from flexarm.presets import PLANTS
from flexarm._kernels.estimator import estimate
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


def track(xs, cmd, alpha, pred, measured):
    xhat, z, out = np.zeros(4), np.zeros(4), []
    for t in range(len(cmd)):
        estimate(measured[t], t, cmd, xhat, P, PENDUBOT.dt, 1, alpha, pred, z)
        out.append(z.copy())
    return np.array(out)


def test_neutral_settings_pass_the_measurement_through(run):
    xs, cmd = run
    y = xs[:-1] + 0.1
    assert np.array_equal(track(xs, cmd, 1.0, 0, y), y)


@pytest.mark.parametrize("alpha", [0.05, 0.3, 0.9])
def test_the_filter_is_exact_on_the_nominal_model(run, alpha):
    xs, cmd = run
    assert np.allclose(track(xs, cmd, alpha, 0, xs[:-1]), xs[:-1], atol=1e-10)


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
