/* The compiled tick: shared declarations.
 *
 * This is a twin of the Python trial loop (pavsig_sim/loop/trial.py, signalling.py), the
 * simulated arm's readout (pavsig_sim/plant/arm.py, servo.py, contact.py), the learners (pavsig_sim/learners/) and
 * the automotion sequencer (pavsig_sim/operators/automotion.py). The Python code is the
 * reference: every expression here is written in the same order as its Python original, so
 * that with IEEE double arithmetic and no contraction of a*b+c into an FMA
 * (-ffp-contract=off) each value is the same double. tests/loop/test_fast.py holds the two
 * paths to byte-identical records.
 *
 * Chipmunk is reached through function pointers taken from pymunk's cffi module (the plant
 * hands them over as integers), so nothing here links against pymunk.
 */
#ifndef PAVSIG_FASTTICK_H
#define PAVSIG_FASTTICK_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>

#if defined(__i386__) && !defined(__SSE2_MATH__)
#error "x87 arithmetic would round differently from CPython's doubles; build without it"
#endif

/* ------------------------------------------------------------------ Chipmunk's types */

typedef struct { double x, y; } cpVect;
typedef struct { cpVect pointA, pointB; double distance; } cpContactPoint;
typedef struct { int count; cpVect normal; cpContactPoint points[2]; } cpContactPointSet;

typedef struct {
    void (*space_step)(void *space, double dt);
    double (*body_angle)(void *body);
    double (*body_angular_velocity)(void *body);
    double (*constraint_impulse)(void *constraint);
    void (*gear_set_phase)(void *constraint, double phase);
    void (*constraint_set_max_bias)(void *constraint, double value);
    void (*constraint_set_max_force)(void *constraint, double value);
    unsigned int (*space_timestamp)(void *space);
    cpContactPointSet (*arbiter_point_set)(void *arbiter);
    cpVect (*body_velocity_at_world_point)(void *body, cpVect point);
    void (*body_apply_force_at_world_point)(void *body, cpVect force, cpVect point);
} Chipmunk;

/* ------------------------------------------------------------------ the plant's twin */

typedef struct { long long step; int joint; long long goal, speed; } Pending;
typedef struct { long long step; int wall, change; } ContactChange;
typedef struct { double t_s; int wall, closed; } Closure;

typedef struct {
    double phase, torque_per_rad, max_torque_nm, no_load_rad_s;
    int error_torque;
    void *servo, *rotor, *base;
} JointTwin;

struct Plant;
typedef struct { struct Plant *plant; int wall; } WallData;

typedef struct Plant {
    Chipmunk cp;
    void *space, *link_u, *link_f, *rotor_s, *rotor_e, *servo_s, *servo_e, *fore;
    double dt, latency_s, line_lag_s, contact_period_s, contact_phase_s, inv_contact_period;
    double motor_response_s, adc_contact;
    long long clamps[2][3]; /* (min ticks, max ticks, speed cap) per joint */
    long long step, target;
    double last_call_s, target_t, sample_s;
    Pending *pending; Py_ssize_t pending_head, pending_n, pending_cap;
    int touching[3], closure[3];
    ContactChange *log; Py_ssize_t log_head, log_n, log_cap;
    Closure *closures; Py_ssize_t closures_n, closures_cap;
    long long contact_k;
    double noise[256 * 7]; int noise_i, noise_n; PyObject *noise_fn;
    JointTwin joints[2];
    double load_per_impulse[2];
    double center_ticks, ticks_per_rad, speed_units_per_rad_s, rad_per_tick, still_units;
    double rad_s_per_speed_unit;
    long long max_ticks, max_speed_units, max_load_units, adc_max;
    int compliant;
    double stiffness, damping, mu;
    PyObject *hypot;  /* math.hypot: the Python contact force's sliding speed, exactly */
    int callback_failed;  /* a Python error was raised inside a Chipmunk callback */
    WallData walls[3];
    double physics_s; long long physics_steps;
} Plant;

int plant_init(Plant *p, PyObject *spec);
void plant_free(Plant *p);
int plant_advance(Plant *p, double t_s);
typedef struct {
    double t_s;
    long long pos[2], speed[2], load[2], adc[3];
} Reading;
int plant_read(Plant *p, double t_s, Reading *out);
int plant_command(Plant *p, double t_s, long long goal, long long speed);
PyObject *plant_state(Plant *p);
void plant_set_goal(Plant *p, int joint, long long goal_ticks, long long speed_units);
long long plant_signed_load(double err, double impulse, double per_impulse, long long max_units);
typedef void (*Callback)(void *arb, void *space, void *data);  /* Chipmunk's */
PyObject *plant_wall_data(Plant *p, PyObject *index);
PyObject *callback_addresses(Callback begin, Callback pre_solve, Callback separate);
extern void pavsig_begin(void *arb, void *space, void *data);
extern void pavsig_separate(void *arb, void *space, void *data);
extern void pavsig_pre_solve(void *arb, void *space, void *data);

/* ------------------------------------------------------------------ the learners' twins */

#define MAX_ACTIVE 2

