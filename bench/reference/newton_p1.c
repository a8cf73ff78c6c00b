/* A C reference of flexarm's regularized Newton method on P1 (docs/problems.md), for bench/bench_newton.py.
 *
 * The same iteration as flexarm.ocp.newton.solve_newton with the report's options, written the way a
 * tight C program would, to say what the hardware allows: forward-Euler dynamics of the two-link arm
 * (torque on joint 1, viscous friction), the tracking cost, a Gauss-Newton LQ step by the difference
 * Riccati equation (the cost's Hessian only), the closed-loop update
 *     u+_t = u_t + g sigma_t + K_t (x+_t - x_t),  x+_{t+1} = x+_t + dt f(x+_t, u+_t),  x+_0 = x_0,
 * Armijo backtracking from g = 1 by beta until J(g) <= J + c g slope, slope = sum q.dx + r.du + qT.dxN,
 * and the stop sum_t du_t^2 < tol. No torque bound, no damping: P1 needs neither.
 *
 * Tight where the iteration allows: the linearization and the cost gradients are taken inside the backward
 * pass (one walk, P and p in registers, the 4 x 4 stage unrolled), the Euler Jacobian's constant rows are
 * folded into the products rather than multiplied (10 numbers a stage are stored for the forward pass, not
 * 20), and the accepted trial's arrays are swapped in, not copied.
 *
 * Built by the bench as a shared library (cc -O3 -march=native, with and without -ffast-math) and called
 * through ctypes; every array is C-contiguous double, time on the first axis: xs (T, 4), us (T-1),
 * J (N, 10), K (N, 4), N = T - 1. Parameters: arm = {a, b, c, d, e, f1, f2, dt}.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct { double a, b, c, d, e, f1, f2, dt; } arm_t;

/* qdd = M(th2)^-1 r(x, u): M = [[a + 2b c2, c + b c2], [c + b c2, c]],
 * r = [u + b s2 w2 (w2 + 2 w1) - f1 w1 - d sin th1 - e sin(th1 + th2), -b s2 w1^2 - f2 w2 - e sin(th1 + th2)]. */
static inline void accel(const arm_t *p, const double *x, double u, double *qdd1, double *qdd2) {
    double c2 = cos(x[1]), s2 = sin(x[1]), s12 = sin(x[0] + x[1]);
    double m11 = p->a + 2.0 * p->b * c2, m12 = p->c + p->b * c2, m22 = p->c;
    double r1 = u + p->b * s2 * x[3] * (x[3] + 2.0 * x[2]) - p->f1 * x[2] - p->d * sin(x[0]) - p->e * s12;
    double r2 = -p->b * s2 * x[2] * x[2] - p->f2 * x[3] - p->e * s12;
    double inv = 1.0 / (m11 * m22 - m12 * m12);
    *qdd1 = inv * (m22 * r1 - m12 * r2);
    *qdd2 = inv * (m11 * r2 - m12 * r1);
}

/* d qdd / d(x, u) into J (2 x 5, row-major), from M qdd = r: M dqdd = dr - dM qdd (M depends on th2 only). */
static inline void accel_jac(const arm_t *p, const double *x, double u, double *J) {
    double c1 = cos(x[0]), s1 = sin(x[0]), c2 = cos(x[1]), s2 = sin(x[1]);
    double c12 = cos(x[0] + x[1]), s12 = sin(x[0] + x[1]);
    double b = p->b, w1 = x[2], w2 = x[3];
    double m11 = p->a + 2.0 * b * c2, m12 = p->c + b * c2, m22 = p->c;
    double inv = 1.0 / (m11 * m22 - m12 * m12);
    double r1 = u + b * s2 * w2 * (w2 + 2.0 * w1) - p->f1 * w1 - p->d * s1 - p->e * s12;
    double r2 = -b * s2 * w1 * w1 - p->f2 * w2 - p->e * s12;
    double q1 = inv * (m22 * r1 - m12 * r2), q2 = inv * (m11 * r2 - m12 * r1);
    /* columns of dr - dM qdd: th1, th2, w1, w2, u */
    double d1[5] = {-p->d * c1 - p->e * c12, b * c2 * w2 * (w2 + 2.0 * w1) - p->e * c12 + b * s2 * (2.0 * q1 + q2),
                    2.0 * b * s2 * w2 - p->f1, 2.0 * b * s2 * (w1 + w2), 1.0};
    double d2[5] = {-p->e * c12, -b * c2 * w1 * w1 - p->e * c12 + b * s2 * q1, -2.0 * b * s2 * w1, -p->f2, 0.0};
    for (int k = 0; k < 5; k++) {
        J[k] = inv * (m22 * d1[k] - m12 * d2[k]);
        J[5 + k] = inv * (m11 * d2[k] - m12 * d1[k]);
    }
}

