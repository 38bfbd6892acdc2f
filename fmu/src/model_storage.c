/* model_storage.c -- the layout of a model's one block of storage, and its pointers re-fixed (model_storage.h). */
#include "model_storage.h"

#include <stdint.h>
#include <stdio.h>
#include <string.h>

/* Every table starts on a cache line. */
#define KC_STORAGE_ALIGN 64

/* Appends `n` entries of `size` bytes at *at (aligned); the offset, or SIZE_MAX once anything overflowed. */
static size_t take(size_t *at, size_t n, size_t size)
{
    if (*at == SIZE_MAX || (size > 0 && n > (SIZE_MAX / 4) / size) || *at > SIZE_MAX / 4) {
        *at = SIZE_MAX;
        return SIZE_MAX;
    }
    size_t off = (*at + KC_STORAGE_ALIGN - 1) / KC_STORAGE_ALIGN * KC_STORAGE_ALIGN;
    *at = off + n * size;
    return off;
}

KcStorageRoom kc_storage_room_of(const KcSystem *s, int table_body)
{
    KcStorageRoom r;
    r.nbody = s->nbody;
    r.nel = s->nel;
    r.ncurve = s->ncurve;
    r.ndof = kc_sys_count_dofs(s, table_body, 7);
    return r;
}

int kc_storage_layout(const KcStorageRoom *room, size_t base, KcStorageLayout *lay, char *msg, size_t len)
{
    memset(lay, 0, sizeof *lay);
    /* Counts beyond 2^24 (16 million bodies, elements or unknowns) are refused as damaged: an int index
     * holds them, and no model that fits in memory has that many. */
    const int cap = 1 << 24;
    if (room->nbody < 0 || room->nel < 0 || room->ncurve < 0 || room->ndof < 0 || room->nbody > cap || room->nel > cap
        || room->ncurve > cap || room->ndof > cap) {
        snprintf(msg, len, "storage for %d bodies, %d elements, %d tables and %d unknowns: expected counts in 0..%d",
                 room->nbody, room->nel, room->ncurve, room->ndof, cap);
        return -1;
    }
    const size_t nb = (size_t)room->nbody, ne = (size_t)room->nel, nd = (size_t)room->ndof;
    size_t at = base;
    lay->body = take(&at, nb, sizeof(KcBody));
    lay->el = take(&at, ne, sizeof(KcElement));
    lay->curve = take(&at, (size_t)room->ncurve, sizeof(KcCurve));
    lay->dof_body = take(&at, nd, sizeof(int));
    lay->dof_coord = take(&at, nd, sizeof(int));
    lay->joint = take(&at, ne, sizeof(int));
    lay->piv = take(&at, nd, sizeof(int));
    for (int k = 0; k < 7; k++) lay->vec[k] = take(&at, nd, sizeof(double));
    lay->lptr = take(&at, nd, sizeof(int));
    lay->llen = take(&at, nd, sizeof(int));
    lay->uptr = take(&at, nd, sizeof(int));
    lay->ustart = take(&at, nd, sizeof(int));
    lay->inv_diag = take(&at, nd, sizeof(double));
    lay->border = take(&at, nd, sizeof(int));
    lay->bstart = take(&at, nd + 1, sizeof(int));
    lay->bvptr = take(&at, nd, sizeof(int));
    /* The factors' envelope holds n (n - 1) values at most, the block inverses at most twice that
     * (kc_solve builds them only then). */
    lay->value_room = nd > 0 ? 3 * nd * nd : 0;
    lay->values = take(&at, lay->value_room, sizeof(double));
    lay->lu = take(&at, 3 * nd * nd + KC_BLOCK_PAD * nd, sizeof(double));
    lay->ipiv = take(&at, nd, sizeof(int));
    for (int k = 0; k < 3; k++) {
        lay->snap_body[k] = take(&at, nb, sizeof(KcBody));
        lay->snap_lambda[k] = take(&at, nd, sizeof(double));
    }
    lay->hist = take(&at, ne, 6 * sizeof(double));
    lay->fric_n = take(&at, ne, 6 * sizeof(double));
    lay->slide_n = take(&at, ne, sizeof(double));
    lay->force_n = take(&at, ne, sizeof(double));
    lay->order_work = take(&at, kc_sys_order_work_ints(room->nbody, room->nel), sizeof(int));
    lay->total = at == SIZE_MAX ? SIZE_MAX : take(&at, 0, 1);
    if (at == SIZE_MAX) {
        snprintf(msg, len, "storage for %d bodies, %d elements and %d unknowns: more bytes than memory can address",
                 room->nbody, room->nel, room->ndof);
        return -1;
    }
    return 0;
}

