"""One call of the swing-up NMPC, as a harness makes them, along the states of a global-board run: its
shooting grid of 30 stages of 10 samples (``nmpc-global``) beside one stage a sample (300 stages, its grid
before), idle and with one CPU-bound process beside it.

Run: python bench/bench_nmpc.py [--runs 3]
Each run replays the 30 000 states of the global board (seed 333) through ``make_controller(...)(t, x)``
and prints the median, p99 and largest call [µs], and how many calls exceed the 2 ms sample. The compiled
loop has no timer of its own: what a call costs inside it is no more than this.
"""
import argparse
import dataclasses
import os
import subprocess
import sys

import numpy as np

from flexarm.benchmark.boards import call_times
from flexarm.benchmark.global_policy import GlobalPolicy, run_global
from flexarm.control.designs.margin import DESIGNS, build
from flexarm.control.designs.nmpc import NMPC_DESIGNS, build_nmpc
from flexarm.presets import PLANTS

PRESET = "dp-c1.1"


def controllers():
    """{label: the NMPC} at today's grid and at one stage a sample, on the benchmark pendubot."""
    start = build(DESIGNS["tvlqr-robust"], PRESET, 30001)
    today = NMPC_DESIGNS["nmpc-global"]
    return {f"{today.horizon // today.interval} stages of {today.interval} samples":
            build_nmpc(today, PRESET, 30001, start=start),
            f"{today.horizon} stages of 1 sample": build_nmpc(dataclasses.replace(today, interval=1), PRESET, 30001,
                                                              start=start)}


def row(times) -> str:
    us = np.asarray(times) * 1e6
    return (f"median {np.median(us):7.1f} µs  p99 {np.percentile(us, 99):7.1f} µs  max {us.max():8.1f} µs  "
            f"over 2 ms: {int((us > 2000).sum())}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    runs = ap.parse_args().runs
    pr = PLANTS[PRESET]
    cs = controllers()
    states = run_global(GlobalPolicy(), next(iter(cs.values())), pr.params, pr.dt, pr.integrator)["xs"]
    print(f"load {os.getloadavg()[0]:.2f}; {len(states) - 1} calls a run")
    for beside in (False, True):
        hog = subprocess.Popen([sys.executable, "-c", "while True: pass"]) if beside else None
        try:
            print("with one CPU-bound process beside" if beside else "idle")
            for label, c in cs.items():
                for r in range(runs):
                    print(f"  {label:<24} run {r + 1}: {row(call_times(c, pr.dt, states))}")
        finally:
            if hog is not None:
                hog.kill()


if __name__ == "__main__":
    main()
