/* system.h -- the multibody system: bodies, elements, unknowns, residual and tangent. */
#ifndef KC_SYSTEM_H
#define KC_SYSTEM_H

#include "body.h"
#include "curve.h"
#include "element.h"
#include "kc_memory.h"
#include "table_control.h"

/* Constraint rows are scaled by this factor (and multipliers by its inverse) so that the
 * equilibrium matrix has entries of one size: a residual of 1e-4 on a constraint row is 1e-9 m. */
#define KC_CONSTRAINT_SCALE 1e5

/* The system's tables have no fixed size. While a vehicle is assembled they grow through `grow`
 * (kc_sys_add_body, kc_sys_add_element, kc_sys_add_curve); the model then moves them into its one block of
 * storage, sized from the counts (model_storage.h), and `grow` is null: the tables are full at their counts.
 * The pointers are re-fixed after every copy of that block (kc_storage_attach). */
typedef struct KcSystem {
    KcBody *body;
    KcElement *el;
    KcCurve *curve;            /* tables the bushings refer to (KcElement.curve) */
    int *dof_body;             /* which body and coordinate each unknown is (multipliers: -1, element) */
    int *dof_coord;
    int *joint;                /* the elements with constraint rows, by index (kc_sys_number_dofs): the loops
                                * over the multipliers visit these, not every element */
    int *order_work;           /* scratch of kc_sys_number_dofs (kc_sys_order_work_ints), not state */
    int nbody, nel, ncurve;
    int ndof;                  /* all unknowns: body coordinates, then multipliers */
    int nbdof;                 /* body coordinates among them */
    int njoint;
    int body_room, el_room, curve_room, dof_room; /* lengths of the tables (dof_body, dof_coord: dof_room) */
    const KcMemory *grow;      /* while assembling: what the tables grow from; null once built */
    double fd_step;            /* finite-difference step for the tangent (m and rad) */
    int table;                 /* the table body (controlled DOFs take their equation from ctrl) */
    KcControl ctrl;
} KcSystem;

/* What a Newton step changes: body poses and multipliers (for undoing a step); its tables hold the
 * system's bodies and unknowns (model_storage.h gives them room). */
typedef struct KcSysSnapshot {
    KcBody *body;
    double *lambda;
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
    double (*hist)[6];         /* per element */
    double (*fric_n)[6];
    double *slide_n;
    double *force_n;
} KcSysHistory;
void kc_sys_save_history(const KcSystem *s, KcSysHistory *h);
void kc_sys_restore_history(KcSystem *s, const KcSysHistory *h);
void kc_sys_restore(KcSystem *s, const KcSysSnapshot *snap);

/* Adds a body / element / force-deflection table; returns its index or -1 when its table is full and
 * cannot grow (a built system, or out of memory). */
int kc_sys_add_body(KcSystem *s, const char *name, int kind, const double p[3]);
int kc_sys_add_element(KcSystem *s, const KcElement *e);
int kc_sys_add_curve(KcSystem *s, const double *x, const double *f, int n);
/* Room for at least `need` entries of `size` bytes in *table (of *room entries), growing it through s->grow
 * (doubling, from 16; what it held copied): 0, or -1 when it is full and cannot grow (a built system, out of
 * memory). For the system's tables, and for a builder's tables that grow with them. */
int kc_sys_grow(const KcSystem *s, void **table, int *room, int need, size_t size);
/* Frees the tables a growing system holds (after a failed assembly, or once they are moved). */
void kc_sys_release_growing(KcSystem *s);
/* Ints of scratch kc_sys_number_dofs needs for nbody bodies and nel elements. */
size_t kc_sys_order_work_ints(int nbody, int nel);

/* Unknowns the numbering below would give: body coordinates (free bodies all six; the table those
 * of its coordinates whose bit is set in table_free_mask: bit 0 bounce, 1 roll, 2 pitch), then each
 * joint's multipliers. */
int kc_sys_count_dofs(const KcSystem *s, int table_body, int table_free_mask);
/* Numbers the unknowns. Returns -1 and changes nothing when there would be more than dof_room. */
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
