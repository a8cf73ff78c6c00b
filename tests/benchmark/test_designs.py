"""The board designs: each swings up and holds the nominal benchmark pendubot, the search's pieces, and a
reduced robustness board in CI with the design's estimator (sampled and batched runs agree)."""
import dataclasses
import json
import math
import os
import re

import numpy as np
import pytest

from conftest import PerSample
from golden import BOARD_ROWS

from flexarm.benchmark import score, tuning
from flexarm.control import designs
from flexarm.benchmark.boards import board_row
from flexarm.control.designs import build
from flexarm.benchmark.robustness_v2 import RobustnessV2, steps


@pytest.fixture(scope="module", params=["tvlqr-margin", "tvlqr-robust", "tvlqr-rate"])
def controller(request):
    return build(request.param, "dp-c1.1", steps(10.0, 0.002))


def test_each_design_swings_up_and_holds_the_nominal_pendubot(controller):
    row, res = board_row("performance-v2", controller, "dp-c1.1")
    assert np.allclose(res["xs"][-1], [np.pi, 0, 0, 0], atol=1e-3)
    assert row["criteria"]["swingup_time"] < 1.3 and row["criteria"]["max_tau"] < 4.0  # within its plan's margin
    assert row["score"] > 0.65  # DP's TV-LQR: 0.526


def test_the_plan_that_weighs_its_torque_rate_tops_performance_v2():
    row = score("performance-v2", build("tvlqr-rate", "dp-c1.1", steps(10.0, 0.002)))
    smooth = score("performance-v2", build("tvlqr-smooth", "dp-c1.1", steps(10.0, 0.002)))
    assert row["score"] == pytest.approx(BOARD_ROWS["performance-v2", "tvlqr-rate", "dp-c1.1"][0], abs=1e-9) and row["score"] >= 0.70  # the target
    assert row["criteria"]["tau_smoothness"] < 0.95 * smooth["criteria"]["tau_smoothness"]


def test_the_designs_plan_keeps_its_torque_margin():
    d = designs.DESIGNS["tvlqr-margin"]
    problem, sol = designs.plan(d, "dp-c1.1")
    assert sol.success and np.abs(sol.us).max() <= d.u_plan + 1e-9
    assert np.allclose(sol.xs[-1], [np.pi, 0, 0, 0], atol=1e-3)
    assert np.allclose(problem.model.rollout(sol.xs[0], sol.us[:-1]), sol.xs, atol=1e-8)


def test_the_estimator_runs_the_same_in_the_kernel_and_sample_by_sample():
    ctrl = build("tvlqr-robust", "dp-c1.1", steps(10.0, 0.002))
    assert ctrl.law().estimator.pred == 10 and ctrl.law().estimator.alpha < 1
    board = RobustnessV2(n_var=3, repetitions=2, n_perturbations=2)
    batched, rb = board_row("robustness-v2", ctrl, "dp-c1.1", board)
    sampled, rs = board_row("robustness-v2", PerSample(ctrl), "dp-c1.1", board)
    assert [r["success"] for r in rs["rows"]] == [r["success"] for r in rb["rows"]]
    assert sampled["criteria"] == batched["criteria"]


def test_track_runs_a_board_controller_as_the_board_does(tmp_path):
    from flexarm.app.cli import main

    assert main(["track", "tvlqr-smooth", "--out", str(tmp_path / "t"), "--no-figures"]) == 0
    summary = json.loads((tmp_path / "t" / "summary.json").read_text())
    row = score("performance-v2", build("tvlqr-smooth", "dp-c1.1", steps(10.0, 0.002)))
    assert summary["criteria"]["score"] == pytest.approx(row["score"], abs=1e-9)
    assert "Q =" not in (tmp_path / "t" / "config.toml").read_text()  # not its weights: left out
    assert main(["track", "tvlqr-smooth", "--config", str(tmp_path / "t" / "config.toml"), "--out", str(tmp_path / "r"),
                 "--no-figures", "--mismatch", "m2=0.8"]) in (0, 1)
    assert json.loads((tmp_path / "r" / "summary.json").read_text())["criteria"] != summary["criteria"]


