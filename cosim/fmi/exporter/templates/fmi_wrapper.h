/* What the FMI 2 and FMI 3 wrappers share: the phases of an instance and the check that a
 * call is allowed in the current one. Part of cosim. fmi2_api.c and fmi3_api.c define
 * FMI_ERROR_STATUS (fmi2Error / fmi3Error) before including it, and error(inst, function,
 * what) before the first use of CHECK; everything else differs in its FMI types. */
#ifndef COSIM_FMI_WRAPPER_H
#define COSIM_FMI_WRAPPER_H

typedef enum { INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED, FAILED } Phase;

/* the call is allowed in the phases of the mask; otherwise an error naming the function */
#define IN(phase) (1 << (phase))
#define ANY_PHASE (IN(INSTANTIATED) | IN(INITIALIZATION) | IN(STEPPING) | IN(TERMINATED))
#define CHECK(c, function, mask) \
    Instance *inst = (Instance *)(c); \
    if (!inst) return FMI_ERROR_STATUS; \
    if (!((mask) & IN(inst->phase))) \
        return error(inst, function, inst->phase == FAILED ? \
                     "the FMU is in the error state (reset or free it)" : \
                     "not allowed in the current state of the FMU");

/* the directional derivatives of model.c (cosim.codegen.c_jacobian): unknowns outputs and
 * state derivatives, knowns states and inputs, at the instance's time, states and inputs; a
 * hybrid model's held outputs and discrete states constant (its instants first brought up
 * to date, as a get of an output does). 0 ok, 1 error with a message in msg. */
int model_directional_derivative(const double *p, double t, const double *x, const double *u,
                                 const double *d, const double *yh, const unsigned *unknowns,
                                 size_t n_unknowns, const unsigned *knowns, size_t n_knowns,
                                 const double *seed, double *sensitivity, char *msg,
                                 size_t size);

static int directional_derivative(CosimData *data, const unsigned *unknowns, size_t nu,
                                  const unsigned *knowns, size_t nk, const double *seed,
                                  double *sensitivity, char *msg, size_t size) {
#if MODEL_HYBRID
    double first;
    if (MODEL_NY > 0 && cosim_get_real(data, VR_Y, &first, msg, size)) return 1;
    const double *discrete = data->hy.d, *held = data->hy.yh;
#else
    const double *discrete = NULL, *held = NULL;
#endif
    return model_directional_derivative(data->p, data->time, data->x, data->u, discrete, held,
                                        unknowns, nu, knowns, nk, seed, sensitivity, msg,
                                        size);
}

#endif
