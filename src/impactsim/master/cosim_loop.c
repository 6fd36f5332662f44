/* The adaptive macro-step loop of master/adaptive.py over flat_coupler.FlatCoupler, in C, so
 * that Python crosses into it once per chunk of recorded rows instead of several times per
 * macro step. It covers the default system: Co-Simulation FMUs (FMI 2 or 3), Jacobi steps,
 * consistent exchange, linear input extrapolation through fmi2SetRealInputDerivatives, the
 * input-prediction error estimate (or none) with the stability guard, rollback through FMU state
 * get/set, recording of every accepted communication point and a stop condition on a recorded
 * signal.
 *
 * The Python loop is the specification: every operation is the same IEEE operation in the same
 * order (numpy's elementwise arithmetic, Python's max/min with their NaN behaviour), so the
 * results are bit for bit the same (tests/master/test_cosim_loop.py). Compiled with
 * -ffp-contract=off so that no multiply-add is fused. */

#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <string.h>

typedef int (*set2_fn)(void *, const unsigned *, size_t, const double *);
typedef int (*get2_fn)(void *, const unsigned *, size_t, double *);
typedef int (*step2_fn)(void *, double, double, int);
typedef int (*der2_fn)(void *, const unsigned *, size_t, const int *, const double *);
typedef int (*set3_fn)(void *, const unsigned *, size_t, const double *, size_t);
typedef int (*get3_fn)(void *, const unsigned *, size_t, double *, size_t);
typedef int (*step3_fn)(void *, double, double, bool, bool *, bool *, bool *, double *);
typedef int (*getstate_fn)(void *, void **);
typedef int (*setstate_fn)(void *, void *);

/* one FMU: its raw FMI functions, where its values sit in U and Y, who feeds it */
typedef struct {
    void *comp;
    long fmi3;
    long extrapolate;              /* set input derivatives (FMI 2 with canInterpolateInputs) */
    void *set_real, *get_real, *do_step, *set_der, *get_state, *set_state;
    void *state;                   /* FMU state, reused by every save */
    const unsigned *vr_in;
    long ni;
    const unsigned *vr_out;
    long no;
    long i0, o0;
    const long *src, *dst;         /* Y[src[k]] feeds U[dst[k]] */
    long nlink;
    const unsigned *vr_rec;        /* recorded variables read from the FMU ... */
    const long *col_rec;           /* ... into these row columns */
    long nrec;
    const int *order1;             /* ni ones: derivative order of each input */
} slave_t;

typedef struct {
    slave_t *s;
    long ns;
    const long *first, *first_set; /* resolve: feedthrough order, inputs set before reading */
    long nfirst;
    const long *late, *late_reread;/* resolve: inputs set after, outputs read again */
    long nlate;
    double *U, *Y, *U_prev, *dU, *U_end, *u_scale, *snap_U, *snap_Y, *snap_Uprev;
    long nU, nY;
    double t, t_prev;
    long have_prev;
    long order;
    double t1, atol, rtol, h_min, h_max, h;
    long prediction;
    /* the stability guard (adaptive._StabilityCap): on/off, its constants, its state */
    long guard, alt_steps;
    double alt_min, cap_shrink, cap_relax;
    long g_k, g_count, g_caps;
    double g_e, g_cap;
    /* adaptive.PulseTrigger on a recorded column (-1: none) */
    long trig_col, trig_armed;
    double trig_thr;
    /* recording: row k of `rows` at times[k]; column col_y[j] holds Y[idx_y[j]] */
    const long *col_y, *idx_y;
    long ny_rec, ncol;
    double *rows, *times, *sizes, *errors;
    long capacity, n;
    long stop_col, stop_op;        /* op: 0 >=, 1 >, 2 <=, 3 <, -1 none */
    double stop_value;
    double stop_after, stop_held;  /* result.StopClock: the end `after` past the first hold */
    long stop_held_set;
    long stopped;
    long accepted, rejected;
    /* a failure: which FMU, which call (FAIL_*), at what time and step */
    long fail_slave, fail_what;
    double fail_t, fail_h;
} ctx_t;

