/* The compiled trial loop: the control tick of loop/trial.py's run_trial (the automotion
 * twin and the velocity goal are motion.c, the event queue kernel.c, the module module.c).
 *
 * One tick, in run_trial's order: read the plant, the signaller's step, the operator's
 * command (the automotion twin; any other operator is its Python object, called on the ticks
 * its hold_until_s does not cover), the velocity goal, the plant command, the event log (the
 * Python EventLog.note, called only on ticks where it can change something), the token's delivery, the row, the end
 * check, and the next period (the Python LoopClock's draws, a block at a time). */
#include "fasttick.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

/* ------------------------------------------------------------------ the trial */

typedef struct {
    PyObject_HEAD
    KernelObject *kernel;
    Plant plant; int plant_ok;
    Learner learner; int learner_ok;
    int auto_op; Automotion a;
    PyObject *op, *deliver, *token_cls, *note, *result, *next_periods, *velocity_goal;
    /* A Python operator's hold_until_s (or None), and what its last act returned: reused on
     * the ticks before hold_until, until anything Python runs (an event, a delivery). */
    PyObject *hold_fn;
    double hold_until, held_velocity;
    /* Its ramp_segment (or None): on a ramp, the ticks before ramp_until are evaluated here;
     * ramp_last_s is the last such tick, owed to its ramp_covered before Python acts. */
    PyObject *ramp_fn;
    Ramp ramp;
    int ramp_on, ramp_owed;
    double ramp_until, ramp_last_s;
    int held_has_goal, held_code, motions_known;
    long long held_goal, held_speed, held_motions;
    PyObject *limits_obj;
    int audio; double repeat_s;
    GoalRule goal_rule;
    double max_time_s, t_start, flush_interval_s, next_flush;
    long long target_motions;
    int last_token, last_contact, in_touch, ended, ended_by;
    double last_delivery_s, sim_time_s;
    long long ticks, events;
    double *periods; Py_ssize_t periods_n, periods_i;
    int keep_rows; Row *rows; Py_ssize_t rows_n, rows_cap;
    ColumnSpec *spec; Py_ssize_t n_columns;
    PyObject *tables[N_STR], *state_codes;
} TrialObject;

static int trial_traverse(TrialObject *T, visitproc visit, void *arg)
{
    Py_VISIT(T->kernel); Py_VISIT(T->op); Py_VISIT(T->deliver); Py_VISIT(T->token_cls);
    Py_VISIT(T->hold_fn); Py_VISIT(T->ramp_fn);
    Py_VISIT(T->note); Py_VISIT(T->result); Py_VISIT(T->next_periods);
    Py_VISIT(T->velocity_goal); Py_VISIT(T->limits_obj); Py_VISIT(T->state_codes);
    for (int s = 0; s < N_STR; s++) Py_VISIT(T->tables[s]);
    if (T->plant_ok) Py_VISIT(T->plant.noise_fn);
    if (T->learner_ok) {
        Py_VISIT(T->learner.right.obj); Py_VISIT(T->learner.left.obj);
        Lookahead *la = T->learner.learned;
        if (la) { Py_VISIT(la->est.obj); Py_VISIT(la->est.add); }
    }
    return 0;
}

static int trial_clear(TrialObject *T)
{
    Py_CLEAR(T->kernel); Py_CLEAR(T->op); Py_CLEAR(T->deliver); Py_CLEAR(T->token_cls);
    Py_CLEAR(T->hold_fn); Py_CLEAR(T->ramp_fn);
    Py_CLEAR(T->note); Py_CLEAR(T->result); Py_CLEAR(T->next_periods);
    Py_CLEAR(T->velocity_goal); Py_CLEAR(T->limits_obj); Py_CLEAR(T->state_codes);
    for (int s = 0; s < N_STR; s++) Py_CLEAR(T->tables[s]);
    return 0;
}

static void trial_dealloc(TrialObject *T)
{
    PyObject_GC_UnTrack(T);
    trial_clear(T);
    if (T->plant_ok) plant_free(&T->plant);
    if (T->learner_ok) learner_free(&T->learner);
    PyMem_Free(T->periods);
    PyMem_Free(T->rows);
    PyMem_Free(T->spec);
    Py_TYPE(T)->tp_free((PyObject *)T);
}