def test_a_board_controller_called_per_sample_runs_in_the_simulator():
    from flexarm.app.pipeline import run_board_track
    from flexarm.app.presets import track_preset

    # the hand-over never hands over on the nominal swing-up: its trace is tvlqr-robust's, called per sample
    handover = run_board_track(track_preset("tvlqr-nmpc"))
    robust = run_board_track(track_preset("tvlqr-robust"))
    assert handover.ok and handover.info["solve_time"] == "per step" and robust.info["solve_time"] == "amortized"
    assert np.allclose(handover.xs, robust.xs, atol=1e-9) and np.allclose(handover.xs_ref[-1], [np.pi, 0, 0, 0])
    pushed = run_board_track(dataclasses.replace(track_preset("tvlqr-nmpc"), delta=(1.0, 0.0, 0.0, 0.0)))
    assert pushed.ok  # 1 rad off the plan at once: the NMPC swings it up


def test_a_reduced_robustness_board_of_the_robust_design():
    row = score("robustness-v2", build("tvlqr-robust", "dp-c1.1", steps(10.0, 0.002)), grid=(7, 3, 10))
    # the baseline on this board: 0.629; the design: velocity noise, delay, response and torque noise all kept
    assert row["score"] > 0.85
    assert row["criteria"]["delay"] >= 0.85 and row["criteria"]["velocity_noise"] >= 0.85


def test_a_search_trial_proposes_a_design_and_scores_it():
    optuna = pytest.importorskip("optuna")
    trial = optuna.trial.FixedTrial({"Q_track_angle": 1e3, "Q_track_velocity": 10.0, "Q_top_angle": 1e3,
                                     "Q_top_velocity": 10.0, "u_plan": 3.0, "R": 4.0, "Q_velocity": 0.1,
                                     "R_track": 1.0, "R_top": 1.0, "alpha": 0.5, "pred": 2,
                                     "Q_angle": 1.0, "horizon": 3.0})
    d = tuning.propose(trial, designs.DESIGNS["tvlqr-margin"])
    assert d.Q_track == (1e3, 1e3, 10.0, 10.0) and d.pred == 2 and d.alpha == 0.5
    assert tuning.objective_value({"robustness": 0.93, "performance": 0.35}, "balanced") == pytest.approx(0.5)
    assert list(tuning.best_so_far([{"value": v} for v in (0.2, 0.5, 0.3)])) == [0.2, 0.5, 0.5]
    bad = dataclasses.replace(d, u_plan=0.05)  # too weak to swing up: the plan fails and scores 0
    assert tuning.evaluate(bad, "dp-c1.1")["robustness"] == 0.0


@pytest.mark.slow  # starts a local Dask cluster
def test_a_search_on_a_dask_cluster_scores_each_proposed_design_as_here():
    """Trials proposed in batches and scored on Dask workers: each trial's score is the design's own
    (evaluated here again), and trial 0 is the base design."""
    distributed = pytest.importorskip("distributed")
    pytest.importorskip("optuna")
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None) as client:
        best, history = tuning.search(3, "performance", scheduler=client, batch=2)
    assert [h["trial"] for h in history] == [0, 1, 2]
    base = designs.DESIGNS["tvlqr-margin"]
    assert history[0]["performance"] == pytest.approx(tuning.evaluate(base, "dp-c1.1", None)["performance"], abs=1e-12)
    import optuna

    d2 = tuning.propose(optuna.trial.FixedTrial({k: v for k, v in history[2].items() if k in history[0] and k not in (
        "trial", "robustness", "performance", "value", "seconds")}), base)
    assert history[2]["performance"] == pytest.approx(tuning.evaluate(d2, "dp-c1.1", None)["performance"], abs=1e-12)
    assert max(h["value"] for h in history) == pytest.approx(tuning.evaluate(best, "dp-c1.1", None)["performance"])


