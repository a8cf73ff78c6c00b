"""The robustness v2 board of the double_pendulum suite, with its semantics, for flexarm's batched kernel.

Read from the suite's code (``analysis/benchmark.py``, ``analysis/benchmark_scores.py``, ``analysis/
utils.py``, ``simulation/simulation.py``, ``simulation/perturbations.py``, ``model/plant.py`` and
``leaderboard/pendubot/robustness_v2/``): the controller is built on the nominal arm; six criteria each
sweep one disturbance; a run succeeds when its final state, wrapped, is strictly within
ε = [0.35, 0.35, 1, 1] of the goal (flexarm's one success test, :mod:`flexarm.sim.goal`).

* model: ten parameters one at a time, ``n_var`` values each: Ir ∈ [0, 1e-4] (gear ratio gr);
  m1r1, I1, m2r2, m2, I2 ∈ [0.75, 1.25]× nominal (for m·r the mass is held and r = value/m; for m2, r2
  is held; I about the joint); b1, b2 ∈ [−0.1, 0.1]; cf1, cf2 ∈ [−0.2, 0.2]. score = successes / runs.
* velocity noise: Gaussian on the measured q̇, σ ∈ [0, 0.5], ``repetitions`` runs per σ; a σ counts when
  more than half its runs succeed; score = counted / n_var.
* torque noise: Gaussian on the actuated torque, σ ∈ [0, 1.1], always 10 runs per σ (the suite's
  ``benchmark()`` never passes its repetition count on: a quirk kept); scored as velocity noise.
* torque response: τ = τ_prev + k (τ_des − τ_prev), k ∈ [0.1, 2.0]; successes / n_var.
* delay: positions and velocities measured ``int(delay / dt)`` samples late, delay ∈ [0, 0.04] s;
  successes / n_var.
* perturbations: ``n_perturbations`` profiles of six Gaussian torque pulses (width σ ∈ [0.05, 0.1] s,
  |amplitude| ∈ [0.5, 5] N m), centres spread over the run at least 1 s apart, three per joint; added
  after the torque limit. The suite's plant multiplies every torque by its actuation matrix, so on the
  pendubot the joint-2 pulses do nothing (a quirk kept on this board); ``strict=True`` applies them
  (flexarm's stricter variant, reported under its own name, never mixed into this board's score).

overall = the mean of the six scores.

Differences kept on purpose: the random draws (noise, pulse profiles) come from flexarm's seeded
generators, not from numpy's unseeded global state, so the noise and perturbation scores agree within
their sampling error, not to the run; a pulse is evaluated at the sample's time k·dt (the suite indexes
its pulse array by int(t/dt) of an accumulated t, which can be one sample off); the motor filter starts
from the last motor torque without the previous sample's pulse (the suite's includes it; the two differ
only where the response k ≠ 1 and a pulse act at once, which no criterion of the board combines);
flexarm stops a run whose speed passes the plant's ``max_speed`` (200 rad/s) and counts it as failed,
where the suite simulates on (such a run cannot end within ε of the goal in either).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexarm.presets import TOLERANCE

CRITERIA = ("model", "velocity_noise", "torque_noise", "torque_response", "delay", "perturbations")
MODEL_PARAMETERS = ("Ir", "m1r1", "I1", "b1", "cf1", "m2r2", "m2", "I2", "b2", "cf2")
TORQUE_NOISE_REPETITIONS = 10
"""The suite always runs 10 repetitions per torque-noise level, whatever its grid says."""


@dataclass(frozen=True)
class RobustnessV2:
    """The board's grid: ``n_var`` values per sweep, ``repetitions`` noise runs per level, and
    ``n_perturbations`` pulse profiles; the suite's full grid is 21 / 10 / 50, its reduced one 7 / 3 / 10."""

    n_var: int = 21
    repetitions: int = 10
    n_perturbations: int = 50
    eps: tuple[float, ...] = TOLERANCE
    t_final: float = 10.0
    dt: float = 0.002
    strict: bool = False
    """Apply the joint-2 pulses (flexarm's variant) instead of dropping them as the suite's plant does."""
    seed: int = 0

    def __post_init__(self):
        for name in ("n_var", "repetitions", "n_perturbations"):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise ValueError(f"{name} must be a positive integer, got {v!r}")
        if int(self.seed) != self.seed or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        if self.n_var % 2 == 0:
            raise ValueError(f"n_var must be odd (the suite's sweeps are centred on the nominal), got {self.n_var}")

    @property
    def name(self) -> str:
        return "robustness-v2-strict" if self.strict else "robustness-v2"


