/* The signaller's tick and its learners: the twins of Signaller.step
 * (pavsig_sim/loop/signalling.py), Normaliser and DirectionOfMotion.step (core/rules.py),
 * TileCoder.active and shift_position (learners/tiles.py), TDLambda (learners/td.py) and
 * GTDLambda / DirectionalGTD (learners/gtd.py); in learned mode, Signaller._step_learned
 * around the learned look-ahead's twins (lookahead.c, latency.c).
 *
 * The learners' arrays are the Python objects' own (array('d') buffers, which their numpy
 * views share), so the objects hold the learned weights when the trial ends. GTD's
 * renormalization (every ~33 steps) is a twin too; its rarer whole-array passes (flush, and
 * clip after a rho > 1/(gamma lam)) are the Python methods themselves, called from here. */
#include "fasttick.h"

#include <math.h>
#include <string.h>

#define G_MIN (1.0 / 1024.0)  /* 2**-10, td.G_MIN (checked against it at start) */
#define G_MAX 1024.0

enum { LAYOUT_PER_JOINT = 0, LAYOUT_CONJUNCTIVE = 1, LAYOUT_SHOULDER_ONLY = 2 };

/* ------------------------------------------------------------------ attribute helpers */

static int attr_double(PyObject *o, const char *name, double *out)
{
    PyObject *v = PyObject_GetAttrString(o, name);
    if (v == NULL) return -1;
    *out = PyFloat_AsDouble(v);
    Py_DECREF(v);
    return (*out == -1.0 && PyErr_Occurred()) ? -1 : 0;
}

static int set_double(PyObject *o, const char *name, double value)
{
    PyObject *v = PyFloat_FromDouble(value);
    if (v == NULL) return -1;
    int rc = PyObject_SetAttrString(o, name, v);
    Py_DECREF(v);
    return rc;
}

/* The writable buffer of `v`, which must be n contiguous doubles (an array('d')). */
int double_buffer(PyObject *v, const char *name, Py_buffer *view, double **data, Py_ssize_t n)
{
    if (PyObject_GetBuffer(v, view, PyBUF_WRITABLE | PyBUF_FORMAT | PyBUF_C_CONTIGUOUS) < 0)
        return -1;
    if (view->itemsize != (Py_ssize_t)sizeof(double) || view->len != n * view->itemsize ||
        view->format == NULL || strcmp(view->format, "d") != 0) {
        PyBuffer_Release(view);
        view->obj = NULL;
        PyErr_Format(PyExc_ValueError, "compiled tick: learner array %s is not %zd doubles",
                     name, n);
        return -1;
    }
    *data = (double *)view->buf;
    return 0;
}

static int attr_buffer(PyObject *o, const char *name, Py_buffer *view, double **data,
                       Py_ssize_t n)
{
    PyObject *v = PyObject_GetAttrString(o, name);
    if (v == NULL) return -1;
    int rc = double_buffer(v, name, view, data, n);
    Py_DECREF(v);
    return rc;
}

int read_indices(PyObject *seq, long long *out, int *n, Py_ssize_t limit)
{
    PyObject *fast = PySequence_Fast(seq, "compiled tick: indices must be a sequence");
    if (fast == NULL) return -1;
    Py_ssize_t len = PySequence_Fast_GET_SIZE(fast);
    if (len > MAX_ACTIVE) {
        Py_DECREF(fast);
        PyErr_SetString(PyExc_ValueError, "compiled tick: too many active features");
        return -1;
    }
    for (Py_ssize_t i = 0; i < len; i++) {
        out[i] = PyLong_AsLongLong(PySequence_Fast_GET_ITEM(fast, i));
        if (out[i] == -1 && PyErr_Occurred()) { Py_DECREF(fast); return -1; }
        if (out[i] < 0 || out[i] >= limit) {
            Py_DECREF(fast);
            PyErr_SetString(PyExc_ValueError, "compiled tick: feature index out of range");
            return -1;
        }
    }
    *n = (int)len;
    Py_DECREF(fast);
    return 0;
}

