/* Modes and events: the frozen relations m of the model's if-expressions, their update by event
 * iteration, and the event indicators as the importer sees them. */
#include <stddef.h>

#include "instance.h"

#define MAX_EVENT_ITER 100
#define Z_HYST 1e-12 /* in units of z; see inst_reported_indicator */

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
    int i, rc = inst_eval_raw(I);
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
    if (rc == ST_OK) rc = inst_eval_raw(I);
    return rc;
}

/* The importer sees z shifted away from the current mode's side by a tiny hysteresis. An
 * integrator may stop at a root where z is exactly 0; m = z > 0 would then keep the old mode
 * and the crossing would be lost (CVODE also deactivates an indicator that is 0 at restart).
 * With the shift, a reported value >= 0 (mode off) implies z >= Z_HYST > 0 and a value <= 0
 * (mode on) implies z <= -Z_HYST < 0, so the mode update at the event always flips. */
double inst_reported_indicator(const Instance *I, int i)
{
    return I->m[i] != 0.0 ? I->z[i] + Z_HYST : I->z[i] - Z_HYST;
}

int inst_get_event_indicators(Instance *I, double *z, size_t nz)
{
    int rc;
    size_t i;
    if (nz != (size_t)I->mi->nz) return ST_ERROR;
    if ((rc = inst_eval(I)) != ST_OK) return rc;
    for (i = 0; i < nz; i++) z[i] = inst_reported_indicator(I, (int)i);
    return ST_OK;
}
