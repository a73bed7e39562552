/* The learned look-ahead's LatencyEstimator.step (loop/lookahead.py), in the Python
 * original's order, so each value is the same double. A timed reversal is handed to the
 * Python estimator's _add (its samples and medians, a few times a motion), whose estimates
 * are read back. */
#include "fasttick.h"

#include <math.h>
#include <string.h>

int latest_init(LatEst *e, PyObject *spec)
{
    long long still, moving, reversals, have_first, token_prev, h, slowing, from_still, react_h;
    memset(e, 0, sizeof(*e));
    PyObject *add = spec_item(spec, "add"), *obj = spec_item(spec, "estimator");
    if (add == NULL || obj == NULL) return -1;
    e->add = Py_NewRef(add);
    e->obj = Py_NewRef(obj);
    if (spec_long(spec, "still", &still) < 0 || spec_long(spec, "_moving", &moving) < 0 ||
        spec_double(spec, "norm_per_unit_s", &e->norm_per_unit_s) < 0 ||
        spec_double(spec, "onset_fraction", &e->onset_fraction) < 0 ||
        spec_double(spec, "max_wait_s", &e->max_wait_s) < 0 ||
        spec_double(spec, "quiet_s", &e->quiet_s) < 0 ||
        spec_double(spec, "near_full", &e->near_full) < 0 ||
        spec_double(spec, "smooth", &e->smooth) < 0 ||
        spec_double(spec, "standstill_s", &e->standstill_s) < 0 ||
        spec_double(spec, "spoiled", &e->spoiled) < 0 ||
        spec_double(spec, "latency_s", &e->latency_s) < 0 ||
        spec_double(spec, "spread_s", &e->spread_s) < 0 ||
        spec_double(spec, "stop_norm", &e->stop_norm) < 0 ||
        spec_long(spec, "reversals", &reversals) < 0 ||
        spec_double(spec, "_first", &e->first) < 0 ||
        spec_long(spec, "_have_first", &have_first) < 0 ||
        spec_long(spec, "_token_prev", &token_prev) < 0 ||
        spec_double(spec, "_last_on_s", &e->last_on_s) < 0 || spec_long(spec, "_h", &h) < 0 ||
        spec_double(spec, "_cruise", &e->cruise) < 0 ||
        spec_long(spec, "_slowing", &slowing) < 0 ||
        spec_double(spec, "_t_hi", &e->t_hi) < 0 || spec_double(spec, "_p_hi", &e->p_hi) < 0 ||
        spec_double(spec, "_t_on", &e->t_on) < 0 || spec_double(spec, "_p_far", &e->p_far) < 0 ||
        spec_double(spec, "_still_since", &e->still_since) < 0 ||
        spec_long(spec, "_from_still", &from_still) < 0 ||
        spec_double(spec, "_t_prev", &e->t_prev) < 0 ||
        spec_double(spec, "_v_prev", &e->v_prev) < 0 ||
        spec_double(spec, "_p_prev", &e->p_prev) < 0 ||
        spec_long(spec, "_react_h", &react_h) < 0 ||
        spec_double(spec, "_react_t", &e->react_t) < 0 ||
        spec_double(spec, "_away_t", &e->away_t) < 0)
        return -1;
    e->still = still; e->moving = moving; e->reversals = reversals;
    e->have_first = have_first != 0; e->token_prev = token_prev != 0; e->h = (int)h;
    e->slowing = slowing != 0; e->from_still = from_still != 0; e->react_h = (int)react_h;
    return 0;
}

void latest_free(LatEst *e)
{
    Py_CLEAR(e->add);
    Py_CLEAR(e->obj);
}

/* The Python estimator's _add(latency, stop), and its estimates back. */
static int add_sample(LatEst *e, double latency_s, double stop_norm)
{
    PyObject *r = PyObject_CallFunction(e->add, "dd", latency_s, stop_norm);
    if (r == NULL) return -1;
    Py_DECREF(r);
    PyObject *lat = PyObject_GetAttrString(e->obj, "latency_s");
    PyObject *spread = PyObject_GetAttrString(e->obj, "spread_s");
    PyObject *stop = PyObject_GetAttrString(e->obj, "stop_norm");
    int rc = -1;
    if (lat && spread && stop) {
        e->latency_s = PyFloat_AsDouble(lat);
        e->spread_s = PyFloat_AsDouble(spread);
        e->stop_norm = PyFloat_AsDouble(stop);
        rc = PyErr_Occurred() ? -1 : 0;
    }
    Py_XDECREF(lat); Py_XDECREF(spread); Py_XDECREF(stop);
    return rc;
}

