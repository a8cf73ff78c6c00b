"""The champion: one board controller per arm, the same design on all three boards of its arm.

It is a hand-over (:class:`~flexarm.control.designs.nmpc.HandOver`): a TV-LQR along a swing-up plan with an
estimator that identifies the measurement delay online and compensates it, handing over to the NMPC (on the pendubot with a planned recovery) once an
angle is off the plan. It reads the time and the measured state only; which arm it is built for is the
preset's (the actuated joint), never the board's.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

from flexarm.control.designs.margin import DESIGNS
from flexarm.control.designs.nmpc import HandOverDesign, build_handover
from flexarm.presets import PLANTS


@dataclass(frozen=True)
class ChampionDesign:
    """A hand-over design for each arm, chosen by the preset's actuated joint."""

    name: str = "champion"
    # tvlqr-rate's plan; its estimator and gains searched on performance v2 and robustness v2's reduced grid,
    # seeds 3 and 4, and kept as the finalist at robustness >= 0.95 on the full grid (seed 3) with the most margin
    # over both targets: `flexarm tune --space champion --objective targets --trials 30 --finalists 6` gives
    # these numbers to 4 significant digits (its trial 20; the full grid, seed 3: 0.9556, and seed 4 the same).
    # The measurement delay is identified online (up to 50 ms), not assumed: robustness v2's delays are
    # compensated, and performance v2, which has none, is tracked as with no compensation (a fixed 14 ms cost
    # it 0.0017 there)
    pendubot: HandOverDesign = field(default_factory=lambda: HandOverDesign(
        name="champion", nmpc="nmpc-recover", tvlqr=replace(DESIGNS["tvlqr-rate"], name="champion", alpha=0.8411,
                                                             max_delay=25, R_track=234.9, R_top=195.7)))
    # tvlqr-acrobot-rate's plan (the acrobot's searched for performance v2); its estimator (the velocities corrected
    # by the measured angles' innovation too: beta) and state and torque weights searched as the pendubot's:
    # `flexarm tune --space champion --preset dp-acrobot-c1.1 --objective targets --trials 30 --finalists 6` gave
    # these numbers to 4 significant digits (its trial 29) when its hand-over was to nmpc-recover at 2 rad; with
    # today's it picks its trial 26 (rows within 0.005 on both boards it searches: README). Its performance v2 is the plan's in nearly every trial
    # (0.6676, under the 0.67 target), so the finalists' robustness chose among them. It hands over to nmpc-acrobot
    # (no planned recovery: the acrobot's 0.7 s plans are too short, 0.45 against 0.60 on the global board's seeds
    # 11-18) once an angle is 1.2 rad off the plan: on those seeds 0.621 against 0.604 at 2 rad, on robustness v2's
    # full grid with seed 3 0.9627 against 0.9625
    acrobot: HandOverDesign = field(default_factory=lambda: HandOverDesign(
        name="champion", nmpc="nmpc-acrobot", threshold=1.2, tvlqr=replace(
            DESIGNS["tvlqr-acrobot-rate"], name="champion", pred=0, max_delay=25, alpha=0.09237, beta=0.7239,
            Q_track=(520.3, 520.3, 111.1, 111.1), R_track=0.1065, Q_top=(38.75, 38.75, 2.070, 2.070), R_top=42.90)))

    def for_preset(self, preset: str) -> HandOverDesign:
        """The arm's design for the plant ``preset``."""
        return self.pendubot if PLANTS[preset].params.actuated == 1 else self.acrobot


CHAMPION = ChampionDesign()


def build_champion(design: ChampionDesign, preset: str, n_steps: int):
    """The champion's board controller for the plant ``preset`` over ``n_steps`` steps."""
    return build_handover(design.for_preset(preset), preset, n_steps)