PyObject *index_list(const long long *x, int n)
{
    PyObject *list = PyList_New(n);
    if (list == NULL) return NULL;
    for (int i = 0; i < n; i++) {
        PyObject *v = PyLong_FromLongLong(x[i]);
        if (v == NULL) { Py_DECREF(list); return NULL; }
        PyList_SET_ITEM(list, i, v);
    }
    return list;
}

/* ------------------------------------------------------------------ one GVF */

static void touch(GVF *g, Py_ssize_t i)
{
    if (!g->touched[i]) {
        g->touched[i] = 1;
        g->touched_list[g->n_touched++] = i;
    }
}

static int gvf_init(GVF *g, PyObject *obj, int gtd)
{
    memset(g, 0, sizeof(*g));
    g->obj = obj;
    Py_INCREF(obj);
    g->gtd = gtd;
    PyObject *nf = PyObject_GetAttrString(obj, "n_features");
    if (nf == NULL) return -1;
    g->n = PyLong_AsSsize_t(nf);
    Py_DECREF(nf);
    if (g->n == -1 && PyErr_Occurred()) return -1;
    if (attr_buffer(obj, "_k", &g->kbuf, &g->k, g->n) < 0 ||
        attr_buffer(obj, "_s", &g->sbuf, &g->s, g->n) < 0)
        return -1;
    if (attr_double(obj, "alpha", &g->alpha) < 0 || attr_double(obj, "gamma", &g->gamma) < 0 ||
        attr_double(obj, "lam", &g->lam) < 0 || attr_double(obj, "_c", &g->c) < 0 ||
        attr_double(obj, "trace_cutoff", &g->trace_cutoff) < 0 ||
        attr_double(obj, "_g", &g->g) < 0 || attr_double(obj, "_d", &g->d) < 0 ||
        attr_double(obj, "last_prediction", &g->last_prediction) < 0)
        return -1;
    PyObject *x0 = PyObject_GetAttrString(obj, "_x_last0");
    if (x0 == NULL) return -1;
    int rc = read_indices(x0, g->x_last0, &g->n_x_last0, g->n);
    Py_DECREF(x0);
    if (rc < 0) return -1;
    if (!gtd) {
        g->touched = PyMem_Calloc((size_t)g->n, 1);
        g->touched_list = PyMem_Malloc((size_t)g->n * sizeof(long long));
        if (g->touched == NULL || g->touched_list == NULL) {
            PyErr_NoMemory();
            return -1;
        }
        for (Py_ssize_t i = 0; i < g->n; i++)
            if (g->s[i] != 0.0 || (g->k[i] == 0.0 && signbit(g->k[i]))) touch(g, i);
    }
    if (gtd) {
        if (attr_buffer(obj, "_ku", &g->kubuf, &g->ku, g->n) < 0) return -1;
        double live;
        if (attr_double(obj, "beta", &g->beta) < 0 || attr_double(obj, "_corr", &g->corr) < 0 ||
            attr_double(obj, "_du", &g->du) < 0 || attr_double(obj, "_a", &g->a) < 0 ||
            attr_double(obj, "_b", &g->b) < 0 || attr_double(obj, "_rho0", &g->rho0) < 0 ||
            attr_double(obj, "_rho_last", &g->rho_last) < 0 || attr_double(obj, "_live", &live) < 0)
            return -1;
        g->live = live != 0.0;
    }
    return 0;
}

static void gvf_free(GVF *g)
{
    if (g->kbuf.obj) PyBuffer_Release(&g->kbuf);
    if (g->sbuf.obj) PyBuffer_Release(&g->sbuf);
    if (g->kubuf.obj) PyBuffer_Release(&g->kubuf);
    PyMem_Free(g->touched);
    PyMem_Free(g->touched_list);
    g->touched = NULL;
    g->touched_list = NULL;
    Py_CLEAR(g->obj);
}

/* The Python object's scalars from the twin's, and back (around a Python method call, and
 * when the trial ends). */
