/* cosim runtime: steppers and the model instance shared by the FMI 2 and FMI 3 wrappers. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cosim_runtime.h"

/* -- steppers --------------------------------------------------------------------------- */
void cosim_zoh_step(int n, int m, const double *Ad, const double *Bd, double *x,
                    const double *u) {
    double next[64];
    for (int i = 0; i < n && i < 64; i++) {
        double sx = 0.0, su = 0.0;
        for (int j = 0; j < n; j++) sx += Ad[i * n + j] * x[j];
        for (int j = 0; j < m; j++) su += Bd[i * m + j] * u[j];
        next[i] = sx + su;
    }
    for (int i = 0; i < n && i < 64; i++) x[i] = next[i];
}

/* matrix exponential of the k x k matrix M (row-major) by scaling and squaring with a
 * Taylor series: ||M / 2^s|| <= 1/2 and 20 terms give full double precision */
static void expm(int k, const double *M, double *E) {
    double S[64 * 64], T[64 * 64], P[64 * 64];
    double norm = 0.0;
    for (int i = 0; i < k; i++) {
        double row = 0.0;
        for (int j = 0; j < k; j++) row += fabs(M[i * k + j]);
        if (row > norm) norm = row;
    }
    int s = 0;
    while (norm > 0.5 && s < 60) { norm *= 0.5; s++; }
    const double scale = ldexp(1.0, -s);
    for (int i = 0; i < k * k; i++) { S[i] = M[i] * scale; E[i] = 0.0; T[i] = 0.0; }
    for (int i = 0; i < k; i++) { E[i * k + i] = 1.0; T[i * k + i] = 1.0; }
    for (int term = 1; term <= 20; term++) {          /* T <- T S / term; E += T */
        for (int i = 0; i < k; i++)
            for (int j = 0; j < k; j++) {
                double acc = 0.0;
                for (int l = 0; l < k; l++) acc += T[i * k + l] * S[l * k + j];
                P[i * k + j] = acc / term;
            }
        for (int i = 0; i < k * k; i++) { T[i] = P[i]; E[i] += P[i]; }
    }
    for (int r = 0; r < s; r++) {                      /* E <- E E */
        for (int i = 0; i < k; i++)
            for (int j = 0; j < k; j++) {
                double acc = 0.0;
                for (int l = 0; l < k; l++) acc += E[i * k + l] * E[l * k + j];
                P[i * k + j] = acc;
            }
        for (int i = 0; i < k * k; i++) E[i] = P[i];
    }
}

void cosim_zoh(int n, int m, const double *A, const double *B, double h, double *Ad,
               double *Bd) {
    const int k = n + m;
    double M[64 * 64], E[64 * 64];
    if (k > 64) return;
    for (int i = 0; i < k * k; i++) M[i] = 0.0;
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++) M[i * k + j] = A[i * n + j] * h;
        for (int j = 0; j < m; j++) M[i * k + n + j] = B[i * m + j] * h;
    }
    expm(k, M, E);
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++) Ad[i * n + j] = E[i * k + j];
        for (int j = 0; j < m; j++) Bd[i * m + j] = E[i * k + n + j];
    }
}

/* -- the model instance ----------------------------------------------------------------- */
static void states_from_parameters(CosimData *d) {
    double x[MODEL_ARRAY(MODEL_NX)];
    model_initial_state(d->p, x);
    for (int i = 0; i < MODEL_NX; i++)
        if (!d->x_set[i]) d->x[i] = x[i];
}

static void invalidate(CosimData *d) {
    d->outputs_valid = 0;
    d->derivatives_valid = 0;
}

void cosim_data_init(CosimData *d, double start_time) {
    memset(d, 0, sizeof *d);
    d->time = start_time;
    for (int i = 0; i < MODEL_NP; i++) d->p[i] = model_parameter_start[i];
    model_zoh_default(d->zoh);
    d->zoh_h = MODEL_STEP;
    states_from_parameters(d);
#if MODEL_HYBRID
    cosim_hybrid_init(d);
#endif
}

void cosim_data_start(CosimData *d) {
    states_from_parameters(d);
    d->initialized = 1;
    invalidate(d);
#if MODEL_HYBRID
    char msg[8];
    cosim_hybrid_begin(d, msg, sizeof msg);
#endif
}

static int fail(char *msg, size_t size, const char *format, const char *name, double value) {
    snprintf(msg, size, format, name, value);
    return 1;
}

