"""The continuous model against the report's expanded equations, and its derivatives against numerics."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from flexarm import ArmParams, ShapeError, TwoLinkArm
from conftest import random_params

states = st.lists(st.floats(-10, 10), min_size=4, max_size=4).map(np.array)
inputs = st.floats(-50, 50)


def report_xdot(p: ArmParams, x, u):
    """The report's §1.2 expressions for ẋ3 and ẋ4, typed in as printed."""
    a, b, c, d, e, f1, f2 = p.a, p.b, p.c, p.d, p.e, p.f1, p.f2
    x1, x2, x3, x4 = x
    den = c * (a - c) - b**2 * np.cos(x2) ** 2
    r1 = -b * x4 * np.sin(x2) * (x4 + 2 * x3) + f1 * x3 + d * np.sin(x1) + e * np.sin(x1 + x2) - u
    r2 = b * np.sin(x2) * x3**2 + f2 * x4 + e * np.sin(x1 + x2)
    dx3 = -c / den * r1 + (c + b * np.cos(x2)) / den * r2
    dx4 = (c + b * np.cos(x2)) / den * r1 - (a + 2 * b * np.cos(x2)) / den * r2
    return np.array([x3, x4, dx3, dx4])


@settings(max_examples=200, deadline=None)
@given(states, inputs)
def test_f_matches_the_reports_expanded_expressions(x, u):
    p = ArmParams()
    assert np.allclose(TwoLinkArm(p).f(x, u), report_xdot(p, x, u), rtol=1e-12, atol=1e-10)


def test_f_solves_the_euler_lagrange_equation(arm):
    rng = np.random.default_rng(0)
    for _ in range(50):
        x, u = rng.uniform(-3, 3, 4), rng.uniform(-10, 10)
        qdd = arm.f(x, u)[2:]
        lhs = arm.mass_matrix(x[1]) @ qdd + arm.coriolis(x) + arm.friction(x) + arm.gravity(x[:2])
        assert np.allclose(lhs, [u, 0.0], atol=1e-10)


def _fd_jac(fun, z, eps=1e-6):
    return np.stack([(fun(z + eps * e) - fun(z - eps * e)) / (2 * eps) for e in np.eye(len(z))], axis=-1)


def test_jacobians_and_hessians_match_finite_differences_for_random_parameter_sets():
    rng = np.random.default_rng(1)
    for _ in range(40):
        arm = TwoLinkArm(random_params(rng, benchmark_terms=bool(rng.integers(2))))
        z = np.r_[rng.uniform(-np.pi, np.pi, 2), rng.uniform(-5, 5, 2), rng.uniform(-20, 20)]
        A, B = arm.jacobians(z[:4], z[4])
        J_fd = _fd_jac(lambda w: arm.f(w[:4], w[4]), z)
        assert np.allclose(np.hstack([A, B]), J_fd, rtol=1e-6, atol=1e-6)
        H_fd = _fd_jac(lambda w: np.hstack(arm.jacobians(w[:4], w[4])), z)
        H = arm.hessian(z[:4], z[4])
        assert np.allclose(H, H_fd, rtol=1e-5, atol=1e-5)
        assert np.allclose(H, H.transpose(0, 2, 1))


def test_power_balance_friction_never_adds_energy(arm):
    """dE/dt along f equals u θ̇1 − f1 θ̇1² − f2 θ̇2² (≤ 0 with u = 0)."""
    rng = np.random.default_rng(2)
    for _ in range(50):
        x = rng.uniform(-4, 4, 4)
        eps = 1e-6
        grad = np.array([(arm.energy(x + eps * e) - arm.energy(x - eps * e)) / (2 * eps) for e in np.eye(4)])
        dE = grad @ arm.f(x, 0.0)
        p = arm.params
        assert dE == pytest.approx(-p.f1 * x[2] ** 2 - p.f2 * x[3] ** 2, abs=1e-6)
        assert dE <= 1e-9


def test_bad_state_and_input_are_named(arm):
    with pytest.raises(ShapeError, match=r"shape \(4,\)"):
        arm.f([0, 0, 0], 0.0)
    with pytest.raises(ShapeError, match="finite"):
        arm.f([0, np.nan, 0, 0], 0.0)
    with pytest.raises(ShapeError, match="u must be"):
        arm.f([0, 0, 0, 0], [1.0, 2.0])
    with pytest.raises(ShapeError, match="u must be finite"):
        arm.f([0, 0, 0, 0], np.inf)


def test_kinematics_hanging_and_upright(arm):
    elbow, tip = arm.joint_positions(np.array([0.0, 0.0, 0, 0]))
    assert np.allclose(tip, [0, -2.0])
    elbow, tip = arm.joint_positions(np.array([np.pi, 0.0, 0, 0]))
    assert np.allclose(tip, [0, 2.0])


@pytest.mark.slow  # sympy regenerates every expression: half a minute
def test_generated_derivatives_are_up_to_date():
    """Regenerating from the symbolic model reproduces the committed files exactly (the kernels' and the C
    references')."""
    import importlib.util
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    spec = importlib.util.spec_from_file_location("gen", root / "tools" / "generate_derivatives.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    python, c = gen.main()
    assert python == (root / "src" / "flexarm" / "physics" / "_generated.py").read_text()
    assert c == (root / "bench" / "reference" / "arm_generated.h").read_text()