static int gvf_push(GVF *g)
{
    if (set_double(g->obj, "_g", g->g) < 0 || set_double(g->obj, "_d", g->d) < 0 ||
        set_double(g->obj, "last_prediction", g->last_prediction) < 0)
        return -1;
    PyObject *x0 = index_list(g->x_last0, g->n_x_last0);
    if (x0 == NULL) return -1;
    int rc = PyObject_SetAttrString(g->obj, "_x_last0", x0);
    Py_DECREF(x0);
    if (rc < 0) return -1;
    if (g->gtd) {
        if (set_double(g->obj, "_du", g->du) < 0 || set_double(g->obj, "_a", g->a) < 0 ||
            set_double(g->obj, "_b", g->b) < 0 || set_double(g->obj, "_rho0", g->rho0) < 0 ||
            set_double(g->obj, "_rho_last", g->rho_last) < 0 ||
            PyObject_SetAttrString(g->obj, "_live", g->live ? Py_True : Py_False) < 0)
            return -1;
    }
    return 0;
}

static int gvf_pull(GVF *g)
{
    double live;
    if (attr_double(g->obj, "_g", &g->g) < 0 || attr_double(g->obj, "_d", &g->d) < 0 ||
        attr_double(g->obj, "_du", &g->du) < 0 || attr_double(g->obj, "_a", &g->a) < 0 ||
        attr_double(g->obj, "_b", &g->b) < 0 || attr_double(g->obj, "_live", &live) < 0)
        return -1;
    g->live = live != 0.0;
    return 0;
}

static int gvf_call(GVF *g, const char *method)
{
    if (gvf_push(g) < 0) return -1;
    PyObject *r = PyObject_CallMethod(g->obj, method, NULL);
    if (r == NULL) return -1;
    Py_DECREF(r);
    return gvf_pull(g);
}

static double gvf_predict(const GVF *g, const long long *x, int n)
{
    const double *k = g->k, *s = g->s;
    double d = g->d, v = 0.0;
    for (int i = 0; i < n; i++) v += k[x[i]] + s[x[i]] * d;
    return v;
}

/* TDLambda.update (Algorithm S1, lazy form). */
static double td_update(GVF *g, const long long *xl, int nl, double cumulant,
                        const long long *xs, int ns)
{
    double *k = g->k, *s = g->s, d = g->d;
    double v = 0.0;
    for (int j = 0; j < ns; j++) v += k[xs[j]] + s[xs[j]] * d;
    double v_last = 0.0;
    for (int i = 0; i < nl; i++) v_last += k[xl[i]] + s[xl[i]] * d;
    double delta = cumulant + g->gamma * v - v_last;
    g->last_prediction = v;
    double gg = g->g * g->c;
    if (gg == 0.0) {
        double step = g->alpha * delta;
        memcpy(g->x_last0, xl, (size_t)nl * sizeof(long long));
        g->n_x_last0 = nl;
        for (int i = 0; i < nl; i++) k[xl[i]] += step;
        return delta;
    }
    double inv = 1.0 / gg;
    for (int i = 0; i < nl; i++) {
        long long f = xl[i];
        k[f] += (s[f] - inv) * d;
        s[f] = inv;
        touch(g, f);
    }
    g->d = d + g->alpha * delta * gg;
    g->g = gg;
    if (gg < G_MIN) {
        /* TDLambda._renormalize: nk += ns * d; ns *= g; the cutoff; all elementwise, so these
         * are numpy's own IEEE operations. A feature never touched has s = +0 and a k that
         * adding +-0 leaves as it is, so with a finite D only the touched ones change. */
        double dd = g->d, g1 = g->g, cut = g->trace_cutoff;
        int all = !isfinite(dd);
        Py_ssize_t n = all ? g->n : g->n_touched;
        const long long *idx = g->touched_list;
        for (Py_ssize_t j = 0; j < n; j++) {
            Py_ssize_t i = all ? j : idx[j];
            k[i] += s[i] * dd;
            s[i] *= g1;
            if (cut > 0.0 && s[i] < cut) s[i] = 0.0;
        }
        g->d = 0.0;
        g->g = 1.0;
    }
    return delta;
}

