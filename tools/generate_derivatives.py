"""Generate ``src/flexarm/physics/_generated.py``: the arm's dynamics, forward and inverse, and the exact
derivatives of its accelerations, all from one symbolic model.

Run from the repository root with ``python tools/generate_derivatives.py``; the output is committed and
a test checks that it is up to date, so the dynamics are reproducible from the model's equations.

The model is docs/problems.md's  M(θ) θ̈ + C(θ, θ̇) + F(θ̇) + G(θ) = τ  with the derived constants
a..e, extended as the double-pendulum benchmark suite's plant is: a motor inertia on joint 1 (through
its gear, which adds h to M's last entry, the rest being in a and c), Coulomb friction
cf_i arctan(100 θ̇_i) beside the viscous f_i θ̇_i, and an actuation (act1, act2) that says which joint
the input u drives. M, C, F and G are written once (``model``); every emitted function is derived
from them:

* forward dynamics θ̈ = M⁻¹ (τ − C − F − G) with τ = [τ1, τ2] (``accel_torques``), and its case
  τ = (act1, act2) u of the actuated arm (``accel``) with its first and second derivatives;
* inverse dynamics τ = M θ̈ + C + F + G (``inverse_dynamics``), and the partial inverse that the
  swing-up reference needs: θ̈1 and τ2 given, θ̈2 and τ1 found (``partial_inverse_dynamics``).
"""
from pathlib import Path

import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.precedence import PRECEDENCE

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "src" / "flexarm" / "physics" / "_generated.py"
OUT_C = ROOT / "bench" / "reference" / "arm_generated.h"
"""The same accelerations and Jacobians in C, for the C references of bench/ (same expressions, same
common subexpressions)."""

X = sp.symbols("x1 x2 x3 x4", real=True)
U, TAU1, TAU2, QDD1, QDD2 = sp.symbols("u tau1 tau2 qdd1 qdd2", real=True)
P = sp.symbols("a b c d e f1 f2 h cf1 cf2 act1 act2", real=True)
"""The kernels' parameter vector p, in this order (flexarm.physics.params.JointParams.vector)."""


def model():
    """M (2×2), C (2,), F (2,) and G (2,) of the arm, and det M written as the report does."""
    x1, x2, x3, x4 = X
    a, b, c, d, e, f1, f2, h, cf1, cf2 = P[:10]
    M = sp.Matrix([[a + 2 * b * sp.cos(x2), c + b * sp.cos(x2)], [c + b * sp.cos(x2), c + h]])
    C = sp.Matrix([-b * sp.sin(x2) * x4 * (x4 + 2 * x3), b * sp.sin(x2) * x3**2])
    G = sp.Matrix([d * sp.sin(x1) + e * sp.sin(x1 + x2), e * sp.sin(x1 + x2)])
    F = sp.Matrix([f1 * x3 + cf1 * sp.atan(100 * x3), f2 * x4 + cf2 * sp.atan(100 * x4)])
    det = c * (a - c) - b**2 * sp.cos(x2) ** 2 + h * (a + 2 * b * sp.cos(x2))  # = det M
    return M, C, F, G, det


def forward(M, C, F, G, det):
    """θ̈ under torques (τ1, τ2), by the adjugate of M over its determinant (not simplified)."""
    adj = sp.Matrix([[M[1, 1], -M[0, 1]], [-M[1, 0], M[0, 0]]])
    return list(adj * (sp.Matrix([TAU1, TAU2]) - C - F - G) / det)


def inverse(M, C, F, G):
    """τ = M θ̈ + C + F θ̇ + G for the accelerations (qdd1, qdd2)."""
    return list(M * sp.Matrix([QDD1, QDD2]) + C + F + G)


def partial_inverse(M, C, F, G):
    """(θ̈2, τ1) from θ̈1 and τ2: the second row solved for θ̈2, then the first row evaluated."""
    tau = inverse(M, C, F, G)
    qdd2 = sp.solve(sp.Eq(tau[1], TAU2), QDD2)[0]
    return [sp.simplify(qdd2), sp.simplify(tau[0].subs(QDD2, qdd2))]


INV, R1, R2, Q1, Q2 = sp.symbols("inv r1 r2 qdd1 qdd2", real=True)


def structured_jacobian(M, C, F, G, det, tau):
    """d[θ̈1, θ̈2]/d[x1..x4, u] as M θ̈ = r(x, u) differentiates: dθ̈/dz = M⁻¹ (∂r/∂z − (∂M/∂z) θ̈), in
    terms of inv = 1/det M, r = (r1, r2) and θ̈ = (qdd1, qdd2) computed first (``emit``'s ``defs``). The numbers
    of differentiating θ̈'s closed form to round-off (1e-14 relative), in fewer operations (one division,
    no 1/det²): a P1 backward pass took ~13 % less time. Returns (the definitions of inv, r1, r2, qdd1,
    qdd2 in order, the 10 entries)."""
    adj = sp.Matrix([[M[1, 1], -M[0, 1]], [-M[1, 0], M[0, 0]]])
    r = sp.Matrix(tau) - C - F - G
    qdd = INV * (adj * sp.Matrix([R1, R2]))
    defs = [(INV, 1 / det), (R1, r[0]), (R2, r[1]), (Q1, qdd[0]), (Q2, qdd[1])]
    z = [*X, U]
    cols = [INV * (adj * (r.diff(v) - M.diff(v) * sp.Matrix([Q1, Q2]))) for v in z]
    return defs, [cols[k][i] for i in range(2) for k in range(len(z))]