enum { FAIL_SET_INPUTS = 1, FAIL_GET_OUTPUTS, FAIL_SET_DER, FAIL_DO_STEP, FAIL_GET_STATE,
       FAIL_SET_STATE, FAIL_NONFINITE, FAIL_READ };

static double py_max(double a, double b) { return b > a ? b : a; } /* Python's max(a, b) */
static double py_min(double a, double b) { return b < a ? b : a; } /* Python's min(a, b) */

static int fail(ctx_t *c, long k, long what, double t, double h)
{
    c->fail_slave = k;
    c->fail_what = what;
    c->fail_t = t;
    c->fail_h = h;
    return -1;
}

static int set_u(slave_t *s, const double *U)
{
    if (!s->ni) return 0;
    if (s->fmi3) return ((set3_fn)s->set_real)(s->comp, s->vr_in, (size_t)s->ni, U + s->i0, (size_t)s->ni);
    return ((set2_fn)s->set_real)(s->comp, s->vr_in, (size_t)s->ni, U + s->i0);
}

static int get_y(slave_t *s, double *Y)
{
    if (!s->no) return 0;
    if (s->fmi3) return ((get3_fn)s->get_real)(s->comp, s->vr_out, (size_t)s->no, Y + s->o0, (size_t)s->no);
    return ((get2_fn)s->get_real)(s->comp, s->vr_out, (size_t)s->no, Y + s->o0);
}

static int do_step(slave_t *s, double t, double h)
{
    if (s->fmi3) {
        bool event = false, terminate = false, early = false;
        double last = 0.0;
        int st = ((step3_fn)s->do_step)(s->comp, t, h, false, &event, &terminate, &early, &last);
        return (st <= 1 && terminate) ? 3 : st; /* terminate requested: a failure */
    }
    return ((step2_fn)s->do_step)(s->comp, t, h, 0);
}

static void exchange(const slave_t *s, double *U, const double *Y)
{
    for (long k = 0; k < s->nlink; k++) U[s->dst[k]] = Y[s->src[k]];
}

/* FlatCoupler.resolve */
static int resolve(ctx_t *c, double t)
{
    for (long j = 0; j < c->nfirst; j++) {
        slave_t *s = &c->s[c->first[j]];
        if (c->first_set[j]) {
            exchange(s, c->U, c->Y);
            if (set_u(s, c->U) > 1) return fail(c, c->first[j], FAIL_SET_INPUTS, t, 0.0);
        }
        if (get_y(s, c->Y) > 1) return fail(c, c->first[j], FAIL_GET_OUTPUTS, t, 0.0);
    }
    for (long j = 0; j < c->nlate; j++) {
        slave_t *s = &c->s[c->late[j]];
        exchange(s, c->U, c->Y);
        if (set_u(s, c->U) > 1) return fail(c, c->late[j], FAIL_SET_INPUTS, t, 0.0);
        if (c->late_reread[j] && get_y(s, c->Y) > 1) return fail(c, c->late[j], FAIL_GET_OUTPUTS, t, 0.0);
    }
    return 0;
}

/* FlatCoupler.step for Jacobi with consistent exchange */
static int step(ctx_t *c, double h)
{
    double t = c->t, t_next = c->t + h;
    int slope = c->order >= 1 && c->have_prev && t > c->t_prev;
    if (slope) {
        double dt = t - c->t_prev;
        for (long k = 0; k < c->nU; k++) {
            c->dU[k] = c->U[k] - c->U_prev[k];
            c->dU[k] /= dt;
        }
    }
    memcpy(c->U_end, c->U, (size_t)c->nU * sizeof(double));
    for (long j = 0; j < c->ns; j++) {
        slave_t *s = &c->s[j];
        if (slope && s->extrapolate) {
            for (long k = s->i0; k < s->i0 + s->ni; k++) c->U_end[k] += c->dU[k] * h;
            if (((der2_fn)s->set_der)(s->comp, s->vr_in, (size_t)s->ni, s->order1, c->dU + s->i0) > 1)
                return fail(c, j, FAIL_SET_DER, t, h);
        }
        if (do_step(s, t, h) > 1) return fail(c, j, FAIL_DO_STEP, t, h);
    }
    memcpy(c->U_prev, c->U, (size_t)c->nU * sizeof(double));
    c->t_prev = t;
    c->have_prev = 1;
    c->t = t_next;
    if (resolve(c, t_next)) return -1;
    double sum = 0.0;
    for (long k = 0; k < c->nY; k++) sum += c->Y[k];
    if (!isfinite(sum)) return fail(c, -1, FAIL_NONFINITE, t_next, h);
    return 0;
}

