"""The numbers a change of shape must keep: the P1/P2 optimal costs and the board rows
(`flexarm benchmark BOARD --controller C --preset P`, default grid and seed), as main gave them when the
redesign of issue 21 began, once its kernels computed the same bits whether compiled in the process or
loaded from numba's cache (FMA contraction off; before, a row could differ between two runs: the global
board's of a planned design by up to 1e-3, performance v2's by up to 5e-7). One module, so that a test
pins a number by name and a number is changed in one place."""

P1_COST = 2245.5771658
"""P1's optimal cost (rel 1e-9: a solve to tol 1e-12); a solve to the default tolerance stops at
:data:`P1_SOLVE_COST`, 1.5e-8 above it, so a test of one holds this to 1e-6."""
P1_SOLVE_COST = 2245.577198993842
"""P1's cost as ``solve_plan(nominal_plan("p1"))`` (the default tolerance) gives it (rel 1e-9)."""
P2_COST = 1.4945162558e7
"""P2's optimal cost, the report's swing-up (rel 1e-6: the figure kept to 11 digits)."""
ACROBOT_SWINGUP_COST = 4440.798372
"""The benchmark acrobot's swing-up plan (rel 1e-6)."""

BOARD_ROWS = {
    # every performance-v2 row moved by 3-7e-6 on 2026-12-21, when the board took the suite's record of a run (the
    # first n of its n + 1 samples, as the suite's CSV keeps them): git log -p tests/golden.py has the old ones
    # every global row moved on 2026-12-21, when the board took the suite's newest reset schedule (its commit
    # 1e8544e; 531c97e's before) and stopped scoring the state at t = 60 s: git log -p tests/golden.py has the old ones
    # the rows are OpenBLAS's Haswell kernels' (tests/conftest.py pins them): five global rows, of arms that spin
    # (the TV-LQR designs') or seldom stay up (the acrobot's), moved on 2026-12-21 from the SkylakeX kernels' that
    # an AVX-512 Intel machine gets, by up to 0.017 (the acrobot champion's on dp-acrobot-v3: 0.1632 to 0.1461);
    # every other row is the same to 1e-9 with either (the acrobot's global rows of nmpc-acrobot and of the champion
    # handing over to it, added later, were not run on SkylakeX's: an acrobot that holds its top after each reset
    # moves by the plan's last bits as much as one that falls)
    ('performance-v2', 'tvlqr-baseline', 'dp-c1.1'): (0.37539217523532686, {
        'swingup_time': 1.738,
        'energy': 12.533871694077668,
        'max_tau': 6.0,
        'integ_tau': 2.594380339332571,
        'tau_cost': 9.570198234567801,
        'tau_smoothness': 0.06176550362109645,
        'velocity_cost': 56.298087188806214,
    }),
    ('robustness-v2', 'tvlqr-baseline', 'dp-c1.1'): (0.6641269841269841, {
        'model': 0.6238095238095238,
        'velocity_noise': 0.19047619047619047,
        'torque_noise': 1.0,
        'torque_response': 0.9523809523809523,
        'delay': 0.23809523809523808,
        'perturbations': 0.98,
    }),
    ('global', 'tvlqr-baseline', 'dp-c1.1'): (0.17080000000006249, {'uptime': 10.24800000000375, 'n_swingups': 56}),
    ('performance-v2', 'tvlqr-margin', 'dp-c1.1'): (0.6897259615341901, {
        'swingup_time': 1.12,
        'energy': 7.747050886697733,
        'max_tau': 3.0,
        'integ_tau': 1.3505120958622137,
        'tau_cost': 2.554815788406604,
        'tau_smoothness': 0.006293669186231104,
        'velocity_cost': 56.418766600455285,
    }),
    ('robustness-v2', 'tvlqr-margin', 'dp-c1.1'): (0.7523809523809524, {
        'model': 0.7047619047619048,
        'velocity_noise': 0.5238095238095238,
        'torque_noise': 1.0,
        'torque_response': 1.0,
        'delay': 0.2857142857142857,
        'perturbations': 1.0,
    }),
    ('global', 'tvlqr-margin', 'dp-c1.1'): (0.1818666666667288, {'uptime': 10.912000000003728, 'n_swingups': 56}),
    ('performance-v2', 'tvlqr-robust', 'dp-c1.1'): (0.6752715169586974, {
        'swingup_time': 1.1480000000000001,
        'energy': 7.809376100318629,
        'max_tau': 3.188400974946896,
        'integ_tau': 1.5193481992119005,
        'tau_cost': 2.8421870127420297,
        'tau_smoothness': 0.008867494015015485,
        'velocity_cost': 49.03430056907945,
    }),
    ('robustness-v2', 'tvlqr-robust', 'dp-c1.1'): (0.9504761904761905, {
        'model': 0.7904761904761904,
        'velocity_noise': 0.9523809523809523,
        'torque_noise': 1.0,
        'torque_response': 1.0,
        'delay': 1.0,
        'perturbations': 0.96,
    }),
    ('global', 'tvlqr-robust', 'dp-c1.1'): (0.18160000000006235, {'uptime': 10.896000000003742, 'n_swingups': 56}),
    ('performance-v2', 'tvlqr-smooth', 'dp-c1.1'): (0.696927224191797, {
        'swingup_time': 1.198,
        'energy': 7.681872094177121,
        'max_tau': 2.874245702298422,
        'integ_tau': 1.3731836828246773,
        'tau_cost': 2.469479607552265,
        'tau_smoothness': 0.005647524084897806,
        'velocity_cost': 54.30301967540386,
    }),
    ('robustness-v2', 'tvlqr-smooth', 'dp-c1.1'): (0.8601587301587301, {
        'model': 0.7047619047619048,
        'velocity_noise': 0.9523809523809523,
        'torque_noise': 1.0,
        'torque_response': 1.0,
        'delay': 0.5238095238095238,
        'perturbations': 0.98,
    }),
    ('global', 'tvlqr-smooth', 'dp-c1.1'): (0.18116666666672898, {'uptime': 10.870000000003738, 'n_swingups': 56}),
    ('performance-v2', 'tvlqr-rate', 'dp-c1.1'): (0.7003428576460996, {
        'swingup_time': 1.264,
        'energy': 7.6879362190089,
        'max_tau': 2.9528332083359516,
        'integ_tau': 1.4783568588383003,
        'tau_cost': 2.671504929567691,
        'tau_smoothness': 0.005209291228980716,
        'velocity_cost': 48.18426771214618,
    }),
    ('robustness-v2', 'tvlqr-rate', 'dp-c1.1'): (0.8504761904761904, {
        'model': 0.7619047619047619,
        'velocity_noise': 0.9047619047619048,
        'torque_noise': 1.0,
        'torque_response': 1.0,
        'delay': 0.47619047619047616,
        'perturbations': 0.96,
    }),
    ('global', 'tvlqr-rate', 'dp-c1.1'): (0.17970000000006256, {'uptime': 10.782000000003753, 'n_swingups': 56}),
    ('performance-v2', 'tvlqr-baseline', 'dp-acrobot-c1.1'): (0.5426553449736389, {
        'swingup_time': 1.478,
        'energy': 12.450221223519286,
        'max_tau': 3.121507467388558,
        'integ_tau': 1.435846335937406,
        'tau_cost': 2.2475308854346983,
        'tau_smoothness': 0.009353090778698583,
        'velocity_cost': 165.1489979423253,
    }),
    ('robustness-v2', 'tvlqr-baseline', 'dp-acrobot-c1.1'): (0.5749206349206349, {
        'model': 0.46190476190476193,
        'velocity_noise': 0.047619047619047616,
        'torque_noise': 1.0,
        'torque_response': 0.7619047619047619,
        'delay': 0.23809523809523808,
        'perturbations': 0.94,
    }),
    ('global', 'tvlqr-baseline', 'dp-acrobot-c1.1'): (0.06636666666667483, {'uptime': 3.9820000000004896, 'n_swingups': 50}),
    ('performance-v2', 'tvlqr-acrobot', 'dp-acrobot-c1.1'): (0.5213029325173254, {
        'swingup_time': 1.498,
        'energy': 12.144007805838392,
        'max_tau': 2.743578961990554,
        'integ_tau': 1.373890061137588,
        'tau_cost': 2.0082267405392766,
        'tau_smoothness': 0.014487500839048945,
        'velocity_cost': 169.13504121792488,
    }),
    ('robustness-v2', 'tvlqr-acrobot', 'dp-acrobot-c1.1'): (0.7868253968253969, {
        'model': 0.6857142857142857,
        'velocity_noise': 0.2857142857142857,
        'torque_noise': 1.0,
        'torque_response': 1.0,
        'delay': 0.8095238095238095,
        'perturbations': 0.94,
    }),
    ('global', 'tvlqr-acrobot', 'dp-acrobot-c1.1'): (0.06320000000000649, {'uptime': 3.792000000000389, 'n_swingups': 45}),
    # nmpc-global changed on purpose in issue 22 (its shooting grid, 30 stages of 10 samples, and its line
    # search, the first step length that lowers the cost), and with it tvlqr-nmpc's global and robustness v2
    # rows; at one stage a sample they were 0.35475667772148467 (performance v2), 0.754266666667012 (global)
    ('performance-v2', 'nmpc-global', 'dp-c1.1'): (0.35862950947046657, {
        'swingup_time': 0.524,
        'energy': 15.918552765565614,
        'max_tau': 6.0,
        'integ_tau': 1.965672773661657,
        'tau_cost': 8.710152841099882,
        'tau_smoothness': 0.06275814378213948,
        'velocity_cost': 88.68016902504131,
    }),
    ('global', 'nmpc-global', 'dp-c1.1'): (0.7259000000003228, {'uptime': 43.55400000001937, 'n_swingups': 16}),
    ('robustness-v2', 'nmpc-global', 'dp-c1.1'): (0.8603174603174604, {'model': 0.8285714285714286, 'velocity_noise': 0.5238095238095238, 'torque_noise': 1.0, 'torque_response': 1.0, 'delay': 0.8095238095238095, 'perturbations': 1.0}),
    # nmpc-recover on nmpc-global's shooting grid and line search since 2026-12-20 (one stage a sample before:
    # performance v2 0.35475667772148467, global 0.8518000000004048)
    ('performance-v2', 'nmpc-recover', 'dp-c1.1'): (0.35862950947046657, {
        'swingup_time': 0.524,
        'energy': 15.918552765565614,
        'max_tau': 6.0,
        'integ_tau': 1.965672773661657,
        'tau_cost': 8.710152841099882,
        'tau_smoothness': 0.06275814378213948,
        'velocity_cost': 88.68016902504131,
    }),
    # its surprise test on the angles alone since 2026-12-20 (on all four coordinates: 0.851800000000405, 16 swing-ups)
    ('global', 'nmpc-recover', 'dp-c1.1'): (0.8339000000003971, {'uptime': 50.03400000002382, 'n_swingups': 16}),
    ('performance-v2', 'tvlqr-nmpc', 'dp-c1.1'): (0.6752715169586972, {
        'swingup_time': 1.1480000000000001,
        'energy': 7.809376100318628,
        'max_tau': 3.1884009749469087,
        'integ_tau': 1.5193481992119242,
        'tau_cost': 2.8421870127420306,
        'tau_smoothness': 0.008867494015015494,
        'velocity_cost': 49.03430056907949,
    }),
    ('global', 'tvlqr-nmpc', 'dp-c1.1'): (0.7155000000003227, {'uptime': 42.93000000001936, 'n_swingups': 16}),
    ('robustness-v2', 'tvlqr-nmpc', 'dp-c1.1'): (0.9706349206349206, {'model': 0.8714285714285714, 'velocity_noise': 0.9523809523809523, 'torque_noise': 1.0, 'torque_response': 1.0, 'delay': 1.0, 'perturbations': 1.0}),
    # the champion (issue 23); its delay identified online since 2026-12-21 (before, pendubot: robustness v2
    # 0.969047619047619, performance v2 0.6986191353476582, global 0.8207666666670635; acrobot: 0.789047619047619,
    # 0.5213029325173251, 0.17563333333343406; git log -p tests/golden.py has their criteria)
    ('robustness-v2', 'champion', 'dp-c1.1'): (0.9634920634920635, {'model': 0.8285714285714286, 'velocity_noise': 0.9523809523809523, 'torque_noise': 1.0, 'torque_response': 1.0, 'delay': 1.0, 'perturbations': 1.0}),
    ('performance-v2', 'champion', 'dp-c1.1'): (0.7003629633169962, {
        'swingup_time': 1.264,
        'energy': 7.6879362086845076,
        'max_tau': 2.9528332083359516,
        'integ_tau': 1.4772637569035558,
        'tau_cost': 2.671502789992297,
        'tau_smoothness': 0.005206013755265246,
        'velocity_cost': 48.18426956856024,
    }),
    ('global', 'champion', 'dp-c1.1'): (0.8217333333337303, {'uptime': 49.30400000002382, 'n_swingups': 16}),
    ('performance-v2', 'tvlqr-acrobot-rate', 'dp-acrobot-c1.1'): (0.6675779600252156, {
        'swingup_time': 1.446,
        'energy': 7.661272319393869,
        'max_tau': 1.4121535448563465,
        'integ_tau': 0.9533784815018506,
        'tau_cost': 0.7698432969357962,
        'tau_smoothness': 0.0021782195035237486,
        'velocity_cost': 169.31962575439812,
    }),
    # the acrobot's champion took tvlqr-acrobot-rate's plan and the estimator's correction by the angles on 2026-12-21
    # (before: robustness v2 0.8365079365079365, performance v2 0.5597369416429544, global on dp-acrobot-v3
    # 0.14606666666672813; git log -p has their criteria)
    ('performance-v2', 'champion', 'dp-acrobot-c1.1'): (0.6675956336221325, {
        'swingup_time': 1.446,
        'energy': 7.661272322249992,
        'max_tau': 1.4121535448563465,
        'integ_tau': 0.9529133552220769,
        'tau_cost': 0.7698431910670096,
        'tau_smoothness': 0.0021753940003035087,
        'velocity_cost': 169.31962587833297,
    }),
    # it hands over to nmpc-acrobot 1.2 rad off its plan since 2026-12-21 (before, to nmpc-recover at 2 rad: robustness
    # v2 0.9158730158730158, model 0.5952380952380952, perturbations 0.9; global on dp-acrobot-v3 0.2024666666667665,
    # uptime 12.14800000000599, 36 swing-ups); nmpc-acrobot took two iterations a sample the same day (before, with
    # one: the champion's robustness v2 0.9626984126984127, model 0.7761904761904762; its global 0.6043666666669467 on
    # dp-acrobot-c1.1 and 0.10606666666671073 on dp-acrobot-v3; nmpc-acrobot's global 0.5237000000002355, performance
    # v2 0.1211457465266822, robustness v2 0.7238095238095238)
    ('robustness-v2', 'champion', 'dp-acrobot-c1.1'): (0.9634920634920635, {'model': 0.780952380952381, 'velocity_noise': 1.0, 'torque_noise': 1.0, 'torque_response': 1.0, 'delay': 1.0, 'perturbations': 1.0}),
    ('global', 'champion', 'dp-acrobot-v3'): (0.12160000000005171, {'uptime': 7.296000000003103, 'n_swingups': 26}),
    ('global', 'champion', 'dp-acrobot-c1.1'): (0.5298000000002347, {'uptime': 31.788000000014083, 'n_swingups': 20}),
    ('global', 'nmpc-acrobot', 'dp-acrobot-c1.1'): (0.6028333333336025, {'uptime': 36.170000000016145, 'n_swingups': 15}),
    ('performance-v2', 'nmpc-acrobot', 'dp-acrobot-c1.1'): (0.0, {'swingup_time': 9.998, 'energy': 368.89506633188233, 'max_tau': 6.0, 'integ_tau': 33.05715459588803, 'tau_cost': 151.7265825341106, 'tau_smoothness': 0.5729535324593619, 'velocity_cost': 2720.1684454870883}),
    ('robustness-v2', 'nmpc-acrobot', 'dp-acrobot-c1.1'): (0.7330158730158729, {'model': 0.6761904761904762, 'velocity_noise': 0.14285714285714285, 'torque_noise': 0.9523809523809523, 'torque_response': 1.0, 'delay': 0.6666666666666666, 'perturbations': 0.96}),
}
"""(board, controller, preset) -> (score, criteria), to 1e-9."""


