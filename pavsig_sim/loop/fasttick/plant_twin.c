/* The compiled arm (plant.c) on its own, for the kernel-level tests (tests/loop/
 * test_plant_twin.py): plant_read, plant_command, plant_advance, set_goal and signed_load
 * callable one at a time on a SimArm's space, its state readable after every call, and the
 * three collision callbacks traced call by call (what each saw, what each did), so that a
 * test driving a Python SimArm and this twin with the same calls names the kernel and the
 * call that differ. */
#include "fasttick.h"

#include <stddef.h>
#include <string.h>

enum { CB_BEGIN, CB_PRE_SOLVE, CB_SEPARATE };
static const char *CB_NAMES[] = {"pavsig_begin", "pavsig_pre_solve", "pavsig_separate"};

/* One collision callback call: its inputs (the step, the touching count, for pre_solve the
 * contact points and the forearm's motion) and its effects (the touching count, the contact
 * log's and the closures' newest entries, the force and torque on the forearm). */
typedef struct {
    int kind, wall;
    long long stamp;
    int touching_before, touching_after;
    Py_ssize_t closures_before;
    ContactChange logged;
    Closure closure; int new_closure;
    cpContactPointSet points;
    cpVect velocity, force_before, force_after;
    double angular_velocity, torque_before, torque_after;
} Traced;

typedef struct {
    PyObject_HEAD
    Plant plant;
    int ok;
    Traced *trace; Py_ssize_t trace_n, trace_cap;
    int trace_failed;
    cpVect (*body_force)(void *body);
    double (*body_torque)(void *body);
    cpVect (*body_velocity)(void *body);
} PlantTwin;

static PlantTwin *twin_of(void *data)
{
    Plant *p = ((WallData *)data)->plant;
    return (PlantTwin *)((char *)p - offsetof(PlantTwin, plant));
}

/* Wraps one of plant.c's callbacks: records what it saw, calls it, records what it did. */
static void traced_call(int kind, void (*cb)(void *, void *, void *), void *arb, void *space,
                        void *data)
{
    PlantTwin *T = twin_of(data);
    Plant *p = &T->plant;
    int wall = ((WallData *)data)->wall;
    Traced e;
    memset(&e, 0, sizeof(e));
    e.kind = kind;
    e.wall = wall;
    e.stamp = (long long)p->cp.space_timestamp(p->space);
    e.touching_before = p->touching[wall];
    e.closures_before = p->closures_n;
    if (kind == CB_PRE_SOLVE) {
        e.points = p->cp.arbiter_point_set(arb);
        e.velocity = T->body_velocity(p->fore);
        e.angular_velocity = p->cp.body_angular_velocity(p->fore);
    }
    e.force_before = T->body_force(p->fore);
    e.torque_before = T->body_torque(p->fore);
    cb(arb, space, data);
    e.touching_after = p->touching[wall];
    if (kind != CB_PRE_SOLVE && p->log_n > 0) e.logged = p->log[p->log_n - 1];
    if (p->closures_n > e.closures_before) {
        e.closure = p->closures[p->closures_n - 1];
        e.new_closure = 1;
    }
    e.force_after = T->body_force(p->fore);
    e.torque_after = T->body_torque(p->fore);
    if (grow((void **)&T->trace, &T->trace_cap, T->trace_n + 1, sizeof(Traced)) < 0) {
        PyErr_Clear();  /* inside Chipmunk's step: reported by take_trace */
        T->trace_failed = 1;
        return;
    }
    T->trace[T->trace_n++] = e;
}

static void twin_begin(void *arb, void *space, void *data)
{
    traced_call(CB_BEGIN, pavsig_begin, arb, space, data);
}

static void twin_pre_solve(void *arb, void *space, void *data)
{
    traced_call(CB_PRE_SOLVE, pavsig_pre_solve, arb, space, data);
}

static void twin_separate(void *arb, void *space, void *data)
{
    traced_call(CB_SEPARATE, pavsig_separate, arb, space, data);
}

/* ------------------------------------------------------------------ the type */

