/* The learned look-ahead's twins: PositionGVF (learners/position.py: predict, at, update,
 * _flush), LatencyEstimator.step and LearnedLookahead.target / observe
 * (loop/lookahead.py). Every expression is in the Python original's order, so each value is
 * the same double. The position GVFs' arrays are the Python object's own (array('d')
 * buffers); a timed reversal is handed to the Python estimator's _add (its samples and
 * medians, a few times a motion), whose estimates are read back. */
#include "fasttick.h"

#include <math.h>
#include <string.h>

/* ------------------------------------------------------------------ spec helpers */

/* spec[key], a sequence of exactly n items (a new reference to its fast form). */
static PyObject *spec_seq(PyObject *spec, const char *key, Py_ssize_t n)
{
    PyObject *v = spec_item(spec, key);
    if (v == NULL) return NULL;
    PyObject *fast = PySequence_Fast(v, "compiled tick: a sequence was expected");
    if (fast == NULL) return NULL;
    if (PySequence_Fast_GET_SIZE(fast) != n) {
        Py_DECREF(fast);
        PyErr_Format(PyExc_ValueError, "compiled tick spec: %s must hold %zd items", key, n);
        return NULL;
    }
    return fast;
}

static int spec_doubles(PyObject *spec, const char *key, double *out, Py_ssize_t n)
{
    PyObject *fast = spec_seq(spec, key, n);
    if (fast == NULL) return -1;
    for (Py_ssize_t i = 0; i < n; i++) {
        out[i] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(fast, i));
        if (out[i] == -1.0 && PyErr_Occurred()) { Py_DECREF(fast); return -1; }
    }
    Py_DECREF(fast);
    return 0;
}

static int spec_buffers(PyObject *spec, const char *key, Py_buffer *views, double **data,
                        int nh, Py_ssize_t n)
{
    PyObject *fast = spec_seq(spec, key, nh);
    if (fast == NULL) return -1;
    for (int h = 0; h < nh; h++) {
        if (double_buffer(PySequence_Fast_GET_ITEM(fast, h), key, &views[h], &data[h], n) < 0) {
            Py_DECREF(fast);
            return -1;
        }
    }
    Py_DECREF(fast);
    return 0;
}

static PyObject *double_list(const double *x, int n)
{
    PyObject *list = PyList_New(n);
    if (list == NULL) return NULL;
    for (int i = 0; i < n; i++) {
        PyObject *v = PyFloat_FromDouble(x[i]);
        if (v == NULL) { Py_DECREF(list); return NULL; }
        PyList_SET_ITEM(list, i, v);
    }
    return list;
}

/* ------------------------------------------------------------------ PositionGVF */

/* A feature a flush with a finite D leaves as it is: s = +0 (so k + s D adds a zero and s g
 * stays +0) and k not -0 (which adding +0 would turn into +0). Every other feature of horizon
 * h is in its list (marks bit h), so a flush need visit only those. */
static int untouched(double k, double s)
{
    return s == 0.0 && !signbit(s) && !(k == 0.0 && signbit(k));
}

static int mark(PosGVF *g, int h, Py_ssize_t i)
{
    unsigned char bit = (unsigned char)(1u << h);
    if (g->marks[i] & bit) return 0;
    if (grow((void **)&g->listed[h], &g->cap[h], g->n_listed[h] + 1, sizeof(Py_ssize_t)) < 0)
        return -1;
    g->marks[i] |= bit;
    g->listed[h][g->n_listed[h]++] = i;
    return 0;
}

