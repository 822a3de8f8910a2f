/* cosim runtime for hybrid models: the look of the blocks that watch their inputs' jumps
 * (Block.watches_input_jumps: a transport delay) at a point, just before its events and
 * instants (phase 0) and just after them (phase 1), as cosim.solvers.hybrid.HybridMaster.
 * _watch does. Their Resets of d are applied and recorded as no event; one that asks to
 * stop (a delay holding more jumps than its max_jumps) stops the run with its reason.
 * Called by cosim_hybrid.c (one definition for exported FMUs and the compiled engine). */
#include <stdio.h>

#include "cosim_runtime.h"

#if MODEL_HYBRID

int cosim_hybrid_watch(CosimData *d, double t, int phase) {
    CosimHybrid *h = &d->hy;
    double dn[MODEL_ARRAY(MODEL_ND)];
    const char *reason = "";
    for (int i = 0; i < MODEL_ND; i++) dn[i] = h->d[i];
    const int block = model_h_watch(phase, d->p, t, d->x, d->u, h->d, h->yh, dn, &reason);
    for (int i = 0; i < MODEL_ND; i++) h->d[i] = dn[i];
    if (block < 0) return 0;
    if (!h->stopped) {
        h->stopped = 1;
        h->stop_event = -1;
        snprintf(h->stop_reason, sizeof h->stop_reason, "%s", reason);
    }
    return 1;
}

#else
typedef int cosim_jumps_unused;       /* a model without events: nothing here */
#endif
