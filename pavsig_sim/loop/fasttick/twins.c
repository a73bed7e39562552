/* The compiled kernels one at a time, for the kernel-level tests (tests/loop/test_twins.py):
 * the signaller's step (normaliser, tile coder, direction rule, learners, token rule), the
 * learned look-ahead (position GVFs, latency estimator, controller), the automotion sequencer
 * and the velocity goal, each callable on its own, so a test that runs
 * a Python unit and its twin side by side names the kernel that differs. */
#include "fasttick.h"

#include <math.h>

/* ------------------------------------------------------------------ SignallerTwin */

typedef struct {
    PyObject_HEAD
    Learner l;
    int ok;
} SignallerTwin;

static int st_init(SignallerTwin *S, PyObject *args, PyObject *kwds)
{
    PyObject *spec;
    static char *kwlist[] = {"spec", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "O!", kwlist, &PyDict_Type, &spec)) return -1;
    if (S->ok) {
        PyErr_SetString(PyExc_RuntimeError, "SignallerTwin is initialised once");
        return -1;
    }
    if (learner_init(&S->l, spec) < 0) { learner_free(&S->l); return -1; }
    S->ok = 1;
    return 0;
}

static int st_traverse(SignallerTwin *S, visitproc visit, void *arg)
{
    if (S->ok) { Py_VISIT(S->l.right.obj); Py_VISIT(S->l.left.obj); }
    if (S->ok && S->l.learned) {
        Py_VISIT(S->l.learned->est.obj);
        Py_VISIT(S->l.learned->est.add);
    }
    return 0;
}

static void st_dealloc(SignallerTwin *S)
{
    PyObject_GC_UnTrack(S);
    if (S->ok) learner_free(&S->l);
    Py_TYPE(S)->tp_free((PyObject *)S);
}

static PyObject *st_step(SignallerTwin *S, PyObject *args)
{
    Reading r;
    if (!S->ok) {
        PyErr_SetString(PyExc_RuntimeError, "SignallerTwin: not initialised");
        return NULL;
    }
    if (!PyArg_ParseTuple(args, "d(LL)(LL)(LL)(LLL)", &r.t_s, &r.pos[0], &r.pos[1],
                          &r.speed[0], &r.speed[1], &r.load[0], &r.load[1], &r.adc[0],
                          &r.adc[1], &r.adc[2]))
        return NULL;
    Signal s;
    if (learner_step(&S->l, &r, &s) < 0) return NULL;
    return Py_BuildValue("{s:d,s:d,s:d,s:d,s:d,s:d,s:d,s:d,s:i,s:i,s:i,s:i,s:L,s:d,s:d}", "sp",
                         s.sp, "sv", s.sv, "ep", s.ep, "ev", s.ev, "cumulant", s.cumulant,
                         "pred_visited", s.pred_visited, "pred_signal", s.pred_signal, "delta",
                         s.delta, "token", s.token, "source", s.source, "contact", s.contact,
                         "heading", s.heading, "lookahead_bins", s.lookahead_bins,
                         "pred_displacement", s.pred_displacement, "learned_latency_s",
                         s.learned_latency_s);
}

static PyObject *st_state(SignallerTwin *S, PyObject *Py_UNUSED(ignored))
{
    if (!S->ok) {
        PyErr_SetString(PyExc_RuntimeError, "SignallerTwin: not initialised");
        return NULL;
    }
    return learner_state(&S->l);
}

static PyMethodDef st_methods[] = {
    {"step", (PyCFunction)st_step, METH_VARARGS,
     "step(t_s, pos, speed, load, adc): Signaller.step on one reading; its values as a dict."},
    {"state", (PyCFunction)st_state, METH_NOARGS,
     "Writes the learners' scalars back into them; returns the signaller's (x_last, ...)."},
    {NULL, NULL, 0, NULL}};

PyTypeObject SignallerTwinType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "pavsig_sim.loop._fasttick.SignallerTwin",
    .tp_doc = "SignallerTwin(spec): the compiled signaller step on its own (fast.signaller_spec).",
    .tp_basicsize = sizeof(SignallerTwin),
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_GC,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)st_init,
    .tp_dealloc = (destructor)st_dealloc,
    .tp_traverse = (traverseproc)st_traverse,
    .tp_methods = st_methods,
};

