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


def test_the_blas_kernels_are_pinned():
    """tests/conftest.py's pin reached numpy's OpenBLAS (the rows above are its Haswell kernels')."""
    import ctypes
    import os
    from pathlib import Path

    import numpy as np

    if os.environ.get("OPENBLAS_CORETYPE") != "Haswell":
        pytest.skip("no pin on this machine (not x86-64 with AVX2 and FMA, or OPENBLAS_CORETYPE set by the user)")
    libs = sorted((Path(np.__file__).parent.parent / "numpy.libs").glob("libscipy_openblas64_*.so"))
    if not libs:
        pytest.skip("numpy is not built with its bundled OpenBLAS here")
    corename = ctypes.CDLL(str(libs[0])).scipy_openblas_get_corename64_
    corename.restype = ctypes.c_char_p
    assert corename() == b"Haswell"
