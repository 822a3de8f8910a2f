/* A joined model-exchange FMU's stage calls as a CPython extension (cosim.fmi.importer.
   me_stages_c): ``outputs(m, t, x, u)`` and ``derivatives(m, t, x, u)`` of the block
   contract, calling the FMU's FMI functions directly (their addresses from the loaded
   library), the values converted once between Python floats and C doubles. The same calls
   with the same values as cosim.fmi.importer.me_stages' Python functions:

   - the FMU's time and states are set only when they differ from the last ones set by
     these calls (``point``: the block's ``_point`` list; a Python path that moves the FMU
     sets its items to None, so the next call sets them again);
   - outputs: the fed-through inputs (one SetReal of them, when they changed), one GetReal;
   - derivatives: every input (one SetReal, when they differ from the last ones set: the
     block's ``_last_inputs``, this object's own copy while it holds the marker), one
     GetDerivatives.

   A status above fmi2Warning calls ``fail(function, status, t, doing)``, which raises the
   block's failure (block name and time); NULL is then returned with that exception set. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stddef.h>
#include <string.h>

typedef int (*fn_time)(void *, double);
typedef int (*fn_states)(void *, const double *, size_t);
typedef int (*fn_get2)(void *, const unsigned int *, size_t, double *);
typedef int (*fn_set2)(void *, const unsigned int *, size_t, const double *);
typedef int (*fn_get3)(void *, const unsigned int *, size_t, double *, size_t);
typedef int (*fn_set3)(void *, const unsigned int *, size_t, const double *, size_t);

enum { F_GET, F_SET, F_SET_TIME, F_SET_STATES, F_GET_DERIVATIVES };
enum { D_SETTING, D_READING, D_DERIVATIVES };

#define MAX_VALUES 4096

typedef struct {
    PyObject_HEAD
    void *component;
    void *get, *set;
    fn_time set_time;
    fn_states set_states;
    fn_states get_derivatives;
    int version;
    const unsigned int *vr_in, *vr_fed, *vr_out;
    Py_ssize_t n_vr_in, n_vr_fed, n_vr_out;        /* value references */
    Py_ssize_t n_in, n_fed, n_out, nx;             /* values */
    Py_ssize_t n_ports, n_fed_ports, n_out_ports;
    Py_ssize_t *fed_ports;                          /* input port indices fed through */
    Py_ssize_t *bounds;                             /* output ports: start, end */
    int all_fed;
    PyObject *block, *point, *fail, *marker;
    double t, *x, *dx, *in, *fed, *out, *last_in;
    int fed_valid;                                  /* ``last_fed`` of the Python calls */
} Stage;

static PyObject *s_model_time, *s_at_point, *s_last_inputs;

