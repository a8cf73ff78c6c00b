"""The NMPC with a planned recovery (flexarm.control.recovery): after a surprise it is up again sooner than
the plain NMPC, it holds the top, and on the global board it scores above the published best."""
import numpy as np
import pytest

from flexarm.app.pipeline import run_board_track
from flexarm.app.presets import TrackConfig
from flexarm.presets import PLANTS
from flexarm.benchmark import performance, score

ARM = PLANTS["dp-c1.1"].params
# where a reset of the global board (seed 333, the fifth) leaves the arm: 0.87 rad past the top, flying away
AFTER_A_RESET = (np.pi + 0.87, -0.3, 7.56, -0.75)


def first_up(trace) -> float:
    up = performance.tip_up(trace.xs, ARM.l1, ARM.l2)
    return float(trace.time[np.argmax(up)]) if up.any() else np.inf


@pytest.fixture(scope="module")
def runs():
    return {name: run_board_track(TrackConfig(controller=name, preset="dp-c1.1", delta=AFTER_A_RESET))
            for name in ("nmpc-global", "nmpc-recover")}


@pytest.mark.slow  # two runs of 10 s, called sample by sample through four surprises
def test_after_a_surprise_the_planned_recovery_is_up_sooner_and_holds_the_top(runs):
    plain, planned = runs["nmpc-global"], runs["nmpc-recover"]
    assert plain.ok and planned.ok  # both end upright at rest (in some turn)
    assert first_up(planned) < 0.6 < 0.8 < first_up(plain)  # the offline plan from here: 0.46 s
    up = performance.tip_up(planned.xs, ARM.l1, ARM.l2)
    assert up[np.argmax(up):].all()  # caught: above the line from its first pass to the end
    assert np.abs(planned.us).max() <= 6.0


@pytest.mark.slow  # the 60 s board, its calls replayed to be timed
def test_the_global_board_of_the_planned_recovery():
    from flexarm.control.designs import build

    row = score("global", build("nmpc-recover", "dp-c1.1", 30001))
    assert row["score"] == pytest.approx(0.8339, abs=2e-3) and row["score"] > 0.799  # VIMPPI, the published best
    assert 15 <= row["criteria"]["n_swingups"] <= 16  # one after each reset (and the first); no spinning