static PyObject *obj_item(PyObject *spec, const char *key)  /* a new reference */
{
    PyObject *v = spec_item(spec, key);
    Py_XINCREF(v);
    return v;
}

static int init_operator(TrialObject *T, PyObject *spec)
{
    PyObject *auto_spec = spec_item(spec, "automotion");
    if (auto_spec == NULL) return -1;
    T->op = obj_item(spec, "operator");
    if (T->op == NULL) return -1;
    T->hold_fn = obj_item(spec, "hold");
    if (T->hold_fn == NULL) return -1;
    T->hold_until = -INFINITY;
    T->ramp_fn = obj_item(spec, "ramp");
    if (T->ramp_fn == NULL) return -1;
    T->state_codes = PyDict_New();
    T->tables[S_STATE] = PyList_New(0);
    if (T->state_codes == NULL || T->tables[S_STATE] == NULL) return -1;
    if (auto_spec == Py_None) return 0;
    if (automotion_init(&T->a, auto_spec, T->tables[S_STATE]) < 0) return -1;
    T->auto_op = 1;
    return 0;
}

static int trial_init(TrialObject *T, PyObject *args, PyObject *kwds)
{
    PyObject *spec, *kernel;
    static char *kwlist[] = {"spec", "kernel", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "O!O!", kwlist, &PyDict_Type, &spec,
                                     &KernelType, &kernel))
        return -1;
    if (T->kernel != NULL) {
        PyErr_SetString(PyExc_RuntimeError, "Trial is initialised once");
        return -1;
    }
    T->kernel = (KernelObject *)kernel;
    Py_INCREF(kernel);
    PyObject *plant = spec_item(spec, "plant"), *learner = spec_item(spec, "signaller");
    if (plant == NULL || learner == NULL) return -1;
    if (plant_init(&T->plant, plant) < 0) { plant_free(&T->plant); return -1; }
    T->plant_ok = 1;
    if (learner_init(&T->learner, learner) < 0) { learner_free(&T->learner); return -1; }
    T->learner_ok = 1;
    if (init_operator(T, spec) < 0) return -1;
    long long audio, keep_rows, goal_at_limit;
    if (spec_long(spec, "audio", &audio) < 0 || spec_double(spec, "repeat_s", &T->repeat_s) < 0 ||
        spec_long(spec, "min_ticks", &T->goal_rule.lo) < 0 ||
        spec_long(spec, "max_ticks", &T->goal_rule.hi) < 0 ||
        spec_long(spec, "max_speed_units", &T->goal_rule.cap) < 0 ||
        spec_double(spec, "horizon_s", &T->goal_rule.horizon_s) < 0 ||
        spec_long(spec, "goal_at_limit", &goal_at_limit) < 0 ||
        spec_double(spec, "ticks_per_s_per_speed_unit", &T->goal_rule.ticks_per_s_per_unit) <
            0 ||
        spec_long(spec, "target_motions", &T->target_motions) < 0 ||
        spec_double(spec, "max_time_s", &T->max_time_s) < 0 ||
        spec_double(spec, "flush_interval_s", &T->flush_interval_s) < 0 ||
        spec_long(spec, "keep_rows", &keep_rows) < 0)
        return -1;
    T->audio = audio != 0;
    T->keep_rows = keep_rows != 0;
    T->goal_rule.goal_at_limit = goal_at_limit != 0;
    if (!(T->goal_rule.horizon_s > 0 && isfinite(T->goal_rule.horizon_s))) {
        PyErr_SetString(PyExc_ValueError, "compiled tick: goal horizon must be > 0");
        return -1;
    }
    if ((T->deliver = obj_item(spec, "deliver")) == NULL ||
        (T->token_cls = obj_item(spec, "token")) == NULL ||
        (T->note = obj_item(spec, "note")) == NULL ||
        (T->result = obj_item(spec, "result")) == NULL ||
        (T->next_periods = obj_item(spec, "next_periods")) == NULL ||
        (T->velocity_goal = obj_item(spec, "velocity_goal")) == NULL ||
        (T->limits_obj = obj_item(spec, "limits")) == NULL)
        return -1;
    PyObject *columns = spec_item(spec, "columns");
    if (columns == NULL || rows_parse_spec(columns, &T->spec, &T->n_columns) < 0) return -1;
    T->tables[S_SOURCE] = Py_BuildValue("[sss]", "", "contact", "prediction");
    if (T->tables[S_SOURCE] == NULL) return -1;
    T->t_start = T->kernel->now;
    T->next_flush = T->flush_interval_s;
    T->last_delivery_s = -1e9;
    /* env.process(control()): the first tick now, URGENT */
    return kernel_push(T->kernel, T->kernel->now + 0.0, URGENT, NULL);
}

