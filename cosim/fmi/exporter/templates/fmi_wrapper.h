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

#endif
