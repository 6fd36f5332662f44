/* Model instance: life cycle, value references, lazy evaluation, variable access, initialization
 * and the Co-Simulation step. Events, derivatives and FMU state are in events.c, derivatives.c
 * and fmu_state.c. */
#include "instance.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "solver.h"

static size_t block_doubles(const ModelInfo *mi)
{
    return (size_t)(3 * mi->nx + 2 * mi->nu + mi->np + mi->npc + 2 * mi->nz + mi->ny + mi->nw);
}

/* Re-point the views after the block was (re)allocated. */
static void bind(Instance *I)
{
    const ModelInfo *mi = I->mi;
    double *d = (double *)(I->s + 1);
    I->x = d;      d += mi->nx;
    I->u = d;      d += mi->nu;
    I->du = d;     d += mi->nu;
    I->p = d;      d += mi->np;
    I->pc = d;     d += mi->npc;
    I->m = d;      d += mi->nz;
    I->xdot = d;   d += mi->nx;
    I->y = d;      d += mi->ny;
    I->z = d;      d += mi->nz;
    I->w = d;      d += mi->nw;
    I->x_user = d;
}

void inst_log(const Instance *I, int status, const char *category, const char *fmt, ...)
{
    char buf[512];
    va_list ap;
    /* errors are always reported, so a failing importer can tell the user why */
    if (!I || !I->log || (!I->logging_on && status < ST_ERROR)) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    I->log(I->env, I->name, status, category, buf);
}

int inst_calc_params(Instance *I)
{
    if (I->mi->npc > 0 && model_calc_params(I->p, I->pc) != 0) {
        inst_log(I, ST_ERROR, "logStatusError", "model_calc_params failed");
        return ST_ERROR;
    }
    I->s->pc_valid = 1;
    return ST_OK;
}

/* Start values of the states follow the parameters until the importer sets them explicitly. */
int inst_refresh_start(Instance *I)
{
    const int nx = I->mi->nx;
    double *x0 = I->scratch;
    int i;
    if (nx == 0) return ST_OK;
    if (model_start(I->s->time, I->p, I->pc, x0) != 0) {
        inst_log(I, ST_ERROR, "logStatusError", "model_start failed at t=%.17g", I->s->time);
        return ST_ERROR;
    }
    for (i = 0; i < nx; i++)
        if (I->x_user[i] == 0.0) I->x[i] = x0[i];
    return ST_OK;
}

static int set_defaults(Instance *I)
{
    const ModelInfo *mi = I->mi;
    StateHead *s = I->s;
    size_t nbytes = s->nbytes;
    memset(s, 0, nbytes);
    s->nbytes = nbytes;
    inst_state_stamp(I);
    s->solver_rtol = 1e-10; /* stiff contacts: torque = k * (difference of angles) */
    s->solver_max_step = 0.0;
    s->phase = PH_INSTANTIATED;
    if (mi->np) memcpy(I->p, mi->p_default, sizeof(double) * (size_t)mi->np);
    if (mi->nu) memcpy(I->u, mi->u_start, sizeof(double) * (size_t)mi->nu);
    if (inst_calc_params(I) != ST_OK) return ST_ERROR;
    return inst_refresh_start(I);
}

Instance *inst_new(const char *name, const char *token, int is_cs, void *env, LogFn log,
                   int logging_on)
{
    const ModelInfo *mi = &MODEL_INFO;
    size_t nbytes = sizeof(StateHead) + sizeof(double) * block_doubles(mi);
    size_t nscratch = (size_t)(4 * (mi->nx + mi->nu + mi->ny + mi->nz + mi->nw) + 8);
    Instance *I = (Instance *)calloc(1, sizeof(Instance));
    if (!I) return NULL;
    I->mi = mi;
    I->env = env;
    I->log = log;
    I->logging_on = logging_on;
    I->is_cs = is_cs;
    I->name = (char *)malloc(strlen(name ? name : "") + 1);
    I->s = (StateHead *)calloc(1, nbytes);
    I->ueff = (double *)calloc((size_t)mi->nu + 1, sizeof(double));
    I->scratch = (double *)calloc(nscratch, sizeof(double));
    if (!I->name || !I->s || !I->ueff || !I->scratch) {
        inst_free(I);
        return NULL;
    }
    strcpy(I->name, name ? name : "");
    I->s->nbytes = nbytes;
    bind(I);
    if (inst_check_token(I, token) != ST_OK || set_defaults(I) != ST_OK) {
        inst_free(I);
        return NULL;
    }
    return I;
}

void inst_free(Instance *I)
{
    if (!I) return;
    solver_free(I);
    free(I->scratch);
    free(I->ueff);
    free(I->s);
    free(I->name);
    free(I);
}

