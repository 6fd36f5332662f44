/* Model instance: variables, lazy evaluation, modes and event iteration, FMU state. */
#include "instance.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "solver.h"

#define STATE_MAGIC 0x494d5331u /* "IMS1" */
#define MAX_EVENT_ITER 100
#define Z_HYST 1e-12 /* in units of z; see reported_indicator */

static unsigned hash_token(const char *s)
{
    unsigned h = 2166136261u; /* FNV-1a */
    for (; s && *s; s++) h = (h ^ (unsigned char)*s) * 16777619u;
    return h;
}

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

static int calc_params(Instance *I)
{
    if (I->mi->npc > 0 && model_calc_params(I->p, I->pc) != 0) {
        inst_log(I, ST_ERROR, "logStatusError", "model_calc_params failed");
        return ST_ERROR;
    }
    I->s->pc_valid = 1;
    return ST_OK;
}

/* Start values of the states follow the parameters until the importer sets them explicitly. */
static int refresh_start(Instance *I)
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
    s->magic = STATE_MAGIC;
    s->token_hash = hash_token(mi->token);
    s->nbytes = nbytes;
    s->solver_rtol = 1e-10; /* stiff contacts: torque = k * (difference of angles) */
    s->solver_max_step = 0.0;
    s->phase = PH_INSTANTIATED;
    if (mi->np) memcpy(I->p, mi->p_default, sizeof(double) * (size_t)mi->np);
    if (mi->nu) memcpy(I->u, mi->u_start, sizeof(double) * (size_t)mi->nu);
    if (calc_params(I) != ST_OK) return ST_ERROR;
    return refresh_start(I);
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

unsigned inst_vr_first(const Instance *I, VarKind kind)
{
    const ModelInfo *mi = I->mi;
    const int sizes[] = {1, mi->nx, mi->nx, mi->nu, mi->ny, mi->np, mi->npc, mi->nw, 1, 1, mi->nz};
    unsigned first = 0;
    int k;
    for (k = 0; k < (int)kind && k < VK_INVALID; k++) first += (unsigned)sizes[k];
    return first;
}

VarKind inst_vr_kind(const Instance *I, unsigned vr, int *index)
{
    int k;
    for (k = VK_EVENT; k >= 0; k--) {
        unsigned first = inst_vr_first(I, (VarKind)k);
        unsigned next = inst_vr_first(I, (VarKind)(k + 1));
        if (vr >= first && vr < next) {
            *index = (int)(vr - first);
            return (VarKind)k;
        }
    }
    *index = -1;
    return VK_INVALID;
}

static int vr_type(const Instance *I, VarKind kind, int idx)
{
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

static int eval_raw(Instance *I)
{
    int rc;
    if (I->s->valid) return ST_OK;
    if (!I->s->pc_valid && calc_params(I) != ST_OK) return ST_ERROR;
    rc = inst_eval_at(I, I->s->time, I->x, I->xdot, I->y, I->z, I->w);
    if (rc == ST_OK) rc = inst_check_finite(I, I->s->time, I->xdot, I->y, I->z);
    if (rc == ST_OK) I->s->valid = 1;
    return rc;
}

int inst_modes_consistent(const Instance *I, const double *z)
{
    int i;
    for (i = 0; i < I->mi->nz; i++) {
        int on = I->mi->z_kind[i] ? z[i] >= 0.0 : z[i] > 0.0;
        if (on != (I->m[i] != 0.0)) return 0;
    }
    return 1;
}

int inst_update_modes(Instance *I, int *changed)
{
    int i, rc = eval_raw(I);
    *changed = 0;
    if (rc != ST_OK) return rc;
    for (i = 0; i < I->mi->nz; i++) {
        double on = (I->mi->z_kind[i] ? I->z[i] >= 0.0 : I->z[i] > 0.0) ? 1.0 : 0.0;
        if (on != I->m[i]) {
            I->m[i] = on;
            *changed = 1;
        }
    }
    if (*changed) {
        I->s->valid = 0;
        if (++I->s->n_event_iter > MAX_EVENT_ITER) {
            inst_log(I, ST_ERROR, "logStatusError",
                     "event iteration did not converge after %d iterations at t=%.17g",
                     MAX_EVENT_ITER, I->s->time);
            return ST_ERROR;
        }
        inst_log(I, ST_OK, "logEvents", "modes changed at t=%.17g", I->s->time);
    }
    return ST_OK;
}

int inst_event_iteration(Instance *I)
{
    int changed = 1, rc = ST_OK;
    I->s->n_event_iter = 0;
    while (changed && rc == ST_OK) rc = inst_update_modes(I, &changed);
    I->s->n_event_iter = 0;
    if (rc == ST_OK) rc = eval_raw(I);
    return rc;
}

/* Before initialization is finished, results must reflect the current parameters and start
 * values with consistent modes, so the evaluation redoes start values and event iteration. */
int inst_eval(Instance *I)
{
    int rc;
    if (I->s->valid) return ST_OK;
    if (I->s->phase == PH_INSTANTIATED || I->s->phase == PH_INIT) {
        if (!I->s->pc_valid && calc_params(I) != ST_OK) return ST_ERROR;
        if ((rc = refresh_start(I)) != ST_OK) return rc;
        return inst_event_iteration(I);
    }
    return eval_raw(I);
}

static double reported_indicator(const Instance *I, int i);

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
            refresh_start(I) != ST_OK)
            return ST_ERROR;
        if (kind == VK_CPARAM && !I->s->pc_valid && calc_params(I) != ST_OK) return ST_ERROR;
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
        case VK_EVENT: v[k] = reported_indicator(I, idx); break;
        default: return ST_ERROR;
        }
    }
    return ST_OK;
}

