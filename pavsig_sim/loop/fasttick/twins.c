/* The compiled kernels one at a time, for the kernel-level tests (tests/loop/test_twins.py):
 * the signaller's step (normaliser, tile coder, direction rule, learners, token rule), the
 * automotion sequencer and the velocity goal, each callable on its own, so a test that runs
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
    return Py_BuildValue("{s:d,s:d,s:d,s:d,s:d,s:d,s:d,s:d,s:i,s:i,s:i,s:i}", "sp", s.sp, "sv",
                         s.sv, "ep", s.ep, "ev", s.ev, "cumulant", s.cumulant, "pred_visited",
                         s.pred_visited, "pred_signal", s.pred_signal, "delta", s.delta, "token",
                         s.token, "source", s.source, "contact", s.contact, "heading",
                         s.heading);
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
