"""How fast could the arm be up again after each reset of the global board? An offline estimate, not a
controller: it knows each reset's end state, and it does not run in real time.

Runs a board controller (``nmpc-global`` by default) on the global board (the suite's draws, seed 333 by
default), takes the state at the run's start (the first swing-up is a recovery too) and at the end of each
reset, and searches, by box-constrained Newton (|u| within the
preset's limit) from bang-bang guesses towards the nearest uprights, the shortest horizon whose plan arrives
catchable (within 0.2 rad and 2 rad/s of upright at rest) with the tip above the line from its first
crossing on. Prints, per reset, the controller's time to the first sample up and its time up before the next
reset, the plan's time to the first sample up, and two board scores: if every recovery were as fast as its
plan (the rest of the controller's run unchanged: the right estimate for a controller that holds the top once
there), and if every recovery were its plan's and the top were then held to the next reset (for one that
falls again, as the acrobot's NMPC did). A local solver may miss faster plans, so the estimate is a
feasible time found, not a proven minimum.

Run from the repository root: ``python tools/global_recovery_bound.py`` (the pendubot, 1–2 min);
``python tools/global_recovery_bound.py --preset dp-acrobot-c1.1 --controller champion --horizons 0.3:3:0.25
--switches 6`` (the acrobot, whose plans take longer and pump: about 2 min).
"""
import argparse
import dataclasses

import numpy as np

from flexarm.benchmark import performance
from flexarm.benchmark.boards import T_FINAL, board_row
from flexarm.benchmark.controllers import make_controller
from flexarm.model.arm import TwoLinkArm
from flexarm.model.discretize import discretize
from flexarm.ocp.cost import TrackingCost
from flexarm.ocp.newton import NewtonOptions, solve_newton
from flexarm.ocp.problem import OCProblem
from flexarm.ocp.reference import Reference
from flexarm.control.designs import CONTROLLERS
from flexarm.presets import BENCHMARK_PLANTS, PLANTS

CATCHABLE = np.array([0.2, 0.2, 2.0, 2.0])
"""How close to upright at rest a plan must end [rad, rad, rad/s, rad/s]."""


def guesses(n: int, u_max: float, switches: int):
    """No torque, then ±u_max switching sign 0..``switches`` times at equal intervals, either sign first."""
    yield np.zeros((n, 1))
    for k in range(switches + 1):
        edges = np.linspace(0, n, k + 2).astype(int)
        for sign in (1, -1):
            us = np.empty((n, 1))
            for j in range(k + 1):
                us[edges[j]:edges[j + 1]] = sign * (-1) ** j * u_max
            yield us


def fastest_plan(model, x0, l1, l2, u_max, horizons, switches) -> float:
    """The first time [s] the tip is up along the shortest catchable plan found from x0 (inf: none)."""
    turns = np.round([(x0[0] - np.pi) / (2 * np.pi), x0[1] / (2 * np.pi)])
    cost = TrackingCost(np.diag([1e-2, 1e-2, 0.0, 0.0]), np.array([[1e-3]]), np.diag([1e4, 1e4, 3e2, 3e2]))
    for H in horizons:
        T = int(round(H / model.dt)) + 1
        for dk in (0, -1, 1):
            goal = np.array([np.pi + 2 * np.pi * (turns[0] + dk), 2 * np.pi * turns[1], 0.0, 0.0])
            problem = OCProblem(model, Reference(xs=np.repeat(goal[None], T, 0), us=np.zeros((T, 1))), cost,
                                x0=x0, u_max=u_max)
            for us in guesses(T - 1, u_max, switches):
                sol = solve_newton(problem, NewtonOptions(max_iter=60, keep_iterates=False), guess=(None, us))
                up = performance.tip_up(sol.xs, l1, l2)
                if np.all(np.abs(sol.xs[-1] - goal) < CATCHABLE) and up.any() and up[np.argmax(up):].all():
                    return np.argmax(up) * model.dt
    return np.inf


def horizon_grid(text: str) -> np.ndarray:
    """FIRST:LAST:STEP [s] as the horizons tried; refused unless 0 < FIRST <= LAST and STEP > 0."""
    try:
        first, last, step = (float(v) for v in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected FIRST:LAST:STEP in seconds, got {text!r}") from None
    if not (0 < first <= last < np.inf and 0 < step < np.inf):
        raise argparse.ArgumentTypeError(f"expected 0 < FIRST <= LAST and STEP > 0, got {text!r}")
    return np.arange(first, last + 1e-9, step)


def whole(text: str) -> int:
    """A whole number >= 0 (a guess's most sign switches, the board's seed)."""
    if not text.isdigit():
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}")
    return int(text)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] + " (about 40 s for the pendubot)",
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--preset", default="dp-c1.1", choices=BENCHMARK_PLANTS, help="the board's plant")
    parser.add_argument("--controller", default="nmpc-global", choices=sorted(CONTROLLERS), metavar="CONTROLLER",
                        help="the board controller whose run is compared (flexarm benchmark --list)")
    parser.add_argument("--seed", type=whole, default=333, help="the board's numpy seed (a whole number >= 0)")
    parser.add_argument("--horizons", type=horizon_grid, default="0.1:1.2:0.05",
                        help="the plans' horizons tried, FIRST:LAST:STEP [s]")
    parser.add_argument("--switches", type=whole, default=1, help="most sign switches of a bang-bang guess")
    args = parser.parse_args()
    preset = PLANTS[args.preset]
    p, dt = preset.params, preset.dt
    controller = make_controller(args.controller, preset=args.preset, t_final=T_FINAL["global"])  # built for 60 s
    row, res = board_row("global", controller, args.preset, seed=args.seed)
    xs, resetting = res["xs"], res["resetting"]
    up = performance.tip_up(xs, p.l1, p.l2)
    # plans are made without Coulomb friction, as the designs make theirs (the designs plan without it)
    model = discretize(TwoLinkArm(dataclasses.replace(p, cf1=0.0, cf2=0.0)), dt, preset.integrator)
    # the run's start counts as a reset's end: the first swing-up from rest is a recovery too
    ends = np.r_[0, np.flatnonzero(resetting[:-1] & ~resetting[1:]) + 1]
    starts = np.r_[np.flatnonzero(~resetting[:-1] & resetting[1:]) + 1, len(up)]
    faster = held = 0.0
    for end in ends:
        nxt = starts[starts > end].min()
        k = end
        while k < nxt and not up[k]:
            k += 1
        first, kept = (k - end) * dt, up[end:nxt].sum() * dt
        plan = fastest_plan(model, xs[end].copy(), p.l1, p.l2, preset.torque_limit, args.horizons, args.switches)
        if np.isfinite(plan):
            faster += max(0.0, first - plan)
            held += max(0.0, (nxt - end) * dt - plan - kept)
        what = f"reset ending at {res['time'][end]:5.2f} s" if end else "the start        "
        print(f"{what}: {args.controller} up after {first:.2f} s and up "
              f"{kept:.2f} of the {(nxt - end) * dt:.2f} s to the next reset; a plan up after {plan:.2f} s")
    uptime = row["criteria"]["uptime"]
    print(f"{args.controller} scores {row['score']:.3f}; with every recovery as fast as its plan: "
          f"{(uptime + faster) / 60:.3f}; with every recovery its plan's and the top then held: "
          f"{(uptime + held) / 60:.3f}")


if __name__ == "__main__":
    main()
