/* The learned look-ahead's twins: PositionGVF (learners/position.py: predict, at, update,
 * _flush) and LearnedLookahead.target / observe (loop/lookahead.py); its LatencyEstimator is
 * latency.c. Every expression is in the Python original's order, so each value is the same
 * double. The position GVFs' arrays are the Python object's own (array('d') buffers). */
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
