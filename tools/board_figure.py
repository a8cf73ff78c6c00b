"""Draw docs/boards.png: flexarm's named board controllers' scores (tests/golden.py's BOARD_ROWS, the rows
the tests pin) beside the published RealAIGym rows (flexarm.benchmark.published), one grouped bar chart
per arm, a group per board.

Run from anywhere: ``python tools/board_figure.py [OUT.png]`` (default docs/boards.png).
"""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BOARDS = ("robustness-v2", "performance-v2", "global")
ARMS = {"pendubot": ("dp-c1.1",), "acrobot": ("dp-acrobot-c1.1", "dp-acrobot-v3")}
"""Each arm's presets in BOARD_ROWS, its own first. A row on another preset is drawn only where its own preset has
none, marked with its preset (the acrobot's global board on 44d3cc5's plant, dp-acrobot-v3, is in the README)."""
ORDER = ("champion", "tvlqr-baseline", "tvlqr-margin", "tvlqr-robust", "tvlqr-smooth", "tvlqr-rate", "tvlqr-acrobot",
         "nmpc-global", "nmpc-recover", "nmpc-acrobot", "tvlqr-nmpc")
"""The README's order of the controllers; any other comes after them."""


def _load(path: Path, name: str):
    """The module at ``path``, imported by itself (no package import, no kernels)."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def rows():
    """(ours, published): ours[arm][controller][board] -> (score, preset) from tests/golden.py;
    published[arm] -> {"published best": {board: (score, name)}, "published TV-LQR": {board: (score, name)}}."""
    golden = _load(ROOT / "tests" / "golden.py", "flexarm_golden")
    published = _load(ROOT / "src" / "flexarm" / "benchmark" / "published.py", "flexarm_published")
    ours: dict[str, dict[str, dict[str, tuple[float, str]]]] = {arm: {} for arm in ARMS}
    for (board, controller, preset), (score, _criteria) in golden.BOARD_ROWS.items():
        arm = next(a for a, presets in ARMS.items() if preset in presets)
        kept = ours[arm].setdefault(controller, {}).get(board)
        if kept is None or (preset == ARMS[arm][0] and kept[1] != preset):
            ours[arm][controller][board] = (float(score), preset)
    theirs = {}
    for arm, table in (("pendubot", published.PUBLISHED), ("acrobot", published.PUBLISHED_ACROBOT)):
        best, tvlqr = {}, {}
        for board in BOARDS:
            entries = table.get(board, [])
            if entries:
                top = max(entries, key=lambda e: e["score"])
                best[board] = (top["score"], top["controller"])
            for e in entries:
                if e["controller"] == "TVLQR":
                    tvlqr[board] = (e["score"], e["controller"])
        theirs[arm] = {"published best": best, "published TV-LQR": tvlqr}
    return ours, theirs


def draw(out: str | Path = ROOT / "docs" / "boards.png") -> Path:
    """Draw the figure to ``out`` (PNG) and return its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    ours, theirs = rows()
    fig, axes = plt.subplots(len(ARMS), 1, figsize=(11, 4.2 * len(ARMS)), constrained_layout=True)
    tab10, tab20 = plt.get_cmap("tab10"), plt.get_cmap("tab20")
    palette = [tab10(i) for i in (0, 1, 2, 3, 4, 5, 6, 8, 9)] + [tab20(i) for i in range(1, 20, 2)]  # no grey
    names = sorted({c for arm in ours.values() for c in arm},
                   key=lambda c: (ORDER.index(c) if c in ORDER else len(ORDER), c))
    colors = {c: palette[i % len(palette)] for i, c in enumerate(names)}
    for ax, arm in zip(np.atleast_1d(axes), ARMS):
        own = ARMS[arm][0]
        series = [(c, {b: (s, None if p == own else p) for b, (s, p) in ours[arm][c].items()})
                  for c in names if c in ours[arm]]
        series += list(theirs[arm].items())
        n = len(series)
        width = 0.8 / n
        x = np.arange(len(BOARDS))
        for i, (label, values) in enumerate(series):
            pos = x - 0.4 + width * (i + 0.5)
            heights = [values.get(b, (np.nan, None))[0] for b in BOARDS]
            published = label.startswith("published")
            bars = ax.bar(pos, heights, width * 0.92, label=label,
                          color="0.55" if label == "published best" else "0.8" if published else colors[label],
                          edgecolor="0.2" if published else "none", hatch="//" if published else None, lw=0.6)
            for bar, b in zip(bars, BOARDS):
                if b in values and values[b][1] is not None and (label == "published best" or not published):
                    ax.annotate(values[b][1], (bar.get_x() + bar.get_width() / 2, bar.get_height()),
                                xytext=(0, 2), textcoords="offset points", ha="center", va="bottom",
                                fontsize=7, rotation=90)
        ax.set_xticks(x, [b.replace("-", " ") for b in BOARDS])
        ax.set_ylim(0, 1.12)
        ax.set_ylabel("score")
        ax.set_title(f"The {arm} ({ARMS[arm][0]})", loc="left")
        ax.grid(axis="y", color="0.9")
        ax.set_axisbelow(True)
        ax.legend(ncol=1, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    out = Path(out)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


if __name__ == "__main__":
    print(draw(*sys.argv[1:2]))
