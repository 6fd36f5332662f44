/* Dormand-Prince 5(4) (Hairer, Norsett, Wanner: Solving ODEs I, II.5) with the 4th-order
 * continuous extension for event location.
 *
 * Events: during a step the modes m are frozen, so the right-hand side is smooth. A state
 * event is a point where an event indicator no longer agrees with its mode. It is bracketed
 * within the accepted step, narrowed on the dense output (Illinois), and the step is then
 * redone with the full 5th-order formula to end exactly on the far side of the root, where
 * the modes are updated by event iteration and integration restarts.
 *
 * Stiff phases: choose_method switches to RODAS4 steps (rosenbrock.c) while Dormand-Prince is
 * stability-limited, and back; a Rosenbrock step fills the same y1, k[6], z1, so acceptance,
 * step size and events are handled alike (its dense output is the cubic Hermite one). */
#include "solver.h"

#include "rosenbrock.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { RHS_OK = 0, RHS_FAIL = 1, RHS_NONFINITE = 2 };

typedef struct {
    double *k[7], *y1, *yt, *r[5], *z0, *z1, *zlo, *zhi, *zt, *ybuf, *wbuf, *xd;
    /* the last model evaluation (k[0], z0, ybuf, wbuf) was a full one at exactly the instance's
     * time and state: at the end of a step it is the evaluation an output read would compute */
    int at_point;
    Rosenbrock *ros;
    double hrho; /* h times the stiffness estimate of the last Dormand-Prince step */
} Work;

static const double C2 = 1.0 / 5, C3 = 3.0 / 10, C4 = 4.0 / 5, C5 = 8.0 / 9;
static const double A21 = 1.0 / 5;
static const double A31 = 3.0 / 40, A32 = 9.0 / 40;
static const double A41 = 44.0 / 45, A42 = -56.0 / 15, A43 = 32.0 / 9;
static const double A51 = 19372.0 / 6561, A52 = -25360.0 / 2187, A53 = 64448.0 / 6561,
                    A54 = -212.0 / 729;
static const double A61 = 9017.0 / 3168, A62 = -355.0 / 33, A63 = 46732.0 / 5247,
                    A64 = 49.0 / 176, A65 = -5103.0 / 18656;
static const double A71 = 35.0 / 384, A73 = 500.0 / 1113, A74 = 125.0 / 192,
                    A75 = -2187.0 / 6784, A76 = 11.0 / 84;
/* error coefficients: 5th minus embedded 4th order weights */
static const double E1 = 71.0 / 57600, E3 = -71.0 / 16695, E4 = 71.0 / 1920,
                    E5 = -17253.0 / 339200, E6 = 22.0 / 525, E7 = -1.0 / 40;
/* continuous extension */
static const double D1 = -12715105075.0 / 11282082432.0, D3 = 87487479700.0 / 32700410799.0,
                    D4 = -10690763975.0 / 1880347072.0, D5 = 701980252875.0 / 199316789632.0,
                    D6 = -1453857185.0 / 822651844.0, D7 = 69997945.0 / 29380423.0;

static Work *work(Instance *I)
{
    const int nx = I->mi->nx, nz = I->mi->nz, ny = I->mi->ny, nw = I->mi->nw;
    Work *W;
    double *d;
    int i;
    if (I->solver) return (Work *)I->solver;
    W = (Work *)calloc(1, sizeof(Work));
    d = (double *)calloc((size_t)(15 * nx + 5 * nz + ny + nw) + 1, sizeof(double));
    if (!W || !d) {
        free(W);
        free(d);
        return NULL;
    }
    for (i = 0; i < 7; i++, d += nx) W->k[i] = d;
    W->y1 = d; d += nx;
    W->yt = d; d += nx;
    for (i = 0; i < 5; i++, d += nx) W->r[i] = d;
    W->z0 = d; d += nz;
    W->z1 = d; d += nz;
    W->zlo = d; d += nz;
    W->zhi = d; d += nz;
    W->zt = d; d += nz;
    W->ybuf = d; d += ny;
    W->wbuf = d; d += nw;
    W->xd = d;
    W->ros = ros_new(I->mi);
    if (!W->ros) {
        free(W->k[0]);
        free(W);
        return NULL;
    }
    I->solver = W;
    return W;
}