void kc_storage_attach(unsigned char *block, const KcStorageLayout *lay, const KcStorageRoom *room, KcSystem *s,
                       KcSolver *sv, KcSolverWork *w)
{
#define AT(type, off) ((type *)(void *)(block + (off)))
    s->body = AT(KcBody, lay->body);
    s->el = AT(KcElement, lay->el);
    s->curve = AT(KcCurve, lay->curve);
    s->dof_body = AT(int, lay->dof_body);
    s->dof_coord = AT(int, lay->dof_coord);
    s->joint = AT(int, lay->joint);
    s->order_work = AT(int, lay->order_work);
    s->body_room = room->nbody;
    s->el_room = room->nel;
    s->curve_room = room->ncurve;
    s->dof_room = room->ndof;
    s->grow = NULL;
    sv->room = room->ndof;
    sv->piv = AT(int, lay->piv);
    double **vec[7] = {&sv->r, &sv->dx, &sv->step_dx, &sv->prev_dx, &sv->prev2_dx, &sv->prev3_dx, &sv->corr};
    for (int k = 0; k < 7; k++) *vec[k] = AT(double, lay->vec[k]);
    sv->packed.lptr = AT(int, lay->lptr);
    sv->packed.llen = AT(int, lay->llen);
    sv->packed.uptr = AT(int, lay->uptr);
    sv->packed.ustart = AT(int, lay->ustart);
    sv->packed.inv_diag = AT(double, lay->inv_diag);
    sv->packed.v = AT(double, lay->values);
    sv->value_room = (long)lay->value_room;
    sv->blocks.order = AT(int, lay->border);
    sv->blocks.start = AT(int, lay->bstart);
    sv->blocks.vptr = AT(int, lay->bvptr);
    w->lu = AT(double, lay->lu);
    w->ipiv = AT(int, lay->ipiv);
    KcSysSnapshot *snap[3] = {&w->own, &w->before, &w->undo};
    for (int k = 0; k < 3; k++) {
        snap[k]->body = AT(KcBody, lay->snap_body[k]);
        snap[k]->lambda = AT(double, lay->snap_lambda[k]);
    }
    w->history.hist = (double(*)[6])(void *)(block + lay->hist);
    w->history.fric_n = (double(*)[6])(void *)(block + lay->fric_n);
    w->history.slide_n = AT(double, lay->slide_n);
    w->history.force_n = AT(double, lay->force_n);
#undef AT
}

void kc_storage_detach(KcSystem *s, KcSolver *sv, KcSolverWork *w)
{
    s->body = NULL;
    s->el = NULL;
    s->curve = NULL;
    s->dof_body = s->dof_coord = s->joint = s->order_work = NULL;
    s->grow = NULL;
    sv->piv = NULL;
    sv->r = sv->dx = sv->step_dx = sv->prev_dx = sv->prev2_dx = sv->prev3_dx = sv->corr = NULL;
    sv->packed.lptr = sv->packed.llen = sv->packed.uptr = sv->packed.ustart = NULL;
    sv->packed.inv_diag = sv->packed.v = NULL;
    sv->blocks.order = sv->blocks.start = sv->blocks.vptr = NULL;
    memset(w, 0, sizeof *w);
}

void kc_storage_take(KcSystem *dst, KcSystem *grown)
{
    if (grown->nbody) memcpy(dst->body, grown->body, sizeof(KcBody) * (size_t)grown->nbody);
    if (grown->nel) memcpy(dst->el, grown->el, sizeof(KcElement) * (size_t)grown->nel);
    if (grown->ncurve) memcpy(dst->curve, grown->curve, sizeof(KcCurve) * (size_t)grown->ncurve);
    kc_sys_release_growing(grown);
}

void *kc_storage_create(KcSystem *s, KcSolver *sv, KcSolverWork *w, int table_body, const KcMemory *mem, char *msg,
                        size_t len)
{
    KcStorageRoom room = kc_storage_room_of(s, table_body);
    KcStorageLayout lay;
    if (kc_storage_layout(&room, 0, &lay, msg, len)) return NULL;
    unsigned char *block = (unsigned char *)mem->alloc(1, lay.total);
    if (!block) {
        snprintf(msg, len, "out of memory: the storage of %d bodies, %d elements and %d unknowns takes %lu bytes",
                 room.nbody, room.nel, room.ndof, (unsigned long)lay.total);
        return NULL;
    }
    KcSystem grown = *s;
    kc_storage_attach(block, &lay, &room, s, sv, w);
    kc_storage_take(s, &grown);
    kc_solver_clear(sv);
    return block;
}
