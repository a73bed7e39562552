/* The simulated arm's readout, command queue and contact callbacks: the twin of SimArm's
 * _advance, _run_to, read, command, set_goal, _take_line and its collision callbacks
 * (pavsig_sim/plant/arm.py, servo.py, contact.py). The physics itself is Chipmunk's
 * cpSpaceStep, the same call the Python path makes. */
#include "fasttick.h"

#include <math.h>
#include <string.h>
#include <time.h>

/* ------------------------------------------------------------------ spec helpers */

PyObject *spec_item(PyObject *spec, const char *key)
{
    PyObject *v = PyDict_GetItemString(spec, key);
    if (v == NULL && !PyErr_Occurred())
        PyErr_Format(PyExc_KeyError, "compiled tick spec: missing %s", key);
    return v;
}

int spec_double(PyObject *spec, const char *key, double *out)
{
    PyObject *v = spec_item(spec, key);
    if (v == NULL) return -1;
    *out = PyFloat_AsDouble(v);
    return (*out == -1.0 && PyErr_Occurred()) ? -1 : 0;
}

int spec_long(PyObject *spec, const char *key, long long *out)
{
    PyObject *v = spec_item(spec, key);
    if (v == NULL) return -1;
    *out = PyLong_AsLongLong(v);
    return (*out == -1 && PyErr_Occurred()) ? -1 : 0;
}

int spec_ptr(PyObject *spec, const char *key, void **out)
{
    PyObject *v = spec_item(spec, key);
    if (v == NULL) return -1;
    *out = PyLong_AsVoidPtr(v);
    if (*out == NULL) {
        if (!PyErr_Occurred())
            PyErr_Format(PyExc_ValueError, "compiled tick spec: %s is a null pointer", key);
        return -1;
    }
    return 0;
}

/* Make *buf hold at least `need` items of `item` bytes (doubling); -1 with MemoryError. */
int grow(void **buf, Py_ssize_t *cap, Py_ssize_t need, size_t item)
{
    if (need <= *cap) return 0;
    Py_ssize_t cap2 = *cap ? *cap : 16;
    while (cap2 < need) cap2 *= 2;
    void *b = PyMem_Realloc(*buf, (size_t)cap2 * item);
    if (b == NULL) { PyErr_NoMemory(); return -1; }
    *buf = b; *cap = cap2;
    return 0;
}

/* FIFO queues kept as arrays with a head index, compacted when they empty. */
static int pending_push(Plant *p, Pending e)
{
    if (p->pending_head == p->pending_n) p->pending_head = p->pending_n = 0;
    if (grow((void **)&p->pending, &p->pending_cap, p->pending_n + 1, sizeof(Pending)) < 0)
        return -1;
    p->pending[p->pending_n++] = e;
    return 0;
}

static int log_push(Plant *p, ContactChange e)
{
    if (p->log_head == p->log_n) p->log_head = p->log_n = 0;
    if (grow((void **)&p->log, &p->log_cap, p->log_n + 1, sizeof(ContactChange)) < 0) return -1;
    p->log[p->log_n++] = e;
    return 0;
}

/* A monotonic wall clock (s), for physics_s only: it never feeds the simulation. */
#ifdef _WIN32
#include <windows.h>
static double monotonic_s(void)
{
    LARGE_INTEGER count, freq;
    QueryPerformanceCounter(&count);
    QueryPerformanceFrequency(&freq);
    return (double)count.QuadPart / (double)freq.QuadPart;
}
#else
static double monotonic_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
#endif

/* ------------------------------------------------------------------ construction */

