"""Reference curves (report §2.2 and §3.1): smooth blends between equilibria and the swing-up curve.

A reference holds T states ``xs`` (T, 4) and T inputs ``us`` (T, 1); the last input enters no cost.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit, prange

from flexarm.physics._generated import partial_inverse_dynamics
from flexarm.model.arm import TwoLinkArm
from flexarm._kernels.goal import wrap
from flexarm.model.equilibria import Equilibrium, equilibrium
from flexarm.physics.params import ArmParams


def cubic(tau) -> np.ndarray:
    """3τ² − 2τ³: 0 → 1 with zero slope at both ends."""
    tau = np.asarray(tau, dtype=float)
    return 3 * tau**2 - 2 * tau**3


def quintic(tau) -> np.ndarray:
    """10τ³ − 15τ⁴ + 6τ⁵: 0 → 1 with zero slope and curvature at both ends."""
    tau = np.asarray(tau, dtype=float)
    return tau**3 * (10 - 15 * tau + 6 * tau**2)


def step(tau) -> np.ndarray:
    """0 before the midpoint, 1 from it on."""
    return (np.asarray(tau, dtype=float) >= 0.5).astype(float)


SHAPES = {"cubic": cubic, "quintic": quintic, "step": step}


@dataclass(frozen=True)
class Reference:
    """A desired state-input curve.

    Attributes
    ----------
    xs : (T, 4) ndarray
        Desired states.
    us : (T, 1) ndarray
        Desired inputs (the last one enters no cost).
    name : str
        What it is.
    transition : tuple of int
        (first, last) sample of the transition.
    xs_model, us_model : (T, 4), (T, 1) ndarray or None
        A curve that the Euler model follows exactly up to the end of the transition (the swing-up's
        velocities), for building an initial guess.
    """

    xs: np.ndarray
    us: np.ndarray
    name: str = ""
    transition: tuple[int, int] = (0, 0)
    xs_model: np.ndarray | None = field(default=None, repr=False)
    us_model: np.ndarray | None = field(default=None, repr=False)

    @property
    def T(self) -> int:
        return self.xs.shape[0]


def _check_counts(**counts):
    for name, n in counts.items():
        if int(n) != n or n < 0:
            raise ValueError(f"{name} must be a non-negative integer number of samples, got {n!r}")


def blend(start, end, n_before: int, n_transition: int, n_after: int, shape: str = "cubic") -> np.ndarray:
    """Constant ``start`` for n_before samples, a transition of n_transition samples
    (``τ = linspace(0, 1, n_transition)``), constant ``end`` for n_after samples: (T, dim)."""
    _check_counts(n_before=n_before, n_transition=n_transition, n_after=n_after)
    if shape not in SHAPES:
        raise ValueError(f"unknown transition shape {shape!r}; expected one of {sorted(SHAPES)}")
    start, end = np.broadcast_arrays(np.atleast_1d(np.asarray(start, float)), np.atleast_1d(np.asarray(end, float)))
    s = SHAPES[shape](np.linspace(0.0, 1.0, n_transition))
    weights = np.concatenate([np.zeros(n_before), s, np.ones(n_after)])
    out = np.empty((weights.shape[0], start.shape[0]))
    _blend_into(start, end, weights, out)
    return out


@njit(cache=True)
def _blend_into(start, end, weights, out):
    """out[t] = start + (end − start) weights[t], row by row (numpy's column writes took 0.3 ms for P1's curve)."""
    for t in range(weights.shape[0]):
        w = weights[t]
        for j in range(start.shape[0]):
            out[t, j] = start[j] + (end[j] - start[j]) * w


def point_to_point(start: Equilibrium, end: Equilibrium, n_before: int = 7500, n_transition: int = 5000,
                   n_after: int = 7500, shape: str = "cubic") -> Reference:
    """P1-style curve between two equilibria: the state and the holding torque blended by one shape,
    velocities zero. With both ends on the θ2 = −θ1 family this is the report's task-1 curve."""
    xs = blend(start.x, end.x, n_before, n_transition, n_after, shape)
    xs[:, 2:] = 0.0
    us = blend(start.u, end.u, n_before, n_transition, n_after, shape)
    return Reference(xs=xs, us=us, name="point-to-point", transition=(n_before, n_before + n_transition - 1))


@njit(cache=True)
def _curve_step(a, b, c, th2, w2, p, dt):
    """One sample of the swing-up curve from θ1 at it and the next two samples (a, b, c) and link 2's (θ2, θ̇2)
    there: θ̇1 and θ̈1 by forward differences, θ̈2 from the dynamics with no torque on joint 2 and the torque u
    on joint 1 that gives θ̈1 (the model's partial inverse dynamics). Returns (θ̇1, u, θ2 and θ̇2 at the next
    sample by forward Euler)."""
    w1 = (b - a) / dt
    al1 = ((c - b) / dt - w1) / dt
    al2, u = partial_inverse_dynamics(a, th2, w1, w2, al1, 0.0, p)
    return w1, u, th2 + dt * w2, w2 + dt * al2


@njit(cache=True)
def _swingup_segment(theta1, p, dt, xs, us):
    """Given θ1 over L+1 samples, fill xs (L, 4), us (L,) from rest by :func:`_curve_step` (θ1 held after its
    last sample)."""
    L = xs.shape[0]
    th2, w2 = 0.0, 0.0
    for t in range(L):
        th1, nxt = theta1[t], theta1[t + 1]
        after = theta1[t + 2] if t + 2 < theta1.shape[0] else nxt
        w1, u, th2_next, w2_next = _curve_step(th1, nxt, after, th2, w2, p, dt)
        xs[t, 0], xs[t, 1], xs[t, 2], xs[t, 3] = th1, th2, w1, w2
        us[t] = u
        th2, w2 = th2_next, w2_next