void solver_free(Instance *I)
{
    Work *W = (Work *)I->solver;
    if (!W) return;
    free(W->k[0]); /* the single data block starts at k[0] */
    ros_free(W->ros);
    free(W);
    I->solver = NULL;
}

/* f and z at (t, x); `full` also computes outputs and locals (into ybuf, wbuf), which only the
 * evaluation at a communication point needs: the stages skip them (model_deriv, same bits) */
static int rhs(Instance *I, Work *W, double t, const double *x, double *xdot, double *z, int full)
{
    int i;
    if ((full ? inst_eval_at(I, t, x, xdot, W->ybuf, z, W->wbuf)
              : inst_deriv_at(I, t, x, xdot, z)) != ST_OK)
        return RHS_FAIL;
    for (i = 0; i < I->mi->nx; i++)
        if (!isfinite(xdot[i])) return RHS_NONFINITE;
    for (i = 0; i < I->mi->nz; i++)
        if (!isfinite(z[i])) return RHS_NONFINITE;
    return RHS_OK;
}

static double rtol_of(const Instance *I)
{
    double r = I->s->solver_rtol;
    return I->s->tol_exp > 0.0 && I->s->tol_exp < r ? I->s->tol_exp : r;
}

static double wrms(const Instance *I, const double *v, const double *ya, const double *yb,
                   double rtol)
{
    const int nx = I->mi->nx;
    double sum = 0.0;
    int i;
    if (nx == 0) return 0.0;
    for (i = 0; i < nx; i++) {
        double sc = rtol * I->mi->x_nominal[i] + rtol * fmax(fabs(ya[i]), yb ? fabs(yb[i]) : 0.0);
        double e = v[i] / sc;
        sum += e * e;
    }
    return sqrt(sum / nx);
}

/* One Dormand-Prince step from (t, y) with k[0] = f(t, y) given: y1, k[6] = f(t+h, y1), z1 and
 * the scaled error norm; `full_end`: k[6] by a full evaluation (the step ends on the
 * communication point). */
static int rk_step(Instance *I, Work *W, double t, const double *y, double h, int full_end,
                   double *err)
{
    const int nx = I->mi->nx;
    double **k = W->k, *yt = W->yt;
    int i, rc;
#define STAGE(c, expr, kout)                                          \
    do {                                                              \
        for (i = 0; i < nx; i++) yt[i] = y[i] + h * (expr);           \
        if ((rc = rhs(I, W, t + (c) * h, yt, kout, W->zt, 0)) != RHS_OK) \
            return rc;                                                   \
    } while (0)
    STAGE(C2, A21 * k[0][i], k[1]);
    STAGE(C3, A31 * k[0][i] + A32 * k[1][i], k[2]);
    STAGE(C4, A41 * k[0][i] + A42 * k[1][i] + A43 * k[2][i], k[3]);
    STAGE(C5, A51 * k[0][i] + A52 * k[1][i] + A53 * k[2][i] + A54 * k[3][i], k[4]);
    STAGE(1.0, A61 * k[0][i] + A62 * k[1][i] + A63 * k[2][i] + A64 * k[3][i] + A65 * k[4][i],
          k[5]);
#undef STAGE
    for (i = 0; i < nx; i++)
        W->y1[i] = y[i] + h * (A71 * k[0][i] + A73 * k[2][i] + A74 * k[3][i] + A75 * k[4][i] +
                               A76 * k[5][i]);
    if ((rc = rhs(I, W, t + h, W->y1, k[6], W->z1, full_end)) != RHS_OK) return rc;
    /* Hairer's stiffness test (DOPRI5): stages 6 and 7 are both at t + h, so their slopes'
     * difference over their arguments' difference estimates the dominant eigenvalue */
    {
        double num = 0.0, den = 0.0;
        for (i = 0; i < nx; i++) {
            double a = k[6][i] - k[5][i], b = W->y1[i] - yt[i];
            num += a * a;
            den += b * b;
        }
        W->hrho = den > 0.0 ? h * sqrt(num / den) : 0.0;
    }
    for (i = 0; i < nx; i++)
        yt[i] = h * (E1 * k[0][i] + E3 * k[2][i] + E4 * k[3][i] + E5 * k[4][i] + E6 * k[5][i] +
                     E7 * k[6][i]);
    *err = wrms(I, yt, y, W->y1, rtol_of(I));
    return RHS_OK;
}

