"""The Gymnasium environments: the boards' plant to 1e-12, the suite's scaling, seeding, autoreset, checks."""
import math

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import flexarm.envs  # noqa: E402,F401  (registers the ids)
from flexarm.benchmark.controllers import in_protocol  # noqa: E402
from flexarm.interop.envs import (ArmEnv, ArmVectorEnv, PolicyController, QuadraticReward,  # noqa: E402
                                  Randomization, _draw)
from flexarm.presets import PLANTS  # noqa: E402
from flexarm.sim.loop import simulate  # noqa: E402
from flexarm.sim.plant import Plant  # noqa: E402


class Playback:
    """The convention reset() + tau = c(t, x): replays the torques an env applied."""

    def __init__(self, taus, dt):
        self.taus, self.dt = taus, dt

    def reset(self):
        pass

    def __call__(self, t, x):
        return self.taus[int(round(t / self.dt))]


def suite_observation(x, representation, vmax=20.0):
    """The suite's ``double_pendulum_dynamics_func.normalize_state``, as its gym_env.py writes it."""
    v = np.clip(x[2:], -vmax, vmax) / vmax
    if representation == 2:
        return np.array([(x[0] % (2 * np.pi) - np.pi) / np.pi, (x[1] % (2 * np.pi) - np.pi) / np.pi, *v])
    return np.array([np.cos(x[0]), np.sin(x[0]), np.cos(x[1]), np.sin(x[1]), *v])


@pytest.mark.parametrize("env_id,preset", [("flexarm/Pendubot-v0", "dp-c1.1"),
                                           ("flexarm/Acrobot-v0", "dp-acrobot-c1.1")])
def test_an_episode_is_the_boards_plant_run_to_1e12(env_id, preset):
    env = gym.make(env_id)
    x0 = np.array([0.3, -0.2, 0.5, 1.0])
    env.reset(seed=3, options={"state": x0})
    rng = np.random.default_rng(0)
    n = 400
    actions = rng.uniform(-1.2, 1.2, n)  # beyond ±1: the action is clipped, then the plant's limit
    states, taus = [env.unwrapped.state], []
    for a in actions:
        _, _, terminated, truncated, info = env.step(np.array([a], np.float32))
        states.append(env.unwrapped.state)
        taus.append(info["torque"])
        assert not terminated and not truncated
    pr = PLANTS[preset]
    assert np.allclose(taus, pr.torque_limit * np.clip(np.float32(actions).astype(float), -1, 1), rtol=0, atol=1e-12)
    plant = Plant(params=pr.params, dt=pr.dt, integrator=pr.integrator, torque_limit=pr.torque_limit)
    ref = (np.zeros((n + 1, 4)), np.zeros((n + 1, 1)))
    trace = simulate(in_protocol(Playback(taus + [0.0], pr.dt), preset), x0, plant, reference=ref)
    assert np.max(np.abs(trace.xs - np.array(states))) <= 1e-12
    assert np.max(np.abs(trace.xs[-1] - x0)) > 0.1  # it moved


@pytest.mark.parametrize("representation", [2, 3])
def test_observations_are_scaled_and_clipped_as_the_suites(representation):
    env = ArmEnv(state_representation=representation)
    for x0 in ([0.0, 0.0, 0.0, 0.0], [math.pi, -0.4, 25.0, -3.0], [7.0, -7.0, -30.0, 19.0]):
        obs, _ = env.reset(seed=0, options={"state": x0})
        assert obs.dtype == np.float32 and env.observation_space.contains(obs)
        assert np.allclose(obs, suite_observation(np.array(x0), representation), atol=1e-7)
    obs, *_ = env.step(np.array([0.3], np.float32))
    assert np.allclose(obs, suite_observation(env.state, representation), atol=1e-7)


def test_the_default_reward_is_the_suites_quadratic_stage():
    r = QuadraticReward()
    top = r(np.array([[math.pi, 0, 0, 0], [math.pi + 2 * math.pi, 2 * math.pi, 0, 0]]), np.zeros(2))
    assert np.allclose(top, 0.0, atol=1e-9)
    # hanging at rest, 2 N m: −(100 π² + 0.01 · 4); q2 wraps to [−π, π)
    assert r(np.zeros((1, 4)), np.array([2.0]))[0] == pytest.approx(-(100 * math.pi**2 + 0.04))
    assert r(np.array([[math.pi, 0.5, 2.0, -1.0]]), np.zeros(1))[0] == pytest.approx(-(100 * 0.25 + 4.0 + 1.0))
    env = ArmEnv()
    env.reset(seed=0)
    _, reward, *_ = env.step(np.array([0.5], np.float32))
    assert reward == pytest.approx(r(env.state[None], np.array([3.0]))[0], rel=1e-12)