int cosim_set_real(CosimData *d, unsigned vr, double value, char *msg, size_t size) {
    if (vr >= VR_END) return fail(msg, size, "%s: no variable with this value reference (%g)",
                                  "setReal", (double)vr);
    const char *name = model_variable_names[vr];
    if (vr >= VR_P && vr < VR_U) {
        if (!isfinite(value)) return fail(msg, size, "parameter %s: value %g is not finite",
                                          name, value);
        if (d->initialized && model_parameter_fixed[vr - VR_P])
            return fail(msg, size, "parameter %s only sets an initial state and cannot be "
                        "changed after initialization (value %g refused)", name, value);
        d->p[vr - VR_P] = value;
        if (!d->initialized) states_from_parameters(d);
    } else if (vr >= VR_U && vr < VR_Y) {
        if (!isfinite(value)) return fail(msg, size, "input %s: value %g is not finite",
                                          name, value);
        d->u[vr - VR_U] = value;
    } else if (vr >= VR_X && vr < VR_DX && !d->initialized) {
        if (!isfinite(value)) return fail(msg, size, "state %s: start value %g is not finite",
                                          name, value);
        d->x[vr - VR_X] = value;
        d->x_set[vr - VR_X] = 1;
    } else {
        return fail(msg, size, "variable %s cannot be set (value %g refused)", name, value);
    }
    invalidate(d);
    return 0;
}

static void update_outputs(CosimData *d) {
    if (!d->outputs_valid) {
#if MODEL_HYBRID
        /* an error here (an event iteration that does not settle) is the next doStep's */
        if (d->hy.deferred && cosim_hybrid_flush(d, d->hy.error, sizeof d->hy.error))
            d->hy.failed = 1;
        cosim_hybrid_outputs(d, d->y);
#else
        model_outputs(d->p, d->time, d->x, d->u, d->y);
#endif
        d->outputs_valid = 1;
    }
}

static void update_derivatives(CosimData *d) {
    if (!d->derivatives_valid) {
#if MODEL_HYBRID
        cosim_hybrid_derivatives(d, d->dx);
#else
        model_derivatives(d->p, d->time, d->x, d->u, d->dx);
#endif
        d->derivatives_valid = 1;
    }
}

int cosim_get_real(CosimData *d, unsigned vr, double *value, char *msg, size_t size) {
    if (vr >= VR_END) return fail(msg, size, "%s: no variable with this value reference (%g)",
                                  "getReal", (double)vr);
    if (vr == VR_TIME) *value = d->time;
    else if (vr < VR_U) *value = d->p[vr - VR_P];
    else if (vr < VR_Y) *value = d->u[vr - VR_U];
    else if (vr < VR_X) { update_outputs(d); *value = d->y[vr - VR_Y]; }
    else if (vr < VR_DX) *value = d->x[vr - VR_X];
    else if (vr < VR_Z) { update_derivatives(d); *value = d->dx[vr - VR_DX]; }
#if MODEL_HYBRID
    else if (vr < VR_D) {
        double z[MODEL_ARRAY(MODEL_NZ)];
        cosim_hybrid_indicators(d, z);
        *value = z[vr - VR_Z];
    } else {            /* a discrete state: after the updates at the last instant reached */
        update_outputs(d);
        *value = d->hy.d[vr - VR_D];
    }
#endif
    return 0;
}

static int check_finite(CosimData *d, char *msg, size_t size) {
    for (int i = 0; i < MODEL_NX; i++)
        if (!isfinite(d->x[i]))
            return fail(msg, size, "state %s became %g", model_variable_names[VR_X + i], d->x[i]);
#if MODEL_HYBRID
    if (d->hy.deferred) return 0;       /* the outputs wait for the inputs at the instant */
#endif
    update_outputs(d);
    for (int i = 0; i < MODEL_NY; i++)
        if (!isfinite(d->y[i]))
            return fail(msg, size, "output %s became %g", model_variable_names[VR_Y + i], d->y[i]);
    return 0;
}

int cosim_do_step(CosimData *d, double t, double h, char *msg, size_t size) {
    char where[512];
    if (!(h > 0.0) || !isfinite(h))
        return fail(msg, size, "%s: the communication step size must be > 0, got %g",
                    "doStep", h);
    if (!isfinite(t) || fabs(t - d->time) > 1e-9 * fmax(1.0, fabs(d->time))) {
        snprintf(where, sizeof where, "doStep at the wrong time: the FMU is at t = %.17g",
                 d->time);
        return fail(msg, size, "%s, asked to step from t = %.17g", where, t);
    }
    if (MODEL_NZOH > 0 && h != d->zoh_h) {
        model_zoh(h, d->zoh);
        d->zoh_h = h;
    }
#if MODEL_HYBRID
    invalidate(d);
    if (cosim_hybrid_do_step(d, t, h, where, sizeof where)) {
        snprintf(msg, size, "doStep from t = %.17g: %s", t, where);
        return 1;
    }
#else
    model_step(d->p, t, h, d->x, d->u, d->zoh);
    d->time = t + h;
#endif
    invalidate(d);
    if (check_finite(d, where, sizeof where)) {
        snprintf(msg, size, "doStep from t = %.17g: %s", t, where);
        return 1;
    }
    return 0;
}