/* ------------------------------------------------------------------ AutomotionTwin */

typedef struct {
    PyObject_HEAD
    Automotion a;
    PyObject *states;  /* the phase names, code -> str */
} AutomotionTwin;

static int at_init(AutomotionTwin *A, PyObject *args, PyObject *kwds)
{
    PyObject *spec;
    static char *kwlist[] = {"spec", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "O!", kwlist, &PyDict_Type, &spec)) return -1;
    Py_CLEAR(A->states);
    A->states = PyList_New(0);
    if (A->states == NULL) return -1;
    return automotion_init(&A->a, spec, A->states);
}

static void at_dealloc(AutomotionTwin *A)
{
    Py_CLEAR(A->states);
    Py_TYPE(A)->tp_free((PyObject *)A);
}

static PyObject *at_act(AutomotionTwin *A, PyObject *args)
{
    double t_s, velocity;
    long long shoulder, goal, speed;
    int has_goal, code;
    if (A->states == NULL) {
        PyErr_SetString(PyExc_RuntimeError, "AutomotionTwin: not initialised");
        return NULL;
    }
    if (!PyArg_ParseTuple(args, "dL", &t_s, &shoulder)) return NULL;
    automotion_act(&A->a, t_s, shoulder, &velocity, &has_goal, &goal, &speed, &code);
    PyObject *g = has_goal ? PyLong_FromLongLong(goal) : Py_NewRef(Py_None);
    if (g == NULL) return NULL;
    return Py_BuildValue("(dNLO)", velocity, g, speed, PyList_GET_ITEM(A->states, code));
}

static PyObject *at_perceive(AutomotionTwin *A, PyObject *arg)
{
    double now_s = PyFloat_AsDouble(arg);
    if (now_s == -1.0 && PyErr_Occurred()) return NULL;
    automotion_perceive(&A->a, now_s);
    Py_RETURN_NONE;
}

static PyObject *at_next_fire(AutomotionTwin *A, PyObject *arg)
{
    double t_s = PyFloat_AsDouble(arg);
    if (t_s == -1.0 && PyErr_Occurred()) return NULL;
    if (!(A->a.timer_period_s > 0.0)) {
        PyErr_SetString(PyExc_ValueError, "AutomotionTwin: the sequencer has no timer");
        return NULL;
    }
    return PyFloat_FromDouble(automotion_next_fire_s(&A->a, t_s));
}

static PyObject *at_motions(AutomotionTwin *A, void *c)
{
    (void)c;
    return PyLong_FromLongLong(A->a.motions_done);
}

static PyMethodDef at_methods[] = {
    {"act", (PyCFunction)at_act, METH_VARARGS,
     "act(t_s, shoulder_ticks): (velocity_units, goal_ticks, speed_units, state)."},
    {"perceive", (PyCFunction)at_perceive, METH_O, "perceive(now_s): a token delivered now."},
    {"next_fire_s", (PyCFunction)at_next_fire, METH_O,
     "next_fire_s(t_s): SequencerTimer.next_fire_s, the timer's first firing at or after t_s."},
    {NULL, NULL, 0, NULL}};

static PyGetSetDef at_getset[] = {
    {"motions_done", (getter)at_motions, NULL, "Motions completed so far.", NULL},
    {NULL, NULL, NULL, NULL, NULL}};

PyTypeObject AutomotionTwinType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "pavsig_sim.loop._fasttick.AutomotionTwin",
    .tp_doc = "AutomotionTwin(spec): the compiled automotion sequencer (fast.automotion_spec).",
    .tp_basicsize = sizeof(AutomotionTwin),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)at_init,
    .tp_dealloc = (destructor)at_dealloc,
    .tp_methods = at_methods,
    .tp_getset = at_getset,
};

/* ------------------------------------------------------------------ velocity_goal */

PyObject *twin_velocity_goal(PyObject *self, PyObject *args)
{
    (void)self;
    GoalRule g;
    long long present;
    double v;
    if (!PyArg_ParseTuple(args, "Ld(LLL)ddp", &present, &v, &g.lo, &g.hi, &g.cap, &g.horizon_s,
                          &g.ticks_per_s_per_unit, &g.goal_at_limit))
        return NULL;
    if (!isfinite(v)) {
        PyErr_SetString(PyExc_ValueError, "velocity_goal: a non-finite velocity");
        return NULL;
    }
    long long goal, speed;
    goal_for_velocity(&g, present, v, &goal, &speed);
    return Py_BuildValue("(LL)", goal, speed);
}

