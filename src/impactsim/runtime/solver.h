/* Embedded Co-Simulation integrator: adaptive Dormand-Prince 5(4) with dense output and
 * state-event location on the model's event indicators. */
#ifndef IMPACTSIM_SOLVER_H
#define IMPACTSIM_SOLVER_H

#include "instance.h"

/* Integrates the instance from its current time to t_end, handling state events inside.
 * On failure the instance is left at the last accepted point (time, x) and ST_ERROR is
 * returned with a logged reason. */
int solver_integrate(Instance *I, double t_end);
void solver_free(Instance *I);

#endif
