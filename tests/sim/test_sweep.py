"""The one robustness sweep: each preset's runs and their values, the two pulse generators, the score on
hand-made runs."""
import numpy as np
import pytest

from flexarm.benchmark.robustness_v2 import RobustnessV2
from flexarm.physics.params import ArmParams
from flexarm.presets import PLANTS
from flexarm.robustness.campaign import QUICK, RobustnessConfig
from flexarm.sim.sweep import Sweep, build_runs, chain_profile, relative_values, score, spread_profile

PENDUBOT = PLANTS["dp-c1.1"]


def model_runs(sweep, params):
    r = build_runs(sweep, params, 0.002, "rk4", 6.0, np.zeros(4), 10.0)
    return {name: (r.value[r.label == name], r.plants.p[r.label == name]) for name in sweep.model_parameters}


def test_the_suites_model_values_are_the_parameters_own():
    runs = model_runs(RobustnessV2(n_var=7).sweep(), PENDUBOT.params)
    j = PENDUBOT.params.joint_params()
    assert np.allclose(runs["m2"][0], np.linspace(0.75, 1.25, 7) * j.m2)
    assert np.allclose(runs["Ir"][0], np.linspace(0, 1e-4, 7)) and np.allclose(runs["cf2"][0], np.linspace(-0.2, 0.2, 7))
    assert np.allclose(runs["b1"][0], np.linspace(-0.1, 0.1, 7))
    assert runs["b1"][1][0][5] == pytest.approx(-0.1)  # the friction set, not added to the nominal's
    assert np.all(relative_values(0.0, 5) == 0.0)


def test_the_campaigns_model_values_are_factors_and_offsets_of_the_nominal():
    p = ArmParams(f1=0.2)
    runs = model_runs(RobustnessConfig(n_values=5).sweep(), p)
    assert set(runs) == {"m1r1", "I1", "m2r2", "m2", "I2", "b1", "b2"}
    assert np.allclose(runs["m2"][0], np.linspace(0.75, 1.25, 5))
    v = runs["m2"][1][0]  # m2 × 0.75, r2 not held: m2 r2 (b, e) stays, m2 l1² and m2 l1 move
    assert v[0] - p.a == pytest.approx(-0.25 * p.m2 * p.l1**2) and v[3] - p.d == pytest.approx(-0.25 * p.g * p.m2 * p.l1)
    assert v[1] == pytest.approx(p.b, rel=1e-14) and v[4] == pytest.approx(p.e, rel=1e-14)
    assert runs["b1"][1][0][5] == pytest.approx(0.2 - 0.1)  # the offset added to the nominal friction
    assert runs["m1r1"][1][-1][3] == pytest.approx(p.g * (1.25 * p.m1 * p.r1 + p.m2 * p.l1))


def test_chain_profiles_are_drawn_as_the_suite_draws_them():
    rng, sweep = np.random.default_rng(0), Sweep()
    for _ in range(200):
        prof = chain_profile(rng, 10.0, sweep)
        centres = np.sort([c for _, c, _, _ in prof])
        assert len(prof) == 6 and [j for j, *_ in prof].count(1.0) == 3
        assert np.all(np.diff(centres) >= 1.0) and centres[0] >= 1.0 and centres[-1] <= 9.0
        assert all(0.05 <= w <= 0.1 and 0.5 <= abs(a) <= 5.0 for _, _, w, a in prof)


def test_spread_profiles_keep_each_joints_pulses_apart():
    rng, sweep = np.random.default_rng(3), QUICK.sweep()
    for _ in range(20):
        prof = spread_profile(rng, 20.0, sweep)
        assert len(prof) == 6
        for joint in (1.0, 2.0):
            centres = sorted(c for j, c, w, a in prof if j == joint)
            assert len(centres) == 3 and np.all(np.diff(centres) >= 1.0)
            assert 0.5 <= centres[0] and centres[-1] <= 19.5
        assert all(0.05 <= w <= 0.1 and 0.5 <= abs(a) <= 5.0 for _, _, w, a in prof)


def test_the_two_presets_differ_where_they_say():
    suite, campaign = RobustnessV2(n_var=7, repetitions=3, n_perturbations=4).sweep(), RobustnessConfig(
        n_values=7, repetitions=3, n_perturbations=4, region_n=2).sweep()
    s = build_runs(suite, PENDUBOT.params, 0.002, "rk4", 6.0, np.zeros(4), 10.0)
    c = build_runs(campaign, PENDUBOT.params, 0.002, "rk4", 6.0, np.zeros(4), 10.0)
    assert s.plants.mdelay[s.criterion == "delay"][2] == 6 and c.plants.mdelay[c.criterion == "delay"][2] == 7  # 6.67
    noise = c.criterion == "velocity_noise"  # the campaign's levels share their seeds, the suite's do not
    assert len(set(c.seed[noise].tolist())) == 3
    assert len(set(s.seed[s.criterion == "velocity_noise"].tolist())) == np.sum(s.criterion == "velocity_noise")
    assert np.any(c.plants.pushes[c.criterion == "perturbations"][:, :, 0] == 2.0)  # both joints pushed
    assert "region" in c.criterion and "region" not in s.criterion


def test_scores_on_hand_made_runs():
    criterion = ["model"] * 4 + ["velocity_noise"] * 6 + ["torque_response"] * 3 + ["perturbations"] * 2 + ["region"] * 4
    value = [0, 1, 2, 3] + [0, 0, 1, 1, 2, 2] + [0, 1, 2] + [0, 1] + [0, 0, 0, 0]
    success = [1, 1, 0, 1] + [1, 1, 1, 0, 0, 0] + [1, 0, 0] + [1, 1] + [1, 0, 0, 0]
    s = score(criterion, value, np.array(success, bool))
    assert s["model"] == 0.75 and s["torque_response"] == pytest.approx(1 / 3) and s["perturbations"] == 1.0
    assert s["velocity_noise"] == pytest.approx(1 / 3)  # a level at exactly 0.5 does not count
    assert s["region"] == 0.25  # beside the overall score, not in it
    assert s["overall"] == pytest.approx(np.mean([0.75, 1 / 3, 1 / 3, 1.0]))


def test_a_named_setting_outside_its_choices_is_refused():
    with pytest.raises(ValueError, match="noise_seeds must be one of"):
        Sweep(noise_seeds="per_level")
    with pytest.raises(ValueError, match="unknown criteria"):
        Sweep(criteria=("pushes",))
    with pytest.raises(ValueError, match="unknown model parameters"):
        Sweep(model_parameters=("f1",))
