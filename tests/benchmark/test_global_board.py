"""The global-policy board (the suite's simulation_v3): the reset schedule, the reset PID's quirks, the
uptime and swing-up count on hand-made runs, and whole runs with controllers whose answer is known."""
import numpy as np
import pytest

from flexarm.presets import PLANTS
from flexarm.benchmark.global_policy import (GlobalPolicy, ResetPID, gravity_torque, n_swingups, reset_schedule,
                                             run_global, uptime)
from flexarm.errors import SolverError

PENDUBOT = PLANTS["dp-c1.1"]
L1, L2 = PENDUBOT.params.l1, PENDUBOT.params.l2
UP, DOWN = [np.pi, 0, 0, 0], [0, 0, 0, 0]


def test_the_resets_are_drawn_in_the_suites_order():
    states, times = reset_schedule(GlobalPolicy())
    rng = np.random.RandomState(333)  # numpy's global generator seeded as the published board was
    expect = rng.uniform(0, 2 * np.pi, (151, 4))[:15] - np.pi  # the suite draws 10 n + 1 states, uses n
    expect[:, 2:] *= 0
    assert np.array_equal(states, expect)
    assert np.array_equal(times, np.linspace(60 / 16, 60 - 60 / 16, 15) + 2 * (rng.rand(15) - 0.5))
    assert np.all(np.abs(states[:, :2]) <= np.pi) and np.all(states[:, 2:] == 0)
    assert times[0] == pytest.approx(3.9924, abs=1e-4)  # the suite's first reset at seed 333 (its code, 1e8544e)


def test_uptime_counts_the_samples_after_the_first_above_the_line():
    t = np.arange(6) * 0.5
    xs = np.array([UP, UP, DOWN, UP, UP, DOWN], float)
    assert uptime(t, xs, L1, L2) == pytest.approx(1.5)  # samples 1, 3, 4; sample 0 has Δt = 0
    tilted = np.array([[np.pi - 0.3, 0, 0, 0]] * 6)  # tip at cos(0.3) = 0.955 of the reach: up
    assert uptime(t, tilted, L1, L2) == pytest.approx(2.5)
    assert uptime(t, np.array([[np.pi - 0.5, 0, 0, 0]] * 6), L1, L2) == 0.0  # cos 0.5 = 0.88 < 0.9


def test_a_swing_up_counts_only_a_dead_time_after_the_last_counted():
    t = np.arange(8) * 0.4
    xs = np.array([DOWN, UP, DOWN, UP, DOWN, DOWN, UP, UP], float)
    # edges at 0.4 (counted), 1.2 (0.8 s later: not counted), 2.4 (2.0 s after 0.4: counted)
    assert n_swingups(t, xs, L1, L2) == 2
    assert n_swingups(t, xs, L1, L2, deadtime=0.1) == 3
    assert n_swingups(t, np.array([UP] * 8, float), L1, L2) == 0  # up from t = 0: not after the dead time


def test_the_reset_pid_keeps_the_suites_step_and_history():
    board = GlobalPolicy()
    pid, goal = ResetPID(board), np.array([0.3, -0.2])
    pid.goal = goal
    x = np.zeros(4)
    u1 = pid(x)
    assert np.allclose(u1, 10 * goal + 0.1 * goal * 0.001)  # no derivative on the first two calls
    pid(x)
    x2 = np.array([0.001, 0.0, 0, 0])
    e = goal - x2[:2]
    u3 = pid(x2)
    d = 1.0 * (e - goal) / 0.001  # differenced with the PID's own 1 ms, not the board's 2 ms
    assert np.allclose(u3, 10 * e + 0.1 * (2 * goal + e) * 0.001 + d) and np.allclose(d, [-1.0, 0.0])
    pid.goal = np.array([-3.0, 0.0])  # the next reset: the history stays
    assert pid.calls == 3 and np.allclose(pid.sums, 2 * goal + e)
    assert np.allclose(pid(np.array([3.0, 0, 0, 0])), [-6.0, 6.0])  # clipped per joint
    assert pid.last[0] == -6.0  # the raw error, not wrapped (0.28 rad)


def test_gravity_torque_holds_the_arm_still():
    from flexarm.model.arm import TwoLinkArm
    arm = TwoLinkArm(PENDUBOT.params)
    p = PENDUBOT.params.joint_params().vector()
    q = np.array([0.7, -1.9])
    assert np.allclose(gravity_torque(p, q), arm.gravity(q))


class Zero:
    def reset(self):
        pass

    def __call__(self, t, x):
        return 0.0


