"""The true plant of a closed-loop run, which may differ from the controller's model, and its compiled step.

The plant may have other parameters, another integrator or finer substeps, noise, a torque limit,
delays, a torque response lag and torque pushes. Per sample t, as the double-pendulum benchmark
suite's simulator does it (the motor's response, then its noise, then its limit):

    y_t = x_{t−d_m} + v_t                    (measurement delay d_m samples, v_t ~ N(0, diag σ_meas²))
    u_cmd,t = controller(t, y_t)
    τ_des = u_cmd,t−k                        (input delay k: the first k samples apply the reference input)
    τ_t = clip(τ_{t−1} + κ (τ_des − τ_{t−1}) + σ_τ n_t, ±torque_limit)
                                             (motor response κ, 1: instant; τ_{−1} = 0; torque noise σ_τ)
    x_{t+1} = F_true(x_t, τ_t, push(t)) + w_t
        (τ_t on the actuated joint, the pushes on either joint after the limit; w_t ~ N(0, diag σ_proc²);
        ``substeps`` sub-steps per period)

A run stops as diverged at the first non-finite state or runaway (|θ̇| > ``max_speed``), and the trace
says where. The noise comes from a counter-based generator seeded per run, inside the kernels, so a
run is the same whether simulated alone, in a batch, on another thread or on another machine.
"""
from __future__ import annotations

import dataclasses

from dataclasses import asdict, dataclass, field

import numpy as np

from flexarm.model.discretize import Integrator
from flexarm.physics.params import ArmParams


