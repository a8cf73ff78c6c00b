"""The benchmark's acrobot (motor on joint 2): its swing-up is planned from the hanging arm's resonance
and held by TV-LQR, through the same commands as the pendubot's."""
import numpy as np
import pytest

from golden import ACROBOT_SWINGUP_COST

from flexarm.ocp.plans import nominal_plan, solve_plan
from flexarm.presets import PLANTS
from flexarm.benchmark.boards import run_performance_v2
from flexarm.control.designs import build
from flexarm.benchmark.robustness_v2 import steps
from flexarm.ocp.reference import resonant_swing_up, swing_up

ACROBOT = PLANTS["dp-acrobot-c1.1"]


@pytest.fixture(scope="module")
def plan():
    return solve_plan(nominal_plan("swingup", "dp-acrobot-c1.1"))


def test_the_acrobot_reference_starts_hanging_and_pumps_at_the_slowest_mode():
    ref = resonant_swing_up(ACROBOT.params, ACROBOT.dt, 1500)
    assert np.array_equal(ref.xs[0], np.zeros(4)) and np.all(ref.xs[1:, 0] == np.pi)
    # the guess's period: the hanging arm's slower mode, 0.74 Hz for this arm
    crossings = np.flatnonzero(np.diff(np.sign(ref.us_model[1:, 0])) > 0)
    assert np.diff(crossings).mean() * ACROBOT.dt == pytest.approx(1 / 0.7403, rel=1e-3)
    with pytest.raises(ValueError, match="resonant_swing_up"):
        swing_up(ACROBOT.params, ACROBOT.dt, 1500, 0)


def test_the_resonant_swing_up_converges_to_upright_within_the_limit(plan):
    problem, sol = plan
    assert sol.success and [s["hessian"] for s in sol.info["stages"]] == ["regularized", "exact"]
    assert sol.cost == pytest.approx(ACROBOT_SWINGUP_COST, rel=1e-6)
    assert np.allclose(sol.xs[-1], [np.pi, 0, 0, 0], atol=1e-3)
    assert np.abs(sol.us).max() <= 6.0
    rolled = problem.model.rollout(sol.xs[0], sol.us[:-1])  # the plan is a trajectory of the model
    assert np.allclose(rolled, sol.xs, atol=1e-8)


def test_tvlqr_holds_the_acrobot_up_on_the_performance_board(plan):
    ctrl = build("tvlqr-baseline", "dp-acrobot-c1.1", steps(10.0, ACROBOT.dt), plan=plan)
    res = run_performance_v2(ctrl, ACROBOT.params, ACROBOT.torque_limit, ACROBOT.dt, "rk4")
    assert res["criteria"]["swingup_time"] == pytest.approx(1.478, abs=0.01)
    assert np.allclose(res["xs"][-1], [np.pi, 0, 0, 0], atol=1e-3) and res["score"] > 0.5
    assert np.all(res["taus"][:, 0] == 0.0)  # the torque is on joint 2


def test_a_trace_on_the_acrobot_has_the_boards_criteria_with_its_torque_on_joint_2(plan):
    from flexarm.app.artifacts import criteria_of

    ctrl = build("tvlqr-baseline", "dp-acrobot-c1.1", steps(10.0, ACROBOT.dt), plan=plan)
    res = run_performance_v2(ctrl, ACROBOT.params, ACROBOT.torque_limit, ACROBOT.dt, "rk4")
    c = criteria_of(res["trace"])
    assert c["energy"] == pytest.approx(res["criteria"]["energy"], rel=1e-12) and c["energy"] > 1.0
    assert c["score"] == pytest.approx(res["score"], abs=1e-12)


def test_compare_prints_the_acrobots_own_published_rows(tmp_path, capsys):
    from flexarm.app.cli import main

    assert main(["benchmark", "performance-v2", "--controller", "tvlqr-margin", "--preset", "dp-acrobot-c1.1",
                 "--compare", "--out", str(tmp_path / "b")]) == 0
    out = capsys.readouterr().out.split("published rows:")[1]
    assert "History SAC" in out and "0.655" in out and "0.682" not in out  # 0.682: the pendubot's


def test_the_acrobots_own_design_swings_up_and_keeps_its_tuning_score():
    from flexarm.benchmark import score

    ctrl = build("tvlqr-acrobot", "dp-acrobot-c1.1", steps(10.0, ACROBOT.dt))
    perf = score("performance-v2", ctrl, preset="dp-acrobot-c1.1")
    assert perf["score"] == pytest.approx(0.5213, abs=1e-3)  # above the published TV-LQR's 0.504
    rob = score("robustness-v2", ctrl, preset="dp-acrobot-c1.1", grid=(7, 3, 10), seed=1)
    assert rob["score"] == pytest.approx(0.8095, abs=1e-3)  # the search's best trial, on its own board