/* Inputs are stored as their value at t_u; moving t_u to now keeps the extrapolated signal
 * continuous when only some inputs or derivatives are set. */
static void rebase_inputs(Instance *I)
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
            rebase_inputs(I);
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
        default:
            inst_log(I, ST_ERROR, "logStatusError", "variable vr %u cannot be set", vr[k]);
            rc = ST_ERROR;
        }
    }
    I->s->valid = 0;
    if (params_changed) {
        I->s->pc_valid = 0;
        if (calc_params(I) != ST_OK) rc = ST_ERROR;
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
    if ((I->s->phase == PH_INSTANTIATED || I->s->phase == PH_INIT) && refresh_start(I) != ST_OK)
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

/* The importer sees z shifted away from the current mode's side by a tiny hysteresis. An
 * integrator may stop at a root where z is exactly 0; m = z > 0 would then keep the old mode
 * and the crossing would be lost (CVODE also deactivates an indicator that is 0 at restart).
 * With the shift, a reported value >= 0 (mode off) implies z >= Z_HYST > 0 and a value <= 0
 * (mode on) implies z <= -Z_HYST < 0, so the mode update at the event always flips. */
static double reported_indicator(const Instance *I, int i)
{
    return I->m[i] != 0.0 ? I->z[i] + Z_HYST : I->z[i] - Z_HYST;
}

int inst_get_event_indicators(Instance *I, double *z, size_t nz)
{
    int rc;
    size_t i;
    if (nz != (size_t)I->mi->nz) return ST_ERROR;
    if ((rc = inst_eval(I)) != ST_OK) return rc;
    for (i = 0; i < nz; i++) z[i] = reported_indicator(I, (int)i);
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
    return refresh_start(I);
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
    rc = solver_integrate(I, tc + h);
    I->s->last_ok = I->s->time;
    I->s->valid = 0;
    return rc;
}

int inst_set_input_derivatives(Instance *I, const unsigned *vr, size_t n, const int *order,
                               const double *v)
{
    size_t k;
    rebase_inputs(I);
    for (k = 0; k < n; k++) {
        int idx;
        if (inst_vr_kind(I, vr[k], &idx) != VK_INPUT || order[k] != 1) {
            inst_log(I, ST_ERROR, "logStatusError",
                     "input derivatives: vr %u is no input or order %d != 1", vr[k], order[k]);
            return ST_ERROR;
        }
        I->du[idx] = v[k];
    }
    I->s->valid = 0;
    return ST_OK;
}

int inst_get_output_derivatives(Instance *I, const unsigned *vr, size_t n, const int *order,
                                double *v)
{
    const ModelInfo *mi = I->mi;
    double *dy = I->scratch, *yp = dy + mi->ny, *ym = yp + mi->ny, *xd = ym + mi->ny;
    double *zs = xd + mi->nx, *ws = zs + mi->nz;
    double t = I->s->time, dt = 1e-6 * fmax(1e-3, fabs(t));
    size_t k;
    int i, rc;
    if ((rc = inst_eval(I)) != ST_OK) return rc;
    inst_inputs_at(I, t, I->ueff);
    if (model_jvp(t, I->x, I->ueff, I->p, I->pc, I->m, I->xdot, I->du, xd, dy) != 0) {
        inst_log(I, ST_ERROR, "logStatusError", "model_jvp failed at t=%.17g", t);
        return ST_ERROR;
    }
    /* model_jvp has no time seed: add the explicit time dependence by a central difference at
     * frozen x and u (exactly zero when g does not depend on t) */
    if (model_eval(t + dt, I->x, I->ueff, I->p, I->pc, I->m, xd, yp, zs, ws) != 0 ||
        model_eval(t - dt, I->x, I->ueff, I->p, I->pc, I->m, xd, ym, zs, ws) != 0) {
        inst_log(I, ST_ERROR, "logStatusError", "model_eval failed at t=%.17g", t);
        return ST_ERROR;
    }
    for (i = 0; i < mi->ny; i++) dy[i] += (yp[i] - ym[i]) / (2.0 * dt);
    for (k = 0; k < n; k++) {
        int idx;
        VarKind kind = inst_vr_kind(I, vr[k], &idx);
        if (order[k] != 1 || (kind != VK_OUTPUT && kind != VK_STATE)) {
            inst_log(I, ST_ERROR, "logStatusError",
                     "output derivatives: vr %u is no output or order %d != 1", vr[k], order[k]);
            return ST_ERROR;
        }
        v[k] = kind == VK_OUTPUT ? dy[idx] : I->xdot[idx];
    }
    return ST_OK;
}

int inst_directional(Instance *I, const unsigned *unknown, size_t nun, const unsigned *known,
                     size_t nk, const double *seed, double *sens)
{
    const ModelInfo *mi = I->mi;
    double *dx = I->scratch, *du = dx + mi->nx, *dxdot = du + mi->nu, *dy = dxdot + mi->nx;
    size_t k;
    int rc;
    if ((rc = inst_eval(I)) != ST_OK) return rc;
    memset(dx, 0, sizeof(double) * (size_t)(2 * mi->nx + mi->nu + mi->ny));
    for (k = 0; k < nk; k++) {
        int idx;
        VarKind kind = inst_vr_kind(I, known[k], &idx);
        if (kind == VK_STATE) dx[idx] += seed[k];
        else if (kind == VK_INPUT) du[idx] += seed[k];
        else {
            inst_log(I, ST_ERROR, "logStatusError",
                     "directional derivative: known vr %u is no state or input", known[k]);
            return ST_ERROR;
        }
    }
    inst_inputs_at(I, I->s->time, I->ueff);
    if (model_jvp(I->s->time, I->x, I->ueff, I->p, I->pc, I->m, dx, du, dxdot, dy) != 0) {
        inst_log(I, ST_ERROR, "logStatusError", "model_jvp failed at t=%.17g", I->s->time);
        return ST_ERROR;
    }
    for (k = 0; k < nun; k++) {
        int idx;
        VarKind kind = inst_vr_kind(I, unknown[k], &idx);
        if (kind == VK_DER) sens[k] = dxdot[idx];
        else if (kind == VK_OUTPUT) sens[k] = dy[idx];
        else {
            inst_log(I, ST_ERROR, "logStatusError",
                     "directional derivative: unknown vr %u is no derivative or output",
                     unknown[k]);
            return ST_ERROR;
        }
    }
    return ST_OK;
}

/* ---- FMU state -------------------------------------------------------------------------- */

int inst_state_get(Instance *I, void **state)
{
    if (!*state) *state = malloc(I->s->nbytes);
    if (!*state) return ST_ERROR;
    memcpy(*state, I->s, I->s->nbytes);
    return ST_OK;
}

static int state_ok(const Instance *I, const StateHead *h)
{
    if (!h || h->magic != STATE_MAGIC || h->nbytes != I->s->nbytes ||
        h->token_hash != I->s->token_hash) {
        inst_log(I, ST_ERROR, "logStatusError", "FMU state does not belong to this model");
        return 0;
    }
    return 1;
}

int inst_state_set(Instance *I, const void *state)
{
    if (!state_ok(I, (const StateHead *)state)) return ST_ERROR;
    memcpy(I->s, state, I->s->nbytes);
    return ST_OK;
}

void inst_state_free(void *state) { free(state); }

size_t inst_state_size(const Instance *I) { return I->s->nbytes; }

int inst_state_serialize(Instance *I, const void *state, unsigned char *buf, size_t size)
{
    if (!state_ok(I, (const StateHead *)state) || size < I->s->nbytes) return ST_ERROR;
    memcpy(buf, state, I->s->nbytes);
    return ST_OK;
}

int inst_state_deserialize(Instance *I, const unsigned char *buf, size_t size, void **state)
{
    StateHead h;
    if (size != I->s->nbytes) {
        inst_log(I, ST_ERROR, "logStatusError", "serialized FMU state has %zu bytes, not %zu",
                 size, I->s->nbytes);
        return ST_ERROR;
    }
    memcpy(&h, buf, sizeof h); /* buf need not be aligned */
    if (!state_ok(I, &h)) return ST_ERROR;
    if (!*state) *state = malloc(size);
    if (!*state) return ST_ERROR;
    memcpy(*state, buf, size);
    return ST_OK;
}
