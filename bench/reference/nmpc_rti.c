/* A C reference of flexarm's swing-up NMPC call (flexarm._kernels.nmpc.nmpc_control), for bench/bench_nmpc.py.
 *
 * The same work as the compiled law, written the way a careful C programmer would: on the window of N stages
 * of m samples (xw, uw, Kw), from the measured y:
 *   - on a run's first call, the plan's window is kept only if y is within 0.1 of the plan's start (else the
 *     top's: upright at rest under the top's LQR);
 *   - the window's angles are moved into the turn the arm is in, and ref is the nearest upright at rest;
 *   - one real-time iteration: the closed-loop rollout u_s = clip(uw_s + K_s (x_s - xw_s)) and its cost; the
 *     RK4 Jacobians of every stage (the stage accelerations and their Jacobian from one generated call, the
 *     stage Jacobians by the chain rule, no temporaries); the box-constrained Riccati step (diagonal Q, QT,
 *     scalar R; a clamped feed-forward gets K = 0); the line search over the step lengths (the best, or the
 *     first that lowers the cost);
 *   - the window shifted by one sample (the new one moved on by 1/m of a stage, interpolated), or, when every
 *     rollout diverged, started again from the top's, the top's LQR torque returned.
 * The Riccati recursion keeps P and p in registers (the 4 x 4 stage unrolled), stores only K and sigma, and
 * the rollouts write into two buffers swapped by pointer, not copied.
 *
 * Built by the bench (cc -O3 -march=native, with and without -ffast-math) as a shared library and called
 * through ctypes. Arrays are C-contiguous double, time on the first axis. */
#include <math.h>  /* nearbyint: half to even, as numpy's round */
#include <string.h>
#include <time.h>     /* clock_gettime: the timed replay */

#include "arm_generated.h"

typedef struct {
    int N, m, T, n_steps, first_lower, first;
    double dt, u_max, R;           /* dt: a stage's length (m samples); R: the stage's torque weight */
    const double *p, *Q, *QT;      /* p: the kernels' parameter vector (12); Q, QT: diagonals (4) */
    const double *plan_xs, *plan_us, *plan_K, *K_top, *upright, *steps;
    double *xw, *uw, *Kw;          /* the window: (N+1, 4), (N), (N, 4), updated in place */
    double *xa, *ua, *xb, *ub;     /* two rollouts' buffers: (N+1, 4), (N) */
    double *K, *sig, *A, *B;       /* the step: (N, 4), (N), (N, 4, 4), (N, 4) */
} nmpc_t;

/* One RK4 step of dt from x under u into out. */
static inline void rk4_step(const double *p, double dt, const double *x, double u, double *out) {
    double k1[2], k2[2], k3[2], k4[2], h = 0.5 * dt;
    accel(x[0], x[1], x[2], x[3], u, p, k1);
    double y2[4] = {x[0] + h * x[2], x[1] + h * x[3], x[2] + h * k1[0], x[3] + h * k1[1]};
    accel(y2[0], y2[1], y2[2], y2[3], u, p, k2);
    double y3[4] = {x[0] + h * y2[2], x[1] + h * y2[3], x[2] + h * k2[0], x[3] + h * k2[1]};
    accel(y3[0], y3[1], y3[2], y3[3], u, p, k3);
    double y4[4] = {x[0] + dt * y3[2], x[1] + dt * y3[3], x[2] + dt * k3[0], x[3] + dt * k3[1]};
    accel(y4[0], y4[1], y4[2], y4[3], u, p, k4);
    double s = dt / 6.0;
    out[0] = x[0] + s * (x[2] + 2 * y2[2] + 2 * y3[2] + y4[2]);
    out[1] = x[1] + s * (x[3] + 2 * y2[3] + 2 * y3[3] + y4[3]);
    out[2] = x[2] + s * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]);
    out[3] = x[3] + s * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]);
}

/* A_s = dF/dx (4 x 4), B_s = dF/du (4) of the RK4 step at (xs[s], us[s]) for s < N. The stage Jacobians
 * dk/dz (z = (x, u)) are carried in a 4 x 5 block: the position rows are the velocity rows of W = I + c dk. */
