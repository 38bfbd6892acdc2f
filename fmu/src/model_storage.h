/* model_storage.h -- one block of storage for a built system and its solver, sized from the model.
 *
 * Nothing has a fixed capacity: once a vehicle (or any system) is assembled, its counts (bodies, elements,
 * tables, and the most unknowns any table mode gives) set the length of every table, and the tables lie
 * in one block at offsets computed from those counts alone. The block holds, in order, after a header
 * of `base` bytes (the model's plain fields):
 *   state   -- bodies, elements, force-deflection tables, the numbering, the solver's vectors and packed
 *              factors, their values last (a state holds only the used ones: kc_solver_used_values);
 *   scratch -- the dense tangent (3 n^2 + 4 n values: it, a copy and a block's factors), pivots, three
 *              snapshots, the committed history of a split step, the numbering's work.
 * An FMU state is then one copy of a variable size (the header, the state part), whatever the model;
 * the pointers in KcSystem, KcSolver and KcSolverWork are re-fixed from the counts after every copy
 * (kc_storage_attach), and a saved copy holds them null (kc_storage_detach), so that a state's bytes do
 * not depend on where the instance lives. */
#ifndef KC_MODEL_STORAGE_H
#define KC_MODEL_STORAGE_H

#include <stddef.h>

#include "kc_memory.h"
#include "solver.h"
#include "system.h"

/* The counts a block is sized from (all zero: no block yet). */
typedef struct KcStorageRoom {
    int nbody, nel, ncurve;
    int ndof; /* the most unknowns: every table coordinate free */
} KcStorageRoom;

typedef struct KcStorageLayout {
    size_t body, el, curve, dof_body, dof_coord, joint;
    size_t piv, vec[7], lptr, llen, uptr, ustart, inv_diag, border, bstart, bvptr;
    size_t values;     /* the packed values: the last of the state */
    size_t value_room; /* their number */
    size_t lu, ipiv, snap_body[3], snap_lambda[3], hist, fric_n, slide_n, force_n, order_work;
    size_t total;      /* bytes of the block, header included */
} KcStorageLayout;

/* The counts of an assembled system (table_body: its table, whose three coordinates may all be freed). */
KcStorageRoom kc_storage_room_of(const KcSystem *s, int table_body);
/* Layout of a block for `room` whose arrays start at `base` (the header's size). Returns 0, or -1 when a
 * count is negative or so large that the sizes would not fit in a size_t (msg says which). */
int kc_storage_layout(const KcStorageRoom *room, size_t base, KcStorageLayout *lay, char *msg, size_t len);
/* Points the tables of s, sv and w at their places in `block` and sets their rooms; counts, poses and
 * values already there are kept (this is what re-fixes a copied block). */
void kc_storage_attach(unsigned char *block, const KcStorageLayout *lay, const KcStorageRoom *room, KcSystem *s,
                       KcSolver *sv, KcSolverWork *w);
/* Nulls those pointers (in a copy that is only kept, not used). */
void kc_storage_detach(KcSystem *s, KcSolver *sv, KcSolverWork *w);
/* Moves the tables of a system assembled with grow (bodies, elements, curves) into the attached system dst
 * (same counts), frees the grown tables, and leaves dst built (grow null). */
void kc_storage_take(KcSystem *dst, KcSystem *grown);

/* A block for a system assembled on its own (tests, tools): header-less (base 0). Moves the tables of *s into
 * it, attaches s, sv (cleared) and w, and returns the block (free it with mem->release), or null with msg set
 * when out of memory. */
void *kc_storage_create(KcSystem *s, KcSolver *sv, KcSolverWork *w, int table_body, const KcMemory *mem, char *msg,
                        size_t len);

#endif
