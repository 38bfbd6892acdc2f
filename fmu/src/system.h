/* system.h -- the multibody system: bodies, elements, unknowns, residual and tangent. */
#ifndef KC_SYSTEM_H
#define KC_SYSTEM_H

#include "body.h"
#include "curve.h"
#include "element.h"
#include "table_control.h"

/* Capacities of the plain-data model (an FMU state is a copy of it). The example vehicle uses 10
 * bodies, about 60 elements and up to 107 unknowns (kinematic, table released); the room above is
 * for templates with more links. Every limit is checked with an error that names it. KC_MAX_DOF may
 * be set at compile time (a test builds the model with a small one to reach the checks). */
#define KC_MAX_BODIES 32
#define KC_MAX_ELEMENTS 160
#ifndef KC_MAX_DOF
#define KC_MAX_DOF 256
#endif
#define KC_MAX_CURVES 24 /* force-deflection tables in use (bushing axes of the vehicle file) */

/* Constraint rows are scaled by this factor (and multipliers by its inverse) so that the
 * equilibrium matrix has entries of one size: a residual of 1e-4 on a constraint row is 1e-9 m. */
#define KC_CONSTRAINT_SCALE 1e5

typedef struct KcSystem {
    KcBody body[KC_MAX_BODIES];
    KcElement el[KC_MAX_ELEMENTS];
    int nbody, nel;
    int ndof;                  /* all unknowns: body coordinates, then multipliers */
    int nbdof;                 /* body coordinates among them */
    int dof_body[KC_MAX_DOF];  /* which body and coordinate each unknown is (multipliers: -1, element) */
    int dof_coord[KC_MAX_DOF];
    int njoint;                /* the elements with constraint rows, by index (kc_sys_number_dofs): the loops */
    int joint[KC_MAX_ELEMENTS]; /* over the multipliers visit these, not every element */
    double fd_step;            /* finite-difference step for the tangent (m and rad) */
    KcCurve curve[KC_MAX_CURVES];  /* tables the bushings refer to (KcElement.curve) */
    int ncurve;
    int table;                 /* the table body (controlled DOFs take their equation from ctrl) */
    KcControl ctrl;
} KcSystem;

/* What a Newton step changes: body poses and multipliers (for undoing a step). */
typedef struct KcSysSnapshot {
    KcBody body[KC_MAX_BODIES];
    double lambda[KC_MAX_DOF];
} KcSysSnapshot;

/* After an accepted step: elements with history (friction) commit their state, from the results of
 * the last kc_sys_residual, which must be at that state (kc_solve ends on one). */
void kc_sys_commit(KcSystem *s);
/* The communication step the next solve spans (rate-dependent elements: bushing damping); 0 = static. */
void kc_sys_set_step(KcSystem *s, double h);

void kc_sys_snapshot(const KcSystem *s, KcSysSnapshot *snap);

/* What kc_sys_commit changes: the elements' committed history (bushing deflections and friction,
 * strut friction), for undoing a step taken in several committed sub-steps. */
typedef struct KcSysHistory {
    double hist[KC_MAX_ELEMENTS][6];
    double fric_n[KC_MAX_ELEMENTS][6];
    double slide_n[KC_MAX_ELEMENTS];
    double force_n[KC_MAX_ELEMENTS];
} KcSysHistory;
void kc_sys_save_history(const KcSystem *s, KcSysHistory *h);
void kc_sys_restore_history(KcSystem *s, const KcSysHistory *h);
void kc_sys_restore(KcSystem *s, const KcSysSnapshot *snap);

/* Adds a body / element; returns its index or -1 when the table is full. */
int kc_sys_add_body(KcSystem *s, const char *name, int kind, const double p[3]);
int kc_sys_add_element(KcSystem *s, const KcElement *e);

/* Unknowns the numbering below would give: body coordinates (free bodies all six; the table those
 * of its coordinates whose bit is set in table_free_mask: bit 0 bounce, 1 roll, 2 pitch), then each
 * joint's multipliers. */
int kc_sys_count_dofs(const KcSystem *s, int table_body, int table_free_mask);
/* Numbers the unknowns. Returns -1 and changes nothing when there would be more than KC_MAX_DOF. */
int kc_sys_number_dofs(KcSystem *s, int table_body, int table_free_mask);
/* Name of unknown i for messages ("upright_FL force z", "tie_rod_FL constraint 1"). */
void kc_sys_dof_name(const KcSystem *s, int i, char *out, unsigned long len);

/* Residual r = generalised forces on the unknowns (zero at equilibrium). The elements keep their
 * results of this evaluation (KcElement.force, .length, tyre contact, bushing deflections): the outputs
 * and the commit of an accepted state read them instead of evaluating the elements again. */
void kc_sys_residual(KcSystem *s, double *r);
/* Tangent A = dr/dx (row-major ndof x ndof, leading dimension ld) by element-wise forward
 * differences: each element is perturbed only in the coordinates of its own bodies. */
void kc_sys_tangent(KcSystem *s, double *A, int ld);
/* x <- x + scale * dx over all unknowns. */
void kc_sys_apply(KcSystem *s, const double *dx, double scale);

#endif
