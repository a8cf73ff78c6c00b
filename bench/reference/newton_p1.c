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
 * Built by the bench as a shared library (cc -O3 -march=native -shared -fPIC) and called through
 * ctypes; every array is C-contiguous double, time on the first axis: xs (T, 4), us (T-1), A (N, 4, 4),
 * B (N, 4), K (N, 4), N = T - 1. Parameters: arm = {a, b, c, d, e, f1, f2, dt}.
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

/* A_t = I + dt df/dx, B_t = dt df/du at (xs[t], us[t]), and the cost gradients q_t = Q (x_t - xr_t),
 * r_t = R (u_t - ur_t) for t < N, qT = QT (x_N - xr_N): one pass over the trajectory. */
void fx_linearize(const arm_t *p, int N, const double *xs, const double *us, const double *xr, const double *ur,
                  const double *Q, double R, const double *QT, double *A, double *B, double *q, double *r,
                  double *qT) {
    double dt = p->dt, J[10];
    for (int t = 0; t < N; t++) {
        const double *x = xs + 4 * t;
        double *At = A + 16 * t, *Bt = B + 4 * t;
        accel_jac(p, x, us[t], J);
        memset(At, 0, 16 * sizeof(double));
        At[0] = At[5] = 1.0;
        At[2] = At[7] = dt;
        for (int k = 0; k < 4; k++) {
            At[8 + k] = dt * J[k] + (k == 2);
            At[12 + k] = dt * J[5 + k] + (k == 3);
        }
        Bt[0] = Bt[1] = 0.0;
        Bt[2] = dt * J[4];
        Bt[3] = dt * J[9];
        for (int i = 0; i < 4; i++) {
            double acc = 0.0;
            for (int j = 0; j < 4; j++) acc += Q[4 * i + j] * (x[j] - xr[4 * t + j]);
            q[4 * t + i] = acc;
        }
        r[t] = R * (us[t] - ur[t]);
    }
    for (int i = 0; i < 4; i++) {
        double acc = 0.0;
        for (int j = 0; j < 4; j++) acc += QT[4 * i + j] * (xs[4 * N + j] - xr[4 * N + j]);
        qT[i] = acc;
    }
}

/* The difference Riccati sweep: P_N = QT, p_N = qT; quu = R + B'PB, Qux = B'PA, qu = r + B'p;
 * K = -Qux / quu, sigma = -qu / quu; P = Q + A'PA + Qux' K, p = q + A'p + Qux' sigma (P symmetric,
 * its upper triangle computed). Returns -1, or the stage where quu <= 0. */
int fx_backward(int N, const double *A, const double *B, const double *Q, double R, const double *QT,
                const double *q, const double *r, const double *qT, double *K, double *sig) {
    double P[16], pv[4], PA[16], PB[4], Qux[4];
    memcpy(P, QT, sizeof P);
    memcpy(pv, qT, sizeof pv);
    for (int t = N - 1; t >= 0; t--) {
        const double *At = A + 16 * t, *Bt = B + 4 * t;
        for (int i = 0; i < 4; i++) {
            double acc = 0.0;
            for (int l = 0; l < 4; l++) acc += P[4 * i + l] * Bt[l];
            PB[i] = acc;
            for (int j = 0; j < 4; j++) {
                acc = 0.0;
                for (int l = 0; l < 4; l++) acc += P[4 * i + l] * At[4 * l + j];
                PA[4 * i + j] = acc;
            }
        }
        double quu = R, qu = r[t];
        for (int l = 0; l < 4; l++) {
            quu += Bt[l] * PB[l];
            qu += Bt[l] * pv[l];
        }
        if (!(quu > 0.0)) return t;
        double inv = 1.0 / quu, s = -inv * qu;
        double *Kt = K + 4 * t;
        for (int j = 0; j < 4; j++) {
            double acc = 0.0;
            for (int l = 0; l < 4; l++) acc += Bt[l] * PA[4 * l + j];
            Qux[j] = acc;
            Kt[j] = -inv * acc;
        }
        sig[t] = s;
        double pn[4];
        for (int i = 0; i < 4; i++) {
            double acc = q[4 * t + i] + Qux[i] * s;
            for (int l = 0; l < 4; l++) acc += At[4 * l + i] * pv[l];
            pn[i] = acc;
            for (int j = i; j < 4; j++) {
                acc = Q[4 * i + j] + Qux[i] * Kt[j];
                for (int l = 0; l < 4; l++) acc += At[4 * l + i] * PA[4 * l + j];
                P[4 * i + j] = P[4 * j + i] = acc;
            }
        }
        memcpy(pv, pn, sizeof pv);
    }
    return -1;
}

/* The LQ policy forward from dx_0 = 0: du_t = K_t dx_t + sigma_t, dx_{t+1} = A_t dx_t + B_t du_t.
 * Returns sum du^2 and writes the slope sum q.dx + r.du + qT.dx_N. */
double fx_forward(int N, const double *A, const double *B, const double *K, const double *sig, const double *q,
                  const double *r, const double *qT, double *slope) {
    double dx[4] = {0.0, 0.0, 0.0, 0.0}, descent = 0.0, sl = 0.0;
    for (int t = 0; t < N; t++) {
        const double *At = A + 16 * t, *Bt = B + 4 * t, *Kt = K + 4 * t;
        double du = sig[t] + Kt[0] * dx[0] + Kt[1] * dx[1] + Kt[2] * dx[2] + Kt[3] * dx[3];
        sl += q[4 * t] * dx[0] + q[4 * t + 1] * dx[1] + q[4 * t + 2] * dx[2] + q[4 * t + 3] * dx[3] + r[t] * du;
        descent += du * du;
        double nx[4];
        for (int i = 0; i < 4; i++)
            nx[i] = At[4 * i] * dx[0] + At[4 * i + 1] * dx[1] + At[4 * i + 2] * dx[2] + At[4 * i + 3] * dx[3]
                    + Bt[i] * du;
        memcpy(dx, nx, sizeof dx);
    }
    *slope = sl + qT[0] * dx[0] + qT[1] * dx[1] + qT[2] * dx[2] + qT[3] * dx[3];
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
    double *buf = malloc(sizeof(double) * (size_t)N * 35 + sizeof(double) * 8);
    if (!buf) return 0;
    double *A = buf, *B = A + 16 * (size_t)N, *q = B + 4 * (size_t)N, *r = q + 4 * (size_t)N;
    double *K = r + N, *sig = K + 4 * (size_t)N, *xt = sig + N, *ut = xt + 4 * (size_t)T, qT[4];
    double *X = xs, *U = us;
    for (int t = 0; t < T; t++) memcpy(xt + 4 * t, xr, 4 * sizeof(double));
    for (int t = 0; t < N; t++) ut[t] = ur[0];
    memset(K, 0, sizeof(double) * 5 * (size_t)N);  /* K and sig: open loop */
    double J = fx_rollout(p, N, xt, ut, K, sig, 0.0, xr, ur, Q, R, QT, X, U);
    for (int it = 0; it < max_iter; it++) {
        double slope;
        costs[it] = J;
        fx_linearize(p, N, X, U, xr, ur, Q, R, QT, A, B, q, r, qT);
        if (fx_backward(N, A, B, Q, R, QT, q, r, qT, K, sig) >= 0) { n = -(it + 1); break; }
        if (fx_forward(N, A, B, K, sig, q, r, qT, &slope) < tol) { n = it + 1; break; }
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
