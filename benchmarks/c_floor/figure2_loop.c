/* The Figure 2 closed loop written by hand in C: the floor of the benchmark.
 *
 * Law 4 (combination): tau = Y P-hat - Kd S - d0 sat(S/phi), phi = 0.1,
 * P-hat' = -Gamma^-1 Y^T S - sigma(P-hat) Gamma^-1 P-hat (switching sigma), the actuator
 * 100/(s+100) per joint, the two-link arm (6.1) from rest, d = 2/(1+t); 0..20 s, h = 1 ms.
 *
 * Coupling as cosim's default master (continuous): the whole loop is one ODE over the
 * stacked state X = (arm q1, q2, q1', q2'; estimator P-hat1, P-hat2; actuator x1, x2),
 * integrated by one classic RK4 step per 1 ms communication step. At each of RK4's four
 * stages every output of the diagram (trajectory, disturbance, reference, regressor,
 * torque, actuator output) is evaluated again at the stage's time and state, then the
 * derivatives of the arm, the estimator and the actuator (which RK4 integrates with the
 * others: no zero-order hold). q is recorded at each communication point t_k = k h.
 * Written straightforwardly: nothing is hoisted out of derivatives(), so the trajectory's
 * sines and cosines are computed at every stage (twice at t_k + h/2), as the scheme reads.
 * This is the floor of the compiled engine's default scheme; the Jacobi floor it replaces
 * (each part by itself with inputs held, the actuator by its ZOH) is in git history.
 *
 *   cc -O2 -o figure2_loop figure2_loop.c -lm
 *   ./figure2_loop [REPEATS [TRACE.csv]]
 *
 * Prints the median loop time over REPEATS runs (clock_gettime, CLOCK_MONOTONIC), q at a
 * few times, and (with TRACE.csv) writes t, q1, q2 at every step of the last run.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define T_END 20.0
#define H 0.001
#define N_STEPS 20000
#define N_STATES 8
#define G 9.81

static double q1_rec[N_STEPS + 1], q2_rec[N_STEPS + 1];

static double sat(double v) { return v < -1.0 ? -1.0 : (v > 1.0 ? 1.0 : v); }

static double clip01(double v) { return v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v); }

/* dX/dt at (t, X): the diagram's outputs at (t, X), then the three blocks' derivatives.
 * X[0..3] arm (q1, q2, q1', q2'), m1 = m2 = 1 kg, l = 1 m; X[4..5] P-hat; X[6..7] the
 * actuator's states (100/(s+100): x' = -100 x + u, y = 100 x). */
static void derivatives(double t, const double *x, double *dx)
{
    const double lam[2] = {20.0, 15.0};
    const double *q = x, *w = x + 2, *p = x + 4, *act = x + 6;

    /* trajectory (6.3) and disturbance (6.2); sn[n] = sin(n t), cs[n] = cos(n t) */
    double sn[5], cs[5];
    for (int n = 1; n <= 4; n++) {
        sn[n] = sin(n * t);
        cs[n] = cos(n * t);
    }
    double qd[2] = {sn[1] + 0.1 * sn[3], 0.1 * sn[2] + 0.1 * sn[4]};
    double qdd[2] = {cs[1] + 0.3 * cs[3], 0.2 * cs[2] + 0.4 * cs[4]};
    double qddd[2] = {-sn[1] - 0.9 * sn[3], -0.4 * sn[2] - 1.6 * sn[4]};
    double d = 2.0 / (1.0 + t);

    /* reference (2.4)-(2.8) */
    double qr_dot[2], qr_ddot[2], s[2];
    for (int i = 0; i < 2; i++) {
        qr_dot[i] = qdd[i] - lam[i] * (q[i] - qd[i]);
        qr_ddot[i] = qddd[i] - lam[i] * (w[i] - qdd[i]);
        s[i] = w[i] - qr_dot[i];
    }

    /* regressor Y (Y21 = 0), torque command Y P-hat - Kd S - d0 sat(S/phi), actuator y */
    double c1 = cos(q[0]), c2 = cos(q[1]), s2 = sin(q[1]), c12 = cos(q[0] + q[1]);
    double y11 = qr_ddot[0] / 3.0 + 0.5 * G * c1;
    double y12 = (4.0 / 3.0 + c2) * qr_ddot[0] + (1.0 / 3.0 + 0.5 * c2) * qr_ddot[1]
                 - s2 * w[1] * qr_dot[0] - 0.5 * s2 * w[1] * qr_dot[1]
                 + G * (0.5 * c12 + c1);
    double y22 = (1.0 / 3.0 + 0.5 * c2) * qr_ddot[0] + qr_ddot[1] / 3.0
                 + 0.5 * s2 * w[0] * qr_dot[0] + 0.5 * G * c12;
    double command[2];
    command[0] = y11 * p[0] + y12 * p[1] - 2.0 * s[0] - 2.0 * sat(s[0] / 0.1);
    command[1] = y22 * p[1] - 2.0 * s[1] - 2.0 * sat(s[1] / 0.1);
    double tau[2] = {100.0 * act[0], 100.0 * act[1]};

    /* the arm (6.1): D(q) q'' = tau + d - H(q, q') q' - G(q) */
    double d11 = 1.0 / 3.0 + (4.0 / 3.0 + c2);
    double d12 = 1.0 / 3.0 + 0.5 * c2;
    double d22 = 1.0 / 3.0;
    double h1 = -s2 * w[1] * w[0] - 0.5 * s2 * w[1] * w[1];
    double h2 = 0.5 * s2 * w[0] * w[0];
    double g1 = 0.5 * G * c1 + G * (0.5 * c12 + c1);
    double g2 = 0.5 * G * c12;
    double r1 = tau[0] + d - h1 - g1, r2 = tau[1] + d - h2 - g2;
    double det = d11 * d22 - d12 * d12;
    dx[0] = w[0];
    dx[1] = w[1];
    dx[2] = (d22 * r1 - d12 * r2) / det;
    dx[3] = (d11 * r2 - d12 * r1) / det;

    /* estimator: P-hat' = -2.3 Y^T S - sigma 2.3 P-hat, switching sigma (6.10),
     * sigma0 = 5, m0 = 1.1 */
    double yts[2] = {y11 * s[0], y12 * s[0] + y22 * s[1]};
    for (int i = 0; i < 2; i++) {
        double sigma = 5.0 * clip01(fabs(p[i]) / 1.1 - 1.0);
        dx[4 + i] = -2.3 * yts[i] - sigma * 2.3 * p[i];
    }

    /* actuator 100/(s+100) per joint */
    for (int i = 0; i < 2; i++)
        dx[6 + i] = -100.0 * act[i] + command[i];
}