def test_the_champion_is_one_design_per_arm_chosen_by_the_preset():
    """`champion` is one name in the board list; the preset's actuated joint picks the arm's numbers, and on
    the pendubot it declares one compiled law (the TV-LQR handing over to the NMPC with its recovery)."""
    from flexarm.benchmark.controllers import make_controller
    from flexarm.control.designs import CHAMPION, CONTROLLERS
    from flexarm.control.law import HandOverLaw

    assert "champion" in CONTROLLERS
    assert CHAMPION.for_preset("dp-c1.1") is CHAMPION.pendubot
    assert CHAMPION.for_preset("dp-acrobot-c1.1") is CHAMPION.acrobot is CHAMPION.for_preset("dp-acrobot-v3")
    c = make_controller("champion", "dp-c1.1")
    law = c.law()
    assert c.name == "champion" and isinstance(law, HandOverLaw) and np.isfinite(law.nmpc.recovery.threshold)
    assert c.tvlqr.estimator.max_delay == CHAMPION.pendubot.tvlqr.max_delay > 0  # its delay identified
    acro = make_controller("champion", "dp-acrobot-c1.1")
    assert acro.threshold == CHAMPION.acrobot.threshold != c.threshold


def _rounded(value, digits=4):
    """value (a float, or a tuple of floats) at ``digits`` significant digits; anything else as it is."""
    if isinstance(value, tuple):
        return tuple(_rounded(v, digits) for v in value)
    return float(f"{value:.{digits}g}") if isinstance(value, float) else value


@pytest.mark.slow  # the plan solved twice, three boards each
@pytest.mark.parametrize("preset, global_preset, global_seeds, global_change", [
    ("dp-c1.1", "dp-c1.1", (333,), 0.01),
    # one draw of the acrobot's global board moves by up to 0.1 with the last bits of its plan (the OpenBLAS
    # kernels' alone: tests/golden.py), a mean over eight by several hundredths, so its mean over seeds 11-26 (the
    # design seeds 11-18 and 19-26, none of the check seeds) is what is held there (0.6232 to 0.6171)
    ("dp-acrobot-c1.1", "dp-acrobot-c1.1", tuple(range(11, 27)), 0.01)])
def test_the_champions_rows_hold_with_its_numbers_at_four_digits(preset, global_preset, global_seeds, global_change):
    """A flat optimum, not a sharp one: every number of each arm's champion design (its plan's included) rounded
    to four significant digits moves none of its rows by more than 0.01 (performance v2, a reduced robustness v2
    on the design seed 3; the global board on the arm's global plant by no more than ``global_change``)."""
    from flexarm.control.designs import CHAMPION, build_handover

    shipped = CHAMPION.for_preset(preset)
    tv = shipped.tvlqr
    rounded = dataclasses.replace(shipped, threshold=_rounded(shipped.threshold), tvlqr=dataclasses.replace(
        tv, **{f.name: _rounded(getattr(tv, f.name)) for f in dataclasses.fields(tv) if f.name != "name"}))
    assert rounded != shipped  # some number had more digits

    def rows(design):
        on_global = build_handover(design, global_preset, 30001)
        return (score("performance-v2", build_handover(design, preset, 5001), preset)["score"],
                np.mean([score("global", on_global, global_preset, seed=seed)["score"] for seed in global_seeds]),
                score("robustness-v2", build_handover(design, preset, 5001), preset, grid=(7, 3, 10), seed=3)["score"])

    for a, b, change in zip(rows(shipped), rows(rounded), (0.01, global_change, 0.01)):
        assert abs(a - b) <= change