/* GTDLambda._renormalize: nk += ns * du ... as _materialize, ns *= g, the cutoff, then
 * _trace_sums: A and B in index order over the non-zero traces. Each element's operations
 * are numpy's own IEEE ones, and the two sums run in the order of the Python loop, so both
 * loops hold the same bits (and no Python call is needed every ~33 steps). */
static void gtd_renormalize(GVF *g)
{
    double *k = g->k, *ku = g->ku, *s = g->s;
    double d = g->d, du = g->du, g1 = g->g, cut = g->trace_cutoff;
    double a = 0.0, b = 0.0;
    for (Py_ssize_t i = 0; i < g->n; i++) {
        double si = s[i];
        k[i] += si * d;
        ku[i] += si * du;
        si *= g1;
        if (cut > 0.0 && si < cut) si = 0.0;
        s[i] = si;
        if (si != 0.0) {
            a += si * ku[i];
            b += si * si;
        }
    }
    g->d = 0.0;
    g->du = 0.0;
    g->g = 1.0;
    g->a = a;
    g->b = b;
}

/* GTDLambda.update (Algorithm S2, lazy form); -1 with an exception set on error. */
static int gtd_update(GVF *g, const long long *xl, int nl, double cumulant,
                      const long long *xs, int ns, double rho, double *delta_out)
{
    if (!(rho >= 0.0)) {
        PyErr_SetString(PyExc_ValueError, "rho: expected >= 0");
        return -1;
    }
    if (g->rho_last * g->c > 1.0 && gvf_call(g, "_clip_traces") < 0) return -1;
    g->rho_last = rho;
    double *k = g->k, *ku = g->ku, *s = g->s, d = g->d, du = g->du;
    double v = 0.0;
    for (int j = 0; j < ns; j++) v += k[xs[j]] + s[xs[j]] * d;
    double v_last = 0.0, u_last = 0.0;
    for (int i = 0; i < nl; i++) {
        double si = s[xl[i]];
        v_last += k[xl[i]] + si * d;
        u_last += ku[xl[i]] + si * du;
    }
    double delta = cumulant + g->gamma * v - v_last;
    *delta_out = delta;
    g->last_prediction = v;
    double beta_u_last = g->beta * u_last;
    double c = g->c;
    if (rho == 0.0 || c == 0.0) {
        if (g->live && gvf_call(g, "_flush") < 0) return -1;
        if (c == 0.0) {
            memcpy(g->x_last0, xl, (size_t)nl * sizeof(long long));
            g->n_x_last0 = nl;
            g->rho0 = rho;
        }
        if (rho != 0.0) {
            double corr = g->corr * rho * u_last;
            double w_step = g->alpha * delta * rho;
            double u_step = g->beta * delta * rho;
            for (int i = 0; i < nl; i++) k[xl[i]] += w_step;
            for (int j = 0; j < ns; j++) k[xs[j]] -= corr;
            for (int i = 0; i < nl; i++) ku[xl[i]] += u_step;
        }
        for (int i = 0; i < nl; i++) ku[xl[i]] -= beta_u_last;
        return 0;
    }
    double gg = g->g * rho * c;
    double inv = rho / gg;
    double a = g->a, b = g->b;
    for (int i = 0; i < nl; i++) {
        long long f = xl[i];
        double si = s[f], kui = ku[f];
        a -= si * kui;
        b -= si * si;
        k[f] += (si - inv) * d;
        kui += (si - inv) * du;
        ku[f] = kui;
        s[f] = inv;
        a += inv * kui;
        b += inv * inv;
    }
    double e_u = gg * (a + b * du);
    g->d = d + g->alpha * delta * gg;
    double corr = g->corr * e_u;
    for (int j = 0; j < ns; j++) k[xs[j]] -= corr;
    g->du = du + g->beta * delta * gg;
    for (int i = 0; i < nl; i++) {
        ku[xl[i]] -= beta_u_last;
        a -= inv * beta_u_last;
    }
    g->a = a;
    g->b = b;
    g->g = gg;
    g->live = 1;
    if (!(G_MIN <= gg && gg <= G_MAX)) gtd_renormalize(g);
    return 0;
}

/* ------------------------------------------------------------------ the signaller */