/* The Euler step's Jacobian rows that are not constant: A = [[1, 0, dt, 0], [0, 1, 0, dt], a2, a3], B = [0, 0, b2, b3],
 * stored per stage as J = (a20, a21, a22, a23, b2, a30, a31, a32, a33, b3). */
enum { NJ = 10 };

/* The backward pass in one walk from the last stage: at each stage the Euler Jacobian (its 10 varying entries,
 * into J), the cost gradients q_t = Q (x_t - xr_t), r_t = R (u_t - ur_t) (into q, r; qT = QT (x_N - xr_N)) and
 * the difference Riccati update, P (its 10 distinct entries) and p in registers, A's constant rows folded into
 * the products: quu = R + B'PB, Qux = B'PA, qu = r + B'p; K = -Qux / quu, sigma = -qu / quu;
 * P = Q + A'PA + Qux' K, p = q + A'p + Qux' sigma. Returns -1, or the stage where quu <= 0. */
int fx_backward(const arm_t *p, int N, const double *xs, const double *us, const double *xr, const double *ur,
                const double *Q, double R, const double *QT, double *Jst, double *q, double *r, double *qT,
                double *K, double *sig) {
    const double dt = p->dt;
    const double q00 = Q[0], q01 = Q[1], q02 = Q[2], q03 = Q[3], q11 = Q[5], q12 = Q[6], q13 = Q[7], q22 = Q[10],
                 q23 = Q[11], q33 = Q[15];
    const double *xN = xs + 4 * N, *xrN = xr + 4 * N;
    for (int i = 0; i < 4; i++) {
        double acc = 0.0;
        for (int j = 0; j < 4; j++) acc += QT[4 * i + j] * (xN[j] - xrN[j]);
        qT[i] = acc;
    }
    double p00 = QT[0], p01 = QT[1], p02 = QT[2], p03 = QT[3], p11 = QT[5], p12 = QT[6], p13 = QT[7], p22 = QT[10],
           p23 = QT[11], p33 = QT[15];
    double v0 = qT[0], v1 = qT[1], v2 = qT[2], v3 = qT[3];
    for (int t = N - 1; t >= 0; t--) {
        const double *x = xs + 4 * t, *xrt = xr + 4 * t;
        double J[10];
        accel_jac(p, x, us[t], J);
        const double a20 = dt * J[0], a21 = dt * J[1], a22 = 1.0 + dt * J[2], a23 = dt * J[3], b2 = dt * J[4];
        const double a30 = dt * J[5], a31 = dt * J[6], a32 = dt * J[7], a33 = 1.0 + dt * J[8], b3 = dt * J[9];
        double *Jt = Jst + NJ * t;
        Jt[0] = a20, Jt[1] = a21, Jt[2] = a22, Jt[3] = a23, Jt[4] = b2;
        Jt[5] = a30, Jt[6] = a31, Jt[7] = a32, Jt[8] = a33, Jt[9] = b3;
        const double e0 = x[0] - xrt[0], e1 = x[1] - xrt[1], e2 = x[2] - xrt[2], e3 = x[3] - xrt[3];
        const double g0 = q00 * e0 + q01 * e1 + q02 * e2 + q03 * e3, g1 = q01 * e0 + q11 * e1 + q12 * e2 + q13 * e3;
        const double g2 = q02 * e0 + q12 * e1 + q22 * e2 + q23 * e3, g3 = q03 * e0 + q13 * e1 + q23 * e2 + q33 * e3;
        const double gu = R * (us[t] - ur[t]);
        q[4 * t] = g0, q[4 * t + 1] = g1, q[4 * t + 2] = g2, q[4 * t + 3] = g3;
        r[t] = gu;
        /* PA = P A (A's rows 0, 1 are constant; PA[1][0] is not needed), PB = P B (B's rows 0, 1 are zero) */
        const double pa00 = p00 + p02 * a20 + p03 * a30, pa01 = p01 + p02 * a21 + p03 * a31;
        const double pa02 = p00 * dt + p02 * a22 + p03 * a32, pa03 = p01 * dt + p02 * a23 + p03 * a33;
        const double pa11 = p11 + p12 * a21 + p13 * a31;
        const double pa12 = p01 * dt + p12 * a22 + p13 * a32, pa13 = p11 * dt + p12 * a23 + p13 * a33;
        const double pa20 = p02 + p22 * a20 + p23 * a30, pa21 = p12 + p22 * a21 + p23 * a31;
        const double pa22 = p02 * dt + p22 * a22 + p23 * a32, pa23 = p12 * dt + p22 * a23 + p23 * a33;
        const double pa30 = p03 + p23 * a20 + p33 * a30, pa31 = p13 + p23 * a21 + p33 * a31;
        const double pa32 = p03 * dt + p23 * a22 + p33 * a32, pa33 = p13 * dt + p23 * a23 + p33 * a33;
        const double pb2 = p22 * b2 + p23 * b3, pb3 = p23 * b2 + p33 * b3;
        const double quu = R + b2 * pb2 + b3 * pb3, qu = gu + b2 * v2 + b3 * v3;
        if (!(quu > 0.0)) return t;
        const double inv = 1.0 / quu, s = -inv * qu;
        const double x0 = b2 * pa20 + b3 * pa30, x1 = b2 * pa21 + b3 * pa31, x2 = b2 * pa22 + b3 * pa32,
                     x3 = b2 * pa23 + b3 * pa33;
        const double k0 = -inv * x0, k1 = -inv * x1, k2 = -inv * x2, k3 = -inv * x3;
        double *Kt = K + 4 * t;
        Kt[0] = k0, Kt[1] = k1, Kt[2] = k2, Kt[3] = k3;
        sig[t] = s;
        /* P = Q + Qux' K + A'PA, p = q + Qux' s + A'p, A' folded as PA was */
        p00 = q00 + x0 * k0 + pa00 + a20 * pa20 + a30 * pa30;
        p01 = q01 + x0 * k1 + pa01 + a20 * pa21 + a30 * pa31;
        p02 = q02 + x0 * k2 + pa02 + a20 * pa22 + a30 * pa32;
        p03 = q03 + x0 * k3 + pa03 + a20 * pa23 + a30 * pa33;
        p11 = q11 + x1 * k1 + pa11 + a21 * pa21 + a31 * pa31;
        p12 = q12 + x1 * k2 + pa12 + a21 * pa22 + a31 * pa32;
        p13 = q13 + x1 * k3 + pa13 + a21 * pa23 + a31 * pa33;
        p22 = q22 + x2 * k2 + dt * pa02 + a22 * pa22 + a32 * pa32;
        p23 = q23 + x2 * k3 + dt * pa03 + a22 * pa23 + a32 * pa33;
        p33 = q33 + x3 * k3 + dt * pa13 + a23 * pa23 + a33 * pa33;
        const double w0 = g0 + x0 * s + v0 + a20 * v2 + a30 * v3, w1 = g1 + x1 * s + v1 + a21 * v2 + a31 * v3;
        const double w2 = g2 + x2 * s + dt * v0 + a22 * v2 + a32 * v3, w3 = g3 + x3 * s + dt * v1 + a23 * v2 + a33 * v3;
        v0 = w0, v1 = w1, v2 = w2, v3 = w3;
    }
    return -1;
}