typedef struct {
    PyObject *obj;  /* the Python TDLambda / GTDLambda whose arrays and scalars this drives */
    Py_buffer kbuf, sbuf, kubuf;
    double *k, *s, *ku;
    Py_ssize_t n;
    int gtd;
    double alpha, gamma, lam, beta, c, corr, trace_cutoff;
    double g, d, du, a, b, rho0, rho_last, last_prediction;
    int live;
    long long x_last0[MAX_ACTIVE]; int n_x_last0;
    /* Features whose trace or weight a renormalization can change (TD): the others have
     * s = 0, so w = k + s D leaves them as they are. */
    unsigned char *touched; long long *touched_list; Py_ssize_t n_touched;
} GVF;

/* ------------------------------------------------------------------ lookahead.c, latency.c */

#define MAX_HORIZONS 8

typedef struct {  /* PositionGVF: its arrays are the Python object's */
    Py_ssize_t n; int nh, last, cut;
    Py_buffer kbuf[MAX_HORIZONS], sbuf[MAX_HORIZONS], seenbuf;
    double *k[MAX_HORIZONS], *s[MAX_HORIZONS], *seen;
    double hs[MAX_HORIZONS], inv_tau[MAX_HORIZONS], g[MAX_HORIZONS], d[MAX_HORIZONS];
    double gamma_last[MAX_HORIZONS], v_old[MAX_HORIZONS];
    double alpha, lam, g_min;
    /* Per horizon, the features a flush can change (see lookahead.c's `untouched`): bit h of
     * marks[i] says whether i is in listed[h]. */
    unsigned char *marks;
    Py_ssize_t *listed[MAX_HORIZONS], n_listed[MAX_HORIZONS], cap[MAX_HORIZONS];
} PosGVF;

typedef struct {  /* LatencyEstimator */
    PyObject *obj, *add;  /* the Python estimator and its _add */
    long long still, moving, reversals;
    double norm_per_unit_s, onset_fraction, max_wait_s, quiet_s;
    double near_full, smooth, standstill_s, spoiled;  /* the module's constants */
    double latency_s, spread_s, stop_norm;
    double first, last_on_s, cruise, t_hi, p_hi, t_on, p_far, still_since;
    double t_prev, v_prev, p_prev, react_t, away_t;
    int have_first, token_prev, h, slowing, from_still, react_h;
} LatEst;

typedef struct {  /* LearnedLookahead */
    PosGVF gvf;
    LatEst est;
    long long position_bins, beyond_bins, every_ticks, since;
    double margin_sd, trust;
    int on_policy, cut, has_anchor;
    long long ax[MAX_ACTIVE]; int nax; double ap, at;  /* the anchor (x, position, time) */
} Lookahead;

int lookahead_init(Lookahead *la, PyObject *spec);
void lookahead_free(Lookahead *la);
PyObject *lookahead_state(const Lookahead *la);
int lookahead_target(const Lookahead *la, const long long *x, int nx, double pos_norm,
                     int heading, long long speed_units, long long *k_out, double *disp_out);
int lookahead_observe(Lookahead *la, double t_s, const long long *x, int nx, double pos_norm,
                      long long speed_units, int heading, int token, int contact);
void posgvf_predict(const PosGVF *g, const long long *x, int n, double *out);
double posgvf_at(const PosGVF *g, const long long *x, int n, double horizon_s, double trust);
int posgvf_update(PosGVF *g, const long long *xl, int nl, double cumulant, const long long *x,
                  int nx, double dt_s, double rho);
int latest_init(LatEst *e, PyObject *spec);  /* latency.c */
void latest_free(LatEst *e);
PyObject *latest_state(const LatEst *e);
int latest_step(LatEst *e, double t_s, int token, long long speed_units, int heading,
                double pos_norm, int contact);
int read_indices(PyObject *seq, long long *out, int *n, Py_ssize_t limit);  /* learn.c */
PyObject *index_list(const long long *x, int n);
int double_buffer(PyObject *v, const char *name, Py_buffer *view, double **data, Py_ssize_t n);

typedef struct {
    int directional;  /* 0: one TD(lambda) GVF; 1: DirectionalGTD (right, left) */
    GVF right, left;
    /* Normaliser */
    double s_lo, s_range, e_lo, e_range, s_cap, s_vrange, e_cap, e_vrange;
    /* TileCoder */
    long long pb, vb, size; int layout, coded_joints, n_joints; double voff;
    /* DirectionOfMotion */
    long long still; int zero_when_still, heading, direction;
    /* Signaller */
    long long lookahead; double threshold, cumulant_scale; long long contact_threshold_adc;
    long long x_last[MAX_ACTIVE]; int n_x_last;
    long long ticks;
    Lookahead *learned;  /* the learned look-ahead, or NULL (fixed mode) */
} Learner;

typedef struct {
    double pred_signal, pred_visited, delta, cumulant, sp, sv, ep, ev;
    double pred_displacement, learned_latency_s;  /* nan in fixed mode */
    long long lookahead_bins;
    int token, source, contact, heading;
} Signal;

int learner_init(Learner *l, PyObject *spec);
void learner_free(Learner *l);
int learner_step(Learner *l, const Reading *r, Signal *out);
PyObject *learner_state(Learner *l);