static int ros_rhs(Instance *I, void *ctx, double t, const double *x, double *xdot, double *z)
{
    return rhs(I, (Work *)ctx, t, x, xdot, z, 0);
}

/* One step of the current method: y1, k[6] = f(t+h, y1), z1 and the scaled error norm. A
 * Rosenbrock step whose iteration matrix is singular counts as a trial point outside the
 * model's domain (the step shrinks); a Jacobian the model cannot give ends the stiff phase. */
static int step(Instance *I, Work *W, double t, const double *y, double h, int full_end,
                double *err)
{
    int rc;
    if (!I->s->stiff) return rk_step(I, W, t, y, h, full_end, err);
    rc = ros_step(I, W->ros, ros_rhs, W, t, y, W->k[0], h, W->y1, W->yt);
    if (rc == ROS_SINGULAR) return RHS_NONFINITE;
    if (rc == ROS_JACOBIAN) {
        inst_log(I, ST_OK, "logEvents", "no finite Jacobian at t=%.17g: explicit steps", t);
        I->s->stiff = 0;
        I->s->n_stiff = 0;
        return rk_step(I, W, t, y, h, full_end, err);
    }
    if (rc != RHS_OK) return rc;
    if ((rc = rhs(I, W, t + h, W->y1, W->k[6], W->z1, full_end)) != RHS_OK) return rc;
    *err = wrms(I, W->yt, y, W->y1, rtol_of(I));
    return RHS_OK;
}

/* Which method the next steps take (solver.method 0): Dormand-Prince until its own stiffness
 * test has said "stability-limited" on 15 accepted steps with fewer than 6 others in between
 * (Hairer's rule), then RODAS4 until the Jacobian's spectral radius would let Dormand-Prince
 * take the next step with room (h rho < 2 on 15 accepted steps in a row; its stability
 * boundary is about 3.3). Called after an accepted step, before its Jacobian is forgotten. */
static void choose_method(Instance *I, Work *W, double h_next, double interval)
{
    StateHead *s = I->s;
    if (s->solver_method != 0.0) {
        s->stiff = s->solver_method == 2.0;
        return;
    }
    if (!s->stiff) {
        if (W->hrho > 3.25) {
            s->n_nonstiff = 0;
            if (++s->n_stiff >= 15) {
                s->stiff = 1;
                s->n_stiff = 0;
                inst_log(I, ST_OK, "logEvents", "stiff at t=%.17g: Rosenbrock steps", s->time);
            }
        } else if (++s->n_nonstiff >= 6) {
            s->n_stiff = 0;
        }
    } else {
        double hc = fmin(h_next, interval) * ros_spectral_radius(W->ros);
        if (hc < 2.0) {
            if (++s->n_nonstiff >= 15) {
                s->stiff = 0;
                s->n_nonstiff = 0;
                s->n_stiff = 0;
                inst_log(I, ST_OK, "logEvents", "not stiff at t=%.17g: explicit steps", s->time);
            }
        } else {
            s->n_nonstiff = 0;
        }
    }
}

static void dense_prepare(Instance *I, Work *W, const double *y, double h)
{
    double **k = W->k, **r = W->r;
    int i;
    for (i = 0; i < I->mi->nx; i++) {
        double dy = W->y1[i] - y[i], b = h * k[0][i] - dy;
        r[0][i] = y[i];
        r[1][i] = dy;
        r[2][i] = b;
        r[3][i] = dy - h * k[6][i] - b;
        /* Rosenbrock steps: the cubic Hermite interpolant of y, f at both ends */
        r[4][i] = I->s->stiff ? 0.0
                              : h * (D1 * k[0][i] + D3 * k[2][i] + D4 * k[3][i] +
                                     D5 * k[4][i] + D6 * k[5][i] + D7 * k[6][i]);
    }
}