int posgvf_init(PosGVF *g, PyObject *spec)
{
    long long n, nh, last, cut;
    if (spec_long(spec, "n_features", &n) < 0 || spec_long(spec, "n_horizons", &nh) < 0 ||
        spec_long(spec, "last", &last) < 0 || spec_long(spec, "_cut", &cut) < 0 ||
        spec_double(spec, "alpha", &g->alpha) < 0 || spec_double(spec, "lam", &g->lam) < 0 ||
        spec_double(spec, "g_min", &g->g_min) < 0)
        return -1;
    if (nh < 1 || nh > MAX_HORIZONS || last != nh - 1 || n < 1) {
        PyErr_SetString(PyExc_ValueError, "compiled tick: position GVFs out of range");
        return -1;
    }
    g->n = (Py_ssize_t)n;
    g->nh = (int)nh;
    g->last = (int)last;
    g->cut = cut != 0;
    if (spec_doubles(spec, "horizons_s", g->hs, nh) < 0 ||
        spec_doubles(spec, "inv_tau", g->inv_tau, nh) < 0 ||
        spec_doubles(spec, "_g", g->g, nh) < 0 || spec_doubles(spec, "_d", g->d, nh) < 0 ||
        spec_doubles(spec, "_gamma_last", g->gamma_last, nh) < 0 ||
        spec_doubles(spec, "_v_old", g->v_old, nh) < 0 ||
        spec_buffers(spec, "k", g->kbuf, g->k, g->nh, g->n) < 0 ||
        spec_buffers(spec, "s", g->sbuf, g->s, g->nh, g->n) < 0)
        return -1;
    PyObject *seen = spec_item(spec, "seen");
    if (seen == NULL || double_buffer(seen, "seen", &g->seenbuf, &g->seen, g->n) < 0) return -1;
    g->marks = PyMem_Calloc((size_t)g->n, 1);
    if (g->marks == NULL) { PyErr_NoMemory(); return -1; }
    for (int h = 0; h < g->nh; h++)
        for (Py_ssize_t i = 0; i < g->n; i++)
            if (!untouched(g->k[h][i], g->s[h][i]) && mark(g, h, i) < 0) return -1;
    return 0;
}

void posgvf_free(PosGVF *g)
{
    for (int h = 0; h < MAX_HORIZONS; h++) {
        if (g->kbuf[h].obj) PyBuffer_Release(&g->kbuf[h]);
        if (g->sbuf[h].obj) PyBuffer_Release(&g->sbuf[h]);
    }
    if (g->seenbuf.obj) PyBuffer_Release(&g->seenbuf);
    for (int h = 0; h < MAX_HORIZONS; h++) {
        PyMem_Free(g->listed[h]);
        g->listed[h] = NULL;
    }
    PyMem_Free(g->marks);
    g->marks = NULL;
}

static double value(const PosGVF *g, int h, const long long *x, int n)
{
    const double *k = g->k[h], *s = g->s[h];
    double d = g->d[h], v = 0.0;
    for (int i = 0; i < n; i++) v += k[x[i]] + s[x[i]] * d;
    return v;
}

void posgvf_predict(const PosGVF *g, const long long *x, int n, double *out)
{
    for (int h = 0; h < g->nh; h++) out[h] = value(g, h, x, n);
}

double posgvf_at(const PosGVF *g, const long long *x, int n, double horizon_s, double trust)
{
    const double *hs = g->hs;
    if (horizon_s <= 0.0) return 0.0;
    int last = g->last;
    if (trust > 0.0) {
        double limit = INFINITY;
        for (int i = 0; i < n; i++)
            if (g->seen[x[i]] < limit) limit = g->seen[x[i]];
        limit /= trust;
        if (limit < hs[0]) return NAN;
        while (last > 0 && hs[last] > limit) last--;
    }
    int i = 0;
    while (i < last && hs[i + 1] < horizon_s) i++;
    double a = value(g, i, x, n);
    if (horizon_s <= hs[0] || i == last) return a * horizon_s / hs[i];
    double b = value(g, i + 1, x, n);
    double lo = hs[i], hi = hs[i + 1];
    return a + (b - a) * (horizon_s - lo) / (hi - lo);
}

/* PositionGVF._flush: nk += ns * d; ns = 0 (clear) or ns *= g; elementwise, numpy's own IEEE
 * operations, on the listed features only where D is finite (the others it leaves as they
 * are). A clear leaves every s at +0: only the features whose k is -0 stay listed. */
static int flush(PosGVF *g, int h, int clear)
{
    double *k = g->k[h], *s = g->s[h], d = g->d[h], gg = g->g[h];
    int all = !isfinite(d);
    Py_ssize_t *listed = g->listed[h];
    Py_ssize_t n = all ? g->n : g->n_listed[h];
    for (Py_ssize_t j = 0; j < n; j++) {
        Py_ssize_t i = all ? j : listed[j];
        k[i] += s[i] * d;
        s[i] = clear ? 0.0 : s[i] * gg;
    }
    g->d[h] = 0.0;
    g->g[h] = 1.0;
    if (!clear) return 0;
    unsigned char bit = (unsigned char)(1u << h);
    Py_ssize_t kept = 0;
    for (Py_ssize_t j = 0; j < g->n_listed[h]; j++) {  /* compacted in place: kept <= j */
        Py_ssize_t i = listed[j];
        if (untouched(k[i], s[i])) g->marks[i] &= (unsigned char)~bit;
        else listed[kept++] = i;
    }
    g->n_listed[h] = kept;
    if (all)  /* the pass changed unlisted features too */
        for (Py_ssize_t i = 0; i < g->n; i++)
            if (!untouched(k[i], s[i]) && mark(g, h, i) < 0) return -1;
    return 0;
}