void fx_rk4_linearize(const double *p, double dt, int N, const double *xs, const double *us, double *A, double *B) {
    const double h = dt / 6.0;
    for (int t = 0; t < N; t++) {
        const double *x = xs + 4 * t;
        const double u = us[t];
        double dk[4][5], acc[4][5] = {{0.0}}, y[4] = {x[0], x[1], x[2], x[3]}, k[4] = {0, 0, 0, 0}, r[12];
        for (int s = 0; s < 4; s++) {
            const double c = s == 0 ? 0.0 : (s == 3 ? dt : 0.5 * dt);
            if (s > 0)
                for (int i = 0; i < 4; i++) y[i] = x[i] + c * k[i];
            accel_and_jac_smooth(y[0], y[1], y[2], y[3], u, p, r);
            k[0] = y[2], k[1] = y[3], k[2] = r[0], k[3] = r[1];
            double nk[4][5];
            for (int j = 0; j < 5; j++) {
                double w[4];
                for (int i = 0; i < 4; i++) w[i] = (i == j) + (s > 0 ? c * dk[i][j] : 0.0);
                const double du = j == 4;
                nk[0][j] = w[2];
                nk[1][j] = w[3];
                nk[2][j] = r[2] * w[0] + r[3] * w[1] + r[4] * w[2] + r[5] * w[3] + r[6] * du;
                nk[3][j] = r[7] * w[0] + r[8] * w[1] + r[9] * w[2] + r[10] * w[3] + r[11] * du;
            }
            const double wt = (s == 0 || s == 3) ? 1.0 : 2.0;
            for (int i = 0; i < 4; i++)
                for (int j = 0; j < 5; j++) {
                    acc[i][j] += wt * nk[i][j];  /* 0 + 1 z0 = z0: the same sum as flexarm's */
                    dk[i][j] = nk[i][j];
                }
        }
        double *At = A + 16 * t, *Bt = B + 4 * t;
        for (int i = 0; i < 4; i++) {
            for (int j = 0; j < 4; j++) At[4 * i + j] = (i == j) + h * acc[i][j];
            Bt[i] = h * acc[i][4];
        }
    }
}

/* fx_rk4_linearize reps times over, for a timing without a call from Python each time. */
void fx_rk4_linearize_reps(int reps, const double *p, double dt, int N, const double *xs, const double *us, double *A,
                           double *B) {
    for (int i = 0; i < reps; i++) fx_rk4_linearize(p, dt, N, xs, us, A, B);
}

/* The closed-loop rollout from y under u_s = clip(uw_s + alpha sig_s + K_s (x_s - xw_s)) into xs, us; its cost
 * sum of 1/2 (x_s - ref)' Q (x_s - ref) + 1/2 R u_s^2 and 1/2 (x_N - ref)' QT (x_N - ref), INFINITY if not finite. */
static double rollout_cost(const nmpc_t *c, const double *y, const double *sig, const double *K, double alpha,
                           const double *ref, double *xs, double *us) {
    const double *Q = c->Q, *QT = c->QT, *xw = c->xw, *uw = c->uw;
    double cost = 0.0;
    memcpy(xs, y, 4 * sizeof(double));
    for (int s = 0; s < c->N; s++) {
        const double *x = xs + 4 * s, *Ks = K + 4 * s, *xr = xw + 4 * s;
        double v = alpha == 0.0 ? uw[s] : uw[s] + alpha * sig[s];
        for (int j = 0; j < 4; j++) v += Ks[j] * (x[j] - xr[j]);
        v = fmin(fmax(v, -c->u_max), c->u_max);
        us[s] = v;
        for (int i = 0; i < 4; i++) {
            const double e = x[i] - ref[i];
            cost += 0.5 * Q[i] * e * e;
        }
        cost += 0.5 * c->R * v * v;
        rk4_step(c->p, c->dt, x, v, xs + 4 * (s + 1));
    }
    const double *x = xs + 4 * c->N;
    for (int i = 0; i < 4; i++) {
        const double e = x[i] - ref[i];
        cost += 0.5 * QT[i] * e * e;
    }
    return isfinite(cost) ? cost : INFINITY;
}

