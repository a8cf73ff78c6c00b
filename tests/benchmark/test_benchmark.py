"""The RealAIGym boards with the double_pendulum suite's semantics: each criterion on hand-made cases, each
quirk of the suite, and the reproduction of the suite's own numbers for the TV-LQR baseline."""
import json

import numpy as np
import pytest

from flexarm.app.cli import main
from flexarm.presets import PLANTS
from flexarm.benchmark import make_controller
from flexarm.benchmark import performance
from flexarm.benchmark.boards import run_performance_v2, run_robustness_v2, step_time
from flexarm.control.designs import build
from flexarm.benchmark.robustness_v2 import RobustnessV2, steps
from flexarm.sim.sweep import build_runs
from flexarm.sim.plant import Plant
from flexarm.sim.loop import simulate

PENDUBOT = PLANTS["dp-c1.1"]


# ---- the grid ------------------------------------------------------------------------------------

def test_the_run_has_the_suites_number_of_steps():
    assert steps(10.0, 0.002) == 5000
    assert sum([0.1] * 10) < 1.0  # an accumulated time that lands just short of its end ...
    assert steps(1.0, 0.1) == 11  # ... takes one more step


def test_the_board_keeps_the_suites_quirks(runs):
    board, r = runs
    criterion, a = r.criterion, r.plants
    pert = criterion == "perturbations"
    assert np.all(a.pushes[pert][:, :, 0] != 2.0)  # the suite's B multiplies the joint-2 pulses away
    strict = build_runs(RobustnessV2(n_var=7, repetitions=3, n_perturbations=10, strict=True).sweep(),
                        PENDUBOT.params, PENDUBOT.dt, PENDUBOT.integrator, 6.0, np.zeros(4), 10.0).plants
    assert np.sum(strict.pushes[:, :, 0] == 2.0) == 30  # flexarm's variant pushes both joints
    assert np.sum(criterion == "torque_noise") == 7 * 10  # always 10 repetitions, whatever the grid
    assert np.sum(criterion == "velocity_noise") == 7 * 3
    delays = a.mdelay[criterion == "delay"]
    assert delays.tolist() == [int(d / 0.002) for d in np.linspace(0, 0.04, 7)]
    assert delays[1] == 3  # 0.00666… / 0.002 = 3.33: truncated
    assert len(set(a.seed.tolist())) == len(criterion)  # a seed per run
    with pytest.raises(ValueError, match="odd"):
        RobustnessV2(n_var=20)


@pytest.fixture(scope="module")
def runs():
    board = RobustnessV2(n_var=7, repetitions=3, n_perturbations=10)
    return board, build_runs(board.sweep(), PENDUBOT.params, PENDUBOT.dt, PENDUBOT.integrator, 6.0, np.zeros(4),
                             board.t_final)


def test_the_m2_sweep_holds_r2(runs):
    _, r = runs
    j = PENDUBOT.params.joint_params()
    i = np.flatnonzero((r.criterion == "model") & (r.label == "m2"))[0]  # m2 = 0.75 × nominal
    b = r.plants.p[i][1]  # b = l1 m2 r2 moves with m2
    assert b == pytest.approx(0.75 * j.b, rel=1e-12) and r.value[i] == pytest.approx(0.75 * j.m2)
    i = np.flatnonzero((r.criterion == "model") & (r.label == "Ir"))[-1]  # Ir = 1e-4 through gr = 6
    assert r.plants.p[i][7] == pytest.approx(6 * 7 * 1e-4) and r.plants.p[i][0] - j.a == pytest.approx(37e-4)


# ---- performance v2 ------------------------------------------------------------------------------

def test_swingup_time_is_the_suites():
    t = np.arange(6) * 0.5
    down, up = [0.0, 0, 0, 0], [np.pi, 0, 0, 0]
    assert performance.swingup_time(t, np.array([down, down, up, up, up, down]), 0.2, 0.3) == 1.0  # last unseen
    assert performance.swingup_time(t, np.array([up] * 6), 0.2, 0.3) == 0.5  # the first sample never starts it
    assert performance.swingup_time(t, np.array([down, up, up, up, down, down]), 0.2, 0.3) == 2.5  # none
    c = {"swingup_time": 2.5, "energy": 0, "max_tau": 0, "integ_tau": 0, "tau_cost": 0, "tau_smoothness": 0,
         "velocity_cost": 0}
    assert performance.score(c, 2.5) == 0.0 and performance.score({**c, "swingup_time": 0.0}, 2.5) == 1.0