def test_a_search_space_starts_from_its_base_design_and_names_what_it_finds():
    """Each space's trial 0 is its base design to the bit (tvlqr-rate's plan rate and final weight included,
    so that the space tvlqr-rate was found in is a space `flexarm tune` searches); the best is named as asked."""
    optuna = pytest.importorskip("optuna")
    for space, base_name in tuning.BASES.items():
        base = designs.DESIGNS[base_name]
        again = tuning.propose(optuna.trial.FixedTrial(tuning.base_params(base, space)), base, space)
        top = base.R_track if base.R_top is None else base.R_top  # None: the tracking's own, written out by a trial
        if space == "champion":  # the base's plan and tracking handing over to nmpc-recover
            assert again == designs.HandOverDesign(name=base.name, tvlqr=dataclasses.replace(base, R_top=top),
                                                   nmpc="nmpc-recover", threshold=0.6)
        else:
            assert again == dataclasses.replace(base, Q_top=base.Q_top or base.Q_track, R_top=top)
    shipped = {"alpha": 0.8411, "identify_delay": True, "R_track": 234.9, "R_top": 195.7}  # the champion is in its space
    assert tuning.propose(optuna.trial.FixedTrial(shipped), designs.DESIGNS["tvlqr-rate"], "champion",
                          name="champion") == designs.CHAMPION.pendubot
    assert tuning.objective_value({"robustness": 0.96, "performance": 0.705}, "targets") == pytest.approx(0.2)
    assert tuning.objective_value({"robustness": 0.99, "performance": 0.699}, "targets") == pytest.approx(-0.1)
    assert tuning.objective_value({"robustness": 0.85, "performance": 0.68}, "targets", 2) == pytest.approx(1.0)
    acro = designs.DESIGNS[tuning.base_name("champion", "dp-acrobot-c1.1")]  # the acrobot's own plan, at 1.2 rad
    again = tuning.propose(optuna.trial.FixedTrial(tuning.base_params(acro, "champion", 2)), acro, "champion", arm=2)
    assert again == designs.HandOverDesign(name=acro.name, tvlqr=acro, nmpc="nmpc-acrobot", threshold=1.2)
    found = {"identify_delay": True, "Q_track_angle": 520.3, "Q_track_velocity": 111.1, "Q_top_angle": 38.75,
             "Q_top_velocity": 2.070, "R_track": 0.1065, "R_top": 42.90, "alpha": 0.09237, "beta": 0.7239}  # the acrobot's
    assert tuning.propose(optuna.trial.FixedTrial(found), acro, "champion", name="champion",
                          arm=2) == designs.CHAMPION.acrobot
    rate = designs.DESIGNS["tvlqr-rate"]
    params = {**tuning.base_params(rate, "rate"), "rate": 1e3, "Q_T_scale": 2.0}
    d = tuning.propose(optuna.trial.FixedTrial(params), rate, "rate")
    assert d.rate == 1e3 and d.Q_T == tuple(2.0 * q for q in rate.Q_T)
    smooth = designs.DESIGNS["tvlqr-smooth"]  # another base, without a rate weight: it starts at the space's least
    d = tuning.propose(optuna.trial.FixedTrial(tuning.base_params(smooth, "rate")), smooth, "rate")
    assert d == dataclasses.replace(smooth, Q_top=smooth.Q_top, rate=tuning.RATE_RANGE[0])
    assert tuning.base_name("rate", "dp-c1.1", "tvlqr-smooth") == "tvlqr-smooth"
    with pytest.raises(ValueError, match="'champion' is not a TV-LQR design"):
        tuning.base_name("rate", "dp-c1.1", "champion")
    with pytest.raises(ValueError, match=r"plans 2.941 s, not one of the margin space's lengths \(2.5, 3.0, 4.0\)"):
        tuning.base_name("margin", "dp-c1.1", "tvlqr-rate")
    best, history = tuning.search(1, "performance", space="rate", name="my-design")
    assert best.name == "my-design" and best.rate == rate.rate and len(history) == 1
    assert history[0]["performance"] == pytest.approx(0.7003, abs=1e-4)  # tvlqr-rate's row: trial 0 is the base
    with pytest.raises(ValueError, match="name"):
        tuning.search(1, "performance", name=" ")