/* ------------------------------------------------------------------ motion.c */

typedef struct {
    long long speed, min_ticks, max_ticks, backoff_ticks, goal, motions_done, tolerance;
    int phase, pending, has_goal;
    double phase_start_s, timeout_s;
    double delay_s, act_at_s;  /* automotion.reaction_delay_s; when a pending back-off starts */
    /* The sequencer's own timer (operators/automotion.py SequencerTimer); period 0: none. */
    double timer_period_s, timer_granularity_s, timer_phase_s, timer_tick_phase_s;
} Automotion;

typedef struct {
    long long lo, hi, cap;  /* the shoulder's limits (ticks) and speed cap (units) */
    double horizon_s, ticks_per_s_per_unit;
    int goal_at_limit;  /* motion.velocity_mode = goal_at_limit */
} GoalRule;

int automotion_init(Automotion *a, PyObject *auto_spec, PyObject *states);
void automotion_act(Automotion *a, double t_s, long long shoulder, double *velocity,
                    int *has_goal, long long *goal, long long *speed, int *state);
void automotion_perceive(Automotion *a, double now_s);
double automotion_next_fire_s(const Automotion *a, double t_s);
void goal_for_velocity(const GoalRule *g, long long present_ticks, double v_units,
                       long long *goal_out, long long *speed_out);

/* A person model's reversal ramp (t0, t1, v0, v1), as operators/human.py's ramp_velocity. */
typedef struct { double t0, t1, v0, v1; } Ramp;
double ramp_velocity(const Ramp *r, double t_s);
long long stick_speed_units(double velocity_units);  /* max(1, round(abs(v))) */

static inline long long py_round(double x)  /* Python's round(x): to nearest, ties to even */
{
    return (long long)nearbyint(x);
}

/* ------------------------------------------------------------------ records */

/* Fields a tick row can hold, by kind; FIELDS (rows.c) names them as records.COLUMNS does. */
enum { F_T, F_OBS_T, F_SP, F_SV, F_EP, F_EV, F_CUMULANT, F_PRED_SIGNAL, F_PRED_VISITED,
       F_DELTA, F_VELOCITY, F_PRED_DISPLACEMENT, F_LEARNED_LATENCY, N_FLOAT };
enum { I_MOTION, I_DIRECTION, I_SH_TICKS, I_SH_SPEED, I_SH_LOAD, I_EL_TICKS, I_EL_SPEED,
       I_EL_LOAD, I_ADC_L, I_ADC_R, I_ADC_B, I_CONTACT, I_TOKEN, I_GOAL, I_SPEED,
       I_LOOKAHEAD_BINS, N_INT };
enum { S_SOURCE, S_STATE, N_STR };

typedef struct {
    double f[N_FLOAT];
    long long i[N_INT];
    uint16_t s[N_STR];
} Row;

typedef struct { char kind; int slot; } ColumnSpec;

typedef struct {
    PyObject_HEAD
    Row *rows; Py_ssize_t n;
    ColumnSpec *spec; Py_ssize_t n_columns;
    PyObject *tables[N_STR];  /* list of str per string field: code -> text */
} RowsObject;

extern PyTypeObject RowsType;
PyObject *rows_fields(void);
int rows_parse_spec(PyObject *names, ColumnSpec **spec, Py_ssize_t *n);
int format_g10(double x, char *out);  /* '%.10g' % x into out (>= 32 bytes); length */
PyObject *rows_new(Row *rows, Py_ssize_t n, ColumnSpec *spec, Py_ssize_t n_columns,
                   PyObject **tables);

/* ------------------------------------------------------------------ the event kernel */

enum { URGENT = 0, NORMAL = 1 };

typedef struct { double t; int prio; long long seq; PyObject *cb; } Event; /* cb NULL: tick */

typedef struct {
    PyObject_HEAD
    double now;
    Event *heap; Py_ssize_t n, cap;
    long long seq;
    int stopped;
} KernelObject;

extern PyTypeObject KernelType;
int kernel_push(KernelObject *k, double t, int prio, PyObject *cb);  /* cb NULL: a tick */
Event kernel_pop(KernelObject *k);  /* the caller owns the callback's reference */

extern PyTypeObject TrialType;
extern PyTypeObject SignallerTwinType, AutomotionTwinType, LookaheadTwinType; /* twins.c */
extern PyTypeObject PlantTwinType;  /* plant_twin.c */
PyObject *twin_signed_load(PyObject *self, PyObject *args);
PyObject *twin_velocity_goal(PyObject *self, PyObject *args);
PyObject *twin_ramp_velocity(PyObject *self, PyObject *args);

/* ------------------------------------------------------------------ spec helpers */

int spec_double(PyObject *spec, const char *key, double *out);
int spec_long(PyObject *spec, const char *key, long long *out);
int spec_ptr(PyObject *spec, const char *key, void **out);
PyObject *spec_item(PyObject *spec, const char *key);  /* borrowed */
int grow(void **buf, Py_ssize_t *cap, Py_ssize_t need, size_t item);

#endif