static int next_period(TrialObject *T, double *out)
{
    if (T->periods_i >= T->periods_n) {
        PyObject *block = PyObject_CallNoArgs(T->next_periods);
        if (block == NULL) return -1;
        PyObject *fast = PySequence_Fast(block, "next_periods() must return a sequence");
        Py_DECREF(block);
        if (fast == NULL) return -1;
        Py_ssize_t n = PySequence_Fast_GET_SIZE(fast);
        if (n < 1) {
            Py_DECREF(fast);
            PyErr_SetString(PyExc_ValueError, "next_periods() returned no period");
            return -1;
        }
        double *p = PyMem_Realloc(T->periods, (size_t)n * sizeof(double));
        if (p == NULL) { Py_DECREF(fast); PyErr_NoMemory(); return -1; }
        T->periods = p;
        for (Py_ssize_t i = 0; i < n; i++) {
            p[i] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(fast, i));
            if (p[i] == -1.0 && PyErr_Occurred()) { Py_DECREF(fast); return -1; }
        }
        Py_DECREF(fast);
        T->periods_n = n;
        T->periods_i = 0;
    }
    *out = T->periods[T->periods_i++];
    return 0;
}

/* core.motion.velocity_goal (both modes); the Python function raises its error for a
 * non-finite value. */
static int velocity_goal(TrialObject *T, long long present_ticks, double v_units,
                         long long *goal_out, long long *speed_out)
{
    if (!isfinite(v_units)) {
        PyObject *r = PyObject_CallFunction(T->velocity_goal, "LdOd", present_ticks, v_units,
                                            T->limits_obj, T->goal_rule.horizon_s);
        Py_XDECREF(r);
        if (r != NULL) PyErr_SetString(PyExc_RuntimeError, "velocity_goal took a non-finite");
        return -1;
    }
    goal_for_velocity(&T->goal_rule, present_ticks, v_units, goal_out, speed_out);
    return 0;
}

static int state_code(TrialObject *T, PyObject *state)
{
    PyObject *code = PyDict_GetItemWithError(T->state_codes, state);
    if (code != NULL) return (int)PyLong_AsLong(code);
    if (PyErr_Occurred()) return -1;
    if (!PyUnicode_Check(state)) {
        PyErr_SetString(PyExc_TypeError, "operator state must be a str");
        return -1;
    }
    Py_ssize_t n = PyList_GET_SIZE(T->tables[S_STATE]);
    if (n >= 65535) {
        PyErr_SetString(PyExc_ValueError, "compiled tick: too many operator states");
        return -1;
    }
    PyObject *v = PyLong_FromSsize_t(n);
    if (v == NULL || PyDict_SetItem(T->state_codes, state, v) < 0 ||
        PyList_Append(T->tables[S_STATE], state) < 0) {
        Py_XDECREF(v);
        return -1;
    }
    Py_DECREF(v);
    return (int)n;
}