static void dense_eval(Instance *I, Work *W, double theta, double *y)
{
    double **r = W->r, th1 = 1.0 - theta;
    int i;
    for (i = 0; i < I->mi->nx; i++)
        y[i] = r[0][i] + theta * (r[1][i] + th1 * (r[2][i] + theta * (r[3][i] + th1 * r[4][i])));
}

static int mode_of(const Instance *I, int i, double z)
{
    return I->mi->z_kind[i] ? z >= 0.0 : z > 0.0;
}

/* First point in (t, t+h] where some indicator disagrees with its mode, to ~1e-12 relative
 * time precision; returns the far (disagreeing) side of the final bracket. */
static int locate_event(Instance *I, Work *W, double t, double h, double *t_root)
{
    const int nz = I->mi->nz;
    double ta = t, tb = t + h, alpha = 1.0;
    double ttol = fmax(1e-12 * fmax(fabs(tb), h), 4.0 * DBL_EPSILON * fabs(tb));
    int side_prev = 0, iter, i, rc;
    memcpy(W->zlo, W->z0, sizeof(double) * (size_t)nz);
    memcpy(W->zhi, W->z1, sizeof(double) * (size_t)nz);
    dense_prepare(I, W, I->x, h);
    for (iter = 0; iter < 100 && tb - ta > ttol; iter++) {
        double tm = tb;
        int side;
        for (i = 0; i < nz; i++) {
            double lo = W->zlo[i], hi = W->zhi[i], den;
            if (mode_of(I, i, hi) == (I->m[i] != 0.0)) continue;
            den = hi - alpha * lo;
            tm = fmin(tm, den != 0.0 ? tb - (tb - ta) * hi / den : 0.5 * (ta + tb));
        }
        /* stay strictly inside so the bracket always shrinks */
        if (tm < ta + 0.5 * ttol) tm = ta + 0.5 * ttol;
        if (tm > tb - 0.5 * ttol) tm = tb - 0.5 * ttol;
        if (!(tm > ta && tm < tb)) tm = 0.5 * (ta + tb);
        dense_eval(I, W, (tm - t) / h, W->yt);
        if ((rc = rhs(I, W, tm, W->yt, W->xd, W->zt, 0)) != RHS_OK) return rc;
        if (inst_modes_consistent(I, W->zt)) {
            ta = tm;
            memcpy(W->zlo, W->zt, sizeof(double) * (size_t)nz);
            side = 2;
        } else {
            tb = tm;
            memcpy(W->zhi, W->zt, sizeof(double) * (size_t)nz);
            side = 1;
        }
        /* Illinois: when the same end survives twice, halve its weight */
        if (side == side_prev) alpha = side == 1 ? alpha * 0.5 : alpha * 2.0;
        else alpha = 1.0;
        side_prev = side;
    }
    *t_root = tb;
    return RHS_OK;
}

/* Initial step size (Hairer's starting step heuristic for order 5). */
static double initial_step(Instance *I, Work *W, double t, double rtol)
{
    const int nx = I->mi->nx;
    double d0 = wrms(I, I->x, I->x, NULL, rtol), d1 = wrms(I, W->k[0], I->x, NULL, rtol);
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1, d2, h1;
    int i;
    if (nx == 0) return INFINITY;
    for (i = 0; i < nx; i++) W->yt[i] = I->x[i] + h0 * W->k[0][i];
    if (rhs(I, W, t + h0, W->yt, W->k[1], W->zt, 0) != RHS_OK) return h0 * 1e-3;
    for (i = 0; i < nx; i++) W->k[1][i] -= W->k[0][i];
    d2 = wrms(I, W->k[1], I->x, NULL, rtol) / h0;
    h1 = fmax(d1, d2) <= 1e-15 ? fmax(1e-6, h0 * 1e-3) : pow(0.01 / fmax(d1, d2), 0.2);
    return fmin(100.0 * h0, h1);
}

