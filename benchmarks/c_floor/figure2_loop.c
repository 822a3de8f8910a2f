/* The Figure 2 closed loop written by hand in C: the floor of the benchmark.
 *
 * Law 4 (combination): tau = Y P-hat - Kd S - d0 sat(S/phi), phi = 0.1,
 * P-hat' = -Gamma^-1 Y^T S - sigma(P-hat) Gamma^-1 P-hat (switching sigma), the actuator
 * 100/(s+100) per joint, the two-link arm (6.1) from rest, d = 2/(1+t); 0..20 s, h = 1 ms.
 * Coupling as cosim's master (Jacobi): at each t_k all outputs are evaluated, then each
 * stateful part is advanced over [t_k, t_k+1] with its inputs held at their t_k values:
 * the arm and the estimator by one classic RK4 step, the actuator exactly by its
 * zero-order-hold discretisation.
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
#define G 9.81

static double q1_rec[N_STEPS + 1], q2_rec[N_STEPS + 1];

static double sat(double v) { return v > 1.0 ? 1.0 : (v < -1.0 ? -1.0 : v); }

static double clip01(double v) { return v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v); }

/* The arm (6.1), m1 = m2 = 1 kg, l = 1 m: x = (q1, q2, q1', q2'), held tau and d. */
static void arm_derivatives(const double *x, const double *tau, const double *d, double *dx)
{
    const double m1 = 1.0, m2 = 1.0;
    double c2 = cos(x[1]), s2 = sin(x[1]), c1 = cos(x[0]), c12 = cos(x[0] + x[1]);
    double d11 = m1 / 3.0 + m2 * (4.0 / 3.0 + c2);
    double d12 = m2 * (1.0 / 3.0 + 0.5 * c2);
    double d22 = m2 / 3.0;
    double h1 = -m2 * s2 * x[3] * x[2] - 0.5 * m2 * s2 * x[3] * x[3];
    double h2 = 0.5 * m2 * s2 * x[2] * x[2];
    double g1 = 0.5 * m1 * G * c1 + m2 * G * (0.5 * c12 + c1);
    double g2 = 0.5 * m2 * G * c12;
    double r1 = tau[0] + d[0] - h1 - g1, r2 = tau[1] + d[1] - h2 - g2;
    double det = d11 * d22 - d12 * d12;
    dx[0] = x[2];
    dx[1] = x[3];
    dx[2] = (d22 * r1 - d12 * r2) / det;
    dx[3] = (d11 * r2 - d12 * r1) / det;
}

/* P-hat' with held Y^T S; switching sigma (6.10), sigma0 = 5, m0 = 1.1, Gamma^-1 = 2.3. */
static void estimator_derivatives(const double *p, const double *yts, double *dp)
{
    for (int i = 0; i < 2; i++) {
        double sigma = 5.0 * clip01(fabs(p[i]) / 1.1 - 1.0);
        dp[i] = -2.3 * yts[i] - sigma * 2.3 * p[i];
    }
}

static void arm_rk4(double *x, const double *tau, const double *d)
{
    double k1[4], k2[4], k3[4], k4[4], xs[4];
    arm_derivatives(x, tau, d, k1);
    for (int i = 0; i < 4; i++) xs[i] = x[i] + 0.5 * H * k1[i];
    arm_derivatives(xs, tau, d, k2);
    for (int i = 0; i < 4; i++) xs[i] = x[i] + 0.5 * H * k2[i];
    arm_derivatives(xs, tau, d, k3);
    for (int i = 0; i < 4; i++) xs[i] = x[i] + H * k3[i];
    arm_derivatives(xs, tau, d, k4);
    for (int i = 0; i < 4; i++) x[i] += H / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

static void estimator_rk4(double *p, const double *yts)
{
    double k1[2], k2[2], k3[2], k4[2], ps[2];
    estimator_derivatives(p, yts, k1);
    for (int i = 0; i < 2; i++) ps[i] = p[i] + 0.5 * H * k1[i];
    estimator_derivatives(ps, yts, k2);
    for (int i = 0; i < 2; i++) ps[i] = p[i] + 0.5 * H * k2[i];
    estimator_derivatives(ps, yts, k3);
    for (int i = 0; i < 2; i++) ps[i] = p[i] + H * k3[i];
    estimator_derivatives(ps, yts, k4);
    for (int i = 0; i < 2; i++) p[i] += H / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

/* One whole 20 s run, recording q at every communication point. */
static void run_loop(void)
{
    double x[4] = {0.0, 0.0, 0.0, 0.0};     /* arm */
    double p[2] = {0.8, 1.2};               /* P-hat */
    double act[2] = {0.0, 0.0};             /* applied torque, actuator state */
    const double lam[2] = {20.0, 15.0};
    const double ad = exp(-100.0 * H), bd = 1.0 - ad;   /* ZOH of 100/(s+100) */
    for (int k = 0; k <= N_STEPS; k++) {
        double t = k * H;
        /* trajectory (6.3) */
        double qd[2] = {sin(t) + 0.1 * sin(3.0 * t), 0.1 * sin(2.0 * t) + 0.1 * sin(4.0 * t)};
        double qdd[2] = {cos(t) + 0.3 * cos(3.0 * t), 0.2 * cos(2.0 * t) + 0.4 * cos(4.0 * t)};
        double qddd[2] = {-sin(t) - 0.9 * sin(3.0 * t), -0.4 * sin(2.0 * t) - 1.6 * sin(4.0 * t)};
        double dist = 2.0 / (1.0 + t);
        double d[2] = {dist, dist};
        /* reference (2.4)-(2.8) */
        double qr_dot[2], qr_ddot[2], s[2];
        for (int i = 0; i < 2; i++) {
            double qbar = x[i] - qd[i];
            qr_dot[i] = qdd[i] - lam[i] * qbar;
            qr_ddot[i] = qddd[i] - lam[i] * (x[2 + i] - qdd[i]);
            s[i] = x[2 + i] - qr_dot[i];
        }
        /* regressor Y and torque command */
        double c1 = cos(x[0]), c2 = cos(x[1]), s2 = sin(x[1]), c12 = cos(x[0] + x[1]);
        double y11 = qr_ddot[0] / 3.0 + 0.5 * G * c1;
        double y12 = (4.0 / 3.0 + c2) * qr_ddot[0] + (1.0 / 3.0 + 0.5 * c2) * qr_ddot[1]
                     - s2 * x[3] * qr_dot[0] - 0.5 * s2 * x[3] * qr_dot[1]
                     + G * (0.5 * c12 + c1);
        double y22 = (1.0 / 3.0 + 0.5 * c2) * qr_ddot[0] + qr_ddot[1] / 3.0
                     + 0.5 * s2 * x[2] * qr_dot[0] + 0.5 * G * c12;
        double command[2];
        command[0] = y11 * p[0] + y12 * p[1] - 2.0 * s[0] - 2.0 * sat(s[0] / 0.1);
        command[1] = y22 * p[1] - 2.0 * s[1] - 2.0 * sat(s[1] / 0.1);
        double yts[2] = {y11 * s[0], y12 * s[0] + y22 * s[1]};
        q1_rec[k] = x[0];
        q2_rec[k] = x[1];
        if (k == N_STEPS) break;
        /* Jacobi: every part advances with its inputs held at t_k */
        double tau[2] = {act[0], act[1]};
        estimator_rk4(p, yts);
        for (int i = 0; i < 2; i++) act[i] = ad * act[i] + bd * command[i];
        arm_rk4(x, tau, d);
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