int inst_reset(Instance *I) { return set_defaults(I); }

int inst_check_token(const Instance *I, const char *token)
{
    /* an importer may pass NULL (FMI 2 allows an empty GUID check); only a mismatch is fatal */
    if (token && token[0] && strcmp(token, I->mi->token) != 0) {
        inst_log(I, ST_ERROR, "logStatusError", "instantiation token '%s' does not match '%s'",
                 token, I->mi->token);
        return ST_ERROR;
    }
    return ST_OK;
}

/* ---- value references ------------------------------------------------------------------- */

/* number of value references of each kind, in value-reference order (README.md) */
static void vr_sizes(const ModelInfo *mi, int sizes[VK_INVALID])
{
    const int n[VK_INVALID] = {1, mi->nx, mi->nx, mi->nu, mi->ny, mi->np, mi->npc, mi->nw, 1, 1,
                               1, mi->nz};
    memcpy(sizes, n, sizeof n);
}

unsigned inst_vr_first(const Instance *I, VarKind kind)
{
    int sizes[VK_INVALID], k;
    unsigned first = 0;
    vr_sizes(I->mi, sizes);
    for (k = 0; k < (int)kind && k < VK_INVALID; k++) first += (unsigned)sizes[k];
    return first;
}

/* one pass over the kinds: every getter and setter call resolves each reference */
VarKind inst_vr_kind(const Instance *I, unsigned vr, int *index)
{
    int sizes[VK_INVALID], k;
    unsigned first = 0;
    vr_sizes(I->mi, sizes);
    for (k = 0; k < VK_INVALID; k++) {
        unsigned next = first + (unsigned)sizes[k];
        if (vr >= first && vr < next) {
            *index = (int)(vr - first);
            return (VarKind)k;
        }
        first = next;
    }
    *index = -1;
    return VK_INVALID;
}

static int vr_type(const Instance *I, VarKind kind, int idx)
{
    if (kind == VK_METHOD) return VT_INTEGER;
    return kind == VK_PARAM ? I->mi->p_type[idx] : VT_REAL;
}

/* ---- evaluation ------------------------------------------------------------------------- */

void inst_inputs_at(Instance *I, double t, double *u)
{
    int j;
    for (j = 0; j < I->mi->nu; j++) u[j] = I->u[j] + I->du[j] * (t - I->s->t_u);
}

int inst_check_finite(const Instance *I, double t, const double *xdot, const double *y,
                      const double *z)
{
    int i;
    for (i = 0; i < I->mi->nx; i++)
        if (!isfinite(xdot[i])) {
            inst_log(I, ST_ERROR, "logStatusError",
                     "derivative of state %d (vr %u) is %g at t=%.17g", i, 1u + (unsigned)i,
                     xdot[i], t);
            return ST_ERROR;
        }
    for (i = 0; y && i < I->mi->ny; i++)
        if (!isfinite(y[i])) {
            inst_log(I, ST_ERROR, "logStatusError", "output %d is %g at t=%.17g", i, y[i], t);
            return ST_ERROR;
        }
    for (i = 0; z && i < I->mi->nz; i++)
        if (!isfinite(z[i])) {
            inst_log(I, ST_ERROR, "logStatusError", "event indicator %d is %g at t=%.17g", i,
                     z[i], t);
            return ST_ERROR;
        }
    return ST_OK;
}

int inst_eval_at(Instance *I, double t, const double *x, double *xdot, double *y, double *z,
                 double *w)
{
    inst_inputs_at(I, t, I->ueff);
    if (model_eval(t, x, I->ueff, I->p, I->pc, I->m, xdot, y, z, w) != 0) {
        inst_log(I, ST_ERROR, "logStatusError", "model_eval failed at t=%.17g", t);
        return ST_ERROR;
    }
    return ST_OK;
}

int inst_deriv_at(Instance *I, double t, const double *x, double *xdot, double *z)
{
    inst_inputs_at(I, t, I->ueff);
    if (model_deriv(t, x, I->ueff, I->p, I->pc, I->m, xdot, z) != 0) {
        inst_log(I, ST_ERROR, "logStatusError", "model_deriv failed at t=%.17g", t);
        return ST_ERROR;
    }
    return ST_OK;
}

int inst_eval_raw(Instance *I)
{
    int rc;
    if (I->s->valid) return ST_OK;
    if (!I->s->pc_valid && inst_calc_params(I) != ST_OK) return ST_ERROR;
    rc = inst_eval_at(I, I->s->time, I->x, I->xdot, I->y, I->z, I->w);
    if (rc == ST_OK) rc = inst_check_finite(I, I->s->time, I->xdot, I->y, I->z);
    if (rc == ST_OK) I->s->valid = 1;
    return rc;
}

