/* solver.h -- warm-started modified Newton on the equilibrium of a KcSystem. */
#ifndef KC_SOLVER_H
#define KC_SOLVER_H

#include <stddef.h>

#include "linalg.h"
#include "system.h"

/* The packed factors must hold the largest system. */
typedef char kc_lu_holds_the_system[(KC_MAX_DOF <= KC_LU_MAX) ? 1 : -1];

/* Scratch of a solve, read only within the kc_solve that writes it: not part of the solver's state (an
 * FMU state leaves it out; it is most of the bytes). */
typedef struct KcSolverWork {
    double lu[KC_MAX_DOF * KC_MAX_DOF];   /* tangent, then its factors (dense, rows ndof apart); after them a
                                           * copy of the tangent and a block's factors (kc_solve's blocks) */
    int ipiv[KC_MAX_DOF];
} KcSolverWork;

/* The predictor's third kind beside the second- and third-order polynomials (kc_solver_predict). */
#define KC_PREDICT_SMOOTH 4

typedef struct KcSolver {
    int n;                                 /* size the factorisation belongs to */
    int lu_valid;                          /* factors still usable (modified Newton) */
    int piv[KC_MAX_DOF];
    double r[KC_MAX_DOF];
    double dx[KC_MAX_DOF];
    double step_dx[KC_MAX_DOF];            /* sum of the increments of the last solve (predictor) */
    double prev_dx[KC_MAX_DOF];
    double prev2_dx[KC_MAX_DOF];           /* the increment before that (second-order predictor) */
    double prev3_dx[KC_MAX_DOF];           /* and the one before (third-order predictor) */
    int order;                             /* of the next prediction: 2, 3 or KC_PREDICT_SMOOTH */
    double corr[KC_MAX_DOF];               /* Newton correction of the last accepted state's residual */
    int have_prev;                         /* previous increments known: 0 .. 3 */
    int predicted;                         /* step_dx already holds the predictor's move */
    /* statistics */
    int iterations;                        /* last solve */
    double residual;                       /* last solve: max |r| measured at the accepted state */
    double round_off;                      /* bound on the residual's round-off (N, N.m), from the tangent */
    long total_iterations, factorisations, solves;
    KcBlockInverse blocks;                 /* the tangent's decoupled blocks, inverted (nblock 0: not built; the
                                            * values follow the factors' in packed.v, within packed.used) */
    KcPackedLU packed;                     /* the factors, packed for the solves; last member (see below) */
} KcSolver;

/* Bytes of a KcSolver that hold its state: the members before the packed factors' values, and of these
 * values the used ones while the factors are valid (a copy of the solver need hold no more). */
#define KC_SOLVER_HEAD (offsetof(KcSolver, packed) + KC_PACKED_LU_HEAD)
typedef char kc_solver_packed_last[(offsetof(KcSolver, packed) + sizeof(KcPackedLU) == sizeof(KcSolver)) ? 1 : -1];
size_t kc_solver_state_size(const KcSolver *sv);
/* A solver with nothing known (no factors, no predictor, zero counters); the unused values are left. */
void kc_solver_clear(KcSolver *sv);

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
 * worst residual and its element. `work` is scratch (its content before and after means nothing). */
int kc_solve(KcSystem *s, KcSolver *sv, KcSolverWork *work, const KcSolverOptions *opt, const KcSysSnapshot *restore_to, char *msg,
             size_t msglen);

/* Applies the last solve's increment scaled by `scale` as a predictor for the next one. */
void kc_solver_predict(KcSystem *s, KcSolver *sv, double scale);
/* Forgets the increments the predictor extrapolates (the factors stay): the inputs stopped changing as
 * they did, so the motion so far foresees nothing of the steps to come. */
void kc_solver_forget_motion(KcSolver *sv);

#endif