/* One classic RK4 step of size H from (t, x), in place. */
static void rk4_step(double t, double *x)
{
    const double half = 0.5 * H, sixth = H / 6.0;
    double k1[N_STATES], k2[N_STATES], k3[N_STATES], k4[N_STATES], xs[N_STATES];
    derivatives(t, x, k1);
    for (int i = 0; i < N_STATES; i++) xs[i] = x[i] + half * k1[i];
    derivatives(t + half, xs, k2);
    for (int i = 0; i < N_STATES; i++) xs[i] = x[i] + half * k2[i];
    derivatives(t + half, xs, k3);
    for (int i = 0; i < N_STATES; i++) xs[i] = x[i] + H * k3[i];
    derivatives(t + H, xs, k4);
    for (int i = 0; i < N_STATES; i++) x[i] += sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
}

/* One whole 20 s run, recording q at every communication point. */
static void run_loop(void)
{
    /* arm at rest, P-hat(0) = (0.8, 1.2), actuator at rest */
    double x[N_STATES] = {0.0, 0.0, 0.0, 0.0, 0.8, 1.2, 0.0, 0.0};
    for (int k = 0; k <= N_STEPS; k++) {
        q1_rec[k] = x[0];
        q2_rec[k] = x[1];
        if (k == N_STEPS) break;
        rk4_step(k * H, x);
    }
}

static int compare(const void *a, const void *b)
{
    double u = *(const double *)a, v = *(const double *)b;
    return (u > v) - (u < v);
}

int main(int argc, char **argv)
{
    int repeats = argc > 1 ? atoi(argv[1]) : 5;
    if (repeats < 1) repeats = 1;
    double *times = malloc(sizeof(double) * repeats);
    for (int r = 0; r < repeats; r++) {
        struct timespec a, b;
        clock_gettime(CLOCK_MONOTONIC, &a);
        run_loop();
        clock_gettime(CLOCK_MONOTONIC, &b);
        times[r] = (b.tv_sec - a.tv_sec) + 1e-9 * (b.tv_nsec - a.tv_nsec);
    }
    qsort(times, repeats, sizeof(double), compare);
    printf("loop_time_median_s %.6e\n", times[repeats / 2]);
    printf("repeats %d\n", repeats);
    const int marks[] = {0, 5000, 10000, 15000, 20000};
    for (int i = 0; i < 5; i++)
        printf("q t=%.1f %.15e %.15e\n", marks[i] * H, q1_rec[marks[i]], q2_rec[marks[i]]);
    if (argc > 2) {
        FILE *f = fopen(argv[2], "w");
        if (!f) { perror(argv[2]); return 1; }
        for (int k = 0; k <= N_STEPS; k++)
            fprintf(f, "%.6f,%.17e,%.17e\n", k * H, q1_rec[k], q2_rec[k]);
        fclose(f);
    }
    free(times);
    return 0;
}