static int pt_init(PlantTwin *T, PyObject *args, PyObject *kwds)
{
    PyObject *spec, *probes;
    static char *kwlist[] = {"spec", "probes", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "O!O!", kwlist, &PyDict_Type, &spec,
                                     &PyDict_Type, &probes))
        return -1;
    if (T->ok) {
        PyErr_SetString(PyExc_RuntimeError, "PlantTwin is initialised once");
        return -1;
    }
    void *f, *t, *v;
    if (spec_ptr(probes, "cpBodyGetForce", &f) < 0 || spec_ptr(probes, "cpBodyGetTorque", &t) < 0 ||
        spec_ptr(probes, "cpBodyGetVelocity", &v) < 0)
        return -1;
    memcpy(&T->body_force, &f, sizeof(void *));
    memcpy(&T->body_torque, &t, sizeof(void *));
    memcpy(&T->body_velocity, &v, sizeof(void *));
    if (plant_init(&T->plant, spec) < 0) { plant_free(&T->plant); return -1; }
    T->ok = 1;
    return 0;
}

static int pt_traverse(PlantTwin *T, visitproc visit, void *arg)
{
    if (T->ok) Py_VISIT(T->plant.noise_fn);
    return 0;
}

static int pt_clear(PlantTwin *T)
{
    if (T->ok) Py_CLEAR(T->plant.noise_fn);
    return 0;
}

static void pt_dealloc(PlantTwin *T)
{
    PyObject_GC_UnTrack(T);
    if (T->ok) plant_free(&T->plant);
    PyMem_Free(T->trace);
    Py_TYPE(T)->tp_free((PyObject *)T);
}

static int ready(PlantTwin *T)
{
    if (!T->ok) PyErr_SetString(PyExc_RuntimeError, "PlantTwin: not initialised");
    return T->ok;
}

static PyObject *pt_read(PlantTwin *T, PyObject *arg)
{
    double t_s = PyFloat_AsDouble(arg);
    if ((t_s == -1.0 && PyErr_Occurred()) || !ready(T)) return NULL;
    Reading r;
    if (plant_read(&T->plant, t_s, &r) < 0) return NULL;
    return Py_BuildValue("(d(LL)(LL)(LL)(LLL))", r.t_s, r.pos[0], r.pos[1], r.speed[0],
                         r.speed[1], r.load[0], r.load[1], r.adc[0], r.adc[1], r.adc[2]);
}

static PyObject *pt_command(PlantTwin *T, PyObject *args)
{
    double t_s;
    long long goal, speed;
    if (!PyArg_ParseTuple(args, "dLL", &t_s, &goal, &speed) || !ready(T)) return NULL;
    if (plant_command(&T->plant, t_s, goal, speed) < 0) return NULL;
    Py_RETURN_NONE;
}

static PyObject *pt_advance(PlantTwin *T, PyObject *arg)
{
    double t_s = PyFloat_AsDouble(arg);
    if ((t_s == -1.0 && PyErr_Occurred()) || !ready(T)) return NULL;
    if (plant_advance(&T->plant, t_s) < 0) return NULL;
    Py_RETURN_NONE;
}

static PyObject *pt_set_goal(PlantTwin *T, PyObject *args)
{
    int joint;
    long long goal, speed;
    if (!PyArg_ParseTuple(args, "iLL", &joint, &goal, &speed) || !ready(T)) return NULL;
    if (joint < 0 || joint > 1) {
        PyErr_SetString(PyExc_ValueError, "PlantTwin.set_goal: joint 0 or 1");
        return NULL;
    }
    plant_set_goal(&T->plant, joint, goal, speed);
    Py_RETURN_NONE;
}

