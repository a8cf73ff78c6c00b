"""Physical parameters of the two-link arm (docs/problems.md, the report's Table 1.1 "set 3"), and the
one place the derived constants a..e (what the kernels take) are computed from them.

``ArmParams`` is the arm as this package describes it (inertias about the centres of mass, validated);
``JointParams`` is the same arm in the double-pendulum benchmark's parameterization (inertias about the
joints, mass × centre-of-mass products), which the robustness sweep scales. a..e are written once, on
``JointParams``; ``ArmParams`` converts and delegates.
"""
from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from flexarm.errors import ConfigError


@dataclass(frozen=True)
class JointParams:
    """The arm in the parameterization of the double-pendulum benchmark suite, which determines the
    derived constants a..e. Not validated: a robustness sweep moves these off any arm ArmParams accepts.

    Notes
    -----
    a = J1 + J2 + m2 l1² + (gr² + 1) Ir,  b = l1 m2r2,  c = J2 − gr Ir,  h = gr (gr + 1) Ir,
    d = g (m1r1 + m2 l1),  e = g m2r2  (docs/problems.md's constants, with J_i = I_i + m_i r_i², and the
    benchmark suite's motor terms: M = [[a + 2b cos θ2, c + b cos θ2], [c + b cos θ2, c + h]]).
    """

    J1: float
    """Inertia of link 1 about joint 1 [kg m²]."""
    J2: float
    """Inertia of link 2 about joint 2 [kg m²]."""
    m1r1: float
    """m1 r1 [kg m]."""
    m2r2: float
    """m2 r2 [kg m]."""
    m2: float
    """Mass of link 2 [kg]."""
    l1: float
    """Length of link 1 [m]."""
    g: float
    """Gravity [m/s²]."""
    f1: float
    """Viscous friction of joint 1 [N m s/rad]."""
    f2: float
    """Viscous friction of joint 2 [N m s/rad]."""
    cf1: float = 0.0
    """Coulomb friction of joint 1 [N m]: the torque cf1 arctan(100 θ̇1) opposes the motion."""
    cf2: float = 0.0
    """Coulomb friction of joint 2 [N m]."""
    Ir: float = 0.0
    """Motor (rotor) inertia on joint 1 [kg m²]."""
    gr: float = 1.0
    """Gear ratio between the motor and joint 1."""
    actuated: int = 1
    """The joint the input drives: 1 (a pendubot) or 2 (an acrobot)."""

    @property
    def a(self) -> float:
        return self.J1 + self.J2 + self.m2 * self.l1**2 + (self.gr**2 + 1.0) * self.Ir

    @property
    def b(self) -> float:
        return self.l1 * self.m2r2

    @property
    def c(self) -> float:
        return self.J2 - self.gr * self.Ir

    @property
    def h(self) -> float:
        """What the motor adds to M's last entry beyond c: M11 = c + h = J2 + gr² Ir."""
        return self.gr * (self.gr + 1.0) * self.Ir

    @property
    def d(self) -> float:
        return self.g * (self.m1r1 + self.m2 * self.l1)

    @property
    def e(self) -> float:
        return self.g * self.m2r2

    def vector(self) -> np.ndarray:
        """``[a, b, c, d, e, f1, f2, h, cf1, cf2, act1, act2]`` (12,): what the compiled kernels take (the
        order of tools/generate_derivatives.py's ``P``)."""
        act = (1.0, 0.0) if self.actuated == 1 else (0.0, 1.0)
        return np.array([self.a, self.b, self.c, self.d, self.e, self.f1, self.f2, self.h, self.cf1, self.cf2, *act])


