"""The published RealAIGym leaderboard rows (the double_pendulum suite's CSVs and leaderboard pages, 2026),
shown beside flexarm's rows by ``flexarm benchmark --compare``: the pendubot's (:data:`PUBLISHED`) and the
acrobot's (:data:`PUBLISHED_ACROBOT`). Scores in [0, 1]; criteria as the boards print them."""

PUBLISHED = {
    "robustness-v2": [
        {"controller": "AR-EAPO", "score": 0.913},
        {"controller": "EvolSAC", "score": 0.786},
        {"controller": "History SAC", "score": 0.770},
        {"controller": "TVLQR", "score": 0.767,
         "criteria": {"model": 0.629, "velocity_noise": 0.905, "torque_noise": 1.0, "torque_response": 1.0,
                      "delay": 0.429, "perturbations": 0.64}},
        {"controller": "iLQR-MPC", "score": 0.674},
        {"controller": "MC-PILCO", "score": 0.614},
        {"controller": "iLQR Riccati", "score": 0.255},
    ],
    "performance-v2": [
        {"controller": "History SAC", "score": 0.682},
        {"controller": "AR-EAPO", "score": 0.659},
        {"controller": "EvolSAC", "score": 0.596},
        {"controller": "iLQR Riccati", "score": 0.536},
        {"controller": "TVLQR", "score": 0.526, "criteria": {"swingup_time": 4.13, "energy": 9.53}},
        {"controller": "MC-PILCO", "score": 0.48},
    ],
    "global": [
        {"controller": "VIMPPI", "score": 0.799},
        {"controller": "AR-EAPO", "score": 0.759},
        {"controller": "acados MPC", "score": 0.726},
        {"controller": "MC-PILCO", "score": 0.509},
        {"controller": "LQR with exploration", "score": 0.24},
    ],
}


PUBLISHED_ACROBOT = {
    "robustness-v2": [
        {"controller": "History SAC", "score": 0.751},
        {"controller": "AR-EAPO", "score": 0.727},
        {"controller": "EvolSAC", "score": 0.687},
        {"controller": "TVLQR", "score": 0.607,
         "criteria": {"model": 0.481, "velocity_noise": 0.190, "torque_noise": 1.0, "torque_response": 0.952,
                      "delay": 0.238, "perturbations": 0.78}},
        {"controller": "iLQR-MPC stabilization", "score": 0.343},
        {"controller": "MC-PILCO", "score": 0.241},
        {"controller": "iLQR Riccati", "score": 0.138},
    ],
    "performance-v2": [
        {"controller": "History SAC", "score": 0.655},
        {"controller": "AR-EAPO", "score": 0.633},
        {"controller": "EvolSAC", "score": 0.524},
        {"controller": "TVLQR", "score": 0.504,
         "criteria": {"swingup_time": 4.05, "energy": 10.43, "tau_cost": 1.87, "tau_smoothness": 0.016,
                      "velocity_cost": 105.83}},
        {"controller": "iLQR Riccati", "score": 0.396},
        {"controller": "iLQR-MPC stabilization", "score": 0.345},
        {"controller": "MC-PILCO", "score": 0.316},
    ],
    # the suite's acrobot global board runs on model 1.0 with its friction, damping and motor inertia kept at its
    # commit 44d3cc5 (leaderboard/acrobot/simulation_v3/sim_parameters.py; dp-acrobot-v3), without them on its
    # main branch (1e8544e; dp-acrobot-c1.1's plant). This row was committed on 2025-03-14 (ce81612), when that file
    # zeroed them and con_acados_mpc.py did not give the passive joint its 0.5 N m (bend_the_rules); 44d3cc5 set
    # both, and both were reverted on 2025-05-15 (2f95f41, 8651d2b): the row is dp-acrobot-c1.1's plant's
    "global": [
        {"controller": "acados MPC", "score": 0.508, "plant": "design C.1, model 1.0 without its friction, damping and motor inertia (dp-acrobot-c1.1's plant)"},
    ],
}


def published_rows(board: str, actuated: int = 1) -> list[dict]:
    """The published rows of ``board`` for the pendubot (``actuated`` = 1) or the acrobot (2)."""
    return (PUBLISHED if actuated == 1 else PUBLISHED_ACROBOT)[board]