static int read_pointer_table(Plant *p, PyObject *spec)
{
    PyObject *fns = spec_item(spec, "functions");
    if (fns == NULL) return -1;
    void *f;
#define FN(name, field)                                                    \
    if (spec_ptr(fns, name, &f) < 0) return -1;                            \
    memcpy(&p->cp.field, &f, sizeof(void *));
    FN("cpSpaceStep", space_step)
    FN("cpBodyGetAngle", body_angle)
    FN("cpBodyGetAngularVelocity", body_angular_velocity)
    FN("cpConstraintGetImpulse", constraint_impulse)
    FN("cpGearJointSetPhase", gear_set_phase)
    FN("cpConstraintSetMaxBias", constraint_set_max_bias)
    FN("cpConstraintSetMaxForce", constraint_set_max_force)
    FN("cpSpaceGetTimestamp", space_timestamp)
    FN("cpArbiterGetContactPointSet", arbiter_point_set)
    FN("cpBodyGetVelocityAtWorldPoint", body_velocity_at_world_point)
    FN("cpBodyApplyForceAtWorldPoint", body_apply_force_at_world_point)
#undef FN
    return 0;
}

static int read_joint(JointTwin *j, PyObject *spec)
{
    long long err_torque;
    if (spec_double(spec, "phase", &j->phase) < 0 ||
        spec_double(spec, "torque_per_rad", &j->torque_per_rad) < 0 ||
        spec_double(spec, "max_torque_nm", &j->max_torque_nm) < 0 ||
        spec_double(spec, "no_load_rad_s", &j->no_load_rad_s) < 0 ||
        spec_long(spec, "error_torque", &err_torque) < 0 ||
        spec_ptr(spec, "servo", &j->servo) < 0 || spec_ptr(spec, "rotor", &j->rotor) < 0 ||
        spec_ptr(spec, "base", &j->base) < 0)
        return -1;
    j->error_torque = err_torque != 0;
    return 0;
}

static int read_int_triple(PyObject *spec, const char *key, int out[3])
{
    PyObject *v = spec_item(spec, key);
    if (v == NULL) return -1;
    for (int i = 0; i < 3; i++) {
        PyObject *x = PySequence_GetItem(v, i);
        if (x == NULL) return -1;
        long value = PyLong_AsLong(x);
        Py_DECREF(x);
        if (value == -1 && PyErr_Occurred()) return -1;
        out[i] = (int)value;
    }
    return 0;
}