@dataclass(frozen=True)
class Plant:
    """The true plant of a closed-loop run (docs/problems.md P3/P4: the nominal arm, nothing else)."""

    params: ArmParams = field(default_factory=ArmParams)
    """Its physical parameters (may differ from the controller's model)."""
    dt: float = 1e-3
    """Control period [s]: the trajectory's sample time."""
    integrator: str = "euler"
    """'euler' or 'rk4'."""
    substeps: int = 1
    """Integration sub-steps per control period (a finer true plant)."""
    process_noise: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)
    """Standard deviation per state of the additive noise after each period."""
    measurement_noise: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)
    """Standard deviation per state of the noise on what the controller sees."""
    torque_limit: float | None = None
    """Torque limit [N m] (saturation), or None."""
    delay: int = 0
    """Input delay [samples]."""
    measurement_delay: int = 0
    """Measurement delay [samples]."""
    torque_noise: float = 0.0
    """Standard deviation of the noise on the applied torque [N m]."""
    torque_lag: float = 1.0
    """κ of the torque response τ_t = τ_{t−1} + κ (τ_des − τ_{t−1}); 1 is an instant response."""
    pushes: tuple[tuple[float, float, float, float], ...] = ()
    """Gaussian torque pulses (joint 1 or 2, centre [s], width σ [s], amplitude [N m])."""
    seed: int = 0
    """Seed of the noise."""
    max_speed: float = 200.0
    """|θ̇| [rad/s] beyond which the run counts as diverged."""

    def __post_init__(self):
        try:
            Integrator(self.integrator)
        except ValueError:
            raise ValueError(f"Plant.integrator must be 'euler' or 'rk4', got {self.integrator!r}") from None
        if not self.dt > 0:
            raise ValueError(f"Plant.dt must be > 0, got {self.dt!r}")
        for name in ("substeps", "delay", "measurement_delay", "seed"):
            v, low = getattr(self, name), (1 if name == "substeps" else 0)
            if int(v) != v or v < low:
                raise ValueError(f"Plant.{name} must be an integer >= {low}, got {v!r}")
        for name in ("process_noise", "measurement_noise"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (4,) or np.any(v < 0) or not np.all(np.isfinite(v)):
                raise ValueError(f"Plant.{name} must be 4 non-negative standard deviations, got {getattr(self, name)!r}")
        if self.torque_limit is not None and not self.torque_limit > 0:
            raise ValueError(f"Plant.torque_limit must be > 0 or None, got {self.torque_limit!r}")
        if not self.torque_noise >= 0:
            raise ValueError(f"Plant.torque_noise must be >= 0, got {self.torque_noise!r}")
        if not 0 < self.torque_lag <= 2:
            raise ValueError(f"Plant.torque_lag must be in (0, 2], got {self.torque_lag!r}")
        for push in self.pushes:
            if len(push) != 4 or push[0] not in (1, 2) or not push[2] > 0:
                raise ValueError(f"Plant.pushes holds (joint 1|2, centre, width > 0, amplitude), got {push!r}")

    @property
    def method(self) -> int:
        return Integrator(self.integrator).code

    def arrays(self) -> "PlantArrays":
        """The plant as the kernels take it (one run)."""
        return PlantArrays.stack([self])

    def to_dict(self) -> dict:
        d = asdict(self)
        d["params"] = self.params.to_dict()
        return d


@dataclass(frozen=True)
class PlantArrays:
    """Per-run plant settings stacked for R runs (a batch): the kernels' view of Plant."""

    p: np.ndarray          # (R, 7) kernel parameter vectors
    sig_meas: np.ndarray   # (R, 4)
    sig_proc: np.ndarray   # (R, 4)
    sig_tau: np.ndarray    # (R,)
    lag: np.ndarray        # (R,)
    torque_limit: np.ndarray  # (R,) (inf: none)
    delay: np.ndarray      # (R,) int
    mdelay: np.ndarray     # (R,) int
    pushes: np.ndarray     # (R, P, 4): joint, centre, width, amplitude (joint 0: no pulse)
    seed: np.ndarray       # (R,) uint64
    dt: float
    method: int
    substeps: int
    max_speed: float

    @classmethod
    def stack(cls, plants, p: np.ndarray | None = None) -> "PlantArrays":
        """Stack Plants sharing dt, integrator and substeps; ``p`` (R, 7) may replace their parameter
        vectors (parameter sweeps act on the derived constants directly)."""
        first = plants[0]
        for pl in plants:
            if (pl.dt, pl.integrator, pl.substeps, pl.max_speed) != (first.dt, first.integrator, first.substeps,
                                                                    first.max_speed):
                raise ValueError("plants of one batch must share dt, integrator, substeps and max_speed")
        P = max([len(pl.pushes) for pl in plants] + [1])
        pushes = np.zeros((len(plants), P, 4))
        for i, pl in enumerate(plants):
            if pl.pushes:
                pushes[i, : len(pl.pushes)] = pl.pushes
        return cls(p=np.ascontiguousarray(p if p is not None else [pl.params.vector() for pl in plants], float),
                   sig_meas=np.array([pl.measurement_noise for pl in plants], float),
                   sig_proc=np.array([pl.process_noise for pl in plants], float),
                   sig_tau=np.array([pl.torque_noise for pl in plants], float),
                   lag=np.array([pl.torque_lag for pl in plants], float),
                   torque_limit=np.array([np.inf if pl.torque_limit is None else pl.torque_limit for pl in plants],
                                         float),
                   delay=np.array([pl.delay for pl in plants], np.int64),
                   mdelay=np.array([pl.measurement_delay for pl in plants], np.int64),
                   pushes=pushes, seed=np.array([pl.seed for pl in plants], np.uint64),
                   dt=first.dt, method=first.method, substeps=first.substeps, max_speed=first.max_speed)

    def select(self, runs) -> "PlantArrays":
        """The runs ``runs`` (a slice or an index array) of this batch."""
        return dataclasses.replace(self, **{f: getattr(self, f)[runs] for f in (
            "p", "sig_meas", "sig_proc", "sig_tau", "lag", "torque_limit", "delay", "mdelay", "pushes", "seed")})

    def run_args(self, r: int) -> tuple:
        """Run r's plant as the single-run loops take it: its fields (p … seed), then dt, method,
        substeps and max_speed."""
        return (self.p[r], self.sig_meas[r], self.sig_proc[r], self.sig_tau[r], self.lag[r], self.torque_limit[r],
                self.delay[r], self.mdelay[r], self.pushes[r], self.seed[r], self.dt, self.method, self.substeps,
                self.max_speed)




