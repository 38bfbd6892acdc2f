/* solver.h -- warm-started modified Newton on the equilibrium of a KcSystem. */
#ifndef KC_SOLVER_H
#define KC_SOLVER_H

#include <stddef.h>

#include "linalg.h"
#include "system.h"

/* Scratch of a solve, read only within the kc_solve that writes it: not part of the solver's state (an
 * FMU state leaves it out; it is most of the bytes). Sized from the model's unknowns (model_storage.h). */
typedef struct KcSolverWork {
    double *lu;                            /* tangent, then its factors (dense, rows ndof apart); after them a copy of
                                            * the tangent and a block's factors (kc_solve's blocks): 3 n^2 + 4 n */
    int *ipiv;
    KcSysSnapshot own, before;             /* kc_solve's start and a fresh step's start */
    KcSysSnapshot undo;                    /* the model's: a step's start (kc_model_do_step) */
    KcSysHistory history;                  /* the model's: committed history before a split step */
} KcSolverWork;

/* The predictor's third kind beside the second- and third-order polynomials (kc_solver_predict). */
#define KC_PREDICT_SMOOTH 4

typedef struct KcSolver {
    int n;                                 /* size the factorisation belongs to */
    int room;                              /* length of the vectors below (the most unknowns of the model) */
    int lu_valid;                          /* factors still usable (modified Newton) */
    int *piv;
    double *r;
    double *dx;
    double *step_dx;                       /* sum of the increments of the last solve (predictor) */
    double *prev_dx;
    double *prev2_dx;                      /* the increment before that (second-order predictor) */
    double *prev3_dx;                      /* and the one before (third-order predictor) */
    int order;                             /* of the next prediction: 2, 3 or KC_PREDICT_SMOOTH */
    double *corr;                          /* Newton correction of the last accepted state's residual */
    int have_prev;                         /* previous increments known: 0 .. 3 */
    int predicted;                         /* step_dx already holds the predictor's move */
    /* statistics */
    int iterations;                        /* last solve */
    double residual;                       /* last solve: max |r| measured at the accepted state */
    double round_off;                      /* bound on the residual's round-off (N, N.m), from the tangent */
    long total_iterations, factorisations, solves;
    KcBlockInverse blocks;                 /* the tangent's decoupled blocks, inverted (nblock 0: not built; the
                                            * values follow the factors' in packed.v, within packed.used) */
    KcPackedLU packed;                     /* the factors, packed for the solves */
    long value_room;                       /* length of packed.v */
} KcSolver;

/* Values of packed.v a state holds: the used ones while the factors are valid (a copy of the solver need
 * hold no more; the storage puts packed.v last of the state), bounded by its room (a damaged count). */
size_t kc_solver_used_values(const KcSolver *sv);
/* A solver with nothing known (no factors, no predictor, zero counters, zero vectors); its tables stay. */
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
