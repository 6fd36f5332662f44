/* One model instance, shared by the FMI 2.0 and FMI 3.0 wrappers.
 *
 * Status codes are numerically identical to fmi2Status and fmi3Status (OK, Warning, Discard,
 * Error, Fatal), so the wrappers can cast them. */
#ifndef IMPACTSIM_INSTANCE_H
#define IMPACTSIM_INSTANCE_H

#include <stddef.h>

#include "model.h"

enum { ST_OK = 0, ST_WARNING = 1, ST_DISCARD = 2, ST_ERROR = 3, ST_FATAL = 4 };

enum {
    PH_INSTANTIATED = 0,
    PH_INIT,
    PH_EVENT,      /* ME event mode (also right after initialization) */
    PH_CONT,       /* ME continuous-time mode */
    PH_STEP,       /* CS step mode */
    PH_TERMINATED
};

/* value types as the FMI getters/setters see them (p_type uses the same numbers) */
enum { VT_REAL = 0, VT_INTEGER = 1, VT_BOOLEAN = 2 };

/* category: "logStatusError", "logEvents", ... */
typedef void (*LogFn)(void *env, const char *instance_name, int status, const char *category,
                      const char *message);

/* Everything that makes up the FMU state lives in one malloc'd block (this header followed by
 * the double arrays), so FMU state get/set and serialization are single memcpy's and a restore
 * is bit-exact by construction. Pointers in Instance are views into the block. */
typedef struct {
    unsigned magic;
    unsigned token_hash;   /* rejects serialized states of other models */
    size_t nbytes;         /* size of the whole block */
    double time;
    double t_u;            /* time at which u holds: inputs are u + du*(t - t_u) */
    double last_ok;        /* CS: last successful time (fmi2LastSuccessfulTime) */
    double h_next;         /* CS: step size to try first in the next step, 0 = estimate */
    double tol_exp;        /* experiment tolerance, 0 = not given */
    double solver_rtol, solver_max_step;
    double solver_method;  /* 0 automatic (explicit, Rosenbrock while stiff), 1 explicit, 2 Rosenbrock */
    int stiff;             /* CS: the steps are Rosenbrock steps */
    int n_stiff, n_nonstiff; /* CS: counts of the stiffness tests (solver.c: choose_method) */
    int phase;
    int valid;             /* cached xdot, y, z, w belong to the current time, x, u, p, m */
    int n_event_iter;      /* mode updates in the current event mode, guards chattering */
    int pc_valid;
} StateHead;

typedef struct Instance {
    const ModelInfo *mi;
    char *name;
    void *env;
    LogFn log;
    int logging_on;
    int is_cs;
    StateHead *s;
    /* views into the block s */
    double *x, *u, *du, *p, *pc, *m, *xdot, *y, *z, *w;
    double *x_user;        /* [nx] 1 where the importer set the state's start value */
    /* scratch, not part of the FMU state */
    double *ueff;          /* [nu] */
    double *scratch;       /* [nx + ny + 2*nu] for directional and output derivatives */
    void *solver;          /* solver work arrays, allocated on first doStep */
} Instance;

/* value-reference layout (README.md) */
typedef enum { VK_TIME, VK_STATE, VK_DER, VK_INPUT, VK_OUTPUT, VK_PARAM, VK_CPARAM, VK_LOCAL,
               VK_RTOL, VK_MAXSTEP, VK_METHOD, VK_EVENT, VK_INVALID } VarKind;
VarKind inst_vr_kind(const Instance *I, unsigned vr, int *index);
unsigned inst_vr_first(const Instance *I, VarKind kind);

Instance *inst_new(const char *name, const char *token, int is_cs, void *env, LogFn log,
                   int logging_on);
void inst_free(Instance *I);
int inst_reset(Instance *I);
void inst_log(const Instance *I, int status, const char *category, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 4, 5)))
#endif
    ;
int inst_check_token(const Instance *I, const char *token);

/* variables */
int inst_get(Instance *I, const unsigned *vr, size_t n, double *v, int type);
int inst_set(Instance *I, const unsigned *vr, size_t n, const double *v, int type);
void inst_inputs_at(Instance *I, double t, double *u);
int inst_eval(Instance *I);
int inst_eval_at(Instance *I, double t, const double *x, double *xdot, double *y, double *z,
                 double *w);
/* xdot and z alone (model_deriv), for the solver's stages */
int inst_deriv_at(Instance *I, double t, const double *x, double *xdot, double *z);
int inst_check_finite(const Instance *I, double t, const double *xdot, const double *y,
                      const double *z);

/* Model Exchange */
int inst_set_time(Instance *I, double t);
int inst_set_states(Instance *I, const double *x, size_t nx);
int inst_get_states(Instance *I, double *x, size_t nx);
int inst_get_nominals(Instance *I, double *xn, size_t nx);
int inst_get_derivatives(Instance *I, double *dx, size_t nx);
int inst_get_event_indicators(Instance *I, double *z, size_t nz);

/* initialization and events */
int inst_enter_init(Instance *I, int tol_defined, double tol, double t0);
int inst_exit_init(Instance *I);
int inst_update_modes(Instance *I, int *changed);
int inst_event_iteration(Instance *I);
int inst_modes_consistent(const Instance *I, const double *z);

/* Co-Simulation */
int inst_do_step(Instance *I, double tc, double h);
int inst_set_input_derivatives(Instance *I, const unsigned *vr, size_t n, const int *order,
                               const double *v);
int inst_get_output_derivatives(Instance *I, const unsigned *vr, size_t n, const int *order,
                                double *v);

/* partial derivatives: unknowns are derivatives or outputs, knowns states or inputs */
int inst_directional(Instance *I, const unsigned *unknown, size_t nu, const unsigned *known,
                     size_t nk, const double *seed, double *sens);

/* FMU state */
int inst_state_get(Instance *I, void **state);
int inst_state_set(Instance *I, const void *state);
void inst_state_free(void *state);
size_t inst_state_size(const Instance *I);
int inst_state_serialize(Instance *I, const void *state, unsigned char *buf, size_t size);
int inst_state_deserialize(Instance *I, const unsigned char *buf, size_t size, void **state);

/* shared by the runtime's own files (instance.c, events.c, derivatives.c, fmu_state.c,
 * solver.c); the wrappers use the functions above */
int inst_calc_params(Instance *I);       /* pc from p */
int inst_refresh_start(Instance *I);     /* start values of the states the importer did not set */
int inst_eval_raw(Instance *I);          /* cached evaluation at the current point and modes */
void inst_rebase_inputs(Instance *I);    /* move t_u to the current time */
double inst_reported_indicator(const Instance *I, int i);
void inst_state_stamp(Instance *I);      /* magic number and token hash of the state block */

#endif
