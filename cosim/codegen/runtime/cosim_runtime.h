/* cosim runtime for generated models: the zero-order-hold step, and the model instance
 * (state, inputs, outputs) behind both FMI 2 and FMI 3 wrappers; the math helpers and
 * the RK4 stepper come from the generated cosim_generated.h. Part of cosim; no FMI types. */
#ifndef COSIM_RUNTIME_H
#define COSIM_RUNTIME_H

#include <stddef.h>

/* the math namespace's helpers and the integration methods' steppers (cosim_rk4, ...),
 * written from cosim.core.mathops and cosim.core.methods by cosim.codegen.c_runtime */
#include "cosim_generated.h"

/* -- exact zero-order hold of linear blocks --------------------------------------------- */
/* x <- Ad x + Bd u (Ad n x n, Bd n x m, row-major) */
void cosim_zoh_step(int n, int m, const double *Ad, const double *Bd, double *x,
                    const double *u);

/* Ad = expm(A h), Bd = int_0^h expm(A s) ds B, by the exponential of [[A, B], [0, 0]] h */
void cosim_zoh(int n, int m, const double *A, const double *B, double h, double *Ad,
               double *Bd);

/* -- the model instance ----------------------------------------------------------------- */
#include "model.h"

#ifndef MODEL_HYBRID
#define MODEL_HYBRID 0
#endif

#if MODEL_HYBRID
/* what the hybrid master reads when it runs: the model's own (model.h's defines and
 * model.c's tables; cosim_hybrid_init points at them), or a compiled run's (its step, event
 * settings, sample periods and time-event tables given at run time: one library serves every
 * value; cosim.solvers.compiled_hybrid) */
typedef struct {
    double step;                              /* the communication grid's step, s */
    double event_tolerance;                   /* s */
    double min_event_interval;                /* s, relative to max(1, |t|) */
    int max_event_iterations;
    const double *clock_period;               /* per clock, s */
    const double *clock_offset;               /* per clock, s */
    const int *timed_first;                   /* per time-event block: its first in times */
    const int *timed_count;                   /* and how many */
    const double *timed_times;                /* s */
} CosimHybridSettings;

/* a compiled run's recorder (NULL in an FMU): the master calls row() where the Python
 * master records a row (kind COSIM_ROW_*: the first one, the one just before an event, the
 * end of a point: recorded if event != 0 or on the record grid), event() at each event e
 * (the crossings in order, then one time event per block) as it is applied */
enum { COSIM_ROW_START = 0, COSIM_ROW_BEFORE_EVENT = 1, COSIM_ROW_POINT = 2 };
typedef struct {
    void *context;
    void (*row)(void *context, double t, int kind, int event);
    void (*event)(void *context, double t, int e);
} CosimHybridRecorder;

/* what the hybrid master keeps between points (cosim_hybrid.c) */
typedef struct {
    double d[MODEL_ARRAY(MODEL_ND)];          /* the discrete states */
    double yh[MODEL_ARRAY(MODEL_NH)];         /* the held outputs of the discrete blocks */
    double z[MODEL_ARRAY(MODEL_NZ)];          /* the crossings at the last point */
    int side[MODEL_ARRAY(MODEL_NZ)];          /* +1, -1, 0: the side of the last value != 0 */
    int zero[MODEL_ARRAY(MODEL_NZ)];          /* at 0, its side already past the crossing */
    int at_zero;                              /* a reset left a crossing at exactly 0 */
    long clock_j[MODEL_ARRAY(MODEL_NCLOCK)];  /* the number of each clock's next instant */
    int timed_pos[MODEL_ARRAY(MODEL_NTIMED)]; /* the position in each time-event table */
    double last_event[MODEL_ARRAY(MODEL_NBLOCKS)];
    int has_last[MODEL_ARRAY(MODEL_NBLOCKS)];
    long events_in_step;
    double t0;                                /* the start time: grid t0 + k MODEL_STEP */
    long k;                                   /* the last grid point reached */
    int deferred;                             /* the last point's instants wait for u */
    int deferred_watch;                       /* and the look after its events (jumps) */
    int deferred_history;                     /* and its history samples, of these: */
    int deferred_timed[MODEL_ARRAY(MODEL_NTIMED)];
    int stopped;                              /* a Reset(stop=True) ended the run */
    int stop_event;                           /* the event that asked to stop */
    char stop_reason[256];
    int failed;                               /* a deferred instant failed: error says why */
    char error[256];
    const CosimHybridSettings *settings;      /* what it reads (see above) */
    const CosimHybridRecorder *recorder;      /* NULL: nothing recorded (an FMU) */
    int on_grid;                              /* the point being handled is a grid point */
    int error_block;                          /* the last failure: its block, time, what */
    double error_time;
    char error_what[256];
} CosimHybrid;
#endif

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
#if MODEL_HYBRID
    CosimHybrid hy;
#endif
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

/* Model Exchange event mode: the events at d->time, the next time event (if any), whether
 * the states changed and the run is to end; the event indicators (n = MODEL_NZ); whether a
 * Reset(stop=True) ended the run */
int cosim_event_update(CosimData *d, int *x_changed, int *terminate, int *next_defined,
                       double *next_time, char *msg, size_t size);
int cosim_get_indicators(CosimData *d, double *z, size_t n, char *msg, size_t size);
int cosim_terminated(const CosimData *d);

#if MODEL_HYBRID
/* the hybrid master (cosim_hybrid.c): 0 ok, 1 error with a message written to msg */
void cosim_hybrid_init(CosimData *d);
/* the settings back to the model's own and no recorder (a state deserialized) */
void cosim_hybrid_rebind(CosimData *d);
/* one segment and the point it ends at, for a run with no end but its grid's (a compiled
 * run: no deferred instants, no inputs to wait for) */
int cosim_hybrid_advance(CosimData *d, char *msg, size_t size);
int cosim_hybrid_begin(CosimData *d, char *msg, size_t size);
void cosim_hybrid_outputs(const CosimData *d, double *y);
void cosim_hybrid_derivatives(const CosimData *d, double *dx);
void cosim_hybrid_indicators(const CosimData *d, double *z);
double cosim_hybrid_next_time(const CosimData *d);      /* INFINITY: none */
int cosim_hybrid_do_step(CosimData *d, double t, double h, char *msg, size_t size);
int cosim_hybrid_event(CosimData *d, int *x_changed, char *msg, size_t size);
/* the sample instants at the end of the last doStep, with the inputs now set */
int cosim_hybrid_flush(CosimData *d, char *msg, size_t size);
/* the input-jump watchers' look at t, before (phase 0) or after (1) the point's events
 * (cosim_jumps.c); 1 if one stopped the run */
int cosim_hybrid_watch(CosimData *d, double t, int phase);
#endif

/* FMU state serialisation: a header with the GUID, then the bytes of CosimData */
size_t cosim_serialized_size(void);
void cosim_serialize(const CosimData *d, char *bytes);
int cosim_deserialize(CosimData *d, const char *bytes, size_t n, char *msg, size_t size);

#endif