static void stage_dealloc(Stage *self) {
    Py_XDECREF(self->block); Py_XDECREF(self->point); Py_XDECREF(self->fail);
    Py_XDECREF(self->marker);
    PyMem_Free(self->x); PyMem_Free(self->fed_ports); PyMem_Free(self->bounds);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyObject *failed(Stage *self, int function, int status, double t, int doing) {
    PyObject *r = PyObject_CallFunction(self->fail, "iidi", function, status, t, doing);
    Py_XDECREF(r);
    if (!PyErr_Occurred()) PyErr_SetString(PyExc_RuntimeError, "FMI call failed");
    return NULL;
}

/* a sequence of floats into values[0..n) (n its length, checked) */
static int read_floats(PyObject *seq, double *values, Py_ssize_t n) {
    if (!PyList_Check(seq) && !PyTuple_Check(seq)) {
        PyErr_SetString(PyExc_TypeError, "expected a list of floats"); return -1; }
    if (PySequence_Fast_GET_SIZE(seq) != n) {
        PyErr_SetString(PyExc_ValueError, "wrong number of values"); return -1; }
    PyObject **items = PySequence_Fast_ITEMS(seq);
    for (Py_ssize_t k = 0; k < n; k++) {
        PyObject *v = items[k];
        values[k] = PyFloat_CheckExact(v) ? PyFloat_AS_DOUBLE(v) : PyFloat_AsDouble(v);
        if (values[k] == -1.0 && PyErr_Occurred()) return -1;
    }
    return 0;
}

/* the elements of the given input ports of u (a list of lists), flat, into values;
   returns how many, or -1 */
static Py_ssize_t flatten(PyObject *u, const Py_ssize_t *ports, Py_ssize_t n_ports,
                          double *values, Py_ssize_t capacity) {
    if (!PyList_Check(u) && !PyTuple_Check(u)) {
        PyErr_SetString(PyExc_TypeError, "expected a list of ports"); return -1; }
    Py_ssize_t n = 0, size = PySequence_Fast_GET_SIZE(u);
    for (Py_ssize_t k = 0; k < n_ports; k++) {
        Py_ssize_t p = ports ? ports[k] : k;
        if (p >= size) { PyErr_SetString(PyExc_ValueError, "missing input port"); return -1; }
        PyObject *port = PySequence_Fast_GET_ITEM(u, p);
        if (!PyList_Check(port) && !PyTuple_Check(port)) {
            PyErr_SetString(PyExc_TypeError, "expected a list of floats"); return -1; }
        Py_ssize_t m = PySequence_Fast_GET_SIZE(port);
        if (n + m > capacity) { PyErr_SetString(PyExc_ValueError, "too many inputs"); return -1; }
        if (read_floats(port, values + n, m) < 0) return -1;
        n += m;
    }
    return n;
}

static int same(const double *a, const double *b, Py_ssize_t n) {
    for (Py_ssize_t k = 0; k < n; k++) if (a[k] != b[k]) return 0;
    return 1;
}

static int set_values(Stage *self, const unsigned int *vrs, Py_ssize_t n_vr,
                      const double *values, Py_ssize_t n) {
    if (self->version == 3)
        return ((fn_set3)self->set)(self->component, vrs, (size_t)n_vr, values, (size_t)n);
    return ((fn_set2)self->set)(self->component, vrs, (size_t)n_vr, values);
}

/* the FMU at (t, x): each set only if it differs from the last one these calls set */
static int at(Stage *self, double t, PyObject *xs) {
    double x[MAX_VALUES];
    if (PyList_GET_ITEM(self->point, 0) == Py_None || t != self->t) {
        PyObject *time = PyFloat_FromDouble(t);
        if (!time || PyObject_SetAttr(self->block, s_model_time, time) < 0) {
            Py_XDECREF(time); return -1; }
        Py_DECREF(time);
        int status = self->set_time(self->component, t);
        if (status > 1) { failed(self, F_SET_TIME, status, t, D_SETTING); return -1; }
        self->t = t;
        PyList_SetItem(self->point, 0, Py_NewRef(self->marker));
    }
    if (!self->nx) return 0;
    if (read_floats(xs, x, self->nx) < 0) return -1;
    if (PyList_GET_ITEM(self->point, 1) == Py_None || !same(x, self->x, self->nx)) {
        memcpy(self->x, x, sizeof(double) * self->nx);
        int status = self->set_states(self->component, self->x, (size_t)self->nx);
        if (status > 1) { failed(self, F_SET_STATES, status, t, D_SETTING); return -1; }
        PyList_SetItem(self->point, 1, Py_NewRef(self->marker));
    }
    return 0;
}

static PyObject *floats(const double *values, Py_ssize_t n) {
    PyObject *list = PyList_New(n);
    if (!list) return NULL;
    for (Py_ssize_t k = 0; k < n; k++) {
        PyObject *v = PyFloat_FromDouble(values[k]);
        if (!v) { Py_DECREF(list); return NULL; }
        PyList_SET_ITEM(list, k, v);
    }
    return list;
}

static int parse(PyObject *const *args, Py_ssize_t nargs, double *t) {
    if (nargs != 4) { PyErr_SetString(PyExc_TypeError, "expected (m, t, x, u)"); return -1; }
    *t = PyFloat_AsDouble(args[1]);
    return (*t == -1.0 && PyErr_Occurred()) ? -1 : 0;
}

static PyObject *stage_outputs(Stage *self, PyObject *const *args, Py_ssize_t nargs) {
    double t;
    if (parse(args, nargs, &t) < 0 || at(self, t, args[2]) < 0) return NULL;
    if (self->n_fed_ports) {
        double fed[MAX_VALUES];
        Py_ssize_t n = flatten(args[3], self->fed_ports, self->n_fed_ports, fed, MAX_VALUES);
        if (n < 0) return NULL;
        if (n != self->n_fed) { PyErr_SetString(PyExc_ValueError, "wrong inputs"); return NULL; }
        if (!self->fed_valid || !same(fed, self->fed, n)) {
            memcpy(self->fed, fed, sizeof(double) * n);
            int status = set_values(self, self->vr_fed, self->n_vr_fed, self->fed, n);
            if (status > 1) return failed(self, F_SET, status, t, D_READING);
            self->fed_valid = 1;
            if (self->all_fed) memcpy(self->last_in, fed, sizeof(double) * n);
            if (PyObject_SetAttr(self->block, s_last_inputs,
                                 self->all_fed ? self->marker : Py_None) < 0) return NULL;
        }
    }
    int status = self->version == 3
        ? ((fn_get3)self->get)(self->component, self->vr_out, (size_t)self->n_vr_out,
                               self->out, (size_t)self->n_out)
        : ((fn_get2)self->get)(self->component, self->vr_out, (size_t)self->n_vr_out,
                               self->out);
    if (status > 1) return failed(self, F_GET, status, t, D_READING);
    PyObject *ports = PyList_New(self->n_out_ports);
    if (!ports) return NULL;
    for (Py_ssize_t k = 0; k < self->n_out_ports; k++) {
        Py_ssize_t a = self->bounds[2 * k], b = self->bounds[2 * k + 1];
        PyObject *port = floats(self->out + a, b - a);
        if (!port) { Py_DECREF(ports); return NULL; }
        PyList_SET_ITEM(ports, k, port);
    }
    return ports;
}

static PyObject *stage_derivatives(Stage *self, PyObject *const *args, Py_ssize_t nargs) {
    double t;
    if (parse(args, nargs, &t) < 0) return NULL;
    if (PyObject_SetAttr(self->block, s_at_point, Py_False) < 0) return NULL;
    if (at(self, t, args[2]) < 0) return NULL;
    double in[MAX_VALUES];
    Py_ssize_t n = flatten(args[3], NULL, self->n_ports, in, MAX_VALUES);
    if (n < 0) return NULL;
    if (n) {
        if (n != self->n_in) { PyErr_SetString(PyExc_ValueError, "wrong inputs"); return NULL; }
        PyObject *last = PyObject_GetAttr(self->block, s_last_inputs);
        if (!last) return NULL;
        int held = last == self->marker;
        Py_DECREF(last);
        if (!held || !same(in, self->last_in, n)) {
            memcpy(self->in, in, sizeof(double) * n);
            int status = set_values(self, self->vr_in, self->n_vr_in, self->in, n);
            if (status > 1) return failed(self, F_SET, status, t, D_SETTING);
            memcpy(self->last_in, in, sizeof(double) * n);
            if (PyObject_SetAttr(self->block, s_last_inputs, self->marker) < 0) return NULL;
            self->fed_valid = 0;
        }
    }
    if (!self->nx) return PyList_New(0);
    int status = self->get_derivatives(self->component, self->dx, (size_t)self->nx);
    if (status > 1) return failed(self, F_GET_DERIVATIVES, status, t, D_DERIVATIVES);
    return floats(self->dx, self->nx);
}

static PyMethodDef stage_methods[] = {
    {"outputs", (PyCFunction)(void (*)(void))stage_outputs, METH_FASTCALL,
     "outputs(m, t, x, u): the outputs per port at (t, x) with the fed-through inputs"},
    {"derivatives", (PyCFunction)(void (*)(void))stage_derivatives, METH_FASTCALL,
     "derivatives(m, t, x, u): dx/dt at (t, x) with the inputs u"},
    {NULL, NULL, 0, NULL}};

static PyTypeObject StageType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "me_stage.Stage",
    .tp_basicsize = sizeof(Stage),
    .tp_dealloc = (destructor)stage_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_methods = stage_methods,
};