def test_the_finalists_are_the_best_n_and_every_trial_tied_with_the_last():
    """Which of equal trials to leave out would be the sort's choice: ties at the cut are all finalists; a trial that
    failed is none."""
    history = [{"trial": i, "value": v} for i, v in enumerate([0.90, 0.95, 0.93, 0.93, 0.80, 0.93 - 1e-16, 0.94,
                                                                 0.93 - 1e-6])]
    assert [h["trial"] for h in tuning.finalist_trials(history, 3)] == [1, 6, 2, 3, 5]  # 5: the same score, 7 not
    assert [h["trial"] for h in tuning.finalist_trials(history, 2)] == [1, 6]
    assert len(tuning.finalist_trials(history, 10)) == 8 and tuning.finalist_trials(history, 0) == []
    failed = [{"trial": 8 + i, "value": 0.0, "error": "the plan did not converge"} for i in range(3)]
    assert len(tuning.finalist_trials(history + failed, 10)) == 8  # not scored again: it would score 0


def test_a_search_keeps_the_finalist_best_on_the_full_grid(monkeypatch):
    """With finalists, the best trials by the objective are scored again with robustness v2's full grid on the
    final seed, and the best of them by that score is kept (here the second of the two finalists)."""
    pytest.importorskip("optuna")
    seen = []

    def fake(design, preset, boards):  # the reduced grid favours a small alpha, the full grid a large one
        alpha = design.tvlqr.alpha
        full = boards and boards[0].n_var == 21
        seen.append((alpha, bool(full), boards[0].seed if boards else None))
        return {"performance": 0.71, "robustness": 0.9 + 0.1 * alpha if full else 1.0 - 0.05 * alpha}

    monkeypatch.setattr(tuning, "evaluate", fake)
    best, history = tuning.search(6, "targets", space="champion", finalists=2, name="mine")
    finalists = sorted(history, key=lambda h: -h["value"])[:2]
    assert all("final_value" in h for h in finalists) and sum("final_value" in h for h in history) == 2
    assert [s[2] for s in seen if s[1]] == [tuning.FINAL_SEED] * 2
    kept = max(finalists, key=lambda h: h["final_value"])
    assert kept["chosen"] and best.tvlqr.alpha == kept["alpha"] == max(h["alpha"] for h in finalists)
    assert best.name == best.tvlqr.name == "mine"
    with pytest.raises(ValueError, match="finalists"):
        tuning.search(1, "targets", space="champion", finalists=-1)
    monkeypatch.setattr(tuning, "evaluate", lambda d, p, b: {"robustness": 0.0, "performance": 0.0, "error": "no plan"})
    _, failed = tuning.search(2, "robustness", finalists=3)  # no finalist: the search's best is kept
    assert [h.get("chosen") for h in failed] == [True, None] and not any("final_value" in h for h in failed)

    def meets(design, preset, boards):  # on the full grid only a large alpha meets 0.95; a small one performs
        alpha = design.tvlqr.alpha
        if boards and boards[0].n_var == 21:
            return {"performance": 0.70 - 0.01 * alpha, "robustness": 0.94 + 0.02 * alpha}
        return {"performance": 0.70 - 0.01 * alpha, "robustness": 0.96}

    monkeypatch.setattr(tuning, "evaluate", meets)
    best, history = tuning.search(6, "targets", space="champion", finalists=6)
    at_target = [h for h in history if h["final_robustness"] >= 0.95]
    most = max(at_target, key=lambda h: tuning.target_margin(h["performance"], h["final_robustness"]))
    assert at_target and best.tvlqr.alpha == most["alpha"]

    def trades(design, preset, boards):  # at the targets, robustness grows with alpha faster than performance falls
        alpha = design.tvlqr.alpha
        if boards and boards[0].n_var == 21:
            return {"performance": 0.70 + 1e-6 * (1 - alpha), "robustness": 0.95 + 0.02 * alpha}
        return {"performance": 0.70 + 1e-6 * (1 - alpha), "robustness": 0.96}

    monkeypatch.setattr(tuning, "evaluate", trades)
    best, history = tuning.search(6, "targets", space="champion", finalists=6)
    assert best.tvlqr.alpha == max(h["alpha"] for h in history)  # the most margin, not the sixth digit