int cosim_set_time(CosimData *d, double t, char *msg, size_t size) {
    if (!isfinite(t)) return fail(msg, size, "%s: time %g is not finite", "setTime", t);
    d->time = t;
    invalidate(d);
    return 0;
}

int cosim_set_states(CosimData *d, const double *x, size_t nx, char *msg, size_t size) {
    if (nx != MODEL_NX) return fail(msg, size, "%s: expected %g states", "setContinuousStates",
                                    (double)MODEL_NX);
    for (size_t i = 0; i < nx; i++)
        if (!isfinite(x[i])) return fail(msg, size, "state %s: value %g is not finite",
                                         model_variable_names[VR_X + i], x[i]);
    for (size_t i = 0; i < nx; i++) d->x[i] = x[i];
    invalidate(d);
    return 0;
}

int cosim_get_derivatives(CosimData *d, double *dx, size_t nx, char *msg, size_t size) {
    if (nx != MODEL_NX) return fail(msg, size, "%s: expected %g derivatives", "getDerivatives",
                                    (double)MODEL_NX);
    update_derivatives(d);
    for (size_t i = 0; i < nx; i++) {
        if (!isfinite(d->dx[i]))
            return fail(msg, size, "derivative %s became %g", model_variable_names[VR_DX + i],
                        d->dx[i]);
        dx[i] = d->dx[i];
    }
    return 0;
}

/* -- events (Model Exchange event mode; all no-ops for a model without events) ----------- */
int cosim_event_update(CosimData *d, int *x_changed, int *terminate, int *next_defined,
                       double *next_time, char *msg, size_t size) {
    *x_changed = 0;
    *terminate = 0;
    *next_defined = 0;
    *next_time = 0.0;
#if MODEL_HYBRID
    invalidate(d);
    if (cosim_hybrid_event(d, x_changed, msg, size)) return 1;
    invalidate(d);
    *terminate = d->hy.stopped;
    const double next = cosim_hybrid_next_time(d);
    if (isfinite(next)) { *next_defined = 1; *next_time = next; }
#else
    (void)d; (void)msg; (void)size;
#endif
    return 0;
}

int cosim_get_indicators(CosimData *d, double *z, size_t n, char *msg, size_t size) {
    if (n != MODEL_NZ) return fail(msg, size, "%s: expected %g event indicators",
                                   "getEventIndicators", (double)MODEL_NZ);
#if MODEL_HYBRID
    if (n > 0) cosim_hybrid_indicators(d, z);
#else
    (void)d; (void)z;
#endif
    return 0;
}

int cosim_terminated(const CosimData *d) {
#if MODEL_HYBRID
    return d->hy.stopped;
#else
    (void)d;
    return 0;
#endif
}

/* -- FMU state serialisation ------------------------------------------------------------ */
#define HEADER_SIZE 64

size_t cosim_serialized_size(void) { return HEADER_SIZE + sizeof(CosimData); }

void cosim_serialize(const CosimData *d, char *bytes) {
    memset(bytes, 0, HEADER_SIZE);
    snprintf(bytes, HEADER_SIZE, "cosim %s", MODEL_GUID);
    memcpy(bytes + HEADER_SIZE, d, sizeof *d);
}

int cosim_deserialize(CosimData *d, const char *bytes, size_t n, char *msg, size_t size) {
    char header[HEADER_SIZE];
    memset(header, 0, HEADER_SIZE);
    snprintf(header, HEADER_SIZE, "cosim %s", MODEL_GUID);
    if (n != cosim_serialized_size() || memcmp(bytes, header, HEADER_SIZE) != 0)
        return fail(msg, size, "%s: the bytes are not a state of this FMU (%g bytes)",
                    "deserialize FMU state", (double)n);
    memcpy(d, bytes + HEADER_SIZE, sizeof *d);
#if MODEL_HYBRID
    cosim_hybrid_rebind(d);          /* pointers are this process's, not the bytes' */
#endif
    return 0;
}