def test_the_motor_responds_then_its_noise_then_its_limit():
    """The suite's actuator: τ = clip(τ_prev + k (u − τ_prev), ±limit), from τ = 0 at rest."""
    model = build_model()
    from flexarm.control import TVLQR

    xs = np.zeros((4, 4))
    us = np.full((4, 1), 5.0)
    ctrl = TVLQR(model, xs, us, np.eye(4) * 1e-12, 1.0, np.eye(4) * 1e-12)  # ≈ feed-forward only
    tr = simulate(ctrl, np.zeros(4), Plant(params=PENDUBOT.params, dt=0.002, integrator="rk4", torque_limit=6.0,
                                           torque_lag=0.5))
    assert tr.us[:3, 0] == pytest.approx([2.5, 3.75, 4.375], rel=1e-6)  # starts from rest, not at u
    tr = simulate(ctrl, np.zeros(4), Plant(params=PENDUBOT.params, dt=0.002, integrator="rk4", torque_limit=6.0,
                                           torque_lag=2.0))
    assert tr.us[0, 0] == pytest.approx(6.0) and tr.us[1, 0] == pytest.approx(4.0, rel=1e-6)  # clipped after


def build_model():
    from flexarm.model.arm import TwoLinkArm
    from flexarm.model.discretize import discretize

    return discretize(TwoLinkArm(PENDUBOT.params), PENDUBOT.dt, "rk4")


# ---- the suite's own numbers ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def baseline():
    return build("tvlqr-baseline", "dp-c1.1", steps(10.0, PENDUBOT.dt))


def test_robustness_v2_reproduces_the_suites_reduced_grid(baseline):
    """DP's harness on this controller, grid 7 / 3 / 10: model 41 of 70, torque response 0.857, delay
    0.286, torque noise 1.0; velocity noise 0.143 and perturbations 1.0 from other random draws."""
    board = RobustnessV2(n_var=7, repetitions=3, n_perturbations=10)
    res = run_robustness_v2(board, baseline, PENDUBOT.params, 6.0, PENDUBOT.dt, PENDUBOT.integrator)
    s = res["scores"]
    model = [r for r in res["rows"] if r["criterion"] == "model"]
    assert sum(r["success"] for r in model) == 41 and len(model) == 70
    assert s["torque_response"] == pytest.approx(6 / 7) and s["delay"] == pytest.approx(2 / 7)
    assert s["torque_noise"] == 1.0
    assert abs(s["velocity_noise"] - 0.143) <= 0.15 and s["perturbations"] >= 0.9


def test_performance_v2_of_the_baseline(baseline):
    res = run_performance_v2(baseline, PENDUBOT.params, 6.0, PENDUBOT.dt, "rk4")
    c = res["criteria"]
    assert c["swingup_time"] == pytest.approx(1.738, abs=0.01) and c["max_tau"] == pytest.approx(6.0)
    assert c["tau_cost"] == pytest.approx(9.57, rel=0.01) and res["score"] == pytest.approx(0.375, abs=0.005)


def test_another_harness_drives_a_board_controller():
    c = make_controller("tvlqr-baseline", preset="dp-c1.1")
    c.reset()
    tau = c(0.0, np.zeros(4))
    assert np.isfinite(tau) and abs(tau) <= 6.0
    assert c(10.0, np.array([np.pi, 0, 0, 0])) == pytest.approx(0.0, abs=1e-9)  # LQR holds the top


def test_the_cli_writes_the_row_the_scripts_read(tmp_path, capsys):
    out = tmp_path / "b"
    assert main(["benchmark", "robustness-v2", "--grid", "3,1,2", "--out", str(out), "--compare"]) == 0
    row = json.loads((out / "row.json").read_text())
    assert {"board", "controller", "preset", "criteria", "score", "wall_time_s"} <= set(row)
    assert set(row["criteria"]) == {"model", "velocity_noise", "torque_noise", "torque_response", "delay",
                                    "perturbations"}
    assert "AR-EAPO" in capsys.readouterr().out
    assert main(["benchmark", "global", "--seed", "1", "--out", str(tmp_path / "g")]) == 0
    assert json.loads((tmp_path / "g" / "row.json").read_text())["seed"] == 1  # the suite's resets, seed 1
    assert main(["benchmark", "global", "--grid", "3,1,1", "--out", str(tmp_path / "p")]) == 2
    assert main(["benchmark", "performance-v2", "--grid", "3,1,1", "--out", str(tmp_path / "p")]) == 2
    assert main(["benchmark", "performance-v2", "--seed", "3", "--out", str(tmp_path / "p")]) == 2
    assert main(["benchmark", "robustness-v2", "--seed", "-1", "--out", str(tmp_path / "p")]) == 2
    assert "seed must be" in capsys.readouterr().err and not (tmp_path / "p").exists()


