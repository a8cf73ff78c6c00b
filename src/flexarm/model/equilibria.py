"""Equilibria of the arm (report §2.1): θ̇ = 0 and G(θ) = the input's torques, with
G = [d sin θ1 + e sin(θ1 + θ2), e sin(θ1 + θ2)].

Pendubot (input on joint 1): G = [u, 0]ᵀ; the second row forces sin(θ1 + θ2) = 0 (link 2 vertical), the
first gives the holding torque u_E = d sin θ1, so θ1 + θ2 = kπ.
Acrobot (input on joint 2): G = [0, u]ᵀ; joint 1 is free, so the first row puts the arm's centre of
mass on the vertical through it: sin(θ1 + θ2) = −(d/e) sin θ1, and u_E = e sin(θ1 + θ2) = −d sin θ1.
Such a θ1 exists only where (d/e) |sin θ1| ≤ 1.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from flexarm.model.arm import TwoLinkArm
from flexarm.physics.params import ArmParams

NAMED = {  # (θ1, absolute angle of link 2), "down" meaning hanging
    "down-down": (0.0, 0.0),
    "down-up": (0.0, np.pi),
    "up-down": (np.pi, 0.0),
    "up-up": (np.pi, np.pi),
}


@dataclass(frozen=True)
class Equilibrium:
    """An equilibrium with its continuous linearization ẋ ≈ A (x − x_E) + B (u − u_E).

    Attributes
    ----------
    x : (4,) ndarray
        State [rad, rad, rad/s, rad/s].
    u : (1,) ndarray
        Holding torque [N m].
    A, B : (4, 4), (4, 1) ndarray
        Continuous-time Jacobians.
    eigenvalues : (4,) ndarray
        Of A.
    stable : bool
        All eigenvalues in the open left half-plane.
    controllable : bool
        The controllability matrix [B, AB, A²B, A³B] has full rank.
    controllability_margin : float
        Its smallest over largest singular value.
    """

    x: np.ndarray
    u: np.ndarray
    A: np.ndarray
    B: np.ndarray
    eigenvalues: np.ndarray
    stable: bool
    controllable: bool
    controllability_margin: float

    @property
    def link2_absolute(self) -> float:
        """θ1 + θ2 wrapped to [0, 2π): 0 when link 2 hangs down, π when it points up."""
        return float(np.mod(self.x[0] + self.x[1], 2 * np.pi))


def _wrap(angle: float) -> float:
    """Into (−π, π]."""
    w = float(np.mod(angle + np.pi, 2 * np.pi) - np.pi)
    return np.pi if np.isclose(w, -np.pi) else w


def equilibrium(params: ArmParams | TwoLinkArm, theta1: float, k: int = 0) -> Equilibrium:
    """The equilibrium with θ1 given [rad] and link 2 down (k even) or up (k odd): θ1 + θ2 = kπ for the
    pendubot, kπ + (−1)ᵏ arcsin(−(d/e) sin θ1) for the acrobot (see the module's doc).

    Parameters
    ----------
    params : ArmParams or TwoLinkArm
        The arm.
    theta1 : float
        Angle of link 1 from the downward vertical [rad].
    k : int
        θ1 + θ2 = kπ.

    Returns
    -------
    Equilibrium
        The state, the holding torque u_E [N m] (on the actuated joint) and the continuous
        linearization there.

    Raises
    ------
    ValueError
        If θ1 is not finite, k is not an integer, or (an acrobot) no equilibrium has this θ1.
    """
    arm = params if isinstance(params, TwoLinkArm) else TwoLinkArm(params)
    if not np.isfinite(theta1):
        raise ValueError(f"theta1 must be finite, got {theta1!r}")
    if int(k) != k:
        raise ValueError(f"k must be an integer, got {k!r}")
    p = arm.params
    if p.actuated == 1:
        link2 = k * np.pi
        u = np.array([p.d * np.sin(theta1)])
    else:
        s = -p.d / p.e * np.sin(theta1)
        if abs(s) > 1.0:
            raise ValueError(f"the acrobot has no equilibrium with θ1 = {theta1:.6g} rad ({np.rad2deg(theta1):.6g}°): "
                             "its motor on joint 2 cannot put the centre of mass under or over joint 1 (needs "
                             f"|sin θ1| ≤ e/d = {p.e / p.d:.4g})")
        link2 = k * np.pi + (-1) ** (int(k) % 2) * np.arcsin(s)
        u = np.array([p.e * s])
    x = np.array([theta1, link2 - theta1, 0.0, 0.0])
    A, B = arm.jacobians(x, u)
    eig = np.linalg.eigvals(A)
    ctrb = np.hstack([np.linalg.matrix_power(A, i) @ B for i in range(4)])
    sv = np.linalg.svd(ctrb, compute_uv=False)
    margin = float(sv[-1] / sv[0])
    return Equilibrium(x=x, u=u, A=A, B=B, eigenvalues=eig, stable=bool(np.all(eig.real < 0)),
                       controllable=bool(margin > 1e-10), controllability_margin=margin)


def named_equilibrium(params: ArmParams | TwoLinkArm, name: str) -> Equilibrium:
    """One of 'down-down', 'down-up', 'up-down', 'up-up' (link 1 first, then link 2 in absolute terms).

    Raises
    ------
    ValueError
        If ``name`` is not one of these.
    """
    if name not in NAMED:
        raise ValueError(f"unknown equilibrium {name!r}; expected one of {sorted(NAMED)}")
    theta1, link2 = NAMED[name]
    return equilibrium(params, theta1, k=int(round(link2 / np.pi)))


def equilibrium_family(params: ArmParams | TwoLinkArm, theta1: float) -> dict[str, Equilibrium]:
    """The four equilibria near θ1 [rad]: link 1 at θ1 or θ1 + π, link 2 hanging or upright.

    Keys follow the named configurations ('down-down' is link 1 at θ1 with link 2 hanging); both
    angles are wrapped into (−π, π].
    """
    out = {}
    for name, (shift, link2) in NAMED.items():
        th1 = _wrap(theta1 + shift)
        th2 = _wrap(link2 - th1)
        k = int(round((th1 + th2) / np.pi))
        eq = equilibrium(params, th1, k)
        out[name] = replace(eq, x=np.array([eq.x[0], _wrap(eq.x[1]), 0.0, 0.0]))  # an acrobot's θ2 is not th2
    return out
