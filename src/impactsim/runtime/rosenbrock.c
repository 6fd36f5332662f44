/* RODAS4 (Hairer, Wanner: Solving ODEs II, IV.7; coefficients of rodas.f, METH=1): a stiffly
 * accurate, L-stable Rosenbrock method of order 4 with an embedded order-3 estimate, in the form
 *
 *     G = I / (h gamma) - J,   Y_i = y + sum_j a_ij K_j,
 *     G K_i = f(t + alpha_i h, Y_i) + sum_j (c_ij / h) K_j + h gamma_i df/dt,
 *     y1 = y + sum_i m_i K_i,   error = K_6.
 *
 * Why here: a sticking bolt puts the head and thread friction's regularised Coulomb slope on the
 * bolt head's inertia, an eigenvalue of -1e6 ... -1e7 1/s that limits an explicit method's step
 * to a fraction of a microsecond while the solution hardly moves. J is the model's exact
 * Jacobian at frozen modes (model_jac); it is dense and small (tens of states), so a plain LU
 * with partial pivoting is the cheapest solver for it. */
#include "rosenbrock.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define NS 6
static const double GAMMA = 0.25;
static const double ALPHA[NS] = {0.0, 0.386, 0.21, 0.63, 1.0, 1.0};
static const double GAMMA_I[NS] = {0.25, -0.1043, 0.1035, -0.3620000000000023e-01, 0.0, 0.0};
/* strictly lower triangular, row by row */
static const double A[NS][NS] = {
    {0},
    {0.1544e+01},
    {0.9466785280815826e+00, 0.2557011698983284e+00},
    {0.3314825187068521e+01, 0.2896124015972201e+01, 0.9986419139977817e+00},
    {0.1221224509226641e+01, 0.6019134481288629e+01, 0.1253708332932087e+02,
     -0.6878860361058950e+00},
    {0.1221224509226641e+01, 0.6019134481288629e+01, 0.1253708332932087e+02,
     -0.6878860361058950e+00, 1.0},
};
static const double C[NS][NS] = {
    {0},
    {-0.56688e+01},
    {-0.2430093356833875e+01, -0.2063599157091915e+00},
    {-0.1073529058151375e+00, -0.9594562251023355e+01, -0.2047028614809616e+02},
    {0.7496443313967647e+01, -0.1024680431464352e+02, -0.3399990352819905e+02,
     0.1170890893206160e+02},
    {0.8083246795921522e+01, -0.7981132988064893e+01, -0.3152159432874371e+02,
     0.1631930543123136e+02, -0.6058818238834054e+01},
};
/* y1 = Y_6 + K_6 (stiffly accurate): m_i = a_6i for i < 6, m_6 = 1 */

struct Rosenbrock {
    int n, have_jac;
    double h_lu;      /* step size G is factored for, 0 = none */
    double *fx, *ft;  /* Jacobian (column-major, as model_jac writes it) and df/dt */
    double *G;        /* LU of G, row-major */
    int *piv;
    double *K[NS], *Y, *F, *dy, *zs;
};

Rosenbrock *ros_new(const ModelInfo *mi)
{
    const int n = mi->nx, ny = mi->ny, nz = mi->nz;
    Rosenbrock *R = (Rosenbrock *)calloc(1, sizeof(Rosenbrock));
    double *d;
    int i;
    if (!R) return NULL;
    d = (double *)calloc((size_t)(2 * n * n + (NS + 3) * n + ny + nz) + 1, sizeof(double));
    R->piv = (int *)calloc((size_t)n + 1, sizeof(int));
    if (!d || !R->piv) {
        free(d);
        free(R->piv);
        free(R);
        return NULL;
    }
    R->n = n;
    R->fx = d; d += n * n;
    R->G = d; d += n * n;
    for (i = 0; i < NS; i++, d += n) R->K[i] = d;
    R->ft = d; d += n;
    R->Y = d; d += n;
    R->F = d; d += n;
    R->dy = d; d += ny;
    R->zs = d;
    return R;
}

void ros_free(Rosenbrock *R)
{
    if (!R) return;
    free(R->fx); /* the single data block starts at fx */
    free(R->piv);
    free(R);
}

void ros_forget(Rosenbrock *R)
{
    R->have_jac = 0;
    R->h_lu = 0.0;
}

static int jacobian(Instance *I, Rosenbrock *R, double t, const double *y)
{
    const ModelInfo *mi = I->mi;
    int j, any_du = 0;
    inst_inputs_at(I, t, I->ueff);
    if (model_jac(t, y, I->ueff, I->p, I->pc, I->m, R->fx, R->ft) != 0) return ROS_JACOBIAN;
    for (j = 0; j < mi->nu; j++) any_du |= I->du[j] != 0.0;
    if (any_du) {
        /* inputs move within the step (CS input derivatives): their share of df/dt */
        memset(R->Y, 0, sizeof(double) * (size_t)R->n);
        if (model_jvp(t, y, I->ueff, I->p, I->pc, I->m, R->Y, I->du, R->F, R->dy) != 0)
            return ROS_JACOBIAN;
        for (j = 0; j < R->n; j++) R->ft[j] += R->F[j];
    }
    for (j = 0; j < R->n * R->n; j++)
        if (!isfinite(R->fx[j])) return ROS_JACOBIAN;
    for (j = 0; j < R->n; j++)
        if (!isfinite(R->ft[j])) return ROS_JACOBIAN;
    R->have_jac = 1;
    R->h_lu = 0.0;
    return 0;
}

