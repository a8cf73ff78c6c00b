"""Build the C references of bench/reference/ as shared libraries, the ways the benches compare against.

Each is built with ``$CC`` (or ``cc``) ``-O3 -march=native`` as a C programmer ships it (GCC then contracts
a·b + c into FMAs), and with ``-ffast-math`` beside it; a "× C" row is measured against the faster of the
two. ``-ffp-contract=off`` builds the same arithmetic as flexarm's kernels (no FMA, no reassociation), for
checks that the two compute the same numbers.
"""
from __future__ import annotations

import argparse
import ctypes
import os
import shutil
import statistics
import subprocess
import time
from pathlib import Path

REFERENCE = Path(__file__).parent / "reference"
FLAVOURS = {"-O3": [], "-O3 -ffast-math": ["-ffast-math"]}
"""The timed builds: label → extra flags after ``-O3 -march=native``."""
SAME_ARITHMETIC = ["-ffp-contract=off"]


def build(source: str, workdir: str, extra: list[str]) -> tuple[ctypes.CDLL | None, str]:
    """Compile reference/``source`` into ``workdir`` with -O3 -march=native and ``extra``: (the library, the
    command as text), or (None, why not)."""
    cc = os.environ.get("CC") or shutil.which("cc")
    if cc is None:
        return None, "no C compiler (cc) on PATH: the C reference rows are skipped"
    lib = Path(workdir) / f"{Path(source).stem}{''.join(extra).replace('=', '_')}.so"
    cmd = [cc, "-O3", "-march=native", *extra, "-shared", "-fPIC", "-o", str(lib), str(REFERENCE / source), "-lm"]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        return None, f"{' '.join(cmd)} failed, the C reference rows are skipped:\n{done.stderr.strip()}"
    return ctypes.CDLL(str(lib)), " ".join([Path(cc).name, "-O3", "-march=native", *extra])


def pointer(a) -> ctypes.c_void_p:
    """The data pointer of a C-contiguous numpy array."""
    assert a.flags.c_contiguous
    return a.ctypes.data_as(ctypes.c_void_p)


def in_turn(fns, repeats: int) -> list[float]:
    """Medians [s] of each of ``fns``, timed in turn within every round, after a warm call of each: this
    VM's slow spells (seconds long, up to 2x) then slow every side alike, where timing one side's pairs after
    another's put them in different spells."""
    for f in fns:
        f()
    times = [[] for _ in fns]
    for _ in range(repeats):
        for f, ts in zip(fns, times):
            t = time.perf_counter()
            f()
            ts.append(time.perf_counter() - t)
    return [statistics.median(ts) for ts in times]


def positive(text: str) -> int:
    """An argparse type: a whole number of at least 1 (a count of rounds or calls)."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text!r}")
    return n
