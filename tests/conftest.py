import pytest

from flexarm import ArmParams, TwoLinkArm


@pytest.fixture
def arm():
    return TwoLinkArm(ArmParams())


def random_params(rng) -> ArmParams:
    """A random valid parameter set (masses, lengths, inertias of similar scale to the report's)."""
    while True:
        l1, l2 = rng.uniform(0.2, 2.0, 2)
        try:
            return ArmParams(m1=rng.uniform(0.2, 3), m2=rng.uniform(0.2, 3), l1=l1, l2=l2,
                             r1=rng.uniform(0.1, 1) * l1, r2=rng.uniform(0.1, 1) * l2,
                             I1=rng.uniform(0.01, 0.5), I2=rng.uniform(0.01, 0.5),
                             g=9.81, f1=rng.uniform(0, 0.5), f2=rng.uniform(0, 0.5))
        except ValueError:
            continue