/* The box-constrained Riccati step along (xs, us) towards ref: gains into c->K, feed-forward into c->sig, the
 * feed-forward boxed so that |u_s + sig_s| <= u_max. Returns -1, or the first stage whose Q_uu is not positive. */
static int box_lq_step(nmpc_t *c, const double *xs, const double *us, const double *ref) {
    const int N = c->N;
    const double *Q = c->Q, *QT = c->QT, R = c->R, u_max = c->u_max;
    fx_rk4_linearize(c->p, c->dt, N, xs, us, c->A, c->B);
    const double *xN = xs + 4 * N;
    double p00 = QT[0], p01 = 0, p02 = 0, p03 = 0, p11 = QT[1], p12 = 0, p13 = 0, p22 = QT[2], p23 = 0, p33 = QT[3];
    double v0 = QT[0] * (xN[0] - ref[0]), v1 = QT[1] * (xN[1] - ref[1]), v2 = QT[2] * (xN[2] - ref[2]),
           v3 = QT[3] * (xN[3] - ref[3]);
    for (int t = N - 1; t >= 0; t--) {
        const double *a = c->A + 16 * t, *b = c->B + 4 * t, *x = xs + 4 * t;
        const double a00 = a[0], a01 = a[1], a02 = a[2], a03 = a[3], a10 = a[4], a11 = a[5], a12 = a[6], a13 = a[7];
        const double a20 = a[8], a21 = a[9], a22 = a[10], a23 = a[11], a30 = a[12], a31 = a[13], a32 = a[14],
                     a33 = a[15];
        const double b0 = b[0], b1 = b[1], b2 = b[2], b3 = b[3];
        const double pb0 = p00 * b0 + p01 * b1 + p02 * b2 + p03 * b3, pb1 = p01 * b0 + p11 * b1 + p12 * b2 + p13 * b3;
        const double pb2 = p02 * b0 + p12 * b1 + p22 * b2 + p23 * b3, pb3 = p03 * b0 + p13 * b1 + p23 * b2 + p33 * b3;
        const double pa00 = p00 * a00 + p01 * a10 + p02 * a20 + p03 * a30, pa01 = p00 * a01 + p01 * a11 + p02 * a21 + p03 * a31;
        const double pa02 = p00 * a02 + p01 * a12 + p02 * a22 + p03 * a32, pa03 = p00 * a03 + p01 * a13 + p02 * a23 + p03 * a33;
        const double pa10 = p01 * a00 + p11 * a10 + p12 * a20 + p13 * a30, pa11 = p01 * a01 + p11 * a11 + p12 * a21 + p13 * a31;
        const double pa12 = p01 * a02 + p11 * a12 + p12 * a22 + p13 * a32, pa13 = p01 * a03 + p11 * a13 + p12 * a23 + p13 * a33;
        const double pa20 = p02 * a00 + p12 * a10 + p22 * a20 + p23 * a30, pa21 = p02 * a01 + p12 * a11 + p22 * a21 + p23 * a31;
        const double pa22 = p02 * a02 + p12 * a12 + p22 * a22 + p23 * a32, pa23 = p02 * a03 + p12 * a13 + p22 * a23 + p23 * a33;
        const double pa30 = p03 * a00 + p13 * a10 + p23 * a20 + p33 * a30, pa31 = p03 * a01 + p13 * a11 + p23 * a21 + p33 * a31;
        const double pa32 = p03 * a02 + p13 * a12 + p23 * a22 + p33 * a32, pa33 = p03 * a03 + p13 * a13 + p23 * a23 + p33 * a33;
        const double quu = R + b0 * pb0 + b1 * pb1 + b2 * pb2 + b3 * pb3;
        const double qu = R * us[t] + b0 * v0 + b1 * v1 + b2 * v2 + b3 * v3;
        if (!(quu > 0.0)) return t;
        const double inv = 1.0 / quu;
        const double x0 = b0 * pa00 + b1 * pa10 + b2 * pa20 + b3 * pa30, x1 = b0 * pa01 + b1 * pa11 + b2 * pa21 + b3 * pa31;
        const double x2 = b0 * pa02 + b1 * pa12 + b2 * pa22 + b3 * pa32, x3 = b0 * pa03 + b1 * pa13 + b2 * pa23 + b3 * pa33;
        const double s_free = -inv * qu, s = fmin(fmax(s_free, -u_max - us[t]), u_max - us[t]);
        double k0 = 0.0, k1 = 0.0, k2 = 0.0, k3 = 0.0;
        if (s == s_free) k0 = -inv * x0, k1 = -inv * x1, k2 = -inv * x2, k3 = -inv * x3;
        double *Kt = c->K + 4 * t;
        Kt[0] = k0, Kt[1] = k1, Kt[2] = k2, Kt[3] = k3;
        c->sig[t] = s;
        const double q0 = Q[0] * (x[0] - ref[0]), q1 = Q[1] * (x[1] - ref[1]), q2 = Q[2] * (x[2] - ref[2]),
                     q3 = Q[3] * (x[3] - ref[3]);
        const double n00 = Q[0] + x0 * k0 + a00 * pa00 + a10 * pa10 + a20 * pa20 + a30 * pa30;
        const double n01 = x0 * k1 + a00 * pa01 + a10 * pa11 + a20 * pa21 + a30 * pa31;
        const double n02 = x0 * k2 + a00 * pa02 + a10 * pa12 + a20 * pa22 + a30 * pa32;
        const double n03 = x0 * k3 + a00 * pa03 + a10 * pa13 + a20 * pa23 + a30 * pa33;
        const double n11 = Q[1] + x1 * k1 + a01 * pa01 + a11 * pa11 + a21 * pa21 + a31 * pa31;
        const double n12 = x1 * k2 + a01 * pa02 + a11 * pa12 + a21 * pa22 + a31 * pa32;
        const double n13 = x1 * k3 + a01 * pa03 + a11 * pa13 + a21 * pa23 + a31 * pa33;
        const double n22 = Q[2] + x2 * k2 + a02 * pa02 + a12 * pa12 + a22 * pa22 + a32 * pa32;
        const double n23 = x2 * k3 + a02 * pa03 + a12 * pa13 + a22 * pa23 + a32 * pa33;
        const double n33 = Q[3] + x3 * k3 + a03 * pa03 + a13 * pa13 + a23 * pa23 + a33 * pa33;
        const double w0 = q0 + x0 * s + a00 * v0 + a10 * v1 + a20 * v2 + a30 * v3;
        const double w1 = q1 + x1 * s + a01 * v0 + a11 * v1 + a21 * v2 + a31 * v3;
        const double w2 = q2 + x2 * s + a02 * v0 + a12 * v1 + a22 * v2 + a32 * v3;
        const double w3 = q3 + x3 * s + a03 * v0 + a13 * v1 + a23 * v2 + a33 * v3;
        p00 = n00, p01 = n01, p02 = n02, p03 = n03, p11 = n11, p12 = n12, p13 = n13, p22 = n22, p23 = n23, p33 = n33;
        v0 = w0, v1 = w1, v2 = w2, v3 = w3;
    }
    return -1;
}

