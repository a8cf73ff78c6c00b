import numpy as np
import pytest

from flexarm import ArmParams, equilibrium, equilibrium_family
from flexarm.model.equilibria import named_equilibrium


@pytest.mark.parametrize("theta1", [-0.35, 0.0, 0.52, 2.0, np.pi])
@pytest.mark.parametrize("k", [0, 1, -1, 2])
def test_equilibria_are_rest_points(arm, theta1, k):
    eq = equilibrium(arm, theta1, k)
    assert np.allclose(arm.f(eq.x, eq.u), 0.0, atol=1e-12)
    assert eq.u[0] == pytest.approx(arm.params.d * np.sin(theta1))


def test_p1_endpoints_torques(arm):
    assert equilibrium(arm, np.deg2rad(-20)).u[0] == pytest.approx(-7.549239, abs=1e-6)
    assert equilibrium(arm, np.deg2rad(30)).u[0] == pytest.approx(11.03625, abs=1e-9)


def test_only_the_hanging_configuration_is_stable(arm):
    fam = equilibrium_family(arm, np.deg2rad(-20))
    assert set(fam) == {"down-down", "down-up", "up-down", "up-up"}
    assert fam["down-down"].stable
    assert not any(fam[n].stable for n in ("down-up", "up-down", "up-up"))
    assert all(e.controllable for e in fam.values())
    assert np.isclose(fam["up-up"].link2_absolute, np.pi)
    assert np.isclose(fam["down-down"].link2_absolute % (2 * np.pi), 0.0) or \
        np.isclose(fam["down-down"].link2_absolute, 2 * np.pi)


def test_named_upright():
    eq = named_equilibrium(ArmParams(), "up-up")
    assert np.allclose(eq.x, [np.pi, 0, 0, 0]) and abs(eq.u[0]) < 1e-12
    # Upright: one unstable eigenvalue pair of the inverted double pendulum is real and positive.
    assert np.max(eq.eigenvalues.real) > 1.0
    with pytest.raises(ValueError, match="unknown equilibrium 'sideways'"):
        named_equilibrium(ArmParams(), "sideways")


@pytest.mark.parametrize("theta1", [-0.35, 0.0, 0.3, np.pi - 0.2])
@pytest.mark.parametrize("k", [0, 1, -1, 2])
def test_acrobot_equilibria_are_rest_points_with_the_mass_centre_over_joint_1(theta1, k):
    """With the motor on joint 2, joint 1 is free: a rest point puts the whole arm's centre of mass on
    the vertical through joint 1, and the held torque is on joint 2."""
    from flexarm.presets import PLANTS
    from flexarm.model.arm import TwoLinkArm

    arm = TwoLinkArm(PLANTS["dp-acrobot-c1.1"].params)
    p = arm.params
    eq = equilibrium(arm, theta1, k)
    assert np.allclose(arm.f(eq.x, eq.u), 0.0, atol=1e-12)
    link2 = eq.x[0] + eq.x[1]
    assert p.d * np.sin(eq.x[0]) + p.e * np.sin(link2) == pytest.approx(0.0, abs=1e-12)
    assert np.cos(link2 - k * np.pi) > 0  # link 2 down for k even, up for k odd
    assert p.d * np.sin(1.5) > p.e  # past the last θ1 whose centre of mass link 2 can bring under joint 1
    with pytest.raises(ValueError, match="the acrobot has no equilibrium with θ1 = 1.5"):
        equilibrium(arm, 1.5)