static int python_act(TrialObject *T, double t, long long shoulder, double *velocity,
                      int *has_goal, long long *goal, long long *speed, int *code)
{
    PyObject *cmd = PyObject_CallMethod(T->op, "act", "dL", t, shoulder);
    if (cmd == NULL) return -1;
    PyObject *v = PyObject_GetAttrString(cmd, "velocity_units");
    PyObject *g = PyObject_GetAttrString(cmd, "goal_ticks");
    PyObject *s = PyObject_GetAttrString(cmd, "speed_units");
    PyObject *st = PyObject_GetAttrString(cmd, "state");
    int rc = -1;
    if (v && g && s && st) {
        *velocity = PyFloat_AsDouble(v);
        *has_goal = g != Py_None;
        *goal = *has_goal ? PyLong_AsLongLong(g) : 0;
        *speed = PyLong_AsLongLong(s);
        if (!PyErr_Occurred()) {
            *code = state_code(T, st);
            rc = *code < 0 ? -1 : 0;
        }
    }
    Py_XDECREF(v); Py_XDECREF(g); Py_XDECREF(s); Py_XDECREF(st);
    Py_DECREF(cmd);
    return rc;
}

static int operator_motions(TrialObject *T, long long *out)
{
    if (T->auto_op) { *out = T->a.motions_done; return 0; }
    if (T->motions_known) { *out = T->held_motions; return 0; }
    PyObject *m = PyObject_GetAttrString(T->op, "motions_done");
    if (m == NULL) return -1;
    *out = PyLong_AsLongLong(m);
    Py_DECREF(m);
    if (*out == -1 && PyErr_Occurred()) return -1;
    /* The count changes only in the operator's own code (act, perceive): known until then. */
    T->motions_known = T->hold_fn != Py_None;
    T->held_motions = *out;
    return 0;
}

/* Python ran (an event's callback, a delivery): what the operator holds may have changed. */
static void forget_hold(TrialObject *T)
{
    T->hold_until = -INFINITY;
    T->ramp_on = 0;  /* what is owed to ramp_covered stays owed */
    T->motions_known = 0;
}

/* The ticks evaluated here since the operator last acted, told to it before it acts again. */
static int settle_ramp(TrialObject *T)
{
    if (!T->ramp_owed) return 0;
    T->ramp_owed = 0;
    PyObject *r = PyObject_CallMethod(T->op, "ramp_covered", "d", T->ramp_last_s);
    if (r == NULL) return -1;
    Py_DECREF(r);
    return 0;
}

/* After an act with no hold: the ramp the operator is on, if its ramp_segment says one. */
static int ask_ramp(TrialObject *T, double t)
{
    PyObject *seg = PyObject_CallFunction(T->ramp_fn, "d", t);
    if (seg == NULL) return -1;
    if (seg != Py_None) {
        Ramp *r = &T->ramp;
        int ok = PyArg_ParseTuple(seg, "ddddd", &r->t0, &r->t1, &r->v0, &r->v1, &T->ramp_until);
        if (!ok) { Py_DECREF(seg); return -1; }
        T->ramp_on = 1;
    }
    Py_DECREF(seg);
    return 0;
}

/* The Python operator's command: its last one on a tick its hold covers, else its act (and
 * then its hold_until_s, when it has one), or the ramp its ramp_segment describes. */
static int operator_act(TrialObject *T, double t, long long shoulder, double *velocity,
                        int *has_goal, long long *goal, long long *speed, int *code)
{
    if (t < T->hold_until) {
        *velocity = T->held_velocity; *has_goal = T->held_has_goal; *goal = T->held_goal;
        *speed = T->held_speed; *code = T->held_code;
        return 0;
    }
    if (T->ramp_on && t < T->ramp_until) {  /* the command ramp_segment describes */
        *velocity = ramp_velocity(&T->ramp, t); *has_goal = 0; *goal = 0;
        *speed = stick_speed_units(*velocity); *code = T->held_code;
        T->ramp_owed = 1; T->ramp_last_s = t;
        return 0;
    }
    T->ramp_on = 0;
    if (settle_ramp(T) < 0) return -1;
    T->motions_known = 0;
    if (python_act(T, t, shoulder, velocity, has_goal, goal, speed, code) < 0) return -1;
    if (T->hold_fn == Py_None) return 0;
    PyObject *until = PyObject_CallFunction(T->hold_fn, "d", t);
    if (until == NULL) return -1;
    double u = PyFloat_AsDouble(until);
    Py_DECREF(until);
    if (u == -1.0 && PyErr_Occurred()) return -1;
    T->hold_until = u;
    T->held_velocity = *velocity; T->held_has_goal = *has_goal; T->held_goal = *goal;
    T->held_speed = *speed; T->held_code = *code;
    if (u <= t && T->ramp_fn != Py_None && ask_ramp(T, t) < 0) return -1;
    return 0;
}

