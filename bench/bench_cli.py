"""The command line's own time (issue #14, "a quick command line"): `flexarm plan p1` warm, with and
without figures, and `flexarm --help`, each the whole command in a fresh process; beside them the two
floors a plan with figures cannot go below, each a fresh Python doing only that: loading numba and one
cached kernel, and importing matplotlib.

Run: python bench/bench_cli.py [--runs N]   (prints rows "work | now | target": median and range of N
runs, default 7; the first plan, which may compile the kernels, is not counted)
"""
import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGETS = {"plan": 1.5, "help": 0.5}
"""Seconds aimed at for the whole warm `flexarm plan p1` (issue #14) and for `flexarm --help`."""


FIRST_KERNEL = ("import numpy as np; from flexarm.model.arm import TwoLinkArm; from flexarm.physics.params import "
                "ArmParams; TwoLinkArm(ArmParams()).jacobians(np.zeros(4), np.zeros(1))")
"""The least a plan does before it solves: start numba and load one kernel from flexarm's cache."""


def command(*args: str) -> list[str]:
    """The `flexarm` command: the script installed beside this Python, else its module run by it."""
    script = Path(sys.executable).with_name("flexarm")
    return [str(script), *args] if script.is_file() else [sys.executable, "-m", "flexarm.app.cli", *args]


def seconds(argv: list[str]) -> float:
    """Wall time of one run of ``argv`` [s]; a failed run stops the benchmark with its error."""
    t0 = time.perf_counter()
    run = subprocess.run(argv, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if run.returncode != 0:
        sys.exit(f"{' '.join(argv)} failed ({run.returncode}): {run.stderr.strip()}")
    return wall


def main(runs: int = 7) -> list[tuple[str, list[float], float]]:
    """Time each work ``runs`` times, interleaved (the machine's load then falls on all alike); print
    and return (work, times [s], target [s])."""
    work = Path(tempfile.mkdtemp(prefix="bench_cli."))
    out = str(work / "p1")
    cases = {"flexarm plan p1 (warm, with figures)": (command("plan", "p1", "--force", "--out", out), TARGETS["plan"]),
             "flexarm plan p1 --no-figures (warm)": (command("plan", "p1", "--no-figures", "--force", "--out", out),
                                                     TARGETS["plan"]),
             "flexarm --help": (command("--help"), TARGETS["help"]),
             "floor: Python, numba and one cached kernel": ([sys.executable, "-c", FIRST_KERNEL], None),
             "floor: Python importing matplotlib": ([sys.executable, "-c", "import matplotlib.figure"], None)}
    try:
        seconds(cases["flexarm plan p1 (warm, with figures)"][0])  # warm: compile or load the kernels once
        times = {name: [] for name in cases}
        for _ in range(runs):
            for name, (argv, _) in cases.items():
                times[name].append(seconds(argv))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"whole commands in a fresh process, {runs} runs each, interleaved; {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"{'work':<44} | {'now: median (range) [s]':>26} | target")
    rows = []
    for name, (_, target) in cases.items():
        t = times[name]
        med = statistics.median(t)
        verdict = "" if target is None else f"≤ {target:g} s  {'met' if med <= target else 'NOT MET'}"
        print(f"{name:<44} | {med:>8.2f} ({min(t):.2f}–{max(t):.2f}){'':>8} | {verdict}")
        rows.append((name, t, target))
    return rows


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7)
    main(parser.parse_args().runs)