static int sizes(PyObject *seq, Py_ssize_t **out, Py_ssize_t *n) {
    PyObject *fast = PySequence_Fast(seq, "expected a sequence of ints");
    if (!fast) return -1;
    *n = PySequence_Fast_GET_SIZE(fast);
    *out = PyMem_Calloc(*n ? *n : 1, sizeof(Py_ssize_t));
    if (!*out) { Py_DECREF(fast); PyErr_NoMemory(); return -1; }
    for (Py_ssize_t k = 0; k < *n; k++) {
        (*out)[k] = PyLong_AsSsize_t(PySequence_Fast_GET_ITEM(fast, k));
        if ((*out)[k] < 0) {
            Py_DECREF(fast);
            if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "negative size");
            return -1;
        }
    }
    Py_DECREF(fast);
    return 0;
}

/* make(block, point, fail, marker, functions, value_references, counts, fed_ports,
        bounds, n_ports, version):
   functions (component, get, set, set_time, set_states, get_derivatives) as addresses;
   value_references (vr_in, vr_fed, vr_out) as addresses; counts (n_vr_in, n_in,
   n_vr_fed, n_fed, n_vr_out, n_out, nx); bounds flat (start, end) per output port */
static PyObject *make(PyObject *module, PyObject *args) {
    PyObject *block, *point, *fail, *marker, *fed_ports, *bounds;
    unsigned long long component, get, set, set_time, set_states, get_dx, vin, vfed, vout;
    Py_ssize_t n_vr_in, n_in, n_vr_fed, n_fed, n_vr_out, n_out, nx, n_ports;
    int version;
    if (!PyArg_ParseTuple(args, "OO!OO(KKKKKK)(KKK)(nnnnnnn)OOni", &block, &PyList_Type,
                          &point, &fail, &marker, &component, &get, &set, &set_time,
                          &set_states, &get_dx, &vin, &vfed, &vout, &n_vr_in, &n_in,
                          &n_vr_fed, &n_fed, &n_vr_out, &n_out, &nx, &fed_ports, &bounds,
                          &n_ports, &version))
        return NULL;
    if (PyList_GET_SIZE(point) != 2 || n_in > MAX_VALUES || n_out > MAX_VALUES
            || nx > MAX_VALUES || n_fed > n_in) {
        PyErr_SetString(PyExc_ValueError, "unsupported sizes"); return NULL; }
    Stage *self = PyObject_New(Stage, &StageType);
    if (!self) return NULL;
    self->block = Py_NewRef(block); self->point = Py_NewRef(point);
    self->fail = Py_NewRef(fail); self->marker = Py_NewRef(marker);
    self->fed_ports = NULL; self->bounds = NULL;
    Py_ssize_t total = 2 * (nx ? nx : 1) + 3 * (n_in ? n_in : 1) + (n_out ? n_out : 1);
    self->x = PyMem_Calloc(total, sizeof(double));
    if (!self->x) { Py_DECREF(self); return PyErr_NoMemory(); }
    self->dx = self->x + (nx ? nx : 1);
    self->in = self->dx + (nx ? nx : 1);
    self->fed = self->in + (n_in ? n_in : 1);
    self->last_in = self->fed + (n_in ? n_in : 1);
    self->out = self->last_in + (n_in ? n_in : 1);
    self->component = (void *)(uintptr_t)component;
    self->get = (void *)(uintptr_t)get; self->set = (void *)(uintptr_t)set;
    self->set_time = (fn_time)(uintptr_t)set_time;
    self->set_states = (fn_states)(uintptr_t)set_states;
    self->get_derivatives = (fn_states)(uintptr_t)get_dx;
    self->vr_in = (const unsigned int *)(uintptr_t)vin;
    self->vr_fed = (const unsigned int *)(uintptr_t)vfed;
    self->vr_out = (const unsigned int *)(uintptr_t)vout;
    self->n_vr_in = n_vr_in; self->n_in = n_in; self->n_vr_fed = n_vr_fed;
    self->n_fed = n_fed; self->n_vr_out = n_vr_out; self->n_out = n_out; self->nx = nx;
    self->n_ports = n_ports; self->version = version; self->t = 0.0; self->fed_valid = 0;
    Py_ssize_t n_bounds;
    if (sizes(fed_ports, &self->fed_ports, &self->n_fed_ports) < 0
            || sizes(bounds, &self->bounds, &n_bounds) < 0) { Py_DECREF(self); return NULL; }
    self->n_out_ports = n_bounds / 2;
    self->all_fed = self->n_fed_ports == n_ports;
    for (Py_ssize_t k = 0; k < n_bounds; k++)
        if (self->bounds[k] > n_out) {
            PyErr_SetString(PyExc_ValueError, "bounds"); Py_DECREF(self); return NULL; }
    return (PyObject *)self;
}

static PyMethodDef module_methods[] = {
    {"make", make, METH_VARARGS, "A Stage (see the module's C source)."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "me_stage", NULL, -1,
                                    module_methods};

PyMODINIT_FUNC PyInit_me_stage(void) {
    if (PyType_Ready(&StageType) < 0) return NULL;
    s_model_time = PyUnicode_InternFromString("model_time");
    s_at_point = PyUnicode_InternFromString("_at_point");
    s_last_inputs = PyUnicode_InternFromString("_last_inputs");
    if (!s_model_time || !s_at_point || !s_last_inputs) return NULL;
    return PyModule_Create(&module);
}