/* The plan's window of N stages of m samples from sample k (past the plan's T stages: upright at rest under
 * the top's LQR). */
static void window_from_plan(nmpc_t *c, int k, const double *upright) {
    for (int s = 0; s <= c->N; s++) {
        const int i = k + s * c->m;
        memcpy(c->xw + 4 * s, i < c->T ? c->plan_xs + 4 * i : upright, 4 * sizeof(double));
        if (s < c->N) {
            c->uw[s] = i < c->T ? c->plan_us[i] : 0.0;
            memcpy(c->Kw + 4 * s, i < c->T ? c->plan_K + 4 * i : c->K_top, 4 * sizeof(double));
        }
    }
}

/* When every rollout diverged: the window starts again from the top's (at rest at ref under the top's LQR),
 * whose clipped torque at y is returned (0 if y is not finite). */
static double hold_top(nmpc_t *c, const double *y, const double *ref) {
    window_from_plan(c, c->T, ref);  /* past the plan's end: the top at rest under its LQR */
    double u = 0.0;
    for (int j = 0; j < 4; j++) u += c->K_top[j] * (y[j] - ref[j]);
    return isfinite(u) ? fmin(fmax(u, -c->u_max), c->u_max) : 0.0;
}

void fx_nmpc_reset(nmpc_t *c) {
    window_from_plan(c, 0, c->upright);
    c->first = 1;
}