int plant_init(Plant *p, PyObject *spec)
{
    memset(p, 0, sizeof(*p));
    long long compliant;
    if (read_pointer_table(p, spec) < 0) return -1;
    if (spec_ptr(spec, "space", &p->space) < 0 || spec_ptr(spec, "link_u", &p->link_u) < 0 ||
        spec_ptr(spec, "link_f", &p->link_f) < 0 || spec_ptr(spec, "rotor_s", &p->rotor_s) < 0 ||
        spec_ptr(spec, "rotor_e", &p->rotor_e) < 0 || spec_ptr(spec, "servo_s", &p->servo_s) < 0 ||
        spec_ptr(spec, "servo_e", &p->servo_e) < 0 || spec_ptr(spec, "fore", &p->fore) < 0)
        return -1;
    if (spec_double(spec, "dt", &p->dt) < 0 || spec_double(spec, "latency_s", &p->latency_s) < 0 ||
        spec_double(spec, "line_lag_s", &p->line_lag_s) < 0 ||
        spec_double(spec, "contact_period_s", &p->contact_period_s) < 0 ||
        spec_double(spec, "contact_phase_s", &p->contact_phase_s) < 0 ||
        spec_double(spec, "inv_contact_period", &p->inv_contact_period) < 0 ||
        spec_double(spec, "motor_response_s", &p->motor_response_s) < 0 ||
        spec_double(spec, "adc_contact", &p->adc_contact) < 0 ||
        spec_long(spec, "step", &p->step) < 0 || spec_long(spec, "target", &p->target) < 0 ||
        spec_double(spec, "last_call_s", &p->last_call_s) < 0 ||
        spec_double(spec, "target_t", &p->target_t) < 0 ||
        spec_double(spec, "sample_s", &p->sample_s) < 0 ||
        spec_long(spec, "contact_k", &p->contact_k) < 0 ||
        spec_double(spec, "center_ticks", &p->center_ticks) < 0 ||
        spec_double(spec, "still_units", &p->still_units) < 0 ||
        spec_double(spec, "ticks_per_rad", &p->ticks_per_rad) < 0 ||
        spec_double(spec, "speed_units_per_rad_s", &p->speed_units_per_rad_s) < 0 ||
        spec_double(spec, "rad_per_tick", &p->rad_per_tick) < 0 ||
        spec_double(spec, "rad_s_per_speed_unit", &p->rad_s_per_speed_unit) < 0 ||
        spec_long(spec, "max_ticks", &p->max_ticks) < 0 ||
        spec_long(spec, "max_speed_units", &p->max_speed_units) < 0 ||
        spec_long(spec, "max_load_units", &p->max_load_units) < 0 ||
        spec_long(spec, "adc_max", &p->adc_max) < 0 ||
        spec_long(spec, "compliant", &compliant) < 0 ||
        spec_double(spec, "stiffness", &p->stiffness) < 0 ||
        spec_double(spec, "damping", &p->damping) < 0 || spec_double(spec, "mu", &p->mu) < 0 ||
        spec_double(spec, "load_per_impulse_s", &p->load_per_impulse[0]) < 0 ||
        spec_double(spec, "load_per_impulse_e", &p->load_per_impulse[1]) < 0)
        return -1;
    p->compliant = compliant != 0;
    if (read_int_triple(spec, "touching", p->touching) < 0 ||
        read_int_triple(spec, "closure", p->closure) < 0)
        return -1;
    PyObject *clamps = spec_item(spec, "clamps");
    if (clamps == NULL) return -1;
    for (int j = 0; j < 2; j++) {
        PyObject *row = PySequence_GetItem(clamps, j);
        if (row == NULL) return -1;
        for (int c = 0; c < 3; c++) {
            PyObject *x = PySequence_GetItem(row, c);
            if (x == NULL) { Py_DECREF(row); return -1; }
            p->clamps[j][c] = PyLong_AsLongLong(x);
            Py_DECREF(x);
            if (p->clamps[j][c] == -1 && PyErr_Occurred()) { Py_DECREF(row); return -1; }
        }
        Py_DECREF(row);
    }
    PyObject *joints = spec_item(spec, "joints");
    if (joints == NULL) return -1;
    for (int j = 0; j < 2; j++) {
        PyObject *js = PySequence_GetItem(joints, j);
        if (js == NULL) return -1;
        int bad = !PyDict_Check(js) || read_joint(&p->joints[j], js) < 0;
        Py_DECREF(js);
        if (bad) {
            if (!PyErr_Occurred()) PyErr_SetString(PyExc_TypeError, "joint spec: a dict");
            return -1;
        }
    }
    /* A fresh arm has nothing queued; a spec with queued commands or contact changes would
     * need them carried over, which the compiled path does not do. */
    PyObject *queued = spec_item(spec, "queued");
    if (queued == NULL) return -1;
    if (PyObject_IsTrue(queued)) {
        PyErr_SetString(PyExc_ValueError, "compiled tick: the arm has queued commands");
        return -1;
    }
    p->noise_fn = spec_item(spec, "noise_block");
    if (p->noise_fn == NULL) return -1;
    Py_INCREF(p->noise_fn);
    p->noise_i = p->noise_n = 0;
    PyObject *math = PyImport_ImportModule("math");
    if (math == NULL) return -1;
    p->hypot = PyObject_GetAttrString(math, "hypot");
    Py_DECREF(math);
    if (p->hypot == NULL) return -1;
    for (int i = 0; i < 3; i++) {
        p->walls[i].plant = p;
        p->walls[i].wall = i;
    }
    return 0;
}

void plant_free(Plant *p)
{
    PyMem_Free(p->pending);
    PyMem_Free(p->log);
    PyMem_Free(p->closures);
    p->pending = NULL; p->log = NULL; p->closures = NULL;
    Py_CLEAR(p->noise_fn);
    Py_CLEAR(p->hypot);
}

/* ------------------------------------------------------------------ collision callbacks */