/* The arm's bookkeeping after the last call, as SimArm keeps it (see the test). */
static PyObject *pt_probe(PlantTwin *T, PyObject *Py_UNUSED(ignored))
{
    if (!ready(T)) return NULL;
    Plant *p = &T->plant;
    PyObject *row;
    if (p->noise_i > 0) {
        const double *n = &p->noise[7 * (p->noise_i - 1)];
        row = Py_BuildValue("[ddddddd]", n[0], n[1], n[2], n[3], n[4], n[5], n[6]);
    } else {
        row = Py_NewRef(Py_None);
    }
    if (row == NULL) return NULL;
    PyObject *pending = PyList_New(0), *log = PyList_New(0);
    if (pending == NULL || log == NULL) goto fail;
    for (Py_ssize_t i = p->pending_head; i < p->pending_n; i++) {
        Pending e = p->pending[i];
        PyObject *x = Py_BuildValue("(LiLL)", e.step, e.joint, e.goal, e.speed);
        if (x == NULL || PyList_Append(pending, x) < 0) { Py_XDECREF(x); goto fail; }
        Py_DECREF(x);
    }
    for (Py_ssize_t i = p->log_head; i < p->log_n; i++) {
        ContactChange c = p->log[i];
        PyObject *x = Py_BuildValue("(Lii)", c.step, c.wall, c.change);
        if (x == NULL || PyList_Append(log, x) < 0) { Py_XDECREF(x); goto fail; }
        Py_DECREF(x);
    }
    PyObject *last;
    if (p->closures_n > 0) {
        Closure c = p->closures[p->closures_n - 1];
        last = Py_BuildValue("(diO)", c.t_s, c.wall, c.closed ? Py_True : Py_False);
    } else {
        last = Py_NewRef(Py_None);
    }
    if (last == NULL) goto fail;
    return Py_BuildValue(
        "{s:L,s:L,s:d,s:d,s:d,s:L,s:[iii],s:[iii],s:(dd),s:i,s:i,s:N,s:N,s:N,s:n,s:N}",
        "step", p->step, "target", p->target, "target_t", p->target_t, "sample_s", p->sample_s,
        "last_call_s", p->last_call_s, "contact_k", p->contact_k, "touching", p->touching[0],
        p->touching[1], p->touching[2], "closure", p->closure[0], p->closure[1], p->closure[2],
        "phases", p->joints[0].phase, p->joints[1].phase, "noise_i", p->noise_i, "noise_n",
        p->noise_n, "noise_row", row, "pending", pending, "contact_log", log, "closures_n",
        p->closures_n, "last_closure", last);
fail:
    Py_DECREF(row);
    Py_XDECREF(pending);
    Py_XDECREF(log);
    return NULL;
}

/* One traced call as {"callback", "wall", "seen": {...}, "did": {...}} (see Traced). */
static PyObject *traced_dict(const Traced *e)
{
    PyObject *seen = NULL, *did = NULL, *logged = NULL, *closure = NULL;
    if (e->kind == CB_PRE_SOLVE) {
        PyObject *points = PyList_New(0);
        if (points == NULL) return NULL;
        for (int i = 0; i < e->points.count && i < 2; i++) {
            const cpContactPoint *c = &e->points.points[i];
            PyObject *x = Py_BuildValue("((dd)(dd)d)", c->pointA.x, c->pointA.y, c->pointB.x,
                                        c->pointB.y, c->distance);
            if (x == NULL || PyList_Append(points, x) < 0) {
                Py_XDECREF(x);
                Py_DECREF(points);
                return NULL;
            }
            Py_DECREF(x);
        }
        seen = Py_BuildValue("{s:L,s:i,s:(dd),s:N,s:(dd),s:d,s:(dd),s:d}", "step", e->stamp,
                             "touching", e->touching_before, "normal", e->points.normal.x,
                             e->points.normal.y, "points", points, "forearm velocity",
                             e->velocity.x, e->velocity.y, "forearm angular velocity",
                             e->angular_velocity, "force", e->force_before.x,
                             e->force_before.y, "torque", e->torque_before);
        logged = Py_NewRef(Py_None);
    } else {
        seen = Py_BuildValue("{s:L,s:i,s:(dd),s:d}", "step", e->stamp, "touching",
                             e->touching_before, "force", e->force_before.x, e->force_before.y,
                             "torque", e->torque_before);
        logged = Py_BuildValue("(Lii)", e->logged.step, e->logged.wall, e->logged.change);
    }
    closure = e->new_closure ? Py_BuildValue("(diO)", e->closure.t_s, e->closure.wall,
                                             e->closure.closed ? Py_True : Py_False)
                             : Py_NewRef(Py_None);
    if (seen == NULL || logged == NULL || closure == NULL) goto fail;
    did = Py_BuildValue("{s:i,s:N,s:N,s:(dd),s:d}", "touching", e->touching_after, "logged",
                        logged, "closure", closure, "force", e->force_after.x,
                        e->force_after.y, "torque", e->torque_after);
    logged = closure = NULL;  /* stolen by did */
    if (did == NULL) goto fail;
    return Py_BuildValue("{s:s,s:i,s:N,s:N}", "callback", CB_NAMES[e->kind], "wall", e->wall,
                         "seen", seen, "did", did);
fail:
    Py_XDECREF(seen);
    Py_XDECREF(logged);
    Py_XDECREF(closure);
    return NULL;
}

