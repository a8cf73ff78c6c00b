"""How fast could the arm be up again after each reset of the global board? An offline estimate, not a
controller: it knows each reset's end state, and it does not run in real time.

Runs ``nmpc-global`` on the global board (the suite's draws, seed 333), takes the state at the end of each
reset, and searches, by box-constrained Newton (|u| ≤ 6 N m) from a few guesses towards the nearest
uprights, the shortest horizon whose plan arrives catchable (within 0.2 rad and 2 rad/s of upright at
rest) with the tip above the line from its first crossing on. Prints, per reset, the NMPC's time to the
first sample up and the plan's, and the board score if every recovery were the plan's (the rest of the
NMPC's run unchanged). A local solver may miss faster plans, so the estimate is a feasible time found, not
a proven minimum.

Run from the repository root: ``python tools/global_recovery_bound.py`` (about 1 min).
"""
import numpy as np

from flexarm.presets import PLANTS
from flexarm.benchmark import performance
from flexarm.benchmark.boards import board_row
from flexarm.control.designs import build
from flexarm.benchmark.robustness_v2 import steps
from flexarm.model.arm import TwoLinkArm
from flexarm.model.discretize import discretize
from flexarm.ocp.cost import TrackingCost
from flexarm.ocp.newton import NewtonOptions, solve_newton
from flexarm.ocp.problem import OCProblem
from flexarm.ocp.reference import Reference

PRESET = PLANTS["dp-c1.1"]
CATCHABLE = np.array([0.2, 0.2, 2.0, 2.0])
"""How close to upright at rest a plan must end [rad, rad, rad/s, rad/s]."""


def guesses(n: int, u_max: float):
    half = n // 2
    for first, second in ((0, 0), (1, 1), (-1, -1), (1, -1), (-1, 1)):
        us = np.empty((n, 1))
        us[:half], us[half:] = first * u_max, second * u_max
        yield us


def fastest_plan(model, x0, l1, l2, horizons) -> float:
    """The first time [s] the tip is up along the shortest catchable plan found from x0 (inf: none)."""
    turns = np.round([(x0[0] - np.pi) / (2 * np.pi), x0[1] / (2 * np.pi)])
    cost = TrackingCost(np.diag([1e-2, 1e-2, 0.0, 0.0]), np.array([[1e-3]]), np.diag([1e4, 1e4, 3e2, 3e2]))
    for H in horizons:
        T = int(round(H / model.dt)) + 1
        for dk in (0, -1, 1):
            goal = np.array([np.pi + 2 * np.pi * (turns[0] + dk), 2 * np.pi * turns[1], 0.0, 0.0])
            problem = OCProblem(model, Reference(xs=np.repeat(goal[None], T, 0), us=np.zeros((T, 1))), cost,
                                x0=x0, u_max=PRESET.torque_limit)
            for us in guesses(T - 1, PRESET.torque_limit):
                sol = solve_newton(problem, NewtonOptions(max_iter=60, keep_iterates=False), guess=(None, us))
                up = performance.tip_up(sol.xs, l1, l2)
                if np.all(np.abs(sol.xs[-1] - goal) < CATCHABLE) and up.any() and up[np.argmax(up):].all():
                    return np.argmax(up) * model.dt
    return np.inf


def main():
    p, dt = PRESET.params, PRESET.dt
    row, res = board_row("global", build("nmpc-global", "dp-c1.1", steps(60.0, dt)), "dp-c1.1")
    xs, resetting = res["xs"], res["resetting"]
    up = performance.tip_up(xs, p.l1, p.l2)
    model = discretize(TwoLinkArm(p), dt, PRESET.integrator)
    gained = 0.0
    for end in np.flatnonzero(resetting[:-1] & ~resetting[1:]) + 1:
        k = end
        while k < len(up) and not up[k] and not resetting[k]:
            k += 1
        nmpc = (k - end) * dt
        plan = fastest_plan(model, xs[end].copy(), p.l1, p.l2, np.arange(0.1, min(nmpc, 1.2) + 1e-9, 0.05))
        gained += max(0.0, nmpc - plan) if np.isfinite(plan) else 0.0
        print(f"reset ending at {res['time'][end]:5.2f} s: nmpc-global up after {nmpc:.2f} s, a plan after {plan:.2f} s")
    print(f"nmpc-global scores {row['score']:.3f}; with every recovery as fast as its plan: "
          f"{(row['criteria']['uptime'] + gained) / 60:.3f}")


if __name__ == "__main__":
    main()