static const char *SOURCES[3] = {"", "contact", "prediction"};

static int call_note(TrialObject *T, double t, long long motion, const Signal *s,
                     const Reading *r)
{
    PyObject *res = PyObject_CallFunction(
        T->note, "dLOOs(LLL)L", t, motion, s->contact ? Py_True : Py_False,
        s->token ? Py_True : Py_False, SOURCES[s->source], r->adc[0], r->adc[1], r->adc[2],
        r->pos[0]);
    if (res == NULL) return -1;
    Py_DECREF(res);
    PyObject *in_touch = PyObject_GetAttrString(T->result, "_in_touch");
    if (in_touch == NULL) return -1;
    T->in_touch = PyObject_IsTrue(in_touch);
    Py_DECREF(in_touch);
    return T->in_touch < 0 ? -1 : 0;
}

static int deliver(TrialObject *T, double t, int source)
{
    if (T->auto_op && !T->audio) {
        automotion_perceive(&T->a, T->kernel->now);
        return 0;
    }
    forget_hold(T);
    PyObject *token = PyObject_CallFunction(T->token_cls, "ds", t, SOURCES[source]);
    if (token == NULL) return -1;
    PyObject *r;
    if (T->deliver != Py_None) r = PyObject_CallOneArg(T->deliver, token);
    else r = PyObject_CallMethod(T->op, "perceive", "dO", T->kernel->now, token);
    Py_DECREF(token);
    if (r == NULL) return -1;
    Py_DECREF(r);
    return 0;
}

static int append_row(TrialObject *T, double t, long long motion, const Reading *r,
                      const Signal *s, long long goal, long long speed, double velocity,
                      int code)
{
    if (grow((void **)&T->rows, &T->rows_cap, T->rows_n + 1, sizeof(Row)) < 0) return -1;
    Row *w = &T->rows[T->rows_n++];
    w->f[F_T] = t; w->f[F_OBS_T] = r->t_s;
    w->f[F_SP] = s->sp; w->f[F_SV] = s->sv; w->f[F_EP] = s->ep; w->f[F_EV] = s->ev;
    w->f[F_CUMULANT] = s->cumulant; w->f[F_PRED_SIGNAL] = s->pred_signal;
    w->f[F_PRED_VISITED] = s->pred_visited; w->f[F_DELTA] = s->delta;
    w->f[F_VELOCITY] = velocity;
    /* The bins read, and what the learned look-ahead predicts (nan in fixed mode). */
    w->f[F_PRED_DISPLACEMENT] = s->pred_displacement;
    w->f[F_LEARNED_LATENCY] = s->learned_latency_s;
    w->i[I_LOOKAHEAD_BINS] = s->lookahead_bins;
    w->i[I_MOTION] = motion; w->i[I_DIRECTION] = s->heading;
    w->i[I_SH_TICKS] = r->pos[0]; w->i[I_SH_SPEED] = r->speed[0]; w->i[I_SH_LOAD] = r->load[0];
    w->i[I_EL_TICKS] = r->pos[1]; w->i[I_EL_SPEED] = r->speed[1]; w->i[I_EL_LOAD] = r->load[1];
    w->i[I_ADC_L] = r->adc[0]; w->i[I_ADC_R] = r->adc[1]; w->i[I_ADC_B] = r->adc[2];
    w->i[I_CONTACT] = s->contact; w->i[I_TOKEN] = s->token;
    w->i[I_GOAL] = goal; w->i[I_SPEED] = speed;
    w->s[S_SOURCE] = (uint16_t)s->source; w->s[S_STATE] = (uint16_t)code;
    return 0;
}