int learner_init(Learner *l, PyObject *spec)
{
    memset(l, 0, sizeof(*l));
    long long directional, layout, coded, joints, zero, heading, direction, ticks;
    PyObject *obj = spec_item(spec, "learner");
    if (obj == NULL || spec_long(spec, "directional", &directional) < 0) return -1;
    l->directional = directional != 0;
    if (l->directional) {
        PyObject *right = PyObject_GetAttrString(obj, "right");
        if (right == NULL) return -1;
        int rc = gvf_init(&l->right, right, 1);
        Py_DECREF(right);
        if (rc < 0) return -1;
        PyObject *left = PyObject_GetAttrString(obj, "left");
        if (left == NULL) return -1;
        rc = gvf_init(&l->left, left, 1);
        Py_DECREF(left);
        if (rc < 0) return -1;
    } else if (gvf_init(&l->right, obj, 0) < 0) {
        return -1;
    }
    if (spec_double(spec, "s_lo", &l->s_lo) < 0 || spec_double(spec, "s_range", &l->s_range) < 0 ||
        spec_double(spec, "e_lo", &l->e_lo) < 0 || spec_double(spec, "e_range", &l->e_range) < 0 ||
        spec_double(spec, "s_cap", &l->s_cap) < 0 ||
        spec_double(spec, "s_vrange", &l->s_vrange) < 0 ||
        spec_double(spec, "e_cap", &l->e_cap) < 0 ||
        spec_double(spec, "e_vrange", &l->e_vrange) < 0 ||
        spec_long(spec, "position_bins", &l->pb) < 0 ||
        spec_long(spec, "velocity_bins", &l->vb) < 0 ||
        spec_long(spec, "grid_size", &l->size) < 0 || spec_long(spec, "layout", &layout) < 0 ||
        spec_long(spec, "coded_joints", &coded) < 0 || spec_long(spec, "n_joints", &joints) < 0 ||
        spec_double(spec, "velocity_offset", &l->voff) < 0 ||
        spec_long(spec, "still_speed_units", &l->still) < 0 ||
        spec_long(spec, "zero_when_still", &zero) < 0 ||
        spec_long(spec, "heading", &heading) < 0 ||
        spec_long(spec, "direction", &direction) < 0 ||
        spec_long(spec, "lookahead", &l->lookahead) < 0 ||
        spec_double(spec, "threshold", &l->threshold) < 0 ||
        spec_double(spec, "cumulant_scale", &l->cumulant_scale) < 0 ||
        spec_long(spec, "contact_threshold_adc", &l->contact_threshold_adc) < 0 ||
        spec_long(spec, "ticks", &ticks) < 0)
        return -1;
    double g_min;
    if (spec_double(spec, "g_min", &g_min) < 0) return -1;
    if (g_min != G_MIN) {
        PyErr_SetString(PyExc_ValueError, "compiled tick: td.G_MIN is not 2**-10");
        return -1;
    }
    l->layout = (int)layout;
    l->coded_joints = (int)coded;
    l->n_joints = (int)joints;
    l->zero_when_still = zero != 0;
    l->heading = (int)heading;
    l->direction = (int)direction;
    l->ticks = ticks;
    if (l->n_joints != 2 || l->coded_joints < 1 || l->coded_joints > 2 || l->layout < 0 ||
        l->layout > 2) {
        PyErr_SetString(PyExc_ValueError, "compiled tick: a two-joint tile coder is needed");
        return -1;
    }
    PyObject *x_last = spec_item(spec, "x_last");
    if (x_last == NULL) return -1;
    if (read_indices(x_last, l->x_last, &l->n_x_last, l->right.n) < 0) return -1;
    PyObject *learned = spec_item(spec, "learned");
    if (learned == NULL) return -1;
    if (learned == Py_None) return 0;
    if (l->lookahead != 0) {
        PyErr_SetString(PyExc_ValueError, "compiled tick: a learned look-ahead with lookahead");
        return -1;
    }
    l->learned = PyMem_Calloc(1, sizeof(Lookahead));
    if (l->learned == NULL) { PyErr_NoMemory(); return -1; }
    return lookahead_init(l->learned, learned);
}