def steps(t_final: float, dt: float) -> int:
    """The number of steps the suite's simulator takes: it steps while its accumulated time t < t_final."""
    t, n = 0.0, 0
    while t < t_final:
        t += dt
        n += 1
    return n


def relative_values(nominal: float, n: int) -> np.ndarray:
    """The suite's sweep around a nominal value: linspace(0.75, 1.25, n) × nominal (0 … 1.25 × from 0)."""
    if nominal == 0:
        return np.linspace(0.0, 1.25, n) * nominal
    return np.linspace(0.75, 1.25, n) * nominal


def model_values(nominal: dict, n: int) -> dict[str, np.ndarray]:
    """Each model parameter's swept values; ``nominal`` holds m1r1, I1, m2r2, m2, I2 (I about the joints)."""
    return {"Ir": np.linspace(0.0, 1e-4, n), "m1r1": relative_values(nominal["m1r1"], n),
            "I1": relative_values(nominal["I1"], n), "b1": np.linspace(-0.1, 0.1, n),
            "cf1": np.linspace(-0.2, 0.2, n), "m2r2": relative_values(nominal["m2r2"], n),
            "m2": relative_values(nominal["m2"], n), "I2": relative_values(nominal["I2"], n),
            "b2": np.linspace(-0.1, 0.1, n), "cf2": np.linspace(-0.2, 0.2, n)}


def pulse_profile(rng, t_final: float, n_per_joint: int = 3, min_gap: float = 1.0,
                  width: tuple[float, float] = (0.05, 0.1), amplitude: tuple[float, float] = (0.5, 5.0)):
    """One profile as the suite draws it: 2·n_per_joint centres in a chain at least ``min_gap`` apart with
    a uniform share of the slack before each, shuffled and split between the joints; widths uniform in
    ``width``; amplitudes of random sign with |a| uniform in ``amplitude``. Returns (joint, centre [s],
    width [s], amplitude [N m]) tuples, joints 1 and 2."""
    n = 2 * n_per_joint
    slack = (t_final - (n + 1) * min_gap) / n
    centres = np.cumsum(min_gap + rng.random(n) * slack)
    rng.shuffle(centres)
    widths = width[0] + rng.random(n) * (width[1] - width[0])
    spread = amplitude[1] - amplitude[0]
    amps = rng.uniform(-spread, spread, n)
    amps += amplitude[0] * np.sign(amps)
    return [(1.0 + (i >= n_per_joint), float(centres[i]), float(widths[i]), float(amps[i])) for i in range(n)]


def scores(board: RobustnessV2, criterion, value, success) -> dict:
    """Each criterion's score and ``overall`` from the runs' criterion names, swept values and successes."""
    criterion, value, success = np.asarray(criterion), np.asarray(value, float), np.asarray(success, bool)
    out = {}
    for c in CRITERIA:
        mine = criterion == c
        if not mine.any():
            continue
        if c in ("velocity_noise", "torque_noise"):
            levels = np.unique(value[mine])
            out[c] = float(np.mean([success[mine & (value == v)].mean() > 0.5 for v in levels]))
        else:
            out[c] = float(success[mine].mean())
    out["overall"] = float(np.mean([out[c] for c in CRITERIA if c in out]))
    return out