def test_a_users_reward_sees_the_states_and_commanded_torques():
    seen = []

    def reward(x, tau):
        seen.append((x.shape, tau.copy()))
        return -np.abs(tau)

    env = ArmVectorEnv(num_envs=3, reward=reward)
    env.reset(seed=0)
    _, rewards, *_ = env.step(np.array([[0.5], [-1.0], [2.0]], np.float32))
    assert seen[0][0] == (3, 4) and np.allclose(seen[0][1], [3.0, -6.0, 6.0])
    assert np.allclose(rewards, [-3.0, -6.0, -6.0])


def test_a_copy_of_the_vector_env_is_the_single_env():
    vec = ArmVectorEnv(num_envs=4, preset="dp-acrobot-c1.1", arm="acrobot")
    one = ArmEnv(arm="acrobot", preset="dp-acrobot-c1.1")
    starts = np.random.default_rng(1).uniform(-1, 1, (4, 4))
    vec.reset(seed=0, options={"state": starts})
    one.reset(seed=0, options={"state": starts[2]})
    for k in range(50):
        a = np.sin(0.1 * k + np.arange(4))[:, None].astype(np.float32)
        obs, rewards, *_ = vec.step(a)
        o1, r1, *_ = one.step(a[2])
        assert np.array_equal(vec.state[2], one.state) and np.array_equal(obs[2], o1) and rewards[2] == r1


def test_seeded_randomization_repeats_and_stays_in_the_boards_ranges():
    rand = Randomization.board()

    def episode(seed):
        env = ArmVectorEnv(num_envs=8, randomization=rand)
        out = [env.reset(seed=seed)[0]]
        for _ in range(30):
            out.append(env.step(np.full((8, 1), 0.4, np.float32))[0])
        return np.array(out), env._copies

    a, copies = episode(5)
    b, _ = episode(5)
    c, _ = episode(6)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert len(np.unique(copies.p[:, 0])) == 8  # every copy drew its own arm
    assert np.all((copies.lag >= 0.1) & (copies.lag <= 2.0)) and np.all(copies.sig_tau <= 1.1)
    assert np.all(copies.sig_meas[:, :2] == 0) and np.all(copies.sig_meas[:, 2:] <= 0.5)
    assert np.all(copies.mdelay <= int(0.04 / 0.002))
    nominal = PLANTS["dp-c1.1"].params
    p, *_ = _draw(np.random.default_rng(0), Randomization(viscous_friction=(0.05, 0.05), motor_inertia=(1e-4, 1e-4)),
                  nominal, 0.002)
    import dataclasses
    expected = dataclasses.replace(nominal.joint_params(), f1=0.05, f2=0.05, Ir=1e-4).vector()
    assert np.array_equal(p, expected)


def test_a_measurement_delay_shows_the_state_of_d_samples_before():
    env = ArmEnv(randomization=Randomization(delay=(0.01, 0.01)))  # 5 samples
    x0 = np.array([0.2, 0.1, 0.0, 0.0])
    obs, _ = env.reset(seed=0, options={"state": x0})
    states = [env.state]
    observed = [obs]
    for _ in range(12):
        observed.append(env.step(np.array([1.0], np.float32))[0])
        states.append(env.state)
    for k, obs in enumerate(observed):
        assert np.allclose(obs, suite_observation(states[max(k - 5, 0)], 2), atol=1e-7)


def test_vector_env_resets_a_copy_on_the_step_after_it_ended():
    env = gym.make_vec("flexarm/Pendubot-v0", num_envs=2, max_episode_steps=3)
    assert isinstance(env, ArmVectorEnv)
    env.reset(seed=0, options={"state": [0.1, 0.0, 0.0, 0.0]})
    for _ in range(2):
        _, _, terminated, truncated, _ = env.step(np.zeros((2, 1), np.float32))
        assert not truncated.any()
    _, _, _, truncated, _ = env.step(np.zeros((2, 1), np.float32))
    assert truncated.all()
    obs, rewards, terminated, truncated, _ = env.step(np.ones((2, 1), np.float32))
    assert np.array_equal(rewards, [0.0, 0.0]) and not truncated.any() and not terminated.any()
    assert np.all(np.abs(env.state) <= 0.01)  # started again near hanging at rest


def test_a_diverged_state_terminates():
    env = ArmEnv()
    env.reset(seed=0, options={"state": [0.0, 0.0, 199.9, 0.0]})
    _, _, terminated, *_ = env.step(np.array([1.0], np.float32))
    assert terminated


@pytest.mark.parametrize("env_id", ["flexarm/Pendubot-v0", "flexarm/Acrobot-v0"])
@pytest.mark.parametrize("representation", [2, 3])
def test_gymnasiums_env_checker_passes(env_id, representation):
    from gymnasium.utils.env_checker import check_env

    check_env(gym.make(env_id, state_representation=representation, randomization=Randomization.board()).unwrapped)


