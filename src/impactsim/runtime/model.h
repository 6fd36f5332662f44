/* The contract between the generated model code (model_funcs.c, model_glue.c) and the
 * hand-written FMI runtime. See README.md in this folder for the value-reference layout. */
#ifndef IMPACTSIM_MODEL_H
#define IMPACTSIM_MODEL_H

typedef struct {
    const char *name;              /* model identifier, also the shared-library name */
    const char *token;             /* instantiation token / GUID */
    int nx, nu, ny, np, npc, nw, nz;
    const double *x_nominal;       /* [nx] */
    const double *u_start;         /* [nu] */
    const double *p_default;       /* [np]  tunable parameters (Real, Integer and Boolean stored as double) */
    const int    *p_type;          /* [np]  0 Real, 1 Integer, 2 Boolean */
    const int    *z_kind;          /* [nz]  0: m = z > 0, 1: m = z >= 0 */
} ModelInfo;

extern const ModelInfo MODEL_INFO;

/* all return 0 on success, non-zero if the generated code reports an error */
int model_calc_params(const double *p, double *pc);
int model_start(double t0, const double *p, const double *pc, double *x0);
int model_eval(double t, const double *x, const double *u, const double *p, const double *pc,
               const double *m, double *xdot, double *y, double *z, double *w);
/* xdot and z of model_eval, bit for bit, without computing outputs and locals */
int model_deriv(double t, const double *x, const double *u, const double *p, const double *pc,
                const double *m, double *xdot, double *z);
int model_jvp(double t, const double *x, const double *u, const double *p, const double *pc,
              const double *m, const double *dx, const double *du, double *dxdot, double *dy);
/* d xdot / d x (dense, column-major: fx[i + nx * j] = d xdot_i / d x_j) and d xdot / d t at
 * frozen modes, for the solver's stiff (Rosenbrock) steps */
int model_jac(double t, const double *x, const double *u, const double *p, const double *pc,
              const double *m, double *fx, double *ft);

#endif