/* Before initialization is finished, results must reflect the current parameters and start
 * values with consistent modes, so the evaluation redoes start values and event iteration. */
int inst_eval(Instance *I)
{
    int rc;
    if (I->s->valid) return ST_OK;
    if (I->s->phase == PH_INSTANTIATED || I->s->phase == PH_INIT) {
        if (!I->s->pc_valid && inst_calc_params(I) != ST_OK) return ST_ERROR;
        if ((rc = inst_refresh_start(I)) != ST_OK) return rc;
        return inst_event_iteration(I);
    }
    return inst_eval_raw(I);
}

/* ---- get / set -------------------------------------------------------------------------- */

int inst_get(Instance *I, const unsigned *vr, size_t n, double *v, int type)
{
    size_t k;
    for (k = 0; k < n; k++) {
        int idx;
        VarKind kind = inst_vr_kind(I, vr[k], &idx);
        if (kind == VK_INVALID || vr_type(I, kind, idx) != type) {
            inst_log(I, ST_ERROR, "logStatusError", "no variable of this type has vr %u", vr[k]);
            return ST_ERROR;
        }
        if (kind == VK_DER || kind == VK_OUTPUT || kind == VK_LOCAL || kind == VK_EVENT) {
            int rc = inst_eval(I);
            if (rc != ST_OK) return rc;
        }
        if (kind == VK_STATE && (I->s->phase == PH_INSTANTIATED || I->s->phase == PH_INIT) &&
            inst_refresh_start(I) != ST_OK)
            return ST_ERROR;
        if (kind == VK_CPARAM && !I->s->pc_valid && inst_calc_params(I) != ST_OK) return ST_ERROR;
        switch (kind) {
        case VK_TIME: v[k] = I->s->time; break;
        case VK_STATE: v[k] = I->x[idx]; break;
        case VK_DER: v[k] = I->xdot[idx]; break;
        case VK_INPUT: v[k] = I->u[idx] + I->du[idx] * (I->s->time - I->s->t_u); break;
        case VK_OUTPUT: v[k] = I->y[idx]; break;
        case VK_PARAM: v[k] = I->p[idx]; break;
        case VK_CPARAM: v[k] = I->pc[idx]; break;
        case VK_LOCAL: v[k] = I->w[idx]; break;
        case VK_RTOL: v[k] = I->s->solver_rtol; break;
        case VK_MAXSTEP: v[k] = I->s->solver_max_step; break;
        case VK_METHOD: v[k] = I->s->solver_method; break;
        case VK_EVENT: v[k] = inst_reported_indicator(I, idx); break;
        default: return ST_ERROR;
        }
    }
    return ST_OK;
}

/* Inputs are stored as their value at t_u; moving t_u to now keeps the extrapolated signal
 * continuous when only some inputs or derivatives are set. */
void inst_rebase_inputs(Instance *I)
{
    int j;
    double t = I->s->time;
    if (t == I->s->t_u) return;
    for (j = 0; j < I->mi->nu; j++) I->u[j] += I->du[j] * (t - I->s->t_u);
    I->s->t_u = t;
}

