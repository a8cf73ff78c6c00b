import dataclasses

import numpy as np
import pytest

from flexarm import ArmParams, TwoLinkArm, ConfigError
from flexarm.physics.params import JointParams
from conftest import random_params


def test_defaults_give_the_derived_constants_of_problems_md():
    p = ArmParams()
    assert (p.a, p.b, p.c, p.d, p.e) == pytest.approx((2.91, 0.75, 0.705, 22.0725, 7.3575), rel=1e-12)


@pytest.mark.parametrize("name,value,match", [
    ("m1", -1.0, "m1 must be > 0"), ("l2", 0.0, "l2 must be > 0"), ("I1", 0.0, "I1 must be > 0"),
    ("g", -9.81, "g must be > 0"), ("f1", -0.1, "f1 must be >= 0"), ("r1", 1.5, "r1 = 1.5 must not exceed l1"),
    ("m2", float("nan"), "m2 must be finite"), ("m1", "heavy", "m1 must be a number"),
])
def test_bad_values_are_refused_by_name(name, value, match):
    with pytest.raises(ValueError, match=match):
        ArmParams(**{name: value})


def test_mass_matrix_margin_is_positive_whenever_the_inertias_are():
    """c(a − c) − b² = I2 (I1 + m1 r1² + m2 l1²) + m2 r2² (I1 + m1 r1²): the check can only fail
    where a positivity check already has, so it guards against future parameterizations."""
    for p in (ArmParams(), ArmParams(m1=1e-6, I1=1e-9, I2=1e-9, r1=1e-6)):
        margin = p.c * (p.a - p.c) - p.b**2
        expanded = p.I2 * (p.I1 + p.m1 * p.r1**2 + p.m2 * p.l1**2) + p.m2 * p.r2**2 * (p.I1 + p.m1 * p.r1**2)
        assert margin == pytest.approx(expanded, rel=1e-9) and margin > 0


def test_params_are_immutable():
    with pytest.raises(AttributeError):
        ArmParams().m1 = 2.0


def test_toml_round_trip(tmp_path):
    p = ArmParams(m1=2.0, f2=0.0)
    p.save(tmp_path / "arm.toml")
    assert ArmParams.load(tmp_path / "arm.toml") == p


def test_unknown_toml_key_is_named(tmp_path):
    (tmp_path / "arm.toml").write_text("[arm]\nm1 = 2.0\nmass3 = 1.0\n")
    with pytest.raises(ConfigError, match="mass3"):
        ArmParams.load(tmp_path / "arm.toml")


def test_command_line_overrides():
    assert ArmParams().with_overrides(["m1=2.0", "f1 = 0"]) == ArmParams(m1=2.0, f1=0.0)
    with pytest.raises(ConfigError, match="m9"):
        ArmParams().with_overrides(["m9=1"])
    with pytest.raises(ConfigError, match="NAME=VALUE"):
        ArmParams().with_overrides(["m1"])
    with pytest.raises(ConfigError, match="must be a number"):
        ArmParams().with_overrides(["m1=abc"])


def test_vector_order():
    p = ArmParams()
    assert np.allclose(p.vector(), [p.a, p.b, p.c, p.d, p.e, p.f1, p.f2, 0.0, 0.0, 0.0, 1.0, 0.0])


def test_the_benchmark_suites_motor_terms_in_the_mass_matrix():
    """The suite's M: M00 += (gr² + 1) Ir, M01 = M10 −= gr Ir, M11 += gr² Ir; and an acrobot's actuation."""
    base = ArmParams(m1=0.5, m2=0.6, l1=0.2, l2=0.3, r1=0.2, r2=0.25, I1=0.01, I2=0.01, f1=0.0, f2=0.0)
    motor = dataclasses.replace(base, Ir=1e-4, gr=6.0, actuated=2)
    Mb, Mm = TwoLinkArm(base).mass_matrix(0.3), TwoLinkArm(motor).mass_matrix(0.3)
    assert np.allclose(Mm - Mb, [[37e-4, -6e-4], [-6e-4, 36e-4]], rtol=1e-12, atol=1e-15)
    assert motor.vector()[10:].tolist() == [0.0, 1.0]
    with pytest.raises(ValueError, match="actuated"):
        ArmParams(actuated=3)


def test_the_constants_come_from_the_benchmarks_parameterization():
    """ArmParams and the benchmark's JointParams share one algebra; it is docs/problems.md's a..e."""
    rng = np.random.default_rng(0)
    for _ in range(50):
        p = random_params(rng)
        j = p.joint_params()
        assert (j.J1, j.J2) == p.joint_inertias() and (j.m1r1, j.m2r2) == (p.m1 * p.r1, p.m2 * p.r2)
        assert np.array_equal(p.vector(), j.vector()) and (p.a, p.b, p.c, p.d, p.e) == tuple(j.vector()[:5])
        expected = [p.I1 + p.I2 + p.m1 * p.r1**2 + p.m2 * (p.l1**2 + p.r2**2), p.m2 * p.l1 * p.r2,
                    p.I2 + p.m2 * p.r2**2, p.g * (p.m1 * p.r1 + p.m2 * p.l1), p.g * p.m2 * p.r2, p.f1, p.f2]
        assert np.allclose(p.vector()[:7], expected, rtol=1e-14, atol=0)
    j = JointParams(J1=0.5, J2=0.2, m1r1=0.3, m2r2=0.25, m2=0.5, l1=1.0, g=10.0, f1=0.1, f2=0.0)
    assert np.allclose(j.vector(), [1.2, 0.25, 0.2, 8.0, 2.5, 0.1, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0], rtol=1e-15)
