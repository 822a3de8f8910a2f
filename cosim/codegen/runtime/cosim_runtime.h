/* cosim runtime for generated models: the math namespace of cosim.mathops in C, the
 * master's RK4 and zero-order-hold steps, and the model instance (state, inputs, outputs)
 * behind both FMI 2 and FMI 3 wrappers. Part of cosim; no FMI types here. */
#ifndef COSIM_RUNTIME_H
#define COSIM_RUNTIME_H

#include <stddef.h>

/* -- cosim.mathops, operation for operation ------------------------------------------- */
static inline double cosim_sat(double x) { return x < -1.0 ? -1.0 : (x > 1.0 ? 1.0 : x); }
static inline double cosim_sgn(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : x * 0.0); }
static inline double cosim_where(double c, double a, double b) { return c > 0.0 ? a : b; }
static inline double cosim_clip(double x, double lo, double hi) {
    return x < lo ? lo : (x > hi ? hi : x);
}
/* Python's min(a, b) / max(a, b): the first argument unless the second is strictly so */
static inline double cosim_min(double a, double b) { return b < a ? b : a; }
static inline double cosim_max(double a, double b) { return b > a ? b : a; }

/* -- steppers (cosim.master) ------------------------------------------------------------ */
typedef void (*cosim_derivatives_fn)(void *context, double t, const double *x,
                                     const double *u, double *dx);

/* substeps classic RK4 steps over [t, t + h] with u held; work holds 5 n doubles */
void cosim_rk4(cosim_derivatives_fn f, void *context, double t, double h, int substeps,
               int n, double *x, const double *u, double *work);

/* x <- Ad x + Bd u (Ad n x n, Bd n x m, row-major) */
void cosim_zoh_step(int n, int m, const double *Ad, const double *Bd, double *x,
                    const double *u);

/* Ad = expm(A h), Bd = int_0^h expm(A s) ds B, by the exponential of [[A, B], [0, 0]] h */
void cosim_zoh(int n, int m, const double *A, const double *B, double h, double *Ad,
               double *Bd);

/* -- the model instance ----------------------------------------------------------------- */
#include "model.h"

typedef struct {
    double time;
    double p[MODEL_ARRAY(MODEL_NP)];
    double x[MODEL_ARRAY(MODEL_NX)];
    double u[MODEL_ARRAY(MODEL_NU)];
    double y[MODEL_ARRAY(MODEL_NY)];
    double dx[MODEL_ARRAY(MODEL_NX)];
    double zoh[MODEL_ARRAY(MODEL_NZOH)];
    double zoh_h;
    int x_set[MODEL_ARRAY(MODEL_NX)];   /* state set explicitly (not from parameters) */
    int outputs_valid;
    int derivatives_valid;
    int initialized;                    /* initialization mode has been left */
} CosimData;

/* every function returning int: 0 ok, 1 error with a message written to msg */
void cosim_data_init(CosimData *d, double start_time);
void cosim_data_start(CosimData *d);           /* leaving initialization mode */
int cosim_set_real(CosimData *d, unsigned vr, double value, char *msg, size_t size);
int cosim_get_real(CosimData *d, unsigned vr, double *value, char *msg, size_t size);
int cosim_do_step(CosimData *d, double t, double h, char *msg, size_t size);
int cosim_set_time(CosimData *d, double t, char *msg, size_t size);
int cosim_set_states(CosimData *d, const double *x, size_t nx, char *msg, size_t size);
int cosim_get_derivatives(CosimData *d, double *dx, size_t nx, char *msg, size_t size);

/* FMU state serialisation: a header with the GUID, then the bytes of CosimData */
size_t cosim_serialized_size(void);
void cosim_serialize(const CosimData *d, char *bytes);
int cosim_deserialize(CosimData *d, const char *bytes, size_t n, char *msg, size_t size);

#endif