def test_a_design_file_is_the_design_it_holds_and_runs_as_it_does(tmp_path):
    """best.json's design (as `flexarm tune` writes it) reads back into the same design, a hand-over's TV-LQR
    table included, and runs on a board as the named design does, to the bit; a file that is not one is refused
    in one line naming the file and the cause."""
    from flexarm.benchmark.controllers import is_user_controller, load_controller, user_label

    def written(name, design, **extra):
        path = tmp_path / name
        path.write_text(json.dumps({"design": designs.design_table(design), **extra}))
        return str(path)

    rate = designs.DESIGNS["tvlqr-rate"]
    spec = written("best.json", rate, space="rate")
    assert is_user_controller(spec) and designs.load_design(spec) == rate and user_label(spec) == "tvlqr-rate"
    handover = designs.HandOverDesign(name="mine", tvlqr=dataclasses.replace(rate, alpha=0.5), nmpc="nmpc-recover")
    assert designs.load_design(written("handover.json", handover)) == handover
    assert designs.load_design(written("nmpc.json", designs.NMPC_DESIGNS["nmpc-acrobot"])) == designs.NMPC_DESIGNS["nmpc-acrobot"]
    n = steps(10.0, 0.002)
    ours = board_row("performance-v2", load_controller(spec, "dp-c1.1", n), "dp-c1.1")[0]
    assert ours["score"] == board_row("performance-v2", build("tvlqr-rate", "dp-c1.1", n), "dp-c1.1")[0]["score"]
    bad = {"kind.json": {"kind": "Champion"}, "field.json": {"kind": "MarginDesign", "horizn": 3.0},
           "value.json": {"kind": "MarginDesign", "Q": [1.0, 1.0]}, "count.json": {"kind": "NMPCDesign", "horizon": 2.5},
           "name.json": {"kind": "HandOverDesign", "nmpc": "nmpc-fast"}, "array.json": [1, 2],
           "top.json": {"kind": "MarginDesign", "Q_top": 5.0}, "window.json": {"kind": "NMPCDesign", "horizon": 0},
           "long.json": {"kind": "MarginDesign", "horizon": 1e9}, "threshold.json": {"kind": "HandOverDesign", "threshold": -1},
           "weight.json": {"kind": "MarginDesign", "R_track": -3.0}, "kindless.json": {"horizon": 3.0},
           "infinite.json": {"kind": "MarginDesign", "R_top": float("inf")}}
    for name, data in bad.items():
        (tmp_path / name).write_text(json.dumps(data))
    (tmp_path / "text.json").write_text("{design")
    for name, message in [("kind.json", 'kind "Champion" is not one of'), ("field.json", "horizn not a field of MarginDesign"),
                          ("value.json", "Q = [1.0, 1.0] is not 4 finite numbers"),
                          ("count.json", "horizon = 2.5 is not a whole number"),
                          ("name.json", "nmpc 'nmpc-fast' is not one of"), ("array.json", "expected a JSON object"),
                          ("text.json", "is not JSON"), ("missing.json", "cannot be read"),
                          ("top.json", "Q_top = 5.0 is not null or 4 finite numbers"),
                          ("window.json", "horizon must be a whole number >= 1, got 0"),
                          ("long.json", "horizon must be a plan length in (0, 60.0] s"),
                          ("threshold.json", "threshold must be an angle > 0"),
                          ("weight.json", "R_track = -3.0 is not > 0"), ("kindless.json", "has no kind; expected one of"),
                          ("infinite.json", "R_top = Infinity is not null or a finite number")]:
        with pytest.raises(ValueError, match=re.escape(message)):
            designs.load_design(str(tmp_path / name))


@pytest.mark.slow  # 80 + 60 trials of a search, about 4 min
@pytest.mark.parametrize("recorded, shipped, preset", [
    (dict(trials=80, objective="performance"), "tvlqr-smooth", "dp-c1.1"),
    (dict(trials=60, objective="performance", space="rate"), "tvlqr-acrobot-rate", "dp-acrobot-c1.1")])