@njit(cache=True)
def _end_theta2(p, dt, n):
    """θ2 at the last transition sample of the swing-up curve of n transition samples: :func:`_swingup_segment`'s
    recursion with the curve's θ1 made as it goes and nothing stored (the same numbers, so the same bits)."""
    th2, w2 = 0.0, 0.0
    a, b = 0.0, 0.0  # θ1 at samples t and t + 1 (one rest sample, then the cubic from τ = 0: π·0)
    for t in range(n):
        i = t + 1  # the cubic's sample that θ1[t + 2] is
        if i < n:
            tau = i / (n - 1)
            c = np.pi * (3 * tau * tau - 2 * tau * tau * tau)
        else:
            c = np.pi
        _, _, th2, w2 = _curve_step(a, b, c, th2, w2, p, dt)
        a, b = b, c
    return th2


@njit(cache=True, parallel=True)
def _search_transition(p, dt, n_min, n_max):
    """The n in [n_min, n_max] whose swing-up curve ends (last transition sample) with θ2 nearest 0 mod 2π
    (the first such n); the curves are made in parallel."""
    m = max(n_max - n_min + 1, 0)
    ends = np.empty(m)
    for k in prange((m + 1) // 2):  # a short curve and a long one each, so that the threads' shares are equal
        ends[k] = _end_theta2(p, dt, n_min + k)
        if m - 1 - k != k:
            ends[m - 1 - k] = _end_theta2(p, dt, n_max - k)
    best, best_err, best_end = n_min, np.inf, 0.0
    for j in range(ends.shape[0]):
        err = abs(wrap(ends[j]))
        if err < best_err:
            best, best_err, best_end = n_min + j, err, ends[j]
    return best, best_end


def resonant_swing_up(params: ArmParams, dt: float, T: int, amplitude: float = 1.0) -> Reference:
    """A swing-up reference for any arm (the acrobot's, and the board plans with margin): from hanging at rest, upright at rest (π, 0, 0, 0) from the second
    sample on, and a guess
    that pumps energy into the hanging arm: ``amplitude`` [N m] at the frequency of its slowest mode.

    The report's pendubot curve (:func:`swing_up`) prescribes the actuated joint's angle; with link 1
    passive the same construction asks link 2 for hundreds of N m, so the acrobot's plan starts from
    resonance instead. The reference says nothing about the path: the cost's weights shape it.
    """
    _check_counts(T=T)
    omega = np.abs(np.linalg.eigvals(equilibrium(TwoLinkArm(params), 0.0).A).imag).min()
    xs = np.zeros((T, 4))
    xs[1:, 0] = np.pi  # from hanging at rest (the first sample is the start)
    guess = amplitude * np.sin(omega * dt * np.arange(T))[:, None]
    return Reference(xs=xs, us=np.zeros((T, 1)), name="resonant swing-up", transition=(0, T - 1),
                     us_model=guess)


def swing_up(params: ArmParams, dt: float = 1e-3, T: int = 20000, n_rest: int = 7500,
             n_range: tuple[int, int] = (100, 10000), n_transition: int | None = None) -> Reference:
    """The report's swing-up curve (§3.1, docs/problems.md P2) from (0, 0, 0, 0) to (π, 0, 0, 0), for
    an arm actuated at joint 1 (a pendubot; an acrobot's is :func:`resonant_swing_up`).

    θ̄1 rests at 0 for n_rest samples, then follows a cubic 0 → π over n transition samples; θ̄2 and ū
    follow from the model in the Euler sense, so up to the transition's last sample (θ̄1, θ̄2, θ̇1, θ̇2, ū)
    is a trajectory of the Euler model (kept in ``xs_model``). n is searched over ``n_range`` for θ̄2
    ending nearest 0 mod 2π, unless ``n_transition`` is given. From the next sample on the reference is
    the exact upright equilibrium with u = 0; the reference velocities are zero throughout.
    """
    _check_counts(T=T, n_rest=n_rest)
    if params.actuated != 1:
        raise ValueError("swing_up builds a pendubot's curve (joint 1 actuated); use resonant_swing_up")
    p = params.vector()
    if n_transition is None:
        lo, hi = n_range
        if not (2 <= lo <= hi):
            raise ValueError(f"n_range must be (low, high) with 2 <= low <= high, got {n_range!r}")
        n_transition, _ = _search_transition(p, dt, int(lo), int(min(hi, T - n_rest - 1)))
    n = int(n_transition)
    if n < 2 or n_rest + n > T:
        raise ValueError(f"transition of {n} samples after {n_rest} at rest does not fit in T = {T}")
    end = n_rest + n  # first sample of the upright tail
    theta1 = np.full(end + 2, np.pi)
    theta1[:n_rest] = 0.0
    theta1[n_rest:end] = np.pi * cubic(np.linspace(0.0, 1.0, n))
    xs_model = np.zeros((T, 4))
    us_model = np.zeros((T, 1))
    xs_model[end:, 0] = np.pi
    _swingup_segment(theta1, p, dt, xs_model[:end], us_model[:end, 0])
    xs = xs_model.copy()
    xs[:, 2:] = 0.0
    return Reference(xs=xs, us=us_model.copy(), name="swing-up", transition=(n_rest, end - 1),
                     xs_model=xs_model, us_model=us_model)
