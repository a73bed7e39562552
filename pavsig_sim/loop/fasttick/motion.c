/* The operators' and the motion's compiled kernels: the automotion sequencer's twin
 * (pavsig_sim/operators/automotion.py) and core.motion.velocity_goal's; twins.c exposes
 * each to the kernel-level tests (tests/loop/test_twins.py). */
#include "fasttick.h"

#include <math.h>

static void auto_next_phase(Automotion *a, double t_s)
{
    a->phase = (a->phase + 1) % 4;
    a->phase_start_s = t_s;
    a->pending = 0;
    if (a->phase == 0) a->motions_done++;
}

/* Automotion.act; the state's code is the phase (codes 0..3 are _MOVES). */
void automotion_act(Automotion *a, double t_s, long long shoulder, double *velocity,
                    int *has_goal, long long *goal, long long *speed, int *state)
{
    if ((a->phase == 0 || a->phase == 2) && a->pending && t_s >= a->act_at_s) {
        long long sign = a->phase == 0 ? -1 : 1;
        long long g = shoulder + sign * a->backoff_ticks;
        g = g > a->min_ticks ? g : a->min_ticks;   /* max(goal, min) */
        a->goal = a->max_ticks < g ? a->max_ticks : g;  /* min(., max) */
        a->has_goal = 1;
        auto_next_phase(a, t_s);
    } else if (a->phase == 1 || a->phase == 3) {
        long long off = shoulder - a->goal;
        int done = (off < 0 ? -off : off) <= a->tolerance;
        if (done || t_s - a->phase_start_s >= a->timeout_s) auto_next_phase(a, t_s);
    }
    *speed = a->speed;
    *state = a->phase;
    if (a->phase == 0) { *velocity = (double)a->speed; *has_goal = 0; *goal = 0; }
    else if (a->phase == 2) { *velocity = (double)(-a->speed); *has_goal = 0; *goal = 0; }
    else { *velocity = 0.0; *has_goal = 1; *goal = a->goal; }
}

/* SequencerTimer.fire_s: when firing k happens (s). Python's int k times a float is the
 * float product, and math.ceil's int times g the same as ceil's double times g. */
static double timer_fire_s(const Automotion *a, long long k)
{
    double due = a->timer_phase_s + (double)k * a->timer_period_s;
    double g = a->timer_granularity_s;
    if (g <= 0.0) return due;
    return a->timer_tick_phase_s + ceil((due - a->timer_tick_phase_s) / g - 1e-9) * g;
}

/* SequencerTimer.next_fire_s: the first firing at or after t_s (s). */
double automotion_next_fire_s(const Automotion *a, double t_s)
{
    double first = floor((t_s - a->timer_granularity_s - a->timer_phase_s) / a->timer_period_s);
    long long k = first > 0.0 ? (long long)first : 0;
    while (timer_fire_s(a, k) < t_s) k++;
    return timer_fire_s(a, k);
}

/* Automotion.perceive (a token delivered at `now_s`). */
void automotion_perceive(Automotion *a, double now_s)
{
    if ((a->phase == 0 || a->phase == 2) && !a->pending) {
        a->pending = 1;
        double seen_s = a->timer_period_s > 0.0 ? automotion_next_fire_s(a, now_s) : now_s;
        a->act_at_s = seen_s + a->delay_s;
    }
}

/* The twin's state from fast.automotion_spec's dict; the phase names are appended to
 * `states` (the record's operator_state codes 0..3). */
int automotion_init(Automotion *a, PyObject *auto_spec, PyObject *states)
{
    long long phase, pending, has_goal;
    if (spec_long(auto_spec, "speed", &a->speed) < 0 ||
        spec_long(auto_spec, "min_ticks", &a->min_ticks) < 0 ||
        spec_long(auto_spec, "max_ticks", &a->max_ticks) < 0 ||
        spec_long(auto_spec, "backoff_ticks", &a->backoff_ticks) < 0 ||
        spec_long(auto_spec, "phase", &phase) < 0 ||
        spec_long(auto_spec, "token_pending", &pending) < 0 ||
        spec_long(auto_spec, "has_goal", &has_goal) < 0 ||
        spec_long(auto_spec, "goal", &a->goal) < 0 ||
        spec_double(auto_spec, "phase_start_s", &a->phase_start_s) < 0 ||
        spec_long(auto_spec, "motions_done", &a->motions_done) < 0 ||
        spec_long(auto_spec, "tolerance_ticks", &a->tolerance) < 0 ||
        spec_double(auto_spec, "timeout_s", &a->timeout_s) < 0 ||
        spec_double(auto_spec, "reaction_delay_s", &a->delay_s) < 0 ||
        spec_double(auto_spec, "act_at_s", &a->act_at_s) < 0 ||
        spec_double(auto_spec, "timer_period_s", &a->timer_period_s) < 0 ||
        spec_double(auto_spec, "timer_granularity_s", &a->timer_granularity_s) < 0 ||
        spec_double(auto_spec, "timer_phase_s", &a->timer_phase_s) < 0 ||
        spec_double(auto_spec, "timer_tick_phase_s", &a->timer_tick_phase_s) < 0)
        return -1;
    a->phase = (int)phase;
    a->pending = pending != 0;
    a->has_goal = has_goal != 0;
    PyObject *moves = spec_item(auto_spec, "moves");
    if (moves == NULL) return -1;
    for (Py_ssize_t i = 0; i < 4; i++) {
        PyObject *name = PySequence_GetItem(moves, i);
        if (name == NULL) return -1;
        int rc = PyList_Append(states, name);
        Py_DECREF(name);
        if (rc < 0) return -1;
    }
    return 0;
}

/* The same operations in the same order as Python's (the build does not contract them into
 * fused multiply-adds, setup.py), so the velocity has the same bits. */
double ramp_velocity(const Ramp *r, double t_s)
{
    return t_s >= r->t1 ? r->v1 : r->v0 + (r->v1 - r->v0) * (t_s - r->t0) / (r->t1 - r->t0);
}

long long stick_speed_units(double velocity_units)
{
    long long s = py_round(fabs(velocity_units));
    return s < 1 ? 1 : s;
}

/* core.motion.velocity_goal for a finite `v_units` (the caller raises for the others). */
void goal_for_velocity(const GoalRule *g, long long present_ticks, double v_units,
                       long long *goal_out, long long *speed_out)
{
    long long lo = g->lo, hi = g->hi, cap = g->cap;
    long long present = present_ticks > lo ? present_ticks : lo;
    present = present < hi ? present : hi;
    double v = v_units;
    if ((double)(-cap) > v) v = (double)(-cap);
    if ((double)cap < v) v = (double)cap;
    if (fabs(v) < 1.0) {  /* a stop: at speed 1, or at the cap under goal_at_limit */
        *goal_out = present;
        *speed_out = g->goal_at_limit ? cap : 1;
        return;
    }
    long long goal;
    if (g->goal_at_limit) {  /* motion.velocity_mode = goal_at_limit: the limit it points to */
        goal = v > 0 ? hi : lo;
    } else {
        goal = present + (long long)nearbyint(v * g->ticks_per_s_per_unit * g->horizon_s);
        goal = goal > lo ? goal : lo;
        goal = goal < hi ? goal : hi;
    }
    long long speed = (long long)nearbyint(fabs(v));
    speed = speed > 1 ? speed : 1;
    *goal_out = goal;
    *speed_out = speed < cap ? speed : cap;
}