static int save(ctx_t *c)
{
    for (long j = 0; j < c->ns; j++) {
        slave_t *s = &c->s[j];
        if (((getstate_fn)s->get_state)(s->comp, &s->state) > 1) return fail(c, j, FAIL_GET_STATE, c->t, 0.0);
    }
    memcpy(c->snap_U, c->U, (size_t)c->nU * sizeof(double));
    memcpy(c->snap_Y, c->Y, (size_t)c->nY * sizeof(double));
    memcpy(c->snap_Uprev, c->U_prev, (size_t)c->nU * sizeof(double));
    return 0;
}

static int restore(ctx_t *c, double t, double t_prev, long have_prev)
{
    for (long j = 0; j < c->ns; j++) {
        slave_t *s = &c->s[j];
        if (((setstate_fn)s->set_state)(s->comp, s->state) > 1) return fail(c, j, FAIL_SET_STATE, c->t, 0.0);
    }
    memcpy(c->U, c->snap_U, (size_t)c->nU * sizeof(double));
    memcpy(c->Y, c->snap_Y, (size_t)c->nY * sizeof(double));
    memcpy(c->U_prev, c->snap_Uprev, (size_t)c->nU * sizeof(double));
    c->t = t;
    c->t_prev = t_prev;
    c->have_prev = have_prev;
    return 0;
}

/* Recorder.sample: the row at c->t; 1 if the stop condition holds there */
static int record(ctx_t *c)
{
    double *row = c->rows + c->n * c->ncol;
    for (long j = 0; j < c->ny_rec; j++) row[c->col_y[j]] = c->Y[c->idx_y[j]];
    for (long j = 0; j < c->ns; j++) {
        slave_t *s = &c->s[j];
        double buf[64];
        if (!s->nrec) continue;
        for (long a = 0; a < s->nrec; a += 64) {
            long m = s->nrec - a < 64 ? s->nrec - a : 64;
            int st = s->fmi3 ? ((get3_fn)s->get_real)(s->comp, s->vr_rec + a, (size_t)m, buf, (size_t)m)
                             : ((get2_fn)s->get_real)(s->comp, s->vr_rec + a, (size_t)m, buf);
            if (st > 1) return fail(c, j, FAIL_READ, c->t, 0.0);
            for (long b = 0; b < m; b++) row[s->col_rec[a + b]] = buf[b];
        }
    }
    c->times[c->n] = c->t;
    c->n++;
    if (c->stop_op < 0) return 0;
    double x = row[c->stop_col], v = c->stop_value;
    int holds;
    switch (c->stop_op) {
    case 0: holds = x >= v; break;
    case 1: holds = x > v; break;
    case 2: holds = x <= v; break;
    default: holds = x < v; break;
    }
    if (!c->stop_held_set && holds) {
        c->stop_held_set = 1;
        c->stop_held = c->t;
    }
    return c->stop_held_set && c->t >= c->stop_held + c->stop_after;
}

/* the input-prediction estimate: max |U_end - U| / (atol + rtol max(u_scale, |U|)), NaN if any;
 * *kmax, *signed: where the largest is and its value with its sign (np.argmax: the first) */