void learner_free(Learner *l)
{
    gvf_free(&l->right);
    gvf_free(&l->left);
    if (l->learned != NULL) lookahead_free(l->learned);
    PyMem_Free(l->learned);
    l->learned = NULL;
}

/* TileCoder.active on ((sp, ep), (sv, ev)). */
static int coder_active(const Learner *l, const double pos[2], const double vel[2],
                        long long *out)
{
    long long pb = l->pb, vb = l->vb, size = l->size;
    for (int j = 0; j < l->coded_joints; j++) {
        double p = pos[j];
        double v = vel[j] * (double)vb + l->voff;
        long long p_bin = p > 0.0 ? (long long)(p * (double)pb) : 0;
        if (p_bin >= pb) p_bin = pb - 1;
        long long v_bin = v > 0.0 ? (long long)v : 0;
        if (v_bin >= vb) v_bin = vb - 1;
        out[j] = j * size + p_bin * vb + v_bin;
    }
    if (l->layout == LAYOUT_CONJUNCTIVE) {
        long long index = 0;
        for (int j = 0; j < l->coded_joints; j++) index = index * size + (out[j] - j * size);
        out[0] = index;
        return 1;
    }
    return l->coded_joints;
}

static long long clip_bin(long long b, long long n)
{
    return b < 0 ? 0 : (b > n - 1 ? n - 1 : b);
}

/* TileCoder.shift_position(x, k, direction) on the shoulder (joint 0). */
static void coder_shift(const Learner *l, const long long *x, int n, long long k, int direction,
                        long long *out)
{
    long long vb = l->vb, pb = l->pb, size = l->size;
    if (l->layout == LAYOUT_CONJUNCTIVE) {
        long long rest = x[0];
        long long c1 = rest % size;  /* the elbow's cell (least significant) */
        rest /= size;
        long long c0 = rest % size;  /* the shoulder's */
        long long p0 = c0 / vb + k * direction, v0 = c0 % vb;
        long long p1 = c1 / vb, v1 = c1 % vb;
        long long cell0 = clip_bin(p0, pb) * vb + clip_bin(v0, vb);
        long long cell1 = clip_bin(p1, pb) * vb + clip_bin(v1, vb);
        out[0] = cell0 * size + cell1;
        return;
    }
    for (int i = 0; i < n; i++) out[i] = x[i];
    long long p = x[0] / vb, v = x[0] % vb;
    p += k * direction;
    if (p < 0) p = 0;
    else if (p >= pb) p = pb - 1;
    out[0] = p * vb + v;
}

static double predict(const Learner *l, const long long *x, int n, int direction)
{
    if (l->directional && direction < 0) return gvf_predict(&l->left, x, n);
    return gvf_predict(&l->right, x, n);
}