def test_a_recorded_search_finds_its_shipped_designs_row_again(recorded, shipped, preset):
    """The searches the designs' comments record, rerun, give the shipped design's row on the board they score
    within 0.005 (their numbers may differ: the spaces' ranges moved since, and many designs tie there)."""
    best, history = tuning.search(preset=preset, name=shipped, **recorded)
    assert len(history) == recorded["trials"]
    assert max(h["performance"] for h in history) == pytest.approx(BOARD_ROWS[("performance-v2", shipped, preset)][0],
                                                                    abs=0.005)


@pytest.mark.slow  # 120 and 200 trials of robustness v2 and their finalists on the full grid, about 20 min
@pytest.mark.parametrize("recorded, preset, shipped, trial, finalists, digits", [
    (dict(trials=120, fixed={"Q_angle": 1.0, "horizon": 3.0}), "dp-c1.1", "tvlqr-robust", 114, 10, 5),
    (dict(trials=200), "dp-acrobot-c1.1", "tvlqr-acrobot", 57, 11, 12)])
def test_a_robustness_designs_recorded_search_finds_its_numbers_again(recorded, preset, shipped, trial, finalists,
                                                                      digits):
    """The robustness designs' recorded searches (margin.py), rerun, keep the shipped design: tvlqr-robust is its
    search's trial 114 in the space it had (the plan's angle weight and length held), tied with six others at the
    cut of eight finalists and the best of them on the full grid, shipped at five significant digits;
    tvlqr-acrobot its search's trial 57, second on the tuning board and first on the full grid, shipped at full
    precision (to the last bits of an exp(log) in optuna)."""
    if preset == "dp-acrobot-c1.1" and os.environ.get("OPENBLAS_CORETYPE") != "Haswell":
        pytest.skip("the acrobot's search walks the path of OpenBLAS's Haswell kernels (conftest.py pins them on a "
                    "CPU with AVX2 and FMA); other kernels' last bits take it elsewhere")
    best, history = tuning.search(objective="robustness", preset=preset, finalists=8, name=shipped, **recorded)
    assert next(h["trial"] for h in history if h.get("chosen")) == trial
    assert sum("final_value" in h for h in history) == finalists
    assert dataclasses.replace(best, **{f.name: _rounded(getattr(best, f.name), digits)
                                        for f in dataclasses.fields(best) if f.name != "name"}) == dataclasses.replace(
        designs.DESIGNS[shipped], **{f.name: _rounded(getattr(designs.DESIGNS[shipped], f.name), digits)
                                     for f in dataclasses.fields(best) if f.name != "name"})