int latest_step(LatEst *e, double t_s, int token, long long speed_units, int heading,
                double pos_norm, int contact)
{
    double still = (double)e->still;
    if (!(token || e->token_prev || e->slowing || e->react_h) && heading == e->h) {
        /* Cruising with no token about (most ticks): only the cruising speed moves. */
        double v = (double)(speed_units * heading);
        double cruise = e->cruise;
        if (v >= e->near_full * cruise || cruise <= (double)e->moving) {
            e->cruise = cruise + e->smooth * (v - cruise);
            e->t_prev = t_s; e->v_prev = v; e->p_prev = pos_norm;
            return 0;
        }
    }
    double t_prev = e->t_prev, v_prev = e->v_prev, p_prev = e->p_prev;
    int onset = token && !e->token_prev;
    e->token_prev = token;
    if (e->react_h && ((double)(speed_units * e->react_h) < -still ||
                       t_s - e->react_t > e->max_wait_s))
        e->react_h = 0;
    if (onset) { e->react_h = heading; e->react_t = t_s; }
    if (!e->slowing && heading != e->h) { e->h = heading; e->cruise = 0.0; }
    double v = (double)(speed_units * e->h);
    e->t_prev = t_s; e->v_prev = v; e->p_prev = pos_norm;
    double cruise = e->cruise;
    if (onset && (!e->have_first || (e->first >= 0.0 && t_s - e->first > e->max_wait_s))) {
        int quiet = t_s - e->last_on_s >= e->quiet_s;
        e->first = quiet ? t_s : e->spoiled;
        e->have_first = 1;
    }
    if (token) e->last_on_s = t_s;
    double hi = e->near_full * cruise;
    if (!e->slowing) {
        if (v >= hi || cruise <= (double)e->moving) {
            e->cruise = cruise + e->smooth * (v - cruise);
            return 0;
        }
        double a = v_prev > hi ? (v_prev - hi) / (v_prev - v) : 0.0;
        e->t_hi = t_prev + a * (t_s - t_prev);
        e->p_hi = p_prev + a * (pos_norm - p_prev);
        e->slowing = 1; e->t_on = -1.0; e->p_far = pos_norm; e->still_since = -1.0;
        e->from_still = 0;
    }
    if (contact && e->t_on < 0.0) e->from_still = 1;
    if (e->t_on < 0.0) {
        double lo = e->onset_fraction * cruise;
        if (v < lo) {
            double a = v_prev > lo ? (v_prev - lo) / (v_prev - v) : 0.0;
            double t_lo = t_prev + a * (t_s - t_prev);
            double ratio = (1.0 - e->near_full) / (e->near_full - e->onset_fraction);
            e->t_on = e->t_hi - (t_lo - e->t_hi) * ratio;
        }
    }
    if (-still <= v && v <= still) {
        if (e->still_since < 0.0) e->still_since = t_s;
        else if (t_s - e->still_since > e->standstill_s) e->from_still = 1;
    } else {
        e->still_since = -1.0;
    }
    if (v >= -still) {
        e->away_t = -1.0;
    } else if (e->away_t < 0.0) {
        double a = v_prev > -still ? (v_prev + still) / (v_prev - v) : 0.0;
        e->away_t = t_prev + a * (t_s - t_prev);
    }
    if (v < -still && !contact) {
        e->reversals++;
        double first = e->first, t_on, stop;
        if (e->from_still) {
            t_on = e->away_t;
            stop = NAN;
        } else {
            t_on = e->t_on;
            double run_in = 0.9 * cruise * (e->t_hi - t_on) * e->norm_per_unit_s;
            stop = (e->p_far - e->p_hi) * (double)e->h + run_in;
            stop = stop > 0.0 ? stop : 0.0;
        }
        int timed = e->have_first && first != e->spoiled && t_on >= 0.0;
        if (timed && 0.0 < t_on - first && t_on - first <= e->max_wait_s &&
            add_sample(e, t_on - first, stop) < 0)
            return -1;
        e->have_first = 0;
        e->slowing = 0; e->cruise = 0.0; e->h = -e->h;
        e->away_t = -1.0;
    } else if (v < -still) {
        /* moving away while still in contact: the reversal is not complete yet */
    } else if (v >= hi) {
        e->slowing = 0;
    } else if ((pos_norm - e->p_far) * (double)e->h > 0.0) {
        e->p_far = pos_norm;
    }
    return 0;
}

PyObject *latest_state(const LatEst *e)
{
#define B(x) ((x) ? Py_True : Py_False)
    return Py_BuildValue(
        "{s:d,s:d,s:d,s:L,s:d,s:O,s:O,s:d,s:i,s:d,s:O,s:d,s:d,s:d,s:d,s:d,s:O,s:d,s:d,s:d,s:i,"
        "s:d,s:d}",
        "latency_s", e->latency_s, "spread_s", e->spread_s, "stop_norm", e->stop_norm,
        "reversals", e->reversals, "_first", e->first, "_have_first", B(e->have_first),
        "_token_prev", B(e->token_prev), "_last_on_s", e->last_on_s, "_h", e->h, "_cruise",
        e->cruise, "_slowing", B(e->slowing), "_t_hi", e->t_hi, "_p_hi", e->p_hi, "_t_on",
        e->t_on, "_p_far", e->p_far, "_still_since", e->still_since, "_from_still",
        B(e->from_still), "_t_prev", e->t_prev, "_v_prev", e->v_prev, "_p_prev", e->p_prev,
        "_react_h", e->react_h, "_react_t", e->react_t, "_away_t", e->away_t);
#undef B
}