static int fail(Instance *I, int rc, double t)
{
    if (rc == RHS_NONFINITE)
        inst_log(I, ST_ERROR, "logStatusError",
                 "derivatives or event indicators are NaN/Inf at t=%.17g", t);
    else if (rc == RHS_FAIL)
        inst_log(I, ST_ERROR, "logStatusError", "model evaluation failed at t=%.17g", t);
    return ST_ERROR;
}

/* Event at the current instance point: update modes, then f and z for the new modes. */
static int handle_event(Instance *I, Work *W)
{
    int rc;
    I->s->valid = 0;
    ros_forget(W->ros); /* new modes */
    inst_log(I, ST_OK, "logEvents", "state event at t=%.17g", I->s->time);
    if ((rc = inst_event_iteration(I)) != ST_OK) return rc;
    rc = rhs(I, W, I->s->time, I->x, W->k[0], W->z0, 1);
    W->at_point = rc == RHS_OK;
    return rc == RHS_OK ? ST_OK : fail(I, rc, I->s->time);
}

/* Hand the solver's last evaluation to the instance's cache when it was at the instance's
 * point, so an output read after the step costs no evaluation; outputs must be finite, as
 * inst_eval_raw demands (otherwise the read evaluates and reports them). */
static void keep_evaluation(Instance *I, Work *W)
{
    const ModelInfo *mi = I->mi;
    int i;
    I->s->valid = 0;
    if (!W->at_point) return;
    for (i = 0; i < mi->ny; i++)
        if (!isfinite(W->ybuf[i])) return;
    memcpy(I->xdot, W->k[0], sizeof(double) * (size_t)mi->nx);
    memcpy(I->y, W->ybuf, sizeof(double) * (size_t)mi->ny);
    memcpy(I->z, W->z0, sizeof(double) * (size_t)mi->nz);
    memcpy(I->w, W->wbuf, sizeof(double) * (size_t)mi->nw);
    I->s->valid = 1;
}