static void note_change(Plant *p, int i, int change)
{
    long long step = (long long)p->cp.space_timestamp(p->space);
    p->touching[i] += change;
    ContactChange c = {step, i, change};
    if (log_push(p, c) < 0) { p->callback_failed = 1; return; }
    if ((change > 0 && p->touching[i] == 1) || (change < 0 && p->touching[i] == 0)) {
        if (grow((void **)&p->closures, &p->closures_cap, p->closures_n + 1, sizeof(Closure)) < 0)
        {
            p->callback_failed = 1;
            return;
        }
        Closure cl = {(double)step * p->dt, i, change > 0};
        p->closures[p->closures_n++] = cl;
    }
}

void pavsig_begin(void *arb, void *space, void *data)
{
    (void)arb; (void)space;
    WallData *w = (WallData *)data;
    note_change(w->plant, w->wall, 1);
}

void pavsig_separate(void *arb, void *space, void *data)
{
    (void)arb; (void)space;
    WallData *w = (WallData *)data;
    note_change(w->plant, w->wall, -1);
}

/* The compliant contact (SimArm._contact_push): F = depth / compliance + c x depth rate at
 * the deepest point, never pulling, plus Coulomb friction along the wall. The sliding speed
 * is Python's math.hypot, whose correctly rounded result C's hypot need not match. */
void pavsig_pre_solve(void *arb, void *space, void *data)
{
    (void)space;
    Plant *p = ((WallData *)data)->plant;
    if (p->callback_failed) return;
    cpContactPointSet points = p->cp.arbiter_point_set(arb);
    if (points.count < 1) { p->callback_failed = 2; return; }
    int best = 0;
    for (int i = 1; i < points.count; i++)  /* min(..., key=distance): the first minimum */
        if (points.points[i].distance < points.points[best].distance) best = i;
    double depth = -points.points[best].distance;
    if (depth <= 0.0) return;
    double nx = points.normal.x, ny = points.normal.y;
    cpVect at = points.points[best].pointA;
    cpVect v = p->cp.body_velocity_at_world_point(p->fore, at);
    double vx = v.x, vy = v.y;
    double rate = vx * nx + vy * ny;
    double normal = p->stiffness * depth + p->damping * rate;
    if (normal <= 0.0) return;
    double tx = vx - rate * nx, ty = vy - rate * ny;
    PyObject *ox = PyFloat_FromDouble(tx), *oy = PyFloat_FromDouble(ty), *os = NULL;
    if (ox != NULL && oy != NULL) {
        PyObject *args[2] = {ox, oy};
        os = PyObject_Vectorcall(p->hypot, args, 2, NULL);
    }
    Py_XDECREF(ox);
    Py_XDECREF(oy);
    if (os == NULL) { p->callback_failed = 1; return; }
    double slide = PyFloat_AsDouble(os);
    Py_DECREF(os);
    double fx = -normal * nx, fy = -normal * ny;
    if (slide > 0.0) {
        double a = p->mu * normal, b = p->damping * slide;
        double friction = (b < a ? b : a) / slide;  /* Python's min(a, b) */
        fx = fx - friction * tx;
        fy = fy - friction * ty;
    }
    cpVect force = {fx, fy};
    p->cp.body_apply_force_at_world_point(p->fore, force, at);
}

/* ------------------------------------------------------------------ time */

static int run_to(Plant *p, long long k)
{
    long long n = k - p->step;
    if (n <= 0) return 0;
    double t0 = monotonic_s();
    for (long long i = 0; i < n; i++) p->cp.space_step(p->space, p->dt);
    p->physics_s += monotonic_s() - t0;
    p->physics_steps += n;
    p->step = k;
    if (p->callback_failed) {
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_RuntimeError, p->callback_failed == 2
                            ? "compiled tick: a rod-wall contact without contact points"
                            : "compiled tick: a contact callback failed");
        return -1;
    }
    return 0;
}

