"""The one robustness sweep: every run of a robustness board or campaign, built from one description
(:class:`Sweep`) by :func:`build_runs` and scored by :func:`score`.

Six criteria each sweep one disturbance with the controller built on the nominal model, in the
vocabulary of the double_pendulum suite: ``model`` (parameters one at a time), ``velocity_noise`` and
``torque_noise`` (Gaussian, several runs a level), ``torque_response`` (τ = τ_prev + k (τ_des − τ_prev)),
``delay`` (of the measurement) and ``perturbations`` (Gaussian torque pulses); ``region`` (a grid of
initial states) is flexarm's own, reported beside the score. The suite's robustness v2
(:class:`flexarm.benchmark.robustness_v2.RobustnessV2`) and flexarm's campaign
(:class:`flexarm.robustness.campaign.RobustnessConfig`) are two presets of it: where they differ, the
difference is a named setting here, each preset keeping its own choice.

score: a noise level counts when more than half its runs succeed (score = counted / levels); every other
criterion is its runs' success fraction; ``overall`` is the mean of the six present.
"""
from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np

from flexarm.names import Criterion
from flexarm.physics.params import ArmParams
from flexarm.sim.plant import Plant, PlantArrays

CRITERIA = get_args(Criterion)
"""The six criteria of the overall score, in the suite's names."""
MODEL_PARAMETERS = ("Ir", "m1r1", "I1", "b1", "cf1", "m2r2", "m2", "I2", "b2", "cf2")
"""The model parameters a sweep may vary, in the suite's names (I about the joint; b viscous, cf Coulomb
friction; Ir the motor's inertia)."""
_FIELD = {"Ir": "Ir", "m1r1": "m1r1", "I1": "J1", "b1": "f1", "cf1": "cf1", "m2r2": "m2r2", "m2": "m2",
          "I2": "J2", "b2": "f2", "cf2": "cf2"}
"""The suite's name of each model parameter -> the JointParams field it sets."""
_SCALED = ("m1r1", "I1", "m2r2", "m2", "I2")
"""The parameters swept as a multiple of their nominal value; the others over an absolute range."""


@dataclass(frozen=True)
class Sweep:
    """What a robustness sweep runs. The named settings after the grid are where the suite's robustness v2
    and flexarm's campaign differ."""

    criteria: tuple[str, ...] = CRITERIA
    """Which criteria to run (of CRITERIA, and 'region')."""
    n_values: int = 21
    """Values per swept range."""
    repetitions: int = 10
    """Noise runs per level."""
    torque_noise_repetitions: int | None = None
    """Runs per torque-noise level (None: ``repetitions``; the suite always runs 10)."""
    n_perturbations: int = 50
    """Pulse profiles."""
    model_parameters: tuple[str, ...] = MODEL_PARAMETERS
    model_scale: tuple[float, float] = (0.75, 1.25)
    """The range of the scaled parameters, × nominal."""
    viscous_friction: tuple[float, float] = (-0.1, 0.1)
    """The range of b1, b2 [N m s]."""
    coulomb_friction: tuple[float, float] = (-0.2, 0.2)
    """The range of cf1, cf2 [N m]."""
    motor_inertia: tuple[float, float] = (0.0, 1e-4)
    """The range of Ir [kg m²]."""
    velocity_noise_max: float = 0.5
    torque_noise_max: float = 1.1
    torque_response: tuple[float, float] = (0.1, 2.0)
    delay_max: float = 0.04
    """The longest measurement delay [s]."""
    perturbation_width: tuple[float, float] = (0.05, 0.1)
    """A pulse's σ [s]."""
    perturbation_amplitude: tuple[float, float] = (0.5, 5.0)
    """A pulse's |amplitude| [N m]."""
    perturbation_gap: float = 1.0
    """The least time between two pulse centres [s]."""
    region_theta1: tuple[float, float] = (-1.0, 1.0)
    region_theta2: tuple[float, float] = (-1.0, 1.0)
    region_n: int = 21
    seed: int = 0
    # where the two presets differ
    model_values: Literal["absolute", "relative"] = "absolute"
    """A model run's value: the parameter's ('absolute': the suite's; its frictions and motor inertia
    replace the nominal ones) or the factor or offset applied to the nominal one ('relative': the
    campaign's; its frictions are added to the nominal ones)."""
    m2_holds_r2: bool = True
    """Sweeping m2 moves m2 r2 with it (the suite holds r2); False: m2 r2 stays (the campaign's)."""
    delay_samples: Literal["truncate", "round"] = "truncate"
    """A delay's samples: int(delay / dt) (the suite's) or round(delay / dt) (the campaign's)."""
    perturbation_draw: Literal["chain", "spread"] = "chain"
    """The pulse profiles: six centres in a chain at least ``perturbation_gap`` apart, shuffled between the
    joints (the suite's), or three sorted centres per joint in [0.5, T − 0.5] s redrawn until they are
    ``perturbation_gap`` apart (the campaign's)."""
    passive_pulses: bool = False
    """Apply the pulses on the passive joint (the suite's plant multiplies every torque by its actuation
    matrix, so they do nothing there: False; True is flexarm's strict variant and the campaign's)."""
    noise_seeds: Literal["per-run", "per-level"] = "per-run"
    """The noise's seeds: one per run, drawn after the profiles (the suite's preset), or ``repetitions``
    seeds drawn first and shared by every level (the campaign's)."""

    def __post_init__(self):
        for name in ("model_values", "delay_samples", "perturbation_draw", "noise_seeds"):
            allowed = typing.get_args(typing.get_type_hints(Sweep)[name])
            if getattr(self, name) not in allowed:
                raise ValueError(f"Sweep.{name} must be one of {list(allowed)}, got {getattr(self, name)!r}")
        unknown = sorted(set(self.criteria) - set(CRITERIA) - {"region"})
        if unknown:
            raise ValueError(f"unknown criteria {unknown}; expected some of {list(CRITERIA) + ['region']}")
        unknown = sorted(set(self.model_parameters) - set(MODEL_PARAMETERS))
        if unknown:
            raise ValueError(f"unknown model parameters {unknown}; expected some of {list(MODEL_PARAMETERS)}")


