"""Robustness campaigns: the batched kernel against single runs, the criteria, Dask, the quick suite."""
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from flexarm.app.presets import P3, P4

from flexarm.app.pipeline import build_controller, campaign_controllers, run_robustness
from flexarm.robustness.campaign import QUICK, RobustnessConfig, success_curves
from flexarm.sim.sweep import build_runs
from golden import QUICK_CAMPAIGN
from flexarm.control.law import Controller
from flexarm.sim.loop import run_batch

BASELINE = Path(__file__).parents[1] / "data" / "robustness_quick.json"


@pytest.fixture(scope="module")
def p2(p2_plan):
    problem, sol = p2_plan
    return problem.model, sol


class _Called(Controller):
    """A TV-LQR with no declared law: the runner calls it sample by sample."""

    def __init__(self, lqr):
        self.lqr, self.name, self.dt = lqr, "tvlqr-called", lqr.dt

    def control(self, k, y):
        return self.lqr.control(k, y)

    def reference(self):
        return self.lqr.reference()


def test_batched_runs_equal_runs_called_sample_by_sample(p2):
    """Every kind of disturbance: the campaign's compiled batch and the runner's per-sample loop give the
    same final states and successes."""
    model, sol = p2
    cfg = dataclasses.replace(QUICK, n_values=3, repetitions=2, n_perturbations=2, region_n=2)
    res = run_robustness(dataclasses.replace(cfg, controllers=("tvlqr",), any_time=False), model, sol.xs, sol.us)
    runs = build_runs(cfg.sweep(), model.params, model.dt, model.integrator.value, None, sol.xs[0].copy(), 19.999)
    lqr = build_controller(P3, model, sol.xs, sol.us)
    goal, every = sol.xs[-1], slice(None, None, 3)
    final, stopped, _, _ = run_batch(_Called(lqr), runs.x0[every], runs.plants.select(every), goal, cfg.eps)
    rows = res["runs"][every]
    for f, s, row in zip(final, stopped, rows):
        d = f - goal
        d[:2] = (d[:2] + np.pi) % (2 * np.pi) - np.pi
        expected = s < 0 and bool(np.all(np.abs(d) < np.array(cfg.eps)))
        assert row["success"] == expected, (row["criterion"], row["value"])
        if s < 0:
            assert row["final_error"] == pytest.approx(np.linalg.norm(d), rel=1e-9, abs=1e-12)


def test_mpc_gain_schedule_is_the_per_sample_mpc(p2):
    model, sol = p2
    K = campaign_controllers(("mpc-report",), model, sol.xs, sol.us)["mpc-report"]().law().gains
    mpc = build_controller(dataclasses.replace(P4, mpc=dataclasses.replace(P4.mpc, terminal="Q_T")), model, sol.xs, sol.us)
    rng = np.random.default_rng(2)
    for t in (0, 7700, 8300, 16000):
        y = sol.xs[t] + rng.normal(0, 0.1, 4)
        assert mpc.control(t, y) == pytest.approx(sol.us[t, 0] + K[t, 0] @ (y - sol.xs[t]), rel=1e-12, abs=1e-9)


def test_quick_suite_is_todays_to_the_run(p2):
    """The reduced fixed-seed campaign of `flexarm robustness --quick`, exactly as tests/golden.py pins it:
    every run's success, the sum of the final errors, every score; and the figures' curves as stored."""
    model, sol = p2
    res = run_robustness(QUICK, model, sol.xs, sol.us)
    for name, (scores, successes, final_errors) in QUICK_CAMPAIGN.items():
        mine = [r for r in res["runs"] if r["controller"] == name]
        assert "".join("1" if r["success"] else "0" for r in mine) == successes, name
        assert sum(r["final_error"] for r in mine if r["final_error"] != float("inf")) == pytest.approx(
            final_errors, rel=1e-12)
        assert res["scores"][name] == scores
    stored = json.loads(BASELINE.read_text())
    curves = success_curves(QUICK, res["runs"])
    for name, cs in stored["curves"].items():
        for key, c in cs.items():
            assert np.allclose(curves[name][key]["values"], c["values"])
            assert np.allclose(curves[name][key]["success"], c["success"], atol=0.34), (name, key)
    assert res["scores"]["tvlqr"]["overall"] > res["scores"]["mpc-report"]["overall"]


@pytest.mark.slow  # starts a local Dask cluster
def test_dask_cluster_gives_the_same_results_seed_for_seed(p2):
    distributed = pytest.importorskip("distributed", reason="needs Dask distributed (flexarm[dask])")
    model, sol = p2
    cfg = dataclasses.replace(QUICK, controllers=("tvlqr",), criteria=("velocity_noise", "perturbations"),
                              n_values=3, repetitions=2, n_perturbations=3, chunk=4)
    local = run_robustness(cfg, model, sol.xs, sol.us)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as lc, \
            distributed.Client(lc) as client:
        remote = run_robustness(cfg, model, sol.xs, sol.us, scheduler=client)
    assert [r["success"] for r in local["runs"]] == [r["success"] for r in remote["runs"]]
    assert np.allclose([r["final_error"] for r in local["runs"]], [r["final_error"] for r in remote["runs"]],
                       rtol=0, atol=0)


def test_bad_campaign_settings_are_named():
    with pytest.raises(ValueError, match="unknown controller"):
        RobustnessConfig(controllers=("pid",))
    with pytest.raises(ValueError, match="unknown criteria"):
        RobustnessConfig(criteria=("wind",))
    with pytest.raises(ValueError, match="repetitions"):
        RobustnessConfig(repetitions=0)
    with pytest.raises(ValueError, match="torque_lag is now torque_response"):
        RobustnessConfig(criteria=("torque_lag",))