/* The torque at this sample from the measured y (4). */
double fx_nmpc_control(nmpc_t *c, const double *y) {
    const int N = c->N;
    if (c->first) {
        c->first = 0;
        double far = 0.0;
        for (int i = 0; i < 4; i++) far = fmax(far, fabs(y[i] - c->plan_xs[i]));
        if (far > 0.1) window_from_plan(c, c->T, c->upright);
    }
    const double two_pi = 2 * M_PI;
    const double turn0 = two_pi * nearbyint((y[0] - c->xw[0]) / two_pi), turn1 = two_pi * nearbyint((y[1] - c->xw[1]) / two_pi);
    for (int s = 0; s <= N; s++) c->xw[4 * s] += turn0, c->xw[4 * s + 1] += turn1;
    const double ref[4] = {M_PI + two_pi * nearbyint((y[0] - M_PI) / two_pi), two_pi * nearbyint(y[1] / two_pi), 0.0, 0.0};
    /* the rollout under the previous policy, the step at it, then the step lengths */
    double *xs = c->xa, *us = c->ua, *xt = c->xb, *ut = c->ub;
    double best = rollout_cost(c, y, NULL, c->Kw, 0.0, ref, xs, us);
    const double *K = c->K;
    if (box_lq_step(c, xs, us, ref) >= 0) {
        K = c->Kw;  /* not convex here: keep the previous policy along the rollout */
    } else {
        memcpy(c->xw, xs, 4 * sizeof(double) * (N + 1));
        memcpy(c->uw, us, sizeof(double) * N);
        for (int i = 0; i < c->n_steps; i++) {
            const double cost = rollout_cost(c, y, c->sig, c->K, c->steps[i], ref, xt, ut);
            if (cost < best) {
                best = cost;
                double *sx = xs, *su = us;
                xs = xt, us = ut, xt = sx, ut = su;
                if (c->first_lower) break;
            }
        }
    }
    if (!isfinite(best)) return hold_top(c, y, ref);
    const double torque = us[0];
    /* the next sample's window: moved on by 1/m of a stage, each node between its neighbours */
    const double f = 1.0 / c->m, g = 1.0 - f;
    for (int s = 0; s < N; s++) {
        const double nu = s + 1 < N ? us[s + 1] : 0.0;
        const double *nk = s + 1 < N ? K + 4 * (s + 1) : c->K_top;
        c->uw[s] = g * us[s] + f * nu;
        for (int i = 0; i < 4; i++) {
            c->xw[4 * s + i] = g * xs[4 * s + i] + f * xs[4 * (s + 1) + i];
            c->Kw[4 * s + i] = g * K[4 * s + i] + f * nk[i];
        }
    }
    for (int i = 0; i < 4; i++) c->xw[4 * N + i] = g * xs[4 * N + i] + f * ref[i];
    return torque;
}

/* The calls of a run: the torques at the n states ys (n, 4), in order, from a reset. */
void fx_nmpc_replay(nmpc_t *c, int n, const double *ys, double *torques) {
    fx_nmpc_reset(c);
    for (int i = 0; i < n; i++) torques[i] = fx_nmpc_control(c, ys + 4 * i);
}

/* The same calls, each timed by the monotonic clock into seconds (n) [s]: the machine's own stalls (a call
 * preempted or the VM descheduled), which no compiled call avoids, counted beside flexarm's calls. */
void fx_nmpc_replay_timed(nmpc_t *c, int n, const double *ys, double *torques, double *seconds) {
    struct timespec a, b;
    fx_nmpc_reset(c);
    for (int i = 0; i < n; i++) {
        clock_gettime(CLOCK_MONOTONIC, &a);
        torques[i] = fx_nmpc_control(c, ys + 4 * i);
        clock_gettime(CLOCK_MONOTONIC, &b);
        seconds[i] = (double)(b.tv_sec - a.tv_sec) + 1e-9 * (double)(b.tv_nsec - a.tv_nsec);
    }
}