def _unpack(outputs) -> str:
    """The line that reads from p the parameters ``outputs`` use (in P's order)."""
    used = set().union(*(sp.sympify(o).free_symbols for o in outputs))
    names = [(i, q) for i, q in enumerate(P) if q in used]
    return "    " + ", ".join(str(q) for _, q in names) + " = " + ", ".join(f"p[{i}]" for i, _ in names)


INLINED = ("accel", "accel_jac_smooth", "accel_and_jac_smooth")
"""The functions every step and linearization calls, inlined into their callers by numba (called, the
tuple they return goes through memory and every register is saved around the call: a P1 backward pass
took ~9 % longer)."""


def emit(name, doc, inputs, outputs, returns: bool, defs=()):
    """One numba function of the scalars ``inputs`` and the parameter vector p (``P``), computing the
    flattened ``outputs`` via common subexpressions: returned as a tuple, or written into ``out``. Outputs
    written in terms of named intermediates come with ``defs`` ((symbol, expression) in order): each
    definition is emitted by its own common subexpressions, then the outputs by theirs (the compiler merges
    what the stages share: the sines and cosines)."""
    args = ", ".join(str(s) for s in inputs) + ", p" + ("" if returns else ", out")
    inline = ", inline=\"always\"" if name in INLINED else ""
    lines = [
        f"@njit(cache=True, error_model=\"numpy\"{inline})",  # no FMA contraction: see _kernels/layout.FAST
        f"def {name}({args}):",
        f'    """{doc}"""',
        _unpack([d for _, d in defs] + list(outputs)),
    ]
    for k, group in enumerate([[d] for _, d in defs] + [outputs]):
        subs, reduced = sp.cse(group, symbols=sp.numbered_symbols(f"w{k}_" if defs else "w"))
        lines += [f"    {sym} = {sp.pycode(expr, fully_qualified_modules=False)}" for sym, expr in subs]
        if k < len(defs):
            lines.append(f"    {defs[k][0]} = {sp.pycode(reduced[0], fully_qualified_modules=False)}")
    code = [sp.pycode(expr, fully_qualified_modules=False) for expr in reduced]
    if returns:
        lines.append("    return (")
        lines += [f"        {c}," for c in code]
        lines.append("    )")
    else:
        lines += [f"    out[{i}] = {c}" for i, c in enumerate(code)]
    return "\n".join(lines) + "\n"


class _CPrinter(C99CodePrinter):
    """C99 with small integer powers written as products (pow() is a library call unless -ffast-math)."""

    def _print_Pow(self, expr):
        n = expr.exp
        if n.is_Integer and 2 <= abs(n) <= 4:
            prod = "*".join([self.parenthesize(expr.base, PRECEDENCE["Mul"])] * abs(int(n)))
            return f"({prod})" if n > 0 else f"(1.0/({prod}))"
        return super()._print_Pow(expr)


def emit_c(name, doc, inputs, outputs):
    """``emit``'s function in C: the scalars ``inputs`` and p (``P``) in, the flattened ``outputs`` into out."""
    subs, reduced = sp.cse(outputs, symbols=sp.numbered_symbols("w"))
    printer = _CPrinter()
    used = set().union(*(sp.sympify(o).free_symbols for o in outputs))
    args = ", ".join(f"double {s}" for s in inputs)
    lines = [f"/* {doc} */", f"static inline void {name}({args}, const double *p, double *out) {{"]
    lines += [f"    const double {q} = p[{i}];" for i, q in enumerate(P) if q in used]
    lines += [f"    const double {sym} = {printer.doprint(expr)};" for sym, expr in subs]
    lines += [f"    out[{i}] = {printer.doprint(expr)};" for i, expr in enumerate(reduced)]
    return "\n".join(lines) + "\n}\n"


def main_c(qdd_step, jac_smooth):
    """The text of OUT_C from the accelerations without Coulomb friction and their Jacobian."""
    z = [*X, U]
    header = ("/* Generated by tools/generate_derivatives.py from the model of docs/problems.md. Do not edit.\n"
              " * The arm's accelerations without Coulomb friction and their Jacobian, as src/flexarm/physics/\n"
              " * _generated.py has them, for the C references of bench/reference/. p is the kernels' parameter\n"
              " * vector [a, b, c, d, e, f1, f2, h, cf1, cf2, act1, act2]. */\n#include <math.h>\n\n")
    return header + "\n".join([
        emit_c("accel", "(qdd1, qdd2) into out[0..1], the input u on the actuated joint.", z, qdd_step),
        emit_c("accel_and_jac_smooth", "accel into out[0..1] and d(qdd1, qdd2)/d(x1..x4, u) row-major into "
               "out[2..11].", z, qdd_step + jac_smooth)])