def test_a_search_with_numbers_fixed_proposes_as_the_space_without_them(monkeypatch):
    """--fix holds numbers of the space (trial 0's too) and TPE proposes the others exactly as in a space that never
    had them: here the margin space as it was when tvlqr-robust was searched (no plan angle weight, 3 s plans),
    written out below and searched by plain TPE on the same objective; past TPE's ten random trials as well."""
    optuna = pytest.importorskip("optuna")

    def value(design):  # any deterministic function of the design (a hand-over's: its TV-LQR's) will do
        design = getattr(design, "tvlqr", design)
        return float(np.sin(design.u_plan) + np.log(design.R_track) * design.alpha - 0.1 * design.pred)

    monkeypatch.setattr(tuning, "evaluate", lambda d, preset, boards: {"performance": 0.7, "robustness": value(d)})
    _, history = tuning.search(14, "robustness", fixed={"Q_angle": 1.0, "horizon": 3.0})
    _, other = tuning.search(3, "robustness", fixed={"Q_angle": 2.0, "horizon": 4.0})  # not the base's: trial 0 too
    assert all(h["Q_angle"] == 2.0 and h["horizon"] == 4.0 for h in other)
    _, champion = tuning.search(3, "robustness", space="champion", fixed={"alpha": 0.9, "identify_delay": True})
    assert [(h["alpha"], h["identify_delay"]) for h in champion] == [(0.9, True)] * 3  # its extra starting trials too
    with pytest.raises(ValueError, match=r"fixed \['pred'\]: not numbers the champion space proposes"):
        tuning.search(1, "robustness", space="champion", fixed={"identify_delay": True, "pred": 3})

    base = designs.DESIGNS["tvlqr-margin"]

    def old_space(trial):  # tuning.propose's margin space of 2026-12-17, in its order
        qa = trial.suggest_float("Q_track_angle", 10.0, 1e5, log=True)
        qv = trial.suggest_float("Q_track_velocity", 1.0, 1e3, log=True)
        ta = trial.suggest_float("Q_top_angle", 10.0, 1e5, log=True)
        tv = trial.suggest_float("Q_top_velocity", 1.0, 1e3, log=True)
        return dataclasses.replace(
            base, u_plan=trial.suggest_float("u_plan", 1.5, 5.5), R=trial.suggest_float("R", 0.5, 50.0, log=True),
            Q=(1.0, 1.0) + (trial.suggest_float("Q_velocity", 0.01, 2.0, log=True),) * 2, Q_track=(qa, qa, qv, qv),
            R_track=trial.suggest_float("R_track", 0.1, 100.0, log=True), Q_top=(ta, ta, tv, tv),
            R_top=trial.suggest_float("R_top", 0.1, 100.0, log=True), alpha=trial.suggest_float("alpha", 0.05, 1.0),
            pred=trial.suggest_int("pred", 0, 12))

    optuna.logging.set_verbosity(optuna.logging.ERROR)
    study = optuna.create_study(direction="maximize", sampler=optuna.samplers.TPESampler(seed=0))
    study.enqueue_trial({k: v for k, v in tuning.base_params(base, "margin").items()
                         if k not in ("Q_angle", "horizon")})
    study.optimize(lambda trial: value(old_space(trial)), n_trials=14)
    assert [h["value"] for h in history] == [t.value for t in study.trials]
    assert all(h["Q_angle"] == 1.0 and h["horizon"] == 3.0 for h in history)
    assert history[-1]["u_plan"] == study.trials[-1].params["u_plan"]


def test_fix_takes_a_number_of_the_space_in_its_range_and_kind():
    """--fix's values as text: of the space's kind, in its range, and a number the space proposes with the others
    fixed; anything else is refused by name."""
    base = designs.DESIGNS["tvlqr-margin"]
    assert tuning.parse_fixed({"horizon": "3", "pred": "-0", "Q_angle": "1e0"}, "margin", base) == {
        "horizon": 3.0, "pred": 0, "Q_angle": 1.0}
    fixed = tuning.parse_fixed({"identify_delay": "true", "R_top": "50"}, "champion", designs.DESIGNS["tvlqr-rate"])
    assert fixed == {"identify_delay": True, "R_top": 50.0}
    for bad, message in [({"Q_angle": "20"}, "outside the margin space's range 0.1-10.0"),
                         ({"horizon": "3.5"}, r"takes one of \[2.5, 3.0, 4.0\]"), ({"pred": "1.5"}, "a whole number"),
                         ({"gain": "1"}, "not a number of the margin space"), ({"alpha": "1_0"}, "expected a number"),
                         ({"alpha": "inf"}, "expected a number")]:
        with pytest.raises(ValueError, match=message):
            tuning.parse_fixed(bad, "margin", base)
    with pytest.raises(ValueError, match="--fix pred: not proposed with identify_delay=True"):
        tuning.parse_fixed({"identify_delay": "true", "pred": "3"}, "champion", designs.DESIGNS["tvlqr-rate"])
    assert math.copysign(1, tuning.parse_fixed({"beta": "-0"}, "champion", designs.DESIGNS["tvlqr-acrobot-rate"],
                                               2)["beta"]) == 1  # -0 is 0