static double prediction_error(const ctx_t *c, long *kmax, double *signed_e)
{
    double err = -INFINITY;
    *kmax = -1;
    *signed_e = 0.0;
    if (!c->nU) return 0.0;
    for (long k = 0; k < c->nU; k++) {
        double u = fabs(c->U[k]), sc = c->u_scale[k];
        double m = (isnan(sc) || isnan(u)) ? NAN : (sc >= u ? sc : u); /* np.maximum */
        double s = (c->U_end[k] - c->U[k]) / (c->atol + c->rtol * m);
        double e = fabs(s);
        if (isnan(e)) return NAN; /* np.max propagates NaN */
        if (e > err) {
            err = e;
            *kmax = k;
            *signed_e = s;
        }
    }
    return err;
}

/* _StabilityCap.limit: the next step after an accepted step of h proposing h_next */
static double stability_limit(ctx_t *c, double h, long k, double ek, double h_next)
{
    int alternating = k == c->g_k && ek * c->g_e < 0.0 && fabs(ek) >= c->alt_min &&
                      fabs(c->g_e) >= c->alt_min;
    c->g_count = alternating ? c->g_count + 1 : 0;
    c->g_k = k;
    c->g_e = ek;
    if (c->g_count >= c->alt_steps - 1) {
        c->g_cap = c->cap_shrink * h;
        c->g_count = 0;
        c->g_caps++;
    } else {
        c->g_cap = c->g_cap * c->cap_relax;
    }
    return py_max(c->h_min, py_min(h_next, c->g_cap));
}

/* adaptive.PulseTrigger.fires on the row just recorded */
static int pulse_starts(ctx_t *c)
{
    double v = c->rows[(c->n - 1) * c->ncol + c->trig_col];
    if (c->trig_armed && v >= c->trig_thr) {
        c->trig_armed = 0;
        return 1;
    }
    if (!c->trig_armed && v < 0.5 * c->trig_thr) c->trig_armed = 1;
    return 0;
}

/* run_adaptive until t1, the stop condition, a failure, a full row buffer or a pulse's start.
 * Returns 0 finished, 1 buffer full (call again), 2 a pulse starts here (call again), -1
 * failure (fail_* set). */
int cosim_adaptive(ctx_t *c)
{
    while (!c->stopped && c->t < c->t1 * (1 - 1e-14) - 1e-300) {
        if (c->n >= c->capacity) return 1;
        double remaining = c->t1 - c->t, h = py_min(c->h, c->h_max);
        if (h >= remaining || remaining - h < 1e-3 * h) h = remaining;
        c->h = h;
        double t_start = c->t, t_prev = c->t_prev;
        long have_prev = c->have_prev;
        if (save(c)) return -1;
        if (step(c, h)) return -1;
        double err = 0.0, fac = 5.0, ek = 0.0;
        long kmax = -1;
        if (c->prediction) {
            err = prediction_error(c, &kmax, &ek);
            fac = 0.9 * pow(py_max(err, 1e-10), -1.0 / (1.0 + (double)c->order));
        }
        if (!(err <= 1.0 || h <= c->h_min * (1 + 1e-9))) {
            if (restore(c, t_start, t_prev, have_prev)) return -1;
            c->rejected++;
            c->h = py_max(c->h_min, h * py_min(0.9, py_max(0.1, fac)));
            continue;
        }
        c->t = t_start + h;
        int stop = record(c);
        if (stop < 0) return -1;
        c->stopped = stop;
        for (long k = 0; k < c->nU; k++) {
            double u = fabs(c->U[k]), sc = c->u_scale[k];
            c->u_scale[k] = (isnan(sc) || isnan(u)) ? NAN : (sc >= u ? sc : u);
        }
        c->sizes[c->n - 1] = h;
        c->errors[c->n - 1] = err;
        c->accepted++;
        c->h = py_max(c->h_min, h * py_min(2.0, py_max(0.2, fac)));
        if (c->guard && c->prediction && c->nU && isfinite(err))
            c->h = stability_limit(c, h, kmax, ek, c->h);
        if (c->trig_col >= 0 && pulse_starts(c)) return 2;
    }
    return 0;
}