static void set_goal(Plant *p, JointTwin *j, long long goal_ticks, long long speed_units)
{
    double phase = -((double)(goal_ticks - (long long)p->center_ticks) * p->rad_per_tick);
    j->phase = phase;
    double max_bias = (double)speed_units * p->rad_s_per_speed_unit;
    if (j->no_load_rad_s < max_bias) max_bias = j->no_load_rad_s;
    p->cp.gear_set_phase(j->servo, phase);
    p->cp.constraint_set_max_bias(j->servo, max_bias);
    if (j->error_torque) {
        double err = phase - (p->cp.body_angle(j->rotor) - p->cp.body_angle(j->base));
        double torque = j->torque_per_rad * (err > 0.0 ? err : -err);
        double cap = j->max_torque_nm;
        p->cp.constraint_set_max_force(j->servo, torque < cap ? torque : cap);
    }
}

int plant_advance(Plant *p, double t_s)
{
    long long target;
    if (t_s == p->target_t) {
        target = p->target;
    } else {
        if (!(t_s >= p->last_call_s - 1e-9)) {
            PyErr_SetString(PyExc_RuntimeError,
                            "compiled tick: a plant call came before the previous one");
            return -1;
        }
        if (t_s > p->last_call_s) p->last_call_s = t_s;
        double sample_s = t_s - p->latency_s;
        if (!(sample_s > 0.0)) sample_s = 0.0;
        target = (long long)(sample_s / p->dt + 1e-6);
        p->target_t = t_s;
        p->target = target;
        p->sample_s = sample_s;
    }
    while (p->pending_head < p->pending_n && p->pending[p->pending_head].step <= target) {
        Pending e = p->pending[p->pending_head++];
        if (run_to(p, e.step) < 0) return -1;
        set_goal(p, &p->joints[e.joint], e.goal, e.speed);
    }
    if (target > p->step && run_to(p, target) < 0) return -1;
    return 0;
}

static void take_line(Plant *p, long long k)
{
    long long step = (long long)((p->contact_phase_s + (double)k * p->contact_period_s) / p->dt
                                 + 1e-6);
    while (p->log_head < p->log_n && p->log[p->log_head].step <= step) {
        ContactChange c = p->log[p->log_head++];
        p->closure[c.wall] += c.change;
    }
}

static long long signed_load(double err, double impulse, double per_impulse, long long max_units)
{
    long long units = py_round(impulse * per_impulse);
    if (units > max_units) units = max_units;
    return err > 0 ? -units : (err < 0 ? units : 0);
}

