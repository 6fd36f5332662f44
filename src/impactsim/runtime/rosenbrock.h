/* Rosenbrock steps (RODAS4) for the stiff phases of a Co-Simulation step; solver.c decides when. */
#ifndef IMPACTSIM_ROSENBROCK_H
#define IMPACTSIM_ROSENBROCK_H

#include "instance.h"

typedef struct Rosenbrock Rosenbrock;

Rosenbrock *ros_new(const ModelInfo *mi);
void ros_free(Rosenbrock *R);
/* the Jacobian belongs to the point a step starts from and to the modes: forget it when either
 * moves */
void ros_forget(Rosenbrock *R);

/* Evaluates f and z at (t, x): 0 on success, else a solver.c RHS_* code */
typedef int (*RosRhs)(Instance *I, void *ctx, double t, const double *x, double *xdot, double *z);

/* One RODAS4 step from (t, y) with f0 = f(t, y): the solution y1 and the embedded error
 * estimate err_vec (in the units of y; the caller scales it). The Jacobian is evaluated at
 * (t, y) unless kept from a rejected try at the same point (ros_forget clears it).
 * Returns 0, a RosRhs code, ROS_JACOBIAN when the model gives no finite Jacobian, or
 * ROS_SINGULAR when the iteration matrix cannot be factored. */
enum { ROS_SINGULAR = 100, ROS_JACOBIAN = 101 };
int ros_step(Instance *I, Rosenbrock *R, RosRhs rhs, void *ctx, double t, const double *y,
             const double *f0, double h, double *y1, double *err_vec);

/* Spectral radius of the Jacobian of the last step (power iteration), 0 if none */
double ros_spectral_radius(Rosenbrock *R);

#endif
