"""The board rows of tests/golden.py, through the command a user runs (`flexarm benchmark`): a change of
shape keeps them to 1e-9. A few quick rows run every day, every row in the slow set."""
import json

import pytest

from flexarm.app.cli import main
from golden import BOARD_ROWS

DAILY = {("robustness-v2", "tvlqr-margin", "dp-c1.1"), ("performance-v2", "tvlqr-robust", "dp-c1.1"),
         ("global", "tvlqr-robust", "dp-c1.1"), ("performance-v2", "champion", "dp-c1.1")}
"""Rows of a second or two each (the design's plan included)."""


@pytest.mark.parametrize("board, controller, preset", [
    pytest.param(*key, marks=() if key in DAILY else pytest.mark.slow, id="-".join(key)) for key in BOARD_ROWS])
def test_the_row_is_todays(board, controller, preset, tmp_path, capsys):
    out = tmp_path / "row"
    assert main(["benchmark", board, "--controller", controller, "--preset", preset, "--out", str(out)]) == 0
    row = json.loads((out / "row.json").read_text())
    score, criteria = BOARD_ROWS[board, controller, preset]
    assert row["score"] == pytest.approx(score, rel=1e-9, abs=1e-12)
    assert row["criteria"] == pytest.approx(criteria, rel=1e-9, abs=1e-12)