/* ramp_velocity(ramp, t_s) and the speed the person models command with it. */
PyObject *twin_ramp_velocity(PyObject *self, PyObject *args)
{
    (void)self;
    Ramp r;
    double t;
    if (!PyArg_ParseTuple(args, "(dddd)d", &r.t0, &r.t1, &r.v0, &r.v1, &t)) return NULL;
    double v = ramp_velocity(&r, t);
    return Py_BuildValue("(dL)", v, stick_speed_units(v));
}

/* ------------------------------------------------------------------ LookaheadTwin */

typedef struct {
    PyObject_HEAD
    Lookahead la;
    int ok;
} LookaheadTwin;

static int lt_init(LookaheadTwin *L, PyObject *args, PyObject *kwds)
{
    PyObject *spec;
    static char *kwlist[] = {"spec", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "O!", kwlist, &PyDict_Type, &spec)) return -1;
    if (L->ok) {
        PyErr_SetString(PyExc_RuntimeError, "LookaheadTwin is initialised once");
        return -1;
    }
    if (lookahead_init(&L->la, spec) < 0) { lookahead_free(&L->la); return -1; }
    L->ok = 1;
    return 0;
}

static int lt_traverse(LookaheadTwin *L, visitproc visit, void *arg)
{
    if (L->ok) { Py_VISIT(L->la.est.obj); Py_VISIT(L->la.est.add); }
    return 0;
}

static void lt_dealloc(LookaheadTwin *L)
{
    PyObject_GC_UnTrack(L);
    if (L->ok) lookahead_free(&L->la);
    Py_TYPE(L)->tp_free((PyObject *)L);
}

static int lt_ready(LookaheadTwin *L)
{
    if (L->ok) return 0;
    PyErr_SetString(PyExc_RuntimeError, "LookaheadTwin: not initialised");
    return -1;
}

/* A feature list argument, each index inside the position GVFs' features. */
static int lt_indices(LookaheadTwin *L, PyObject *seq, long long *x, int *n)
{
    return read_indices(seq, x, n, L->la.gvf.n);
}

static PyObject *lt_gvf_update(LookaheadTwin *L, PyObject *args)
{
    PyObject *xl_obj, *x_obj;
    double cumulant, dt_s, rho = 1.0;
    long long xl[MAX_ACTIVE], x[MAX_ACTIVE];
    int nl, nx;
    if (lt_ready(L) < 0 || !PyArg_ParseTuple(args, "OdOd|d", &xl_obj, &cumulant, &x_obj, &dt_s,
                                             &rho))
        return NULL;
    if (lt_indices(L, xl_obj, xl, &nl) < 0 || lt_indices(L, x_obj, x, &nx) < 0) return NULL;
    if (posgvf_update(&L->la.gvf, xl, nl, cumulant, x, nx, dt_s, rho) < 0) return NULL;
    Py_RETURN_NONE;
}

static PyObject *lt_gvf_predict(LookaheadTwin *L, PyObject *arg)
{
    long long x[MAX_ACTIVE];
    int nx;
    double out[MAX_HORIZONS];
    if (lt_ready(L) < 0 || lt_indices(L, arg, x, &nx) < 0) return NULL;
    posgvf_predict(&L->la.gvf, x, nx, out);
    PyObject *list = PyList_New(L->la.gvf.nh);
    if (list == NULL) return NULL;
    for (int h = 0; h < L->la.gvf.nh; h++) {
        PyObject *v = PyFloat_FromDouble(out[h]);
        if (v == NULL) { Py_DECREF(list); return NULL; }
        PyList_SET_ITEM(list, h, v);
    }
    return list;
}

static PyObject *lt_gvf_at(LookaheadTwin *L, PyObject *args)
{
    PyObject *x_obj;
    double horizon_s, trust = 0.0;
    long long x[MAX_ACTIVE];
    int nx;
    if (lt_ready(L) < 0 || !PyArg_ParseTuple(args, "Od|d", &x_obj, &horizon_s, &trust) ||
        lt_indices(L, x_obj, x, &nx) < 0)
        return NULL;
    return PyFloat_FromDouble(posgvf_at(&L->la.gvf, x, nx, horizon_s, trust));
}