int solver_integrate(Instance *I, double t_end)
{
    const int nx = I->mi->nx;
    const double rtol = rtol_of(I), hmax = I->s->solver_max_step;
    const double interval = t_end - I->s->time;
    double t = I->s->time, h = I->s->h_next, err = 0.0;
    int rc, rejected = 0, last_rc = RHS_OK;
    Work *W = work(I);
    if (!W) {
        inst_log(I, ST_ERROR, "logStatusError", "out of memory");
        return ST_ERROR;
    }
    if (I->s->valid) {
        /* the importer read outputs since the last step, so the instance's cached evaluation
         * is f and z at this very point (every setter clears `valid`): the numbers rhs() would
         * compute, one model evaluation per communication step saved (the bar's steps at the
         * 4 us output interval take 8.5 evaluations) */
        memcpy(W->k[0], I->xdot, sizeof(double) * (size_t)nx);
        memcpy(W->z0, I->z, sizeof(double) * (size_t)I->mi->nz);
    } else if ((rc = rhs(I, W, t, I->x, W->k[0], W->z0, 0)) != RHS_OK) {
        return fail(I, rc, t);
    }
    W->at_point = 0; /* ybuf, wbuf are not (yet) of this point */
    ros_forget(W->ros); /* parameters or inputs may have been set */
    if (I->s->solver_method != 0.0) I->s->stiff = I->s->solver_method == 2.0;
    /* inputs or parameters set since the last step may have moved an indicator */
    if (!inst_modes_consistent(I, W->z0)) {
        if (handle_event(I, W) != ST_OK) return ST_ERROR;
        h = 0.0;
    }
    while (t < t_end) {
        double remaining = t_end - t, hmin = 8.0 * DBL_EPSILON * fmax(fabs(t), fabs(t_end));
        double h_natural, fac, t_ev;
        /* error exponents: 1/5 for Dormand-Prince's 4th-order estimate, 1/4 for RODAS4's 3rd */
        const double expo = I->s->stiff ? 0.25 : 0.2;
        int clipped = 0;
        if (remaining <= hmin) { /* rounding sliver: not worth a step */
            W->at_point = 0;  /* the time moves to t_end without a new evaluation */
            break;
        }
        if (h <= 0.0) h = initial_step(I, W, t, rtol);
        if (hmax > 0.0 && h > hmax) h = hmax;
        h_natural = h;
        /* do not leave a sliver behind the last step */
        if (h >= remaining || remaining - h < 1e-3 * h) {
            h = remaining;
            clipped = 1;
        }
        if (h < hmin) {
            inst_log(I, ST_ERROR, "logStatusError", "step size underflow (h=%g) at t=%.17g%s", h,
                     t, last_rc == RHS_NONFINITE ? ": derivatives are NaN/Inf" : "");
            return ST_ERROR;
        }
        W->at_point = 0;
        rc = step(I, W, t, I->x, h, clipped, &err);
        last_rc = rc;
        if (rc == RHS_FAIL) return fail(I, rc, t);
        if (rc == RHS_NONFINITE || !(err <= 1.0)) {
            /* a trial point may leave the model's domain: shrink like a rejection */
            h *= rc == RHS_NONFINITE ? 0.25 : fmax(0.2, 0.9 * pow(err, -expo));
            rejected = 1;
            continue;
        }
        fac = err == 0.0 ? 5.0 : fmin(5.0, fmax(0.2, 0.9 * pow(err, -expo)));
        if (rejected) fac = fmin(fac, 1.0);
        rejected = 0;
        if (I->mi->nz > 0 && !inst_modes_consistent(I, W->z1)) {
            if ((rc = locate_event(I, W, t, h, &t_ev)) != RHS_OK) return fail(I, rc, t);
            if (t_ev < t + h) {
                double hr = t_ev - t;
                const int at_start = hr < 1e-3 * h;
                /* An indicator that sits at exactly 0 and leaves it slowly (two equal angles)
                 * changes sign on the dense output closer to t than the states resolve: the
                 * step onto the far side of the bracket still ends with the indicator at 0,
                 * and the next step would find the same root again, 1e-12 further on (for
                 * hundreds of thousands of steps in Rosenbrock steps, whose LU leaves the two
                 * angles unequal by rounding). A root in the first 0.1 % of the step whose
                 * step still ends before it: double that step until it ends past the root. */
                for (;;) {
                    rc = step(I, W, t, I->x, hr, 0, &err);
                    if (rc != RHS_OK) return fail(I, rc, t);
                    if (!inst_modes_consistent(I, W->z1) || !at_start || hr >= h) break;
                    hr = fmin(2.0 * hr, h);
                }
                t_ev = hr >= h ? (clipped ? t_end : t + h) : t + hr;
                W->at_point = 0; /* a stage evaluation: no outputs (handle_event makes them) */
            } else {
                t_ev = clipped ? t_end : t + h;
                W->at_point = 0; /* the event search evaluated elsewhere since */
            }
            t = t_ev;
            choose_method(I, W, h * fac, interval);
            ros_forget(W->ros);
            memcpy(I->x, W->y1, sizeof(double) * (size_t)nx);
            I->s->time = t;
            if (!inst_modes_consistent(I, W->z1)) {
                if (handle_event(I, W) != ST_OK) return ST_ERROR;
                h = 0.0; /* the dynamics may change scale completely: estimate afresh */
            } else {
                /* the exact step landed before the root: carry on from here */
                memcpy(W->k[0], W->k[6], sizeof(double) * (size_t)nx);
                memcpy(W->z0, W->z1, sizeof(double) * (size_t)I->mi->nz);
            }
            continue;
        }
        /* only the step onto t_end evaluated k[6] fully, at t + h */
        W->at_point = clipped && t + h == t_end;
        t = clipped ? t_end : t + h;
        choose_method(I, W, h * fac, interval);
        ros_forget(W->ros);
        memcpy(I->x, W->y1, sizeof(double) * (size_t)nx);
        memcpy(W->k[0], W->k[6], sizeof(double) * (size_t)nx);
        memcpy(W->z0, W->z1, sizeof(double) * (size_t)I->mi->nz);
        I->s->time = t;
        /* a step cut short to hit t_end says nothing against the natural step size */
        h = clipped ? fmax(h * fac, h_natural) : h * fac;
    }
    if (I->s->time != t_end) W->at_point = 0;
    I->s->time = t_end;
    I->s->h_next = h;
    keep_evaluation(I, W);
    return ST_OK;
}