def main():
    """The texts of OUT (Python) and OUT_C."""
    M, C, F, G, det = model()
    qdd_any = forward(M, C, F, G, det)
    qdd_tau = [sp.simplify(q) for q in qdd_any]
    act1, act2 = P[10:]
    qdd = [sp.simplify(q.subs({TAU1: act1 * U, TAU2: act2 * U})) for q in qdd_any]
    # accel leaves out Coulomb friction: its arctans are a step's costliest operation, and most arms have
    # none. The kernels take accel_torques, which has everything, for an arm with Coulomb friction.
    cf1, cf2 = P[8:10]
    qdd_step = [sp.simplify(q.subs({cf1: 0, cf2: 0})) for q in qdd]
    z = [*X, U]
    jac = [sp.diff(q, v) for q in qdd for v in z]
    jac_smooth = [sp.diff(q, v) for q in qdd_step for v in z]
    hess = [sp.diff(q, v, w) for q in qdd for v in z for w in z]
    defs, jac_structured = structured_jacobian(M, C, F.subs({cf1: 0, cf2: 0}), G, det, (act1 * U, act2 * U))
    header = (
        '"""Generated by tools/generate_derivatives.py from the model of docs/problems.md. Do not edit.\n\n'
        "Each function takes scalars, the state x1..x4 = (θ1, θ2, θ̇1, θ̇2) first, and\n"
        "p = [a, b, c, d, e, f1, f2, h, cf1, cf2, act1, act2]: accel(x, u) returns (θ̈1, θ̈2) with the input\n"
        "u [N m] driving the joints by (act1, act2), without Coulomb friction (accel_torques has it);\n"
        "accel_jac returns "
"d[θ̈1, θ̈2]/d[x1..x4, u] row-major (2×5, 10 values); accel_and_jac_smooth both\n"
        "at once (without Coulomb friction); accel_hess writes the\n"
        "second derivatives (2×5×5, row-major) into out (50,). accel_torques(x, τ1, τ2) returns (θ̈1, θ̈2)\n"
        "under torques on both joints [N m]; inverse_dynamics(x, θ̈1, θ̈2) returns the torques (τ1, τ2) [N m]\n"
        "that give those accelerations [rad/s²]; partial_inverse_dynamics(x, θ̈1, τ2) returns (θ̈2, τ1);\n"
        "lagrange_terms(x) returns M (m11, m12, m22) [kg m²], C (2), F (2) and G (2) [N m], the terms of the\n"
        "Euler-Lagrange equation that TwoLinkArm shows.\n"
        '"""\n'
        "from math import atan, cos, sin\n\nfrom numba import njit\n\n\n"

    )
    body = "\n\n".join(
        [
            emit("accel", "Angular accelerations (θ̈1, θ̈2) with the input u on the actuated joint, for an arm "
                 "without Coulomb friction (cf1 = cf2 = 0; accel_torques has it).", [*X, U], qdd_step, True),
            emit("accel_jac", "Jacobian of the accelerations w.r.t. (x, u), 2×5 flattened.", z, jac, True),
            emit("accel_jac_smooth", "accel_jac without Coulomb friction (cf1 = cf2 = 0: no arctans), in the "
                 "structured form of structured_jacobian.", z, jac_structured, True, defs),
            emit("accel_and_jac_smooth", "accel and its Jacobian at once (12 values; the Jacobian in the closed "
                 "form, accel_jac_smooth's to round-off), their common terms (the sines and cosines) computed once: "
                 "an RK4 stage's linearization needs both.", z,
                 qdd_step + jac_smooth, True),
            emit("accel_hess", "Hessians of the accelerations w.r.t. (x, u), 2×5×5 flattened.", z, hess, False),
            emit("accel_torques", "Angular accelerations (θ̈1, θ̈2) with the torques tau1, tau2 on joints 1, 2.",
                 [*X, TAU1, TAU2], qdd_tau, True),
            emit("inverse_dynamics",
                 "Torques (τ1, τ2) giving the accelerations (qdd1, qdd2): M θ̈ + C + F θ̇ + G.",
                 [*X, QDD1, QDD2], inverse(M, C, F, G), True),
            emit("lagrange_terms", "M (m11, m12, m22), C (2), F (2), G (2): the terms of the Euler-Lagrange equation.",
                 list(X), [M[0, 0], M[0, 1], M[1, 1], *C, *F, *G], True),
            emit("partial_inverse_dynamics",
                 "(θ̈2, τ1) given θ̈1 = qdd1 and the joint-2 torque tau2: row 2 solved for θ̈2, then row 1.",
                 [*X, QDD1, TAU2], partial_inverse(M, C, F, G), True),
        ]
    )
    return header + body, main_c(qdd_step, jac_smooth)


if __name__ == "__main__":
    python, c = main()
    OUT.write_text(python)
    OUT_C.write_text(c)
    print(f"wrote {OUT} and {OUT_C}")