def test_the_env_renders_the_arm_as_the_animation_draws_it():
    pytest.importorskip("pygame")
    from gymnasium.utils.env_checker import check_env

    env = gym.make("flexarm/Pendubot-v0", render_mode="rgb_array")
    check_env(env.unwrapped)
    env.reset(seed=0, options={"state": [0.0, 0.0, 0.0, 0.0]})
    down = env.render()
    env.unwrapped.reset(options={"state": [np.pi, 0.0, 0.0, 0.0]})
    up = env.render()
    assert down.shape == up.shape == (360, 480, 3) and down.dtype == np.uint8 and np.any(down != up)
    assert ArmEnv().render() is None
    with pytest.raises(ValueError, match="render_mode"):
        ArmEnv(render_mode="human")


def test_stable_baselines3s_env_checker_passes():
    sb3 = pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed (the [rl] extra)")
    from stable_baselines3.common.env_checker import check_env

    check_env(gym.make("flexarm/Pendubot-v0").unwrapped, warn=True)
    assert sb3.__version__


@pytest.mark.parametrize("kwargs,match", [
    ({"arm": "acrobot"}, "drives joint 1"),
    ({"preset": "nope"}, "preset 'nope'"),
    ({"state_representation": 4}, "state_representation"),
    ({"preset": "report"}, "torque limit"),
    ({"reward": 3}, "reward must be callable"),
    ({"randomization": "board"}, "Randomization.board()"),
])
def test_bad_settings_are_refused_naming_the_value(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ArmEnv(**kwargs)


def test_bad_ranges_and_starts_are_refused():
    with pytest.raises(ValueError, match="velocity_noise"):
        Randomization(velocity_noise=(-0.1, 0.2))
    with pytest.raises(ValueError, match="torque_response"):
        Randomization(torque_response=(0.0, 1.0))
    with pytest.raises(ValueError, match="low <= high"):
        Randomization(delay=(0.02, 0.01))
    with pytest.raises(ValueError, match="options"):
        ArmEnv().reset(options={"state": [0.0, np.nan, 0.0, 0.0]})
    with pytest.raises(ValueError, match="num_envs"):
        ArmVectorEnv(num_envs=0)
    with pytest.raises(ValueError, match="range of two numbers, got 0.04"):
        Randomization(delay=0.04)
    with pytest.raises(ValueError, match="finite numbers"):
        Randomization(model_scale=(np.nan, 1.0))
    with pytest.raises(ValueError, match=r"delay must lie in \[0, 1.0\] s"):
        Randomization(delay=(0.0, 100.0))
    with pytest.raises(ValueError, match="options\\['state'\\] must be 4 finite numbers, got 'abc'"):
        ArmEnv().reset(options={"state": "abc"})
    env = ArmEnv()
    env.reset(seed=0)
    for bad, says in (([0.1, 0.2], r"one number \(shape \(1,\)\), got shape \(2,\)"), ([], "got shape"),
                      ([np.nan], "finite")):
        with pytest.raises(ValueError, match=says):
            env.step(bad)
    vec = ArmVectorEnv(num_envs=3)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(3, 1\)"):
        vec.step(np.zeros((2, 1)))
    scalar = ArmVectorEnv(num_envs=3, reward=lambda x, tau: 1.0)
    scalar.reset(seed=0)
    with pytest.raises(ValueError, match="must return 3 finite numbers"):
        scalar.step(np.zeros((3, 1)))


def test_a_policy_is_a_board_controller_with_the_envs_scaling():
    seen = []

    def predict(obs):
        seen.append(obs)
        return np.array([0.25])

    c = PolicyController(predict, preset="dp-c1.1", state_representation=3)
    x = np.array([1.0, 2.0, 30.0, -4.0])
    assert c(0.0, x) == pytest.approx(1.5)
    assert seen[0].dtype == np.float32 and np.allclose(seen[0], suite_observation(x, 3), atol=1e-7)
    from flexarm.benchmark import score

    row = score("performance-v2", PolicyController(lambda obs: np.array([-obs[0]])))
    assert row["controller"] == "policy" and 0.0 <= row["score"] <= 1.0


def test_the_parallel_step_is_the_serial_one_to_the_bit(monkeypatch):
    """Many copies step on every core; with every perturbation drawn, their states, observations and rewards are
    those of the copies stepped one after the other."""
    from flexarm.interop import envs

    def run(parallel_from):
        monkeypatch.setattr(envs, "PARALLEL_FROM", parallel_from)
        env = ArmVectorEnv(num_envs=96, randomization=Randomization.board())
        env.reset(seed=4)
        actions = np.random.default_rng(1).uniform(-1, 1, (40, 96, 1)).astype(np.float32)
        out = [env.step(a)[:2] for a in actions]
        return env.state, np.array([o for o, _ in out]), np.array([r for _, r in out])

    serial, parallel = run(10**9), run(1)
    for a, b in zip(serial, parallel):
        assert np.array_equal(a, b)