/* One control tick; sets T->ended when the trial ends. */
static int tick(TrialObject *T)
{
    double t = T->kernel->now;
    Reading r;
    Signal s;
    if (plant_read(&T->plant, t, &r) < 0 || learner_step(&T->learner, &r, &s) < 0) return -1;
    double velocity;
    int has_goal, code;
    long long goal, speed;
    if (T->auto_op) automotion_act(&T->a, t, r.pos[0], &velocity, &has_goal, &goal, &speed, &code);
    else if (operator_act(T, t, r.pos[0], &velocity, &has_goal, &goal, &speed, &code) < 0)
        return -1;
    long long jg, js;
    if (!has_goal) {
        if (velocity_goal(T, r.pos[0], velocity, &jg, &js) < 0) return -1;
    } else {
        jg = goal > T->goal_rule.lo ? goal : T->goal_rule.lo;
        jg = jg < T->goal_rule.hi ? jg : T->goal_rule.hi;
        js = speed < T->goal_rule.cap ? speed : T->goal_rule.cap;
        js = js > 1 ? js : 1;
    }
    if (plant_command(&T->plant, t, jg, js) < 0) return -1;
    long long motion;
    if (operator_motions(T, &motion) < 0) return -1;
    /* EventLog.note changes nothing on a tick without contact, after one without, outside
     * a touch, with the token flag as on the last tick (none, or one held): skip it there
     * (most ticks; a held prediction token lasts hundreds). The log's own last flags then
     * stay what they were, which is what this tick's would have set them to. */
    if (s.contact || T->last_contact || T->in_touch || s.token != T->last_token) {
        if (call_note(T, t, motion, &s, &r) < 0) return -1;
    }
    T->last_contact = s.contact;
    if (s.token && (!T->last_token || t - T->last_delivery_s >= T->repeat_s)) {
        T->last_delivery_s = t;
        if (deliver(T, t, s.source) < 0) return -1;
    }
    T->last_token = s.token;
    T->ticks++;
    if (T->keep_rows && append_row(T, t, motion, &r, &s, jg, js, velocity, code) < 0) return -1;
    T->sim_time_s = t - T->t_start;
    long long done;
    if (operator_motions(T, &done) < 0) return -1;
    if (done >= T->target_motions || t - T->t_start >= T->max_time_s) {
        T->ended_by = done >= T->target_motions ? 0 : 1;
        T->ended = 1;
        T->kernel->stopped = 1;
        return 0;
    }
    double period;
    if (next_period(T, &period) < 0) return -1;
    if (!(period >= 0.0)) {
        PyObject *p = PyFloat_FromDouble(period);
        if (p) PyErr_Format(PyExc_ValueError, "Negative delay %R", p);
        Py_XDECREF(p);
        return -1;
    }
    return kernel_push(T->kernel, T->kernel->now + period, NORMAL, NULL);
}

/* Run to the end of the next stretch (a tick at or past the next flush deadline, as
 * RecordWriter flushes) or of the trial; True when the trial has ended. */
static PyObject *trial_run(TrialObject *T, PyObject *Py_UNUSED(ignored))
{
    KernelObject *k = T->kernel;
    if (k == NULL || !T->plant_ok || !T->learner_ok) {
        PyErr_SetString(PyExc_RuntimeError, "Trial: not initialised");
        return NULL;
    }
    while (!T->ended) {
        if (k->n == 0 || k->stopped) { T->ended = 1; break; }
        if ((++T->events & 1023) == 0 && PyErr_CheckSignals() < 0) return NULL;
        Event e = kernel_pop(k);
        k->now = e.t;
        if (e.cb == NULL) {
            if (tick(T) < 0) return NULL;
            if (!T->ended && e.t >= T->next_flush) {  /* RecordWriter's flush deadline */
                T->next_flush = e.t + T->flush_interval_s;
                Py_RETURN_FALSE;
            }
        } else {
            forget_hold(T);
            PyObject *r = PyObject_CallNoArgs(e.cb);
            Py_DECREF(e.cb);
            if (r == NULL) return NULL;
            Py_DECREF(r);
        }
    }
    Py_RETURN_TRUE;
}

