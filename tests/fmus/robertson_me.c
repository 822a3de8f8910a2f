/* Test FMU (FMI 2.0 Model Exchange): Robertson's stiff chemical kinetics, no inputs, no
 * outputs (the states are locals, as in the Reference FMUs' Roberts):
 *   y1' = -0.04 y1 + 1e4 y2 y3,  y2' = 0.04 y1 - 1e4 y2 y3 - 3e7 y2^2,  y3' = 3e7 y2^2,
 * y(0) = (1, 0, 0). The equations are the textbook ones (Robertson 1966); the code is
 * written for the cosim tests.
 */
#define MODEL_GUID "{0c7d2e4b-5a6f-4b18-9e3d-1f2a3b4c5d6e}"
#define N_REALS 6
#define N_STATES 3
#define N_INDICATORS 0
enum { Y1, Y2, Y3, DY1, DY2, DY3 };
#define STATE_VRS {Y1, Y2, Y3}
#define DERIVATIVE_VRS {DY1, DY2, DY3}

typedef struct { int unused; } ModelData;

#include "fmi2_frame.h"

static void model_start(Instance *c) { c->r[Y1] = 1.0; c->r[Y2] = 0.0; c->r[Y3] = 0.0; }

static void model_update(Instance *c) {
    double y1 = c->r[Y1], y2 = c->r[Y2], y3 = c->r[Y3];
    c->r[DY1] = -0.04 * y1 + 1e4 * y2 * y3;
    c->r[DY2] = 0.04 * y1 - 1e4 * y2 * y3 - 3e7 * y2 * y2;
    c->r[DY3] = 3e7 * y2 * y2;
}

static void model_indicators(Instance *c, double z[]) { (void)c; (void)z; }
static int model_check(Instance *c, const char *function) { (void)c; (void)function; return fmi2OK; }
static int model_event(Instance *c, void *p) { (void)p; model_update(c); return fmi2OK; }
static int model_do_step(Instance *c, double t, double h) { return unsupported(c, "fmi2DoStep"); }
