/* Derivatives through the model's Jacobian-vector product: FMI directional derivatives, and for
 * Co-Simulation the input derivatives (inputs extrapolated linearly within a step) and output
 * derivatives. */
#include <math.h>
#include <string.h>

#include "instance.h"

int inst_set_input_derivatives(Instance *I, const unsigned *vr, size_t n, const int *order,
                               const double *v)
{
    size_t k;
    inst_rebase_inputs(I);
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
