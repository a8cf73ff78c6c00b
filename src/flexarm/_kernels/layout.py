"""What every kernel agrees on: sizes, integrator codes, compile flags and per-stage arrays.

States are (4,) = (θ1, θ2, θ̇1, θ̇2), inputs (1,), derivatives are taken w.r.t. z = (x, u) (5,), and
trajectories carry time on the first axis. A per-stage weight array whose leading dimension is 1 is
constant over the horizon (``stage``).
"""
import numpy as np
from numba import njit

EULER = 0
RK4 = 1
NX = 4
NU = 1
NZ = NX + NU  # derivatives are taken with respect to z = (x, u)
# For the hot kernels: numpy's error model (no zero-division branches). No fast-math flag, not even FMA
# contraction (it ran the Riccati sweep ~13 % faster): with it, a kernel loaded from numba's cache
# computed other last bits than the same kernel compiled in the process, so a board row depended on
# whether the cache was warm (the global board's by up to 1e-3; tests/golden.py pins them now).
FAST = {"cache": True, "error_model": "numpy"}


@njit(cache=True)
def stage(W, t):
    """Index of stage t in a per-stage array whose leading dimension 1 means constant."""
    return np.int64(t) if W.shape[0] > 1 else np.int64(0)  # one type, whatever t's integer type


@njit(cache=True, inline="always")
def weights_at(Qs, Rs, t):
    """Stage t's Q (as 4 rows of 4) and R from per-stage weight arrays (``stage``), as scalars: a kernel reads
    constant weights once before its loop, where the loop's stores (which might alias them) would have the
    compiler reload them at every stage (~5 % of a P1 pass)."""
    tq, tr = stage(Qs, t), stage(Rs, t)
    return ((Qs[tq, 0, 0], Qs[tq, 0, 1], Qs[tq, 0, 2], Qs[tq, 0, 3]), (Qs[tq, 1, 0], Qs[tq, 1, 1], Qs[tq, 1, 2], Qs[tq, 1, 3]),
            (Qs[tq, 2, 0], Qs[tq, 2, 1], Qs[tq, 2, 2], Qs[tq, 2, 3]), (Qs[tq, 3, 0], Qs[tq, 3, 1], Qs[tq, 3, 2], Qs[tq, 3, 3]),
            Rs[tr, 0, 0])
