/* solver.h -- warm-started modified Newton on the equilibrium of a KcSystem. */
#ifndef KC_SOLVER_H
#define KC_SOLVER_H

#include <stddef.h>

#include "linalg.h"
#include "system.h"

/* The packed factors must hold the largest system. */
typedef char kc_lu_holds_the_system[(KC_MAX_DOF <= KC_LU_MAX) ? 1 : -1];

typedef struct KcSolver {
    int n;                                 /* size the factorisation belongs to */
    int lu_valid;                          /* factors still usable (modified Newton) */
    double lu[KC_MAX_DOF * KC_MAX_DOF];   /* tangent, then its factors (dense) */
    int piv[KC_MAX_DOF];
    KcPackedLU packed;                     /* the factors, packed for the solves */
    double r[KC_MAX_DOF];
    double dx[KC_MAX_DOF];
    double step_dx[KC_MAX_DOF];            /* sum of the increments of the last solve (predictor) */
    double prev_dx[KC_MAX_DOF];
    double prev2_dx[KC_MAX_DOF];           /* the increment before that (second-order predictor) */
    double prev3_dx[KC_MAX_DOF];           /* and the one before (third-order predictor) */
    int order;                             /* of the next prediction: 2 or 3 */
    double corr[KC_MAX_DOF];               /* Newton correction of the last accepted state's residual */
    int have_prev;                         /* previous increments known: 0 .. 3 */
    int predicted;                         /* step_dx already holds the predictor's move */
    /* statistics */
    int iterations;                        /* last solve */
    double residual;                       /* last solve: max |r| measured at the accepted state */
    double round_off;                      /* bound on the residual's round-off (N, N.m), from the tangent */
    long total_iterations, factorisations, solves;
} KcSolver;

typedef struct KcSolverOptions {
    double tol;                            /* max |r| accepted (N, N.m); below round-off, where Newton stalls */
    int max_iterations;
    double contraction;                    /* refresh the tangent when |r| falls by less than this */
} KcSolverOptions;

/* Resets the factorisation and the predictor (after a change of the unknowns). */
void kc_solver_invalidate(KcSolver *sv);

/* Solves for equilibrium from the system's current state. On success returns 0 and leaves the
 * system at equilibrium. On failure returns > 0 (no convergence) or < 0 (singular tangent),
 * restores restore_to (or, when it is null, the starting state) and writes a message naming the
 * worst residual and its element. */
int kc_solve(KcSystem *s, KcSolver *sv, const KcSolverOptions *opt, const KcSysSnapshot *restore_to, char *msg,
             size_t msglen);

/* Applies the last solve's increment scaled by `scale` as a predictor for the next one. */
void kc_solver_predict(KcSystem *s, KcSolver *sv, double scale);
/* Forgets the increments the predictor extrapolates (the factors stay): the inputs stopped changing as
 * they did, so the motion so far foresees nothing of the steps to come. */
void kc_solver_forget_motion(KcSolver *sv);

#endif