def test_the_resets_take_the_arm_at_the_drawn_times_for_the_reset_length():
    res = run_global(GlobalPolicy(), Zero(), PENDUBOT.params, PENDUBOT.dt, "rk4")
    assert res["status"] == "completed" and res["score"] < 0.05  # a passive arm is up only in passing
    assert len(res["time"]) == 30001 and res["time"][-1] == pytest.approx(60.0)
    on = np.flatnonzero(np.diff(res["resetting"].astype(int)) == 1) + 1
    states, times = reset_schedule(GlobalPolicy())
    assert len(on) == 15 and np.all(res["time"][on] >= times) and np.all(res["time"][on] - times < 0.002)
    lengths = np.flatnonzero(np.diff(res["resetting"].astype(int)) == -1) + 1 - on
    assert set(lengths) <= {100, 101}  # 0.2 s of 2 ms samples: the timer must exceed 0.2 (float sums)
    assert np.abs(res["taus"][res["resetting"]]).max() <= 6.0 and np.any(res["taus"][res["resetting"], 1] != 0)
    assert np.all(res["taus"][~res["resetting"]] == 0.0)


def test_an_arm_held_up_all_run_scores_its_uptime():
    from flexarm.benchmark import global_policy as gp

    board = GlobalPolicy(t_final=1.0, n_resets=0)  # upright at rest with no resets: nothing to do
    res = gp.run_global(board, Zero(), PENDUBOT.params, PENDUBOT.dt, "rk4", x0=np.array(UP, float))
    # 499 samples of 2 ms after the first: the state at t = 1 s is not scored (the suite's saved trajectory)
    assert res["score"] == pytest.approx(0.998, abs=1e-9)


class Failing(Zero):
    def __call__(self, t, x):
        if t > 0.5:
            raise SolverError("infeasible")
        return 0.0


def test_a_failing_solver_ends_the_run_with_its_status():
    res = run_global(GlobalPolicy(t_final=2.0, n_resets=0), Failing(), PENDUBOT.params, PENDUBOT.dt, "rk4")
    assert res["status"] == "solver_failed" and "infeasible" in res["message"]
    assert np.all(np.isnan(res["xs"][260:]))


def test_the_cli_writes_the_global_row(tmp_path):
    import json

    from flexarm.app.cli import main

    out = tmp_path / "g"
    assert main(["benchmark", "global", "--out", str(out)]) == 0
    row = json.loads((out / "row.json").read_text())
    assert row["board"] == "global" and set(row["criteria"]) == {"uptime", "n_swingups"}
    assert row["score"] == pytest.approx(row["criteria"]["uptime"] / 60.0)
    assert row["criteria"]["uptime"] > 1.5  # the planned swing-up is held until the first reset
    assert row["step_time_us"]["p99"] < 2000.0  # within the 2 ms sample
    series = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    assert series.shape == (30001, 8) and (out / "figures" / "timeseries.png").exists()
    from flexarm.sim.trace import Trace  # the run, for 'flexarm animate --trace': its states, the goal as reference

    trace = Trace.load(out / "trace.npz")
    assert np.allclose(trace.xs, series[:, 1:5], rtol=1e-8, atol=1e-12) and np.allclose(trace.xs_ref, [np.pi, 0, 0, 0])
    # the baseline ends the board spinning: the one success test says missed (once a trace said success), and
    # the trace carries its arm (the animation once drew the report's)
    assert trace.status.value == "missed" and abs(trace.xs[-1, 2]) > 100
    assert trace.info["plant"]["params"]["l1"] == 0.2 and trace.info["plant"]["integrator"] == "rk4"
    assert main(["score", "--trace", str(out / "trace.npz")]) == 1


def test_the_board_times_each_call_of_its_own_run():
    """The board calls the controller once a sample outside its resets and times each of those calls (an NMPC's
    compiled step as a harness calls it); the planned recovery's run is another than the plain NMPC's."""
    from flexarm.control.designs import build

    board = GlobalPolicy(t_final=8.0, n_resets=2, seed=5)
    runs = {name: run_global(board, build(name, "dp-c1.1", 30001), PENDUBOT.params, PENDUBOT.dt, "rk4")
            for name in ("nmpc-global", "nmpc-recover")}
    for res in runs.values():
        assert res["status"] == "completed" and res["score"] > 0.3
        assert len(res["call_times"]) == (~res["resetting"][:-1]).sum() and (res["call_times"] > 0).all()
    assert np.abs(runs["nmpc-global"]["xs"] - runs["nmpc-recover"]["xs"]).max() > 0.1  # its recoveries ran
