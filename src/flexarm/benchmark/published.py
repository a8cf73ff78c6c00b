"""The published RealAIGym leaderboard rows (the double_pendulum suite's CSVs, 2026), shown beside
flexarm's rows by ``flexarm benchmark --compare``. Scores in [0, 1]; criteria as the boards print them."""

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