int inst_set(Instance *I, const unsigned *vr, size_t n, const double *v, int type)
{
    size_t k;
    int params_changed = 0, rc = ST_OK;
    const int before_init = I->s->phase == PH_INSTANTIATED || I->s->phase == PH_INIT;
    if (I->s->phase == PH_TERMINATED) {
        inst_log(I, ST_ERROR, "logStatusError", "cannot set variables after terminate");
        return ST_ERROR;
    }
    for (k = 0; k < n && rc == ST_OK; k++) {
        int idx;
        VarKind kind = inst_vr_kind(I, vr[k], &idx);
        if (kind == VK_INVALID || vr_type(I, kind, idx) != type) {
            inst_log(I, ST_ERROR, "logStatusError", "no variable of this type has vr %u", vr[k]);
            return ST_ERROR;
        }
        switch (kind) {
        case VK_STATE:
            if (!before_init) {
                inst_log(I, ST_ERROR, "logStatusError",
                         "state vr %u can only be set before initialization ends", vr[k]);
                rc = ST_ERROR;
                break;
            }
            I->x[idx] = v[k];
            I->x_user[idx] = 1.0;
            break;
        case VK_INPUT:
            inst_rebase_inputs(I);
            I->u[idx] = v[k];
            break;
        case VK_PARAM:
            if (type == VT_BOOLEAN) I->p[idx] = v[k] != 0.0 ? 1.0 : 0.0;
            else I->p[idx] = v[k];
            params_changed = 1;
            break;
        case VK_RTOL:
            if (!(v[k] > 0.0 && v[k] < 1.0)) {
                inst_log(I, ST_ERROR, "logStatusError", "solver.rtol must be in (0, 1)");
                rc = ST_ERROR;
                break;
            }
            I->s->solver_rtol = v[k];
            break;
        case VK_MAXSTEP:
            if (!(v[k] >= 0.0)) {
                inst_log(I, ST_ERROR, "logStatusError", "solver.max_step must be >= 0");
                rc = ST_ERROR;
                break;
            }
            I->s->solver_max_step = v[k];
            break;
        case VK_METHOD:
            if (!(v[k] == 0.0 || v[k] == 1.0 || v[k] == 2.0)) {
                inst_log(I, ST_ERROR, "logStatusError",
                         "solver.method must be 0 (automatic), 1 (explicit) or 2 (Rosenbrock)");
                rc = ST_ERROR;
                break;
            }
            I->s->solver_method = v[k];
            break;
        default:
            inst_log(I, ST_ERROR, "logStatusError", "variable vr %u cannot be set", vr[k]);
            rc = ST_ERROR;
        }
    }
    I->s->valid = 0;
    if (params_changed) {
        I->s->pc_valid = 0;
        if (inst_calc_params(I) != ST_OK) rc = ST_ERROR;
    }
    return rc;
}

/* ---- Model Exchange --------------------------------------------------------------------- */

int inst_set_time(Instance *I, double t)
{
    I->s->time = t;
    I->s->valid = 0;
    return ST_OK;
}

int inst_set_states(Instance *I, const double *x, size_t nx)
{
    if (nx != (size_t)I->mi->nx) return ST_ERROR;
    if (nx) memcpy(I->x, x, sizeof(double) * nx);
    I->s->valid = 0;
    return ST_OK;
}

int inst_get_states(Instance *I, double *x, size_t nx)
{
    if (nx != (size_t)I->mi->nx) return ST_ERROR;
    if ((I->s->phase == PH_INSTANTIATED || I->s->phase == PH_INIT) && inst_refresh_start(I) != ST_OK)
        return ST_ERROR;
    if (nx) memcpy(x, I->x, sizeof(double) * nx);
    return ST_OK;
}

int inst_get_nominals(Instance *I, double *xn, size_t nx)
{
    if (nx != (size_t)I->mi->nx) return ST_ERROR;
    if (nx) memcpy(xn, I->mi->x_nominal, sizeof(double) * nx);
    return ST_OK;
}

int inst_get_derivatives(Instance *I, double *dx, size_t nx)
{
    int rc;
    if (nx != (size_t)I->mi->nx) return ST_ERROR;
    if ((rc = inst_eval(I)) != ST_OK) return rc;
    if (nx) memcpy(dx, I->xdot, sizeof(double) * nx);
    return ST_OK;
}

/* ---- initialization --------------------------------------------------------------------- */

int inst_enter_init(Instance *I, int tol_defined, double tol, double t0)
{
    I->s->time = t0;
    I->s->t_u = t0;
    I->s->tol_exp = tol_defined && tol > 0.0 ? tol : 0.0;
    I->s->phase = PH_INIT;
    I->s->valid = 0;
    return inst_refresh_start(I);
}

int inst_exit_init(Instance *I)
{
    int rc;
    I->s->valid = 0;
    if ((rc = inst_eval(I)) != ST_OK) return rc;
    I->s->last_ok = I->s->time;
    I->s->h_next = 0.0;
    I->s->n_event_iter = 0;
    I->s->phase = I->is_cs ? PH_STEP : PH_EVENT;
    return ST_OK;
}

/* ---- Co-Simulation ---------------------------------------------------------------------- */

int inst_do_step(Instance *I, double tc, double h)
{
    int rc;
    double t = I->s->time;
    if (I->s->phase != PH_STEP) {
        inst_log(I, ST_ERROR, "logStatusError", "doStep is only allowed in step mode");
        return ST_ERROR;
    }
    if (fabs(tc - t) > 1e-9 * fmax(1.0, fabs(t)) || !(h >= 0.0)) {
        inst_log(I, ST_ERROR, "logStatusError",
                 "doStep(t=%.17g, h=%.17g) does not continue from the FMU time %.17g", tc, h, t);
        return ST_ERROR;
    }
    rc = solver_integrate(I, tc + h); /* leaves `valid` set only where its cache is exact */
    I->s->last_ok = I->s->time;
    if (rc != ST_OK) I->s->valid = 0;
    return rc;
}