/* G = I/(h gamma) - J, factored in place with partial pivoting */
static int factor(Rosenbrock *R, double h)
{
    const int n = R->n;
    double *G = R->G, diag = 1.0 / (h * GAMMA);
    int i, j, k;
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) G[i * n + j] = (i == j ? diag : 0.0) - R->fx[i + n * j];
    for (k = 0; k < n; k++) {
        int p = k;
        double big = fabs(G[k * n + k]), *rk;
        for (i = k + 1; i < n; i++)
            if (fabs(G[i * n + k]) > big) {
                big = fabs(G[i * n + k]);
                p = i;
            }
        if (!(big > 0.0) || !isfinite(big)) return ROS_SINGULAR;
        R->piv[k] = p;
        if (p != k)
            for (j = 0; j < n; j++) {
                double tmp = G[k * n + j];
                G[k * n + j] = G[p * n + j];
                G[p * n + j] = tmp;
            }
        rk = G + k * n;
        for (i = k + 1; i < n; i++) {
            double *ri = G + i * n, l = ri[k] / rk[k];
            ri[k] = l;
            if (l != 0.0)
                for (j = k + 1; j < n; j++) ri[j] -= l * rk[j];
        }
    }
    R->h_lu = h;
    return 0;
}

static void solve(const Rosenbrock *R, double *b)
{
    const int n = R->n;
    const double *G = R->G;
    int i, j;
    for (i = 0; i < n; i++) {
        int p = R->piv[i];
        if (p != i) {
            double tmp = b[i];
            b[i] = b[p];
            b[p] = tmp;
        }
    }
    for (i = 1; i < n; i++) {
        double s = b[i];
        for (j = 0; j < i; j++) s -= G[i * n + j] * b[j];
        b[i] = s;
    }
    for (i = n - 1; i >= 0; i--) {
        double s = b[i];
        for (j = i + 1; j < n; j++) s -= G[i * n + j] * b[j];
        b[i] = s / G[i * n + i];
    }
}

int ros_step(Instance *I, Rosenbrock *R, RosRhs rhs, void *ctx, double t, const double *y,
             const double *f0, double h, double *y1, double *err_vec)
{
    const int n = R->n;
    int s, i, j, rc;
    if (!R->have_jac && (rc = jacobian(I, R, t, y)) != 0) return rc;
    if (R->h_lu != h && (rc = factor(R, h)) != 0) return rc;
    for (s = 0; s < NS; s++) {
        double *K = R->K[s];
        const double *F = f0;
        if (s > 0) {
            for (i = 0; i < n; i++) {
                double acc = y[i];
                for (j = 0; j < s; j++) acc += A[s][j] * R->K[j][i];
                R->Y[i] = acc;
            }
            if ((rc = rhs(I, ctx, t + ALPHA[s] * h, R->Y, R->F, R->zs)) != 0) return rc;
            F = R->F;
        }
        for (i = 0; i < n; i++) {
            double acc = F[i] + h * GAMMA_I[s] * R->ft[i];
            for (j = 0; j < s; j++) acc += C[s][j] / h * R->K[j][i];
            K[i] = acc;
        }
        solve(R, K);
    }
    /* the last stage's argument is Y_6 */
    for (i = 0; i < n; i++) {
        y1[i] = R->Y[i] + R->K[NS - 1][i];
        err_vec[i] = R->K[NS - 1][i];
    }
    return 0;
}

double ros_spectral_radius(Rosenbrock *R)
{
    const int n = R->n;
    double *v = R->Y, *w = R->F, r = 0.0;
    int it, i, j;
    if (!R->have_jac || n == 0) return 0.0;
    for (i = 0; i < n; i++) v[i] = 1.0 / sqrt((double)n);
    for (it = 0; it < 8; it++) {
        double nn = 0.0;
        for (i = 0; i < n; i++) w[i] = 0.0;
        for (j = 0; j < n; j++)
            if (v[j] != 0.0)
                for (i = 0; i < n; i++) w[i] += R->fx[i + n * j] * v[j];
        for (i = 0; i < n; i++) nn += w[i] * w[i];
        nn = sqrt(nn);
        if (!(nn > 0.0) || !isfinite(nn)) return isfinite(nn) ? 0.0 : INFINITY;
        r = nn;
        for (i = 0; i < n; i++) v[i] = w[i] / nn;
    }
    return r;
}
