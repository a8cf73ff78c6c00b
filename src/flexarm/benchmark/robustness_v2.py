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

from flexarm.presets import TOLERANCE
from flexarm.sim.sweep import Sweep

TORQUE_NOISE_REPETITIONS = 10
"""The suite always runs 10 repetitions per torque-noise level, whatever its grid says."""
MAX_RUNS = 1_000_000
"""The most runs a board accepts (the suite's full grid has 722; a million take hours)."""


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
        runs = (10 + self.repetitions + TORQUE_NOISE_REPETITIONS + 2) * self.n_var + self.n_perturbations
        if runs > MAX_RUNS:
            raise ValueError(f"the grid {self.n_var},{self.repetitions},{self.n_perturbations} makes about {runs:.3g} "
                             f"runs; at most {MAX_RUNS:.0e} are accepted")

    @property
    def name(self) -> str:
        return "robustness-v2-strict" if self.strict else "robustness-v2"

    def sweep(self) -> Sweep:
        """The suite's preset of the one sweep: its grid and seed, and the suite's choices (absolute
        values, r2 held, delays truncated, pulses in a chain, 10 torque-noise runs a level, a seed per run;
        the passive joint's pulses dropped unless ``strict``)."""
        return Sweep(n_values=self.n_var, repetitions=self.repetitions, n_perturbations=self.n_perturbations,
                     torque_noise_repetitions=TORQUE_NOISE_REPETITIONS, passive_pulses=self.strict, seed=self.seed)


def steps(t_final: float, dt: float) -> int:
    """The number of steps the suite's simulator takes: it steps while its accumulated time t < t_final."""
    t, n = 0.0, 0
    while t < t_final:
        t += dt
        n += 1
    return n