@dataclass
class Runs:
    """A sweep's runs, one row each: what each one varies and its plant and start."""

    criterion: np.ndarray
    label: np.ndarray
    """The swept parameter (model), the other angle's offset (region), or ''."""
    value: np.ndarray
    seed: np.ndarray
    """The run's noise seed as a row reports it (0 for a run without noise in the campaign)."""
    x0: np.ndarray
    """(R, 4) each run's start."""
    plants: PlantArrays


def relative_values(nominal: float, n: int, scale=(0.75, 1.25)) -> np.ndarray:
    """The suite's sweep around a nominal value: linspace(0.75, 1.25, n) × nominal (0 … 1.25 × from 0)."""
    if nominal == 0:
        return np.linspace(0.0, scale[1], n) * nominal
    return np.linspace(*scale, n) * nominal


def chain_profile(rng, t_final: float, sweep: Sweep, n_per_joint: int = 3):
    """One profile as the suite draws it: 2·n_per_joint centres in a chain at least ``perturbation_gap``
    apart with a uniform share of the slack before each, shuffled and split between the joints; widths
    uniform in ``perturbation_width``; amplitudes of random sign with |a| uniform in
    ``perturbation_amplitude``. Returns (joint, centre [s], width [s], amplitude [N m]) tuples, joints 1, 2."""
    n, gap, width, amplitude = 2 * n_per_joint, sweep.perturbation_gap, sweep.perturbation_width, sweep.perturbation_amplitude
    slack = (t_final - (n + 1) * gap) / n
    centres = np.cumsum(gap + rng.random(n) * slack)
    rng.shuffle(centres)
    widths = width[0] + rng.random(n) * (width[1] - width[0])
    spread = amplitude[1] - amplitude[0]
    amps = rng.uniform(-spread, spread, n)
    amps += amplitude[0] * np.sign(amps)
    return [(1.0 + (i >= n_per_joint), float(centres[i]), float(widths[i]), float(amps[i])) for i in range(n)]


def spread_profile(rng, t_final: float, sweep: Sweep):
    """One profile as the campaign draws it: three pulses per joint, centres in [0.5, t_final − 0.5] s at
    least ``perturbation_gap`` apart."""
    pulses = []
    for joint in (1, 2):
        while True:
            centres = np.sort(rng.uniform(0.5, t_final - 0.5, 3))
            if np.all(np.diff(centres) >= sweep.perturbation_gap):
                break
        for c in centres:
            amp = rng.uniform(*sweep.perturbation_amplitude) * rng.choice([-1.0, 1.0])
            pulses.append((float(joint), float(c), float(rng.uniform(*sweep.perturbation_width)), float(amp)))
    return pulses


def _model_runs(sweep: Sweep, params: ArmParams):
    """(label, value, parameter vector) of each model run."""
    joint = params.joint_params()
    r2 = joint.m2r2 / joint.m2
    ranges = {"Ir": sweep.motor_inertia, "b1": sweep.viscous_friction, "b2": sweep.viscous_friction,
              "cf1": sweep.coulomb_friction, "cf2": sweep.coulomb_friction}
    for name in sweep.model_parameters:
        field = _FIELD[name]
        nominal = getattr(joint, field)
        if name in _SCALED:
            factors = np.linspace(*sweep.model_scale, sweep.n_values)
            values = relative_values(nominal, sweep.n_values, sweep.model_scale) if sweep.model_values == "absolute" \
                else factors
        else:
            values = np.linspace(*ranges[name], sweep.n_values)
        for v in values:
            if sweep.model_values == "absolute":
                change = {field: v}
            else:  # v is a factor of a scaled parameter, or an offset of a friction
                change = {field: nominal * v if name in _SCALED else nominal + v}
            if name == "m2" and sweep.m2_holds_r2:
                change["m2r2"] = change["m2"] * r2
            yield name, v, dataclasses.replace(joint, **change).vector()