/* The rows buffered since the last call, as a Rows object (a records.RowBlock). */
static PyObject *trial_take_rows(TrialObject *T, PyObject *Py_UNUSED(ignored))
{
    Row *rows = T->rows;
    Py_ssize_t n = T->rows_n;
    T->rows = NULL;
    T->rows_n = T->rows_cap = 0;
    if (rows == NULL) {
        rows = PyMem_Malloc(sizeof(Row));
        if (rows == NULL) return PyErr_NoMemory();
    }
    return rows_new(rows, n, T->spec, T->n_columns, T->tables);
}

static PyObject *trial_wall_data(TrialObject *T, PyObject *arg)
{
    return plant_wall_data(&T->plant, arg);
}

/* The end state of every twin, written back where it has a Python object (the learners)
 * and returned for the rest. */
static PyObject *trial_state(TrialObject *T, PyObject *Py_UNUSED(ignored))
{
    if (settle_ramp(T) < 0) return NULL;  /* the person model's last velocity */
    PyObject *plant = plant_state(&T->plant);
    if (plant == NULL) return NULL;
    PyObject *signaller = learner_state(&T->learner);
    if (signaller == NULL) { Py_DECREF(plant); return NULL; }
    PyObject *op;
    if (T->auto_op) {
        op = Py_BuildValue("{s:i,s:O,s:L,s:O,s:d,s:L,s:d}", "phase", T->a.phase, "token_pending",
                           T->a.pending ? Py_True : Py_False, "goal", T->a.goal, "has_goal",
                           T->a.has_goal ? Py_True : Py_False, "phase_start_s",
                           T->a.phase_start_s, "motions_done", T->a.motions_done, "act_at_s",
                           T->a.act_at_s);
    } else {
        op = Py_None;
        Py_INCREF(op);
    }
    if (op == NULL) { Py_DECREF(plant); Py_DECREF(signaller); return NULL; }
    return Py_BuildValue("{s:N,s:N,s:N,s:L,s:d,s:O,s:s}", "plant", plant, "signaller", signaller,
                         "automotion", op, "ticks", T->ticks, "sim_time_s", T->sim_time_s,
                         "ended", T->ended ? Py_True : Py_False, "ended_by",
                         T->ended_by == 0 ? "motions" : "time_cap");
}

static PyObject *trial_get_physics_s(TrialObject *T, void *c)
{
    (void)c;
    return PyFloat_FromDouble(T->plant.physics_s);
}

static PyObject *trial_get_ticks(TrialObject *T, void *c)
{
    (void)c;
    return PyLong_FromLongLong(T->ticks);
}

static PyMethodDef trial_methods[] = {
    {"run", (PyCFunction)trial_run, METH_NOARGS,
     "Run to the end of the next flush interval of trial time, or of the trial; True once "
     "the trial has ended."},
    {"take_rows", (PyCFunction)trial_take_rows, METH_NOARGS,
     "The rows buffered since the last call (a Rows object)."},
    {"wall_data", (PyCFunction)trial_wall_data, METH_O,
     "Address of wall i's callback data (a Chipmunk collision handler's userData)."},
    {"state", (PyCFunction)trial_state, METH_NOARGS,
     "End state: writes the learners' scalars back into them, returns the rest as a dict."},
    {NULL, NULL, 0, NULL}};

static PyGetSetDef trial_getset[] = {
    {"physics_s", (getter)trial_get_physics_s, NULL,
     "Wall time spent in cpSpaceStep so far (s, monotonic clock).", NULL},
    {"ticks", (getter)trial_get_ticks, NULL, "Control ticks done.", NULL},
    {NULL, NULL, NULL, NULL, NULL}};

PyTypeObject TrialType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "pavsig_sim.loop._fasttick.Trial",
    .tp_doc = "Trial(spec, kernel): one simulated trial's control loop, compiled.",
    .tp_basicsize = sizeof(TrialObject),
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_GC,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)trial_init,
    .tp_dealloc = (destructor)trial_dealloc,
    .tp_traverse = (traverseproc)trial_traverse,
    .tp_clear = (inquiry)trial_clear,
    .tp_methods = trial_methods,
    .tp_getset = trial_getset,
};