int posgvf_update(PosGVF *g, const long long *xl, int nl, double cumulant, const long long *x,
                  int nx, double dt_s, double rho)
{
    double *gl = g->gamma_last;
    if (rho == 0.0) {
        if (!g->cut) {
            for (int h = 0; h < g->nh; h++) gl[h] = 0.0;
            g->cut = 1;
        }
        return 0;
    }
    g->cut = 0;
    double lam = g->lam, alpha = g->alpha;
    for (int i = 0; i < nl; i++) g->seen[xl[i]] += dt_s;
    for (int h = 0; h < g->nh; h++) {
        double gamma = 1.0 - dt_s * g->inv_tau[h];
        if (gamma < 0.0) gamma = 0.0;
        double *k = g->k[h], *s = g->s[h], d = g->d[h];
        double v = 0.0, zx = 0.0;
        for (int i = 0; i < nl; i++) {
            double si = s[xl[i]];
            v += k[xl[i]] + si * d;
            zx += si;
        }
        double v_next = 0.0;
        for (int j = 0; j < nx; j++) v_next += k[x[j]] + s[x[j]] * d;
        double delta = cumulant + gamma * v_next - v;
        double decay = gl[h] * lam;
        gl[h] = gamma;
        double gg, v_old;
        if (decay == 0.0) {
            if (flush(g, h, 1) < 0) return -1;
            gg = 1.0; d = 0.0; zx = 0.0; v_old = v;
        } else {
            double g0 = g->g[h];
            zx *= g0;
            gg = g0 * decay;
            v_old = g->v_old[h];
        }
        for (int i = 0; i < nl; i++)  /* the features whose k and s this step writes */
            if (mark(g, h, (Py_ssize_t)xl[i]) < 0) return -1;
        double inc = (1.0 - alpha * decay * zx) / gg;
        double corr = alpha * (v - v_old);
        for (int i = 0; i < nl; i++) {
            k[xl[i]] -= inc * d + corr;
            s[xl[i]] += inc;
        }
        g->d[h] = d + alpha * (delta + v - v_old) * gg;
        g->g[h] = gg;
        g->v_old[h] = v_next;
        if (gg < g->g_min && flush(g, h, 0) < 0) return -1;
    }
    return 0;
}

PyObject *posgvf_state(const PosGVF *g)
{
    return Py_BuildValue("{s:N,s:N,s:N,s:N,s:O}", "_g", double_list(g->g, g->nh), "_d",
                         double_list(g->d, g->nh), "_gamma_last",
                         double_list(g->gamma_last, g->nh), "_v_old",
                         double_list(g->v_old, g->nh), "_cut", g->cut ? Py_True : Py_False);
}

/* ------------------------------------------------------------------ LatencyEstimator */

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

/* ------------------------------------------------------------------ LearnedLookahead */

int lookahead_init(Lookahead *la, PyObject *spec)
{
    memset(la, 0, sizeof(*la));
    PyObject *gvf = spec_item(spec, "gvf"), *est = spec_item(spec, "latency");
    if (gvf == NULL || est == NULL) return -1;
    if (posgvf_init(&la->gvf, gvf) < 0 || latest_init(&la->est, est) < 0) return -1;
    long long on_policy, cut;
    if (spec_long(spec, "position_bins", &la->position_bins) < 0 ||
        spec_long(spec, "beyond_bins", &la->beyond_bins) < 0 ||
        spec_long(spec, "every_ticks", &la->every_ticks) < 0 ||
        spec_long(spec, "_since", &la->since) < 0 ||
        spec_double(spec, "margin_sd", &la->margin_sd) < 0 ||
        spec_double(spec, "trust", &la->trust) < 0 ||
        spec_long(spec, "on_policy", &on_policy) < 0 || spec_long(spec, "_cut", &cut) < 0)
        return -1;
    la->on_policy = on_policy != 0;
    la->cut = cut != 0;
    PyObject *anchor = spec_item(spec, "_anchor");
    if (anchor == NULL) return -1;
    if (anchor != Py_None) {
        PyObject *x;
        if (!PyArg_ParseTuple(anchor, "Odd", &x, &la->ap, &la->at)) return -1;
        if (read_indices(x, la->ax, &la->nax, la->gvf.n) < 0) return -1;
        la->has_anchor = 1;
    }
    return 0;
}