def build_runs(sweep: Sweep, params: ArmParams, dt: float, integrator: str, torque_limit: float | None,
               x0, t_final: float) -> Runs:
    """Every run of ``sweep`` around the nominal arm ``params`` from x0 (4,) for ``t_final`` seconds on the
    plant (dt, integrator, torque limit), deterministic in ``sweep.seed``."""
    rng = np.random.default_rng(sweep.seed)
    nominal = params.joint_params().vector()
    x0 = np.asarray(x0, float)
    rows, vectors, starts, sig_meas, sig_tau, lag, mdelay, pushes, seeds = [], [], [], [], [], [], [], [], []

    def add(criterion, label, value, vector=None, meas=0.0, tau=0.0, k=1.0, delay=0, pulses=(), seed=0, start=None):
        rows.append((criterion, label, float(value)))
        vectors.append(nominal if vector is None else vector)
        starts.append(x0 if start is None else start)
        sig_meas.append((0.0, 0.0, meas, meas))
        sig_tau.append(tau)
        lag.append(k)
        mdelay.append(delay)
        pushes.append(tuple(pulses))
        seeds.append(seed)

    n = sweep.n_values
    level_seeds = rng.integers(1, 2**62, size=sweep.repetitions) if sweep.noise_seeds == "per-level" else None
    for criterion in sweep.criteria:
        if criterion == "model":
            for name, v, vector in _model_runs(sweep, params):
                add("model", name, v, vector)
        elif criterion in ("velocity_noise", "torque_noise"):
            top = sweep.velocity_noise_max if criterion == "velocity_noise" else sweep.torque_noise_max
            reps = sweep.repetitions if criterion == "velocity_noise" or sweep.torque_noise_repetitions is None \
                else sweep.torque_noise_repetitions
            for s in np.linspace(0.0, top, n):
                for i in range(reps):
                    seed = 0 if level_seeds is None else int(level_seeds[i])
                    if criterion == "velocity_noise":
                        add(criterion, "", s, meas=float(s), seed=seed)
                    else:
                        add(criterion, "", s, tau=float(s), seed=seed)
        elif criterion == "torque_response":
            for k in np.linspace(*sweep.torque_response, n):
                add(criterion, "", k, k=float(k))
        elif criterion == "delay":
            for d in np.linspace(0.0, sweep.delay_max, n):
                add(criterion, "", d, delay=int(d / dt) if sweep.delay_samples == "truncate" else int(round(d / dt)))
        elif criterion == "perturbations":
            passive = 2.0 if params.actuated == 1 else 1.0
            for i in range(sweep.n_perturbations):
                if sweep.perturbation_draw == "chain":
                    profile = chain_profile(rng, t_final, sweep)
                else:
                    profile = spread_profile(rng, t_final, sweep)
                if not sweep.passive_pulses:
                    profile = [pl for pl in profile if pl[0] != passive]
                add(criterion, "", i, pulses=profile)
        elif criterion == "region":
            for d1 in np.linspace(*sweep.region_theta1, sweep.region_n):
                for d2 in np.linspace(*sweep.region_theta2, sweep.region_n):
                    add(criterion, f"{d2:.6g}", d1, start=x0 + np.array([d1, d2, 0.0, 0.0]))
    R = len(rows)
    if sweep.noise_seeds == "per-run":
        seeds = rng.integers(1, 2**62, size=R).astype(np.uint64)
    P = max([len(pl) for pl in pushes] + [1])
    push = np.zeros((R, P, 4))
    for i, pl in enumerate(pushes):
        if pl:
            push[i, : len(pl)] = pl
    plant = Plant(params=params, dt=dt, integrator=integrator)
    arrays = PlantArrays(p=np.ascontiguousarray(vectors, float), sig_meas=np.array(sig_meas, float),
                         sig_proc=np.zeros((R, 4)), sig_tau=np.array(sig_tau, float), lag=np.array(lag, float),
                         torque_limit=np.full(R, math.inf if torque_limit is None else float(torque_limit)),
                         delay=np.zeros(R, np.int64), mdelay=np.array(mdelay, np.int64), pushes=push,
                         seed=np.asarray(seeds, np.uint64), dt=dt, method=plant.method, substeps=1,
                         max_speed=Plant.max_speed)
    criterion, label, value = (np.array(c) for c in zip(*rows))
    return Runs(criterion, label, value, np.asarray(seeds, np.uint64), np.array(starts), arrays)


def score(criterion, value, success) -> dict:
    """Each criterion's score and ``overall`` (the mean of the six of CRITERIA present) from the runs'
    criterion names, swept values and successes; 'region' is its success fraction, beside the overall."""
    criterion, value, success = np.asarray(criterion), np.asarray(value, float), np.asarray(success, bool)
    out = {}
    for c in dict.fromkeys(criterion):
        mine = criterion == c
        if c in ("velocity_noise", "torque_noise"):
            levels = np.unique(value[mine])
            out[c] = float(np.mean([success[mine & (value == v)].mean() > 0.5 for v in levels]))
        else:
            out[c] = float(success[mine].mean())
    present = [out[c] for c in CRITERIA if c in out]
    out["overall"] = float(np.mean(present)) if present else float("nan")
    return out