/* The LQ policy forward from dx_0 = 0: du_t = K_t dx_t + sigma_t, dx_{t+1} = A_t dx_t + B_t du_t (A, B from J).
 * Returns sum du^2 and writes the slope sum q.dx + r.du + qT.dx_N. */
double fx_forward(int N, double dt, const double *Jst, const double *K, const double *sig, const double *q,
                  const double *r, const double *qT, double *slope) {
    double d0 = 0.0, d1 = 0.0, d2 = 0.0, d3 = 0.0, descent = 0.0, sl = 0.0;
    for (int t = 0; t < N; t++) {
        const double *Jt = Jst + NJ * t, *Kt = K + 4 * t, *qt = q + 4 * t;
        const double du = sig[t] + Kt[0] * d0 + Kt[1] * d1 + Kt[2] * d2 + Kt[3] * d3;
        sl += qt[0] * d0 + qt[1] * d1 + qt[2] * d2 + qt[3] * d3 + r[t] * du;
        descent += du * du;
        const double n2 = Jt[0] * d0 + Jt[1] * d1 + Jt[2] * d2 + Jt[3] * d3 + Jt[4] * du;
        const double n3 = Jt[5] * d0 + Jt[6] * d1 + Jt[7] * d2 + Jt[8] * d3 + Jt[9] * du;
        d0 += dt * d2;
        d1 += dt * d3;
        d2 = n2;
        d3 = n3;
    }
    *slope = sl + qT[0] * d0 + qT[1] * d1 + qT[2] * d2 + qT[3] * d3;
    return descent;
}