static PyObject *lt_est_step(LookaheadTwin *L, PyObject *args)
{
    double t_s, pos_norm;
    int token, heading, contact = 0;
    long long speed;
    if (lt_ready(L) < 0 || !PyArg_ParseTuple(args, "dpLid|p", &t_s, &token, &speed, &heading,
                                             &pos_norm, &contact))
        return NULL;
    if (latest_step(&L->la.est, t_s, token, speed, heading, pos_norm, contact) < 0) return NULL;
    Py_RETURN_NONE;
}

static PyObject *lt_target(LookaheadTwin *L, PyObject *args)
{
    PyObject *x_obj;
    double pos_norm;
    int heading;
    long long speed, x[MAX_ACTIVE], k;
    int nx;
    double disp;
    if (lt_ready(L) < 0 || !PyArg_ParseTuple(args, "OdiL", &x_obj, &pos_norm, &heading, &speed) ||
        lt_indices(L, x_obj, x, &nx) < 0)
        return NULL;
    if (lookahead_target(&L->la, x, nx, pos_norm, heading, speed, &k, &disp) < 0) return NULL;
    return Py_BuildValue("(Ld)", k, disp);
}

static PyObject *lt_observe(LookaheadTwin *L, PyObject *args)
{
    PyObject *x_obj;
    double t_s, pos_norm;
    long long speed, x[MAX_ACTIVE];
    int heading, token, contact = 0, nx;
    if (lt_ready(L) < 0 || !PyArg_ParseTuple(args, "dOdLip|p", &t_s, &x_obj, &pos_norm, &speed,
                                             &heading, &token, &contact) ||
        lt_indices(L, x_obj, x, &nx) < 0)
        return NULL;
    if (lookahead_observe(&L->la, t_s, x, nx, pos_norm, speed, heading, token, contact) < 0)
        return NULL;
    Py_RETURN_NONE;
}

static PyObject *lt_state(LookaheadTwin *L, PyObject *Py_UNUSED(ignored))
{
    if (lt_ready(L) < 0) return NULL;
    return lookahead_state(&L->la);
}

static PyMethodDef lt_methods[] = {
    {"gvf_update", (PyCFunction)lt_gvf_update, METH_VARARGS,
     "gvf_update(x_last, cumulant, x, dt_s, rho=1.0): PositionGVF.update."},
    {"gvf_predict", (PyCFunction)lt_gvf_predict, METH_O, "gvf_predict(x): PositionGVF.predict."},
    {"gvf_at", (PyCFunction)lt_gvf_at, METH_VARARGS,
     "gvf_at(x, horizon_s, trust=0.0): PositionGVF.at."},
    {"est_step", (PyCFunction)lt_est_step, METH_VARARGS,
     "est_step(t_s, token, speed_units, heading, pos_norm, contact=False): "
     "LatencyEstimator.step."},
    {"target", (PyCFunction)lt_target, METH_VARARGS,
     "target(x, pos_norm, heading, speed_units): LearnedLookahead.target, (k, displacement)."},
    {"observe", (PyCFunction)lt_observe, METH_VARARGS,
     "observe(t_s, x, pos_norm, speed_units, heading, token, contact=False): "
     "LearnedLookahead.observe."},
    {"state", (PyCFunction)lt_state, METH_NOARGS,
     "The twins' scalars by the Python objects' names: {lookahead, gvf, latency}."},
    {NULL, NULL, 0, NULL}};

PyTypeObject LookaheadTwinType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "pavsig_sim.loop._fasttick.LookaheadTwin",
    .tp_doc = "LookaheadTwin(spec): the compiled learned look-ahead (fast.learned_spec), its "
              "position GVFs, latency estimator and controller each callable on its own.",
    .tp_basicsize = sizeof(LookaheadTwin),
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_GC,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)lt_init,
    .tp_dealloc = (destructor)lt_dealloc,
    .tp_traverse = (traverseproc)lt_traverse,
    .tp_methods = lt_methods,
};