class Wrapped:
    """A controller from outside flexarm: only reset() and tau = c(t, x), so the boards call it per sample."""

    def __init__(self, inner):
        self.inner, self.calls = inner, 0

    def reset(self):
        self.inner.reset()

    def __call__(self, t, x):
        self.calls += 1
        return self.inner(t, x)


def test_a_controller_from_outside_gets_the_same_row_as_the_batched_kernel(baseline):
    from flexarm.benchmark.boards import board_row

    board = RobustnessV2(n_var=3, repetitions=1, n_perturbations=2)
    batched, res_b = board_row("robustness-v2", baseline, "dp-c1.1", board)
    outside = Wrapped(baseline)
    sampled, res_s = board_row("robustness-v2", outside, "dp-c1.1", board)
    assert outside.calls > 0 and sampled["controller"] == "Wrapped"
    assert [r["success"] for r in res_s["rows"]] == [r["success"] for r in res_b["rows"]]
    assert sampled["criteria"] == batched["criteria"]
    perf_b, _ = board_row("performance-v2", baseline, "dp-c1.1")
    perf_s, _ = board_row("performance-v2", outside, "dp-c1.1")
    assert perf_s["score"] == pytest.approx(perf_b["score"], abs=1e-12)
    for k, v in perf_b["criteria"].items():
        assert perf_s["criteria"][k] == pytest.approx(v, rel=1e-9, abs=1e-12)


def test_the_example_scores_a_users_controller():
    import importlib.util
    from pathlib import Path

    from flexarm.benchmark import score

    path = Path(__file__).resolve().parents[2] / "examples" / "own_controller.py"
    spec = importlib.util.spec_from_file_location("own_controller", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    row = score("performance-v2", example.FilteredBaseline())
    assert row["controller"] == "FilteredBaseline" and 0.0 < row["score"] < 1.0
    assert row["criteria"]["swingup_time"] < 10.0
    with pytest.raises(ValueError, match="belong to robustness-v2"):
        score("global", example.FilteredBaseline(), grid=(3, 1, 1))


def test_performance_v2_runs_its_10_s_whatever_the_schedule_was_built_for():
    """A schedule built a sample longer (make_controller's) is run for the board's 10 s, compiled, and gives
    the board's own row; one shorter than the run is refused, naming both lengths."""
    from golden import BOARD_ROWS
    from flexarm.benchmark import score

    row = score("performance-v2", make_controller("tvlqr-robust", "dp-c1.1"))
    assert row["score"] == pytest.approx(BOARD_ROWS["performance-v2", "tvlqr-robust", "dp-c1.1"][0], rel=1e-12)
    with pytest.raises(ValueError, match="reference of 101 samples; the board's run takes 5001"):
        score("performance-v2", build("tvlqr-robust", "dp-c1.1", 100))


def test_a_rows_step_time_counts_the_calls_over_the_sample():
    """Median, p99 and max [µs] of the calls, and how many of them took longer than the sample; none timed: None."""
    st = step_time([0.001, 0.0030, 0.0005, 0.002], 0.002)  # the one at exactly the sample is within it
    assert st["median"] == pytest.approx(1500.0) and st["max"] == pytest.approx(3000.0)
    assert st["over_budget"] == 1 and st["calls"] == 4 and st["budget"] == pytest.approx(2000.0)
    assert st["p99"] == pytest.approx(np.percentile([1000.0, 3000.0, 500.0, 2000.0], 99))
    assert st["within_budget"] is False  # p99 over the sample
    assert step_time([], 0.002) | {"budget": None} == {"median": None, "p99": None, "max": None, "over_budget": None,
                                                         "calls": 0, "budget": None, "within_budget": None}