int learner_step(Learner *l, const Reading *r, Signal *o)
{
    double sp = ((double)r->pos[0] - l->s_lo) / l->s_range;
    double sv = ((double)r->speed[0] + l->s_cap) / l->s_vrange;
    double ep = ((double)r->pos[1] - l->e_lo) / l->e_range;
    double ev = ((double)r->speed[1] + l->e_cap) / l->e_vrange;
    double pos[2] = {sp, ep}, vel[2] = {sv, ev};
    long long x[MAX_ACTIVE];
    int nx = coder_active(l, pos, vel, x);

    long long adc_max = r->adc[0];
    if (r->adc[1] > adc_max) adc_max = r->adc[1];
    if (r->adc[2] > adc_max) adc_max = r->adc[2];
    int contact = adc_max > l->contact_threshold_adc;
    double cumulant = l->cumulant_scale * (double)adc_max;
    /* DirectionOfMotion.step */
    long long speed = r->speed[0];
    if (speed > l->still) l->heading = l->direction = 1;
    else if (speed < -l->still) l->heading = l->direction = -1;
    else if (l->zero_when_still) l->direction = 0;
    int learning = l->direction, heading = l->heading;

    double pred_visited = predict(l, x, nx, heading), pred_signal;
    long long k = l->lookahead;
    double displacement = NAN;
    if (l->learned != NULL) {
        if (lookahead_target(l->learned, x, nx, sp, heading, speed, &k, &displacement) < 0)
            return -1;
        if (k) {
            /* The highest prediction over the bins up to the predicted position's. */
            long long ahead[MAX_ACTIVE];
            if (l->layout != LAYOUT_CONJUNCTIVE) {
                /* one position bin is velocity_bins indices (target() keeps k in the grid) */
                for (int i = 1; i < nx; i++) ahead[i] = x[i];
                pred_signal = -INFINITY;
                for (long long j = 1; j <= k; j++) {
                    ahead[0] = x[0] + j * heading * l->vb;
                    double v = predict(l, ahead, nx, heading);
                    if (v > pred_signal) pred_signal = v;
                }
            } else {  /* Python's max(): the first, then any greater */
                for (long long j = 1; j <= k; j++) {
                    coder_shift(l, x, nx, j, heading, ahead);
                    double v = predict(l, ahead, nx, heading);
                    if (j == 1 || v > pred_signal) pred_signal = v;
                }
            }
        } else {
            pred_signal = pred_visited;
        }
    } else if (l->lookahead) {
        long long ahead[MAX_ACTIVE];
        coder_shift(l, x, nx, l->lookahead, heading, ahead);
        pred_signal = predict(l, ahead, nx, heading);
    } else {
        pred_signal = pred_visited;
    }
    int token, source;
    if (contact) { token = 1; source = 1; }
    else if (pred_signal > l->threshold) { token = 1; source = 2; }
    else { token = 0; source = 0; }

    double delta;
    if (l->directional) {
        double rho_right = learning > 0 ? 1.0 : 0.0, rho_left = learning < 0 ? 1.0 : 0.0;
        double d_right, d_left;
        if (gtd_update(&l->right, l->x_last, l->n_x_last, cumulant, x, nx, rho_right,
                       &d_right) < 0 ||
            gtd_update(&l->left, l->x_last, l->n_x_last, cumulant, x, nx, rho_left, &d_left) < 0)
            return -1;
        delta = learning < 0 ? d_left : d_right;
    } else {
        delta = td_update(&l->right, l->x_last, l->n_x_last, cumulant, x, nx);
    }
    memcpy(l->x_last, x, (size_t)nx * sizeof(long long));
    l->n_x_last = nx;
    l->ticks++;
    o->learned_latency_s = NAN;
    if (l->learned != NULL) {
        /* The time as the record holds it ('%.10g'), so that a replay times alike. */
        char buf[32];
        if (format_g10(r->t_s, buf) < 0) return -1;
        double t_rec = PyOS_string_to_double(buf, NULL, NULL);
        if (t_rec == -1.0 && PyErr_Occurred()) return -1;
        if (lookahead_observe(l->learned, t_rec, x, nx, sp, speed, heading, token, contact) < 0)
            return -1;
        o->learned_latency_s = l->learned->est.latency_s;
    }
    o->lookahead_bins = k;
    o->pred_displacement = displacement;
    o->pred_signal = pred_signal;
    o->pred_visited = pred_visited;
    o->delta = delta;
    o->cumulant = cumulant;
    o->sp = sp; o->sv = sv; o->ep = ep; o->ev = ev;
    o->token = token; o->source = source; o->contact = contact; o->heading = heading;
    return 0;
}

/* Write the twin's state back into the Python objects; returns the signaller's part. */
PyObject *learner_state(Learner *l)
{
    if (gvf_push(&l->right) < 0) return NULL;
    if (l->directional && gvf_push(&l->left) < 0) return NULL;
    PyObject *x_last = index_list(l->x_last, l->n_x_last);
    if (x_last == NULL) return NULL;
    PyObject *learned = l->learned != NULL ? lookahead_state(l->learned) : Py_NewRef(Py_None);
    if (learned == NULL) { Py_DECREF(x_last); return NULL; }
    return Py_BuildValue("{s:N,s:L,s:i,s:i,s:N}", "x_last", x_last, "ticks", l->ticks,
                         "heading", l->heading, "direction", l->direction, "learned", learned);
}