static PyObject *pt_take_trace(PlantTwin *T, PyObject *Py_UNUSED(ignored))
{
    if (T->trace_failed) {
        T->trace_failed = 0;
        T->trace_n = 0;
        return PyErr_NoMemory();
    }
    PyObject *out = PyList_New(T->trace_n);
    if (out == NULL) return NULL;
    for (Py_ssize_t i = 0; i < T->trace_n; i++) {
        PyObject *d = traced_dict(&T->trace[i]);
        if (d == NULL) { Py_DECREF(out); return NULL; }
        PyList_SET_ITEM(out, i, d);
    }
    T->trace_n = 0;
    return out;
}

static PyObject *pt_state(PlantTwin *T, PyObject *Py_UNUSED(ignored))
{
    return ready(T) ? plant_state(&T->plant) : NULL;
}

static PyObject *pt_wall_data(PlantTwin *T, PyObject *arg)
{
    return plant_wall_data(&T->plant, arg);
}

static PyObject *pt_callbacks(PyObject *cls, PyObject *Py_UNUSED(ignored))
{
    (void)cls;
    return callback_addresses(twin_begin, twin_pre_solve, twin_separate);
}

static PyMethodDef pt_methods[] = {
    {"read", (PyCFunction)pt_read, METH_O,
     "read(t_s): plant_read, as (t_s, pos, speed, load, adc), each a tuple per joint/wall."},
    {"command", (PyCFunction)pt_command, METH_VARARGS,
     "command(t_s, goal_ticks, speed_units): plant_command (the shoulder's)."},
    {"advance", (PyCFunction)pt_advance, METH_O, "advance(t_s): plant_advance."},
    {"set_goal", (PyCFunction)pt_set_goal, METH_VARARGS,
     "set_goal(joint, goal_ticks, speed_units): set_goal on joint 0 (shoulder) or 1."},
    {"probe", (PyCFunction)pt_probe, METH_NOARGS, "The arm's bookkeeping now, as a dict."},
    {"state", (PyCFunction)pt_state, METH_NOARGS, "plant_state: what adopt_state takes."},
    {"take_trace", (PyCFunction)pt_take_trace, METH_NOARGS,
     "The collision callback calls since the last take_trace, each as a dict."},
    {"wall_data", (PyCFunction)pt_wall_data, METH_O,
     "Address of wall i's callback data (the collision handler's userData)."},
    {"callbacks", (PyCFunction)pt_callbacks, METH_NOARGS | METH_CLASS,
     "Addresses of the traced callbacks (begin, pre_solve, separate): plant.c's, wrapped."},
    {NULL, NULL, 0, NULL}};

PyTypeObject PlantTwinType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "pavsig_sim.loop._fasttick.PlantTwin",
    .tp_doc = "PlantTwin(spec, probes): the compiled arm on its own (plant.compiled_spec of a "
              "fresh SimArm; probes: addresses of cpBodyGetForce, cpBodyGetTorque, "
              "cpBodyGetVelocity). Restore the arm's collision handlers before it goes.",
    .tp_basicsize = sizeof(PlantTwin),
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_GC,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)pt_init,
    .tp_dealloc = (destructor)pt_dealloc,
    .tp_traverse = (traverseproc)pt_traverse,
    .tp_clear = (inquiry)pt_clear,
    .tp_methods = pt_methods,
};

/* signed_load(err_rad, impulse, load_per_impulse, max_units): plant.c's, as servo.signed_load. */
PyObject *twin_signed_load(PyObject *self, PyObject *args)
{
    (void)self;
    double err, impulse, per_impulse;
    long long max_units;
    if (!PyArg_ParseTuple(args, "dddL", &err, &impulse, &per_impulse, &max_units)) return NULL;
    return PyLong_FromLongLong(plant_signed_load(err, impulse, per_impulse, max_units));
}