static long long clip(long long x, long long lo, long long hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

static int refill_noise(Plant *p)
{
    PyObject *block = PyObject_CallNoArgs(p->noise_fn);
    if (block == NULL) return -1;
    Py_buffer view;
    if (PyObject_GetBuffer(block, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        Py_DECREF(block);
        return -1;
    }
    int ok = view.len % (7 * (Py_ssize_t)sizeof(double)) == 0 &&
             view.len <= (Py_ssize_t)sizeof(p->noise) && view.len > 0 &&
             view.itemsize == (Py_ssize_t)sizeof(double) && view.format != NULL &&
             (strcmp(view.format, "d") == 0 || strcmp(view.format, "<d") == 0 ||
              strcmp(view.format, "=d") == 0);
    if (ok) {
        memcpy(p->noise, view.buf, (size_t)view.len);
        p->noise_n = (int)(view.len / (Py_ssize_t)(7 * sizeof(double)));
        p->noise_i = 0;
    }
    PyBuffer_Release(&view);
    Py_DECREF(block);
    if (!ok) {
        PyErr_SetString(PyExc_ValueError, "compiled tick: noise block is not float64 (n, 7)");
        return -1;
    }
    return 0;
}

int plant_read(Plant *p, double t_s, Reading *r)
{
    if (plant_advance(p, t_s) < 0) return -1;
    Chipmunk *cp = &p->cp;
    double a_u = cp->body_angle(p->link_u), w_u = cp->body_angular_velocity(p->link_u);
    double a_f = cp->body_angle(p->link_f), w_f = cp->body_angular_velocity(p->link_f);
    JointTwin *sh = &p->joints[0], *el = &p->joints[1];
    double err_s = sh->phase - cp->body_angle(p->rotor_s);
    double err_e = el->phase - (cp->body_angle(p->rotor_e) - a_u);
    double torque = sh->torque_per_rad * (err_s > 0.0 ? err_s : -err_s);
    cp->constraint_set_max_force(p->servo_s,
                                 torque < sh->max_torque_nm ? torque : sh->max_torque_nm);
    if (p->noise_i >= p->noise_n && refill_noise(p) < 0) return -1;
    const double *n = &p->noise[7 * p->noise_i];
    p->noise_i++;
    double tpr = p->ticks_per_rad, spu = p->speed_units_per_rad_s;
    double v_s = -w_u * spu, v_e = (w_u - w_f) * spu, still = p->still_units;
    long long pos_s, pos_e, speed_s, speed_e;
    if (still > 0.0 && -still < v_s && v_s < still) {  /* a still MX reads exactly */
        pos_s = py_round(p->center_ticks - a_u * tpr);
        speed_s = 0;
    } else {
        pos_s = py_round(p->center_ticks - a_u * tpr + n[0]);
        speed_s = py_round(v_s + n[5]);
    }
    if (still > 0.0 && -still < v_e && v_e < still) {
        pos_e = py_round(p->center_ticks + (a_u - a_f) * tpr);
        speed_e = 0;
    } else {
        pos_e = py_round(p->center_ticks + (a_u - a_f) * tpr + n[1]);
        speed_e = py_round(v_e + n[6]);
    }
    long long k = (long long)floor((p->sample_s - p->line_lag_s) * p->inv_contact_period + 1e-9);
    if (k != p->contact_k) {
        p->contact_k = k;
        if (p->log_head < p->log_n && k >= 0) take_line(p, k);
    }
    double contact = p->adc_contact;
    long long adc[3];
    for (int i = 0; i < 3; i++)
        adc[i] = clip(py_round((p->closure[i] > 0 ? contact : 0.0) + n[2 + i]), 0, p->adc_max);
    r->t_s = p->sample_s;
    r->pos[0] = clip(pos_s, 0, p->max_ticks);
    r->pos[1] = clip(pos_e, 0, p->max_ticks);
    r->speed[0] = clip(speed_s, -p->max_speed_units, p->max_speed_units);
    r->speed[1] = clip(speed_e, -p->max_speed_units, p->max_speed_units);
    r->load[0] = signed_load(err_s, cp->constraint_impulse(p->servo_s), p->load_per_impulse[0],
                             p->max_load_units);
    r->load[1] = signed_load(err_e, cp->constraint_impulse(p->servo_e), p->load_per_impulse[1],
                             p->max_load_units);
    for (int i = 0; i < 3; i++) r->adc[i] = adc[i];
    return 0;
}

/* The shoulder's command (the elbow's entry is always None in a trial). */
int plant_command(Plant *p, double t_s, long long goal, long long speed)
{
    if (!(1 <= speed && speed <= p->max_speed_units)) {
        PyErr_Format(PyExc_ValueError, "compiled tick: shoulder moving speed %lld", speed);
        return -1;
    }
    long long lo = p->clamps[0][0], hi = p->clamps[0][1], cap = p->clamps[0][2];
    goal = lo > goal ? lo : goal;
    goal = hi < goal ? hi : goal;
    speed = cap < speed ? cap : speed;
    if (plant_advance(p, t_s) < 0) return -1;
    long long k = (long long)ceil((t_s + p->motor_response_s) / p->dt - 1e-6);
    if (k < p->step) k = p->step;
    Pending e = {k, 0, goal, speed};
    return pending_push(p, e);
}

/* The address of wall i's callback data (a Chipmunk collision handler's userData). */
PyObject *plant_wall_data(Plant *p, PyObject *arg)
{
    long i = PyLong_AsLong(arg);
    if (i == -1 && PyErr_Occurred()) return NULL;
    if (i < 0 || i > 2) {
        PyErr_SetString(PyExc_IndexError, "wall index out of range");
        return NULL;
    }
    return PyLong_FromVoidPtr(&p->walls[i]);
}

/* {"begin", "pre_solve", "separate"}: the addresses of three collision callbacks. */
PyObject *callback_addresses(Callback begin, Callback pre_solve, Callback separate)
{
    void *b, *p, *s;
    memcpy(&b, &begin, sizeof(void *));
    memcpy(&p, &pre_solve, sizeof(void *));
    memcpy(&s, &separate, sizeof(void *));
    return Py_BuildValue("{s:N,s:N,s:N}", "begin", PyLong_FromVoidPtr(b), "pre_solve",
                         PyLong_FromVoidPtr(p), "separate", PyLong_FromVoidPtr(s));
}

/* set_goal and signed_load on their own, for the kernel tests (plant_twin.c): the very
 * functions plant_advance and plant_read call. */
void plant_set_goal(Plant *p, int joint, long long goal_ticks, long long speed_units)
{
    set_goal(p, &p->joints[joint], goal_ticks, speed_units);
}

long long plant_signed_load(double err, double impulse, double per_impulse, long long max_units)
{
    return signed_load(err, impulse, per_impulse, max_units);
}

/* What the Python SimArm needs to carry on from where the compiled tick left it. */
PyObject *plant_state(Plant *p)
{
    PyObject *closures = PyList_New(p->closures_n);
    if (closures == NULL) return NULL;
    for (Py_ssize_t i = 0; i < p->closures_n; i++) {
        PyObject *c = Py_BuildValue("(diO)", p->closures[i].t_s, p->closures[i].wall,
                                    p->closures[i].closed ? Py_True : Py_False);
        if (c == NULL) { Py_DECREF(closures); return NULL; }
        PyList_SET_ITEM(closures, i, c);
    }
    PyObject *pending = PyList_New(0);
    if (pending == NULL) { Py_DECREF(closures); return NULL; }
    for (Py_ssize_t i = p->pending_head; i < p->pending_n; i++) {
        Pending e = p->pending[i];
        PyObject *t = Py_BuildValue("(LiLL)", e.step, e.joint, e.goal, e.speed);
        if (t == NULL || PyList_Append(pending, t) < 0) {
            Py_XDECREF(t); Py_DECREF(pending); Py_DECREF(closures);
            return NULL;
        }
        Py_DECREF(t);
    }
    PyObject *log = PyList_New(0);
    if (log == NULL) { Py_DECREF(pending); Py_DECREF(closures); return NULL; }
    for (Py_ssize_t i = p->log_head; i < p->log_n; i++) {
        ContactChange c = p->log[i];
        PyObject *t = Py_BuildValue("(Lii)", c.step, c.wall, c.change);
        if (t == NULL || PyList_Append(log, t) < 0) {
            Py_XDECREF(t); Py_DECREF(log); Py_DECREF(pending); Py_DECREF(closures);
            return NULL;
        }
        Py_DECREF(t);
    }
    PyObject *noise = PyList_New(0);
    if (noise == NULL) { Py_DECREF(log); Py_DECREF(pending); Py_DECREF(closures); return NULL; }
    for (int i = p->noise_i; i < p->noise_n; i++) {
        const double *n = &p->noise[7 * i];
        PyObject *row = Py_BuildValue("[ddddddd]", n[0], n[1], n[2], n[3], n[4], n[5], n[6]);
        if (row == NULL || PyList_Append(noise, row) < 0) {
            Py_XDECREF(row); Py_DECREF(noise); Py_DECREF(log); Py_DECREF(pending);
            Py_DECREF(closures);
            return NULL;
        }
        Py_DECREF(row);
    }
    return Py_BuildValue(
        "{s:L,s:d,s:d,s:L,s:d,s:L,s:[iii],s:[iii],s:N,s:N,s:N,s:N,s:(dd),s:d,s:L}",
        "step", p->step, "last_call_s", p->last_call_s, "target_t", p->target_t,
        "target", p->target, "sample_s", p->sample_s, "contact_k", p->contact_k,
        "touching", p->touching[0], p->touching[1], p->touching[2],
        "closure", p->closure[0], p->closure[1], p->closure[2],
        "closures", closures, "pending", pending, "contact_log", log, "noise", noise,
        "phases", p->joints[0].phase, p->joints[1].phase,
        "physics_s", p->physics_s, "physics_steps", p->physics_steps);
}