/* The closed-loop update with step g into xs_new, us_new, and its cost J (INFINITY if the state blows up). */
double fx_rollout(const arm_t *p, int N, const double *xs, const double *us, const double *K, const double *sig,
                  double g, const double *xr, const double *ur, const double *Q, double R, const double *QT,
                  double *xs_new, double *us_new) {
    double x[4] = {xs[0], xs[1], xs[2], xs[3]}, J = 0.0, dt = p->dt;
    memcpy(xs_new, x, sizeof x);
    for (int t = 0; t < N; t++) {
        const double *xt = xs + 4 * t, *Kt = K + 4 * t, *xrt = xr + 4 * t;
        double u = us[t] + g * sig[t] + Kt[0] * (x[0] - xt[0]) + Kt[1] * (x[1] - xt[1]) + Kt[2] * (x[2] - xt[2])
                   + Kt[3] * (x[3] - xt[3]);
        double e[4] = {x[0] - xrt[0], x[1] - xrt[1], x[2] - xrt[2], x[3] - xrt[3]}, du = u - ur[t];
        double acc = R * du * du;
        for (int i = 0; i < 4; i++)
            acc += e[i] * (Q[4 * i] * e[0] + Q[4 * i + 1] * e[1] + Q[4 * i + 2] * e[2] + Q[4 * i + 3] * e[3]);
        J += 0.5 * acc;
        us_new[t] = u;
        double a1, a2;
        accel(p, x, u, &a1, &a2);
        x[0] += dt * x[2];
        x[1] += dt * x[3];
        x[2] += dt * a1;
        x[3] += dt * a2;
        memcpy(xs_new + 4 * (t + 1), x, sizeof x);
        if (!isfinite(x[0] + x[1] + x[2] + x[3])) return INFINITY;
    }
    const double *xrN = xr + 4 * N;
    double e[4] = {x[0] - xrN[0], x[1] - xrN[1], x[2] - xrN[2], x[3] - xrN[3]};
    for (int i = 0; i < 4; i++)
        J += 0.5 * e[i] * (QT[4 * i] * e[0] + QT[4 * i + 1] * e[1] + QT[4 * i + 2] * e[2] + QT[4 * i + 3] * e[3]);
    return J;
}

/* The whole solve from the held first reference sample (xs_t = xr_0, us_t = ur_0, rolled out open loop).
 * Writes the solution into xs (T, 4), us (T-1) and the cost at each direction's iterate into costs
 * (max_iter). Returns the number of directions computed (the last met the tolerance), or minus it when
 * the line search or the LQ step failed, or when max_iter directions did not converge. */
int fx_solve(const arm_t *p, int T, const double *xr, const double *ur, const double *Q, double R, const double *QT,
             double tol, double beta, double c, int max_iter, int max_trials, double *xs, double *us,
             double *costs) {
    int N = T - 1, n = -max_iter;
    double *buf = malloc(sizeof(double) * (size_t)N * (NJ + 19) + sizeof(double) * 8);
    if (!buf) return 0;
    double *Jac = buf, *q = Jac + NJ * (size_t)N, *r = q + 4 * (size_t)N;
    double *K = r + N, *sig = K + 4 * (size_t)N, *xt = sig + N, *ut = xt + 4 * (size_t)T, qT[4];
    double *X = xs, *U = us;
    for (int t = 0; t < T; t++) memcpy(xt + 4 * t, xr, 4 * sizeof(double));
    for (int t = 0; t < N; t++) ut[t] = ur[0];
    memset(K, 0, sizeof(double) * 5 * (size_t)N);  /* K and sig: open loop */
    double J = fx_rollout(p, N, xt, ut, K, sig, 0.0, xr, ur, Q, R, QT, X, U);
    for (int it = 0; it < max_iter; it++) {
        double slope;
        costs[it] = J;
        if (fx_backward(p, N, X, U, xr, ur, Q, R, QT, Jac, q, r, qT, K, sig) >= 0) { n = -(it + 1); break; }
        if (fx_forward(N, p->dt, Jac, K, sig, q, r, qT, &slope) < tol) { n = it + 1; break; }
        double g = 1.0, Jt = INFINITY;
        int ok = 0;
        for (int k = 0; k < max_trials && slope < 0.0; k++, g *= beta) {
            Jt = fx_rollout(p, N, X, U, K, sig, g, xr, ur, Q, R, QT, xt, ut);
            if (Jt <= J + c * g * slope) { ok = 1; break; }
        }
        if (!ok) { n = -(it + 1); break; }
        double *s = X; X = xt; xt = s;
        s = U; U = ut; ut = s;
        J = Jt;
    }
    if (X != xs) {  /* the solution sits in the scratch arrays: copy it out */
        memcpy(xs, X, sizeof(double) * 4 * (size_t)T);
        memcpy(us, U, sizeof(double) * (size_t)N);
    }
    free(buf);
    return n;
}