void lookahead_free(Lookahead *la)
{
    posgvf_free(&la->gvf);
    latest_free(&la->est);
}

int lookahead_target(const Lookahead *la, const long long *x, int nx, double pos_norm,
                     int heading, long long speed_units, long long *k_out, double *disp_out)
{
    const LatEst *lat = &la->est;
    double horizon = lat->latency_s + la->margin_sd * lat->spread_s, disp;
    if (horizon > 0.0) {
        disp = posgvf_at(&la->gvf, x, nx, horizon, la->trust);
        if (disp != disp) {  /* nan: nothing learned here yet */
            long long ahead_units = speed_units * heading;
            disp = ahead_units > 0 ? (double)ahead_units * lat->norm_per_unit_s * horizon : 0.0;
        }
    } else {
        disp = 0.0;
    }
    long long n = la->position_bins;
    double ahead = pos_norm + (double)heading * (disp + lat->stop_norm);
    long long b = pos_norm > 0.0 ? (long long)(pos_norm * (double)n) : 0;
    b = b < n ? b : n - 1;
    double an = ahead * (double)n;
    long long a;
    if (ahead > 0.0 && !(an < 9.2e18)) {  /* past a long long: Python's int() is not */
        if (isinf(an)) {
            PyErr_SetString(PyExc_OverflowError, "cannot convert float infinity to integer");
            return -1;
        }
        a = n - 1;  /* the clip below, of an int beyond any grid */
    } else {
        a = (ahead > 0.0 ? (long long)an : 0) + heading * la->beyond_bins;
        a = a < 0 ? 0 : (a < n ? a : n - 1);
    }
    long long k = (a - b) * heading;
    *k_out = k > 0 ? k : 0;
    *disp_out = disp;
    return 0;
}

int lookahead_observe(Lookahead *la, double t_s, const long long *x, int nx, double pos_norm,
                      long long speed_units, int heading, int token, int contact)
{
    LatEst *lat = &la->est;
    if (latest_step(lat, t_s, token, speed_units, heading, pos_norm, contact) < 0) return -1;
    if (!la->has_anchor || (!la->on_policy && (lat->react_h || lat->slowing))) {
        if (la->has_anchor && !la->cut) {
            if (posgvf_update(&la->gvf, la->ax, la->nax, 0.0, x, nx, 0.0, 0.0) < 0) return -1;
            la->cut = 1;
        }
        memcpy(la->ax, x, (size_t)nx * sizeof(long long));
        la->nax = nx; la->ap = pos_norm; la->at = t_s; la->has_anchor = 1;
        la->since = 0;
        return 0;
    }
    la->cut = 0;
    la->since++;
    if (la->since >= la->every_ticks) {
        if (posgvf_update(&la->gvf, la->ax, la->nax, (double)heading * (pos_norm - la->ap), x,
                          nx, t_s - la->at, 1.0) < 0)
            return -1;
        memcpy(la->ax, x, (size_t)nx * sizeof(long long));
        la->nax = nx; la->ap = pos_norm; la->at = t_s;
        la->since = 0;
    }
    return 0;
}

/* The end state, by the Python objects' attribute names: {"lookahead", "gvf", "latency"}. */
PyObject *lookahead_state(const Lookahead *la)
{
    PyObject *anchor;
    if (la->has_anchor) {
        PyObject *x = index_list(la->ax, la->nax);
        if (x == NULL) return NULL;
        anchor = Py_BuildValue("(Ndd)", x, la->ap, la->at);
    } else {
        anchor = Py_NewRef(Py_None);
    }
    if (anchor == NULL) return NULL;
    return Py_BuildValue("{s:{s:N,s:O,s:L},s:N,s:N}", "lookahead", "_anchor", anchor, "_cut",
                         la->cut ? Py_True : Py_False, "_since", la->since, "gvf",
                         posgvf_state(&la->gvf), "latency", latest_state(&la->est));
}