QUICK_CAMPAIGN = {
    'tvlqr': (
        {'model': 0.8857142857142857, 'velocity_noise': 1.0, 'torque_noise': 1.0, 'torque_response': 0.8, 'delay': 1.0, 'perturbations': 0.5, 'region': 1.0, 'overall': 0.8642857142857143},
        '1111111111001111111111100111111111111111111111111111111111111111111110111110110011111111111111111111'
        '111111'
        , 1.320417376854039),
    'mpc': (
        {'model': 0.7714285714285715, 'velocity_noise': 0.6, 'torque_noise': 1.0, 'torque_response': 0.8, 'delay': 0.2, 'perturbations': 0.3333333333333333, 'region': 1.0, 'overall': 0.6174603174603176},
        '1111111111001001111100100111111111111111111101000011111111111111111110100000110001111111111111111111'
        '111111'
        , 1.3275211562303455),
    'mpc-report': (
        {'model': 0.2, 'velocity_noise': 0.2, 'torque_noise': 0.2, 'torque_response': 0.0, 'delay': 0.2, 'perturbations': 0.0, 'region': 0.04, 'overall': 0.13333333333333333},
        '0010000100001000010000100001000010011100000000000011100000000000000000100000000000000000000001000000'
        '000000'
        , 211.91297688498724),
}
"""`flexarm robustness --quick`'s campaign (robustness.campaign.QUICK on P2): each controller's scores, its runs'
successes in order (1: reached the goal) and the sum of the finite final errors, as it gave them before
the one sweep (exactly: the runs are deterministic)."""