@dataclass(frozen=True)
class ArmParams:
    """Masses [kg], lengths [m], inertias about the centres of mass [kg m²], g [m/s²], viscous
    frictions [N m s/rad]. Defaults are the report's set 3 with I2 = I1 (docs/problems.md).

    Raises
    ------
    ValueError
        If a value is not finite, a mass, length, inertia or g is not positive, a friction is
        negative, r_i > l_i, or the mass matrix is not positive definite for every θ2
        (``c (a − c) − b² ≤ 0``).
    """

    m1: float = 1.5
    m2: float = 1.5
    l1: float = 1.0
    l2: float = 1.0
    r1: float = 0.5
    r2: float = 0.5
    I1: float = 0.33
    I2: float = 0.33
    g: float = 9.81
    f1: float = 0.1
    f2: float = 0.1
    cf1: float = 0.0
    """Coulomb friction of joint 1 [N m] (cf1 arctan(100 θ̇1))."""
    cf2: float = 0.0
    """Coulomb friction of joint 2 [N m]."""
    Ir: float = 0.0
    """Motor (rotor) inertia on joint 1 [kg m²]."""
    gr: float = 1.0
    """Gear ratio between the motor and joint 1."""
    actuated: int = 1
    """The joint the input drives: 1 (a pendubot, the report's arm) or 2 (an acrobot)."""

    def __post_init__(self):
        if self.actuated not in (1, 2):
            raise ValueError(f"ArmParams.actuated must be 1 or 2 (the joint the input drives), got {self.actuated!r}")
        object.__setattr__(self, "actuated", int(self.actuated))
        for f in fields(self):
            if f.name == "actuated":
                continue
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise ValueError(f"ArmParams.{f.name} must be a number, got {v!r}")
            if not math.isfinite(v):
                raise ValueError(f"ArmParams.{f.name} must be finite, got {v!r}")
            object.__setattr__(self, f.name, float(v))
        for name in ("m1", "m2", "l1", "l2", "r1", "r2", "I1", "I2", "g"):
            if getattr(self, name) <= 0:
                raise ValueError(f"ArmParams.{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("f1", "f2", "cf1", "cf2", "Ir"):
            if getattr(self, name) < 0:
                raise ValueError(f"ArmParams.{name} must be >= 0, got {getattr(self, name)!r}")
        for i in (1, 2):
            r, l = getattr(self, f"r{i}"), getattr(self, f"l{i}")
            if r > l:
                raise ValueError(f"ArmParams.r{i} = {r!r} must not exceed l{i} = {l!r}")
        if not self.gr > 0:
            raise ValueError(f"ArmParams.gr must be > 0, got {self.gr!r}")
        jp = self.joint_params()
        margin = jp.c * (jp.a - jp.c) - jp.b**2 + jp.h * (jp.a - 2 * jp.b)  # det M at its smallest
        if margin <= 0:
            raise ValueError(
                f"mass matrix not positive definite for every θ2: c(a − c) − b² = {margin:.6g} <= 0 "
                f"(check I1, I2, m1, m2, r1, r2, l1)")

    # Derived constants of docs/problems.md, computed once, by JointParams.
    @property
    def a(self) -> float:
        return self.joint_params().a

    @property
    def b(self) -> float:
        return self.joint_params().b

    @property
    def c(self) -> float:
        return self.joint_params().c

    @property
    def d(self) -> float:
        return self.joint_params().d

    @property
    def e(self) -> float:
        return self.joint_params().e

    @classmethod
    def from_joint_inertias(cls, J1: float, J2: float, **values) -> "ArmParams":
        """Parameters from inertias about the joints (as the double-pendulum benchmark gives them):
        I_i = J_i − m_i r_i² (this package's I1, I2 are about the centres of mass)."""
        base = {f.name: getattr(cls, f.name) for f in fields(cls)}
        base.update(values)
        I1, I2 = J1 - base["m1"] * base["r1"] ** 2, J2 - base["m2"] * base["r2"] ** 2
        for name, J, I in (("J1", J1, I1), ("J2", J2, I2)):
            if not I > 0:
                raise ValueError(f"{name} = {J!r} is not more than m r² of its link: the inertia about the "
                                 f"centre of mass would be {I:.6g}")
        return cls(**{**base, "I1": I1, "I2": I2})

    def joint_inertias(self) -> tuple[float, float]:
        """(J1, J2) = (I1 + m1 r1², I2 + m2 r2²), the inertias about the joints."""
        return self.I1 + self.m1 * self.r1**2, self.I2 + self.m2 * self.r2**2

    def joint_params(self) -> JointParams:
        """The same arm in the benchmark's parameterization (inertias about the joints)."""
        J1, J2 = self.joint_inertias()
        return JointParams(J1=J1, J2=J2, m1r1=self.m1 * self.r1, m2r2=self.m2 * self.r2, m2=self.m2, l1=self.l1,
                           g=self.g, f1=self.f1, f2=self.f2, cf1=self.cf1, cf2=self.cf2, Ir=self.Ir, gr=self.gr,
                           actuated=self.actuated)

    def vector(self) -> np.ndarray:
        """The kernels' parameter vector (12,) (:meth:`JointParams.vector`)."""
        return self.joint_params().vector()

    def to_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "ArmParams":
        """Build from a mapping; an unknown key is refused, naming it."""
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise ConfigError(f"unknown arm parameter(s) {unknown}; expected some of {sorted(names)}")
        return cls(**data)

    def with_overrides(self, assignments: list[str] | tuple[str, ...]) -> "ArmParams":
        """Apply ``["m1=2.0", ...]`` as given on a command line."""
        return dataclasses.replace(self, **_parse_assignments(assignments, {f.name for f in fields(self)}))

    @classmethod
    def load(cls, path: str | Path) -> "ArmParams":
        """Read a TOML file: the keys at top level, or in an ``[arm]`` table."""
        data = read_toml(path)
        return cls.from_dict(data.get("arm", data))

    def save(self, path: str | Path) -> None:
        from flexarm._io import write_toml

        write_toml(path, {"arm": self.to_dict()})


def read_toml(path: str | Path) -> dict:
    path = Path(path)
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"config file {str(path)!r} does not exist") from None
    except OSError as exc:
        raise ConfigError(f"config file {str(path)!r} cannot be read: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file {str(path)!r} is not valid TOML: {exc}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"config file {str(path)!r} is not a text (TOML) file") from None


def _parse_assignments(assignments, names) -> dict[str, float]:
    out = {}
    for item in assignments:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep:
            raise ConfigError(f"expected NAME=VALUE, got {item!r}")
        if key not in names:
            raise ConfigError(f"unknown parameter {key!r} in {item!r}; expected one of {sorted(names)}")
        if key in out:
            raise ConfigError(f"parameter {key!r} is given twice ({key}={out[key]:g} and {item!r})")
        try:
            out[key] = float(value)
        except ValueError:
            raise ConfigError(f"value of {key!r} must be a number, got {value!r}") from None
    return out
