/*
 * state_check.c -- kc_model_check_state (model_api.h): walks a KcModel about to be restored from an
 * FMU state and checks every index, count and switch against the tables it refers to.
 *
 * A state that fmi2SetFMUstate or fmi2DeSerializeFMUstate restores is plain bytes from the host: a
 * damaged one must be refused, not stepped (an element whose body index is 100000 would be read from
 * far outside KcSystem.body). The model indexes its arrays with these integers on every step without
 * checking them again (that is the step's hot path), so this walk is the one place that does, once per
 * restore. Doubles are not checked beyond the clock: a damaged pose or rate gives a wrong or failed
 * solve, never an access out of bounds.
 *
 * The arrays lie after the header at offsets computed from its counts (model_storage.h); the walk reads them
 * there through views of the header's structures attached to the state's bytes (its own pointers are
 * null or stale), after checking that the counts give a layout and fit in the room they were sized for.
 *
 * When a structure of the model gains an index or a count, its check belongs here. Element kinds that
 * act on one body only (bj = -1) are listed in one_body_kind(); every other kind reads body bj.
 */
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdint.h>
#include <string.h>

#include "model.h"

typedef struct Check {
    char *msg;
    size_t len;
} Check;

#if defined(__GNUC__)
static int fail(const Check *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static int index_in(const Check *c, int value, int lo, int hi, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));
#endif

/* Writes the message; always returns -1. */
static int fail(const Check *c, const char *fmt, ...)
{
    va_list ap;
    if (c->msg && c->len > 0) {
        va_start(ap, fmt);
        vsnprintf(c->msg, c->len, fmt, ap);
        va_end(ap);
    }
    return -1;
}

/* 0 when lo <= value <= hi; else -1 with "<field> = <value>: expected lo..hi" (field from fmt). */
static int index_in(const Check *c, int value, int lo, int hi, const char *fmt, ...)
{
    char field[96];
    va_list ap;
    if (value >= lo && value <= hi) {
        return 0;
    }
    va_start(ap, fmt);
    vsnprintf(field, sizeof field, fmt, ap);
    va_end(ap);
    if (hi < lo) {
        return fail(c, "%s = %d: expected none (the table it indexes is empty)", field, value);
    }
    return fail(c, "%s = %d: expected %d..%d", field, value, lo, hi);
}

static int flag(const Check *c, int value, const char *field)
{
    return index_in(c, value, 0, 1, "%s", field);
}

static int name_ok(const Check *c, const char *name, size_t cap, const char *what, int i)
{
    if (memchr(name, '\0', cap) != NULL) {
        return 0;
    }
    return fail(c, "%s[%d].name: expected a text of fewer than %lu bytes, got no terminating NUL", what, i,
                (unsigned long)cap);
}

static int one_body_kind(int kind)
{
    return kind == KC_EL_TYRE || kind == KC_EL_POINTLOAD || kind == KC_EL_HUBLOAD;
}

static int check_bodies(const Check *c, const KcSystem *s)
{
    for (int b = 0; b < s->nbody; b++) {
        const KcBody *body = &s->body[b];
        if (name_ok(c, body->name, sizeof body->name, "body", b)
            || index_in(c, body->kind, KC_BODY_FIXED, KC_BODY_TABLE, "body[%d].kind", b)) {
            return -1;
        }
        const int ncoord = kc_body_ncoord(body);
        for (int k = 0; k < 6; k++) {
            /* a coordinate the body does not have (the table's beyond its 3) is never an unknown: the moves
             * of a tangent would write past the body's coordinates */
            if (index_in(c, body->dof[k], -1, k < ncoord ? s->ndof - 1 : -1, "body[%d].dof[%d]", b, k)) {
                return -1;
            }
            const int d = body->dof[k];
            if (d >= 0 && (s->dof_body[d] != b || s->dof_coord[d] != k)) {
                return fail(c, "body[%d].dof[%d] = %d: unknown %d is dof_body %d, dof_coord %d", b, k, d, d,
                            s->dof_body[d], s->dof_coord[d]);
            }
        }
    }
    return 0;
}

static int check_elements(const Check *c, const KcSystem *s)
{
    int rows = 0;
    for (int e = 0; e < s->nel; e++) {
        const KcElement *el = &s->el[e];
        if (name_ok(c, el->name, sizeof el->name, "element", e)
            || index_in(c, el->bi, 0, s->nbody - 1, "element[%d].bi", e)
            || index_in(c, el->bj, one_body_kind(el->kind) ? -1 : 0, s->nbody - 1, "element[%d].bj (kind %d)", e,
                        el->kind)
            || index_in(c, el->rows, 0, (int)(sizeof el->lambda / sizeof el->lambda[0]), "element[%d].rows", e)
            || (el->rows > 0 && index_in(c, el->row0, 0, s->ndof - el->rows, "element[%d].row0", e))
            || index_in(c, el->tyre_mode, 0, 2, "element[%d].tyre_mode", e)
            || index_in(c, el->mode, 0, 2, "element[%d].mode", e)
            || index_in(c, el->inactive, 0, 1, "element[%d].inactive", e)
            || index_in(c, el->brake_on, 0, 1, "element[%d].brake_on", e)) {
            return -1;
        }
        for (int k = 0; k < 3; k++) {
            if (index_in(c, el->pad_mode[k], 0, 1, "element[%d].pad_mode[%d]", e, k)) {
                return -1;
            }
        }
        for (int k = 0; k < 6; k++) {
            if (index_in(c, el->curve[k], 0, s->ncurve, "element[%d].curve[%d]", e, k)) {
                return -1;
            }
        }
        rows += el->rows;
    }
    /* The list of joints the multiplier loops visit: exactly the elements with rows, in order. */
    int nj = 0;
    for (int e = 0; e < s->nel; e++) {
        if (s->el[e].rows == 0) continue;
        if (nj >= s->njoint || s->joint[nj] != e)
            return fail(c, "joint[%d]: expected element %d (the %d-th element with constraint rows)", nj, e, nj + 1);
        nj++;
    }
    if (s->njoint != nj) return fail(c, "njoint = %d: expected %d (the elements with constraint rows)", s->njoint, nj);
    /* A snapshot keeps every multiplier in one array of the unknowns. */
    return rows > s->ndof ? fail(c, "elements: %d constraint rows: expected at most the %d unknowns", rows, s->ndof)
                          : 0;
}

static int check_unknowns(const Check *c, const KcSystem *s)
{
    int nb = 0;
    for (int i = 0; i < s->ndof; i++) {
        int b = s->dof_body[i];
        if (index_in(c, b, -1, s->nbody - 1, "dof_body[%d]", i)) {
            return -1;
        }
        if (b >= 0) {
            if (index_in(c, s->dof_coord[i], 0, kc_body_ncoord(&s->body[b]) - 1, "dof_coord[%d]", i)) {
                return -1;
            }
            if (s->body[b].dof[s->dof_coord[i]] != i) {
                return fail(c, "dof_body[%d] = %d, dof_coord[%d] = %d: body %d numbers that coordinate %d", i, b, i,
                            s->dof_coord[i], b, s->body[b].dof[s->dof_coord[i]]);
            }
            nb++;
        } else if (index_in(c, s->dof_coord[i], 0, s->nel - 1, "dof_coord[%d] (a multiplier's element)", i)) {
            return -1;
        }
    }
    return nb == s->nbdof ? 0 : fail(c, "nbdof = %d: expected %d (the body coordinates among the unknowns)", s->nbdof, nb);
}

static int check_system(const Check *c, const KcSystem *s)
{
    if (index_in(c, s->nbody, 1, s->body_room, "nbody") || index_in(c, s->nel, 0, s->el_room, "nel")
        || index_in(c, s->ndof, 0, s->dof_room, "ndof") || index_in(c, s->nbdof, 0, s->ndof, "nbdof")
        || index_in(c, s->ncurve, 0, s->curve_room, "ncurve") || index_in(c, s->table, 0, s->nbody - 1, "table")) {
        return -1;
    }
    for (int i = 0; i < s->ncurve; i++) {
        if (index_in(c, s->curve[i].n, 2, KC_CURVE_CAP, "curve[%d].n", i)) {
            return -1;
        }
    }
    if (check_bodies(c, s) || check_elements(c, s) || check_unknowns(c, s)) {
        return -1;
    }
    const KcControl *ctrl = &s->ctrl;
    if (index_in(c, ctrl->chassis, 0, s->nbody - 1, "ctrl.chassis")) {
        return -1;
    }
    for (int k = 0; k < 3; k++) {
        if (index_in(c, ctrl->ideal[k], 0, 1, "ctrl.ideal[%d]", k)) {
            return -1;
        }
    }
    for (int k = 0; k < KC_CTRL_CORNERS; k++) {
        if (index_in(c, ctrl->quantity[k], KC_CTRL_LOAD, KC_CTRL_TRAVEL, "ctrl.quantity[%d]", k)
            || index_in(c, ctrl->tyre[k], 0, s->nel - 1, "ctrl.tyre[%d]", k)
            || index_in(c, ctrl->carrier[k], 0, s->nbody - 1, "ctrl.carrier[%d]", k)) {
            return -1;
        }
    }
    return 0;
}

/* An element the rig reads with both of its bodies (bushing deflections, the steering axis, the rack). */
static int two_body_element(const Check *c, const KcSystem *s, int e, const char *field)
{
    if (index_in(c, e, 0, s->nel - 1, "%s", field)) {
        return -1;
    }
    return s->el[e].bj >= 0 ? 0 : fail(c, "%s = %d: expected an element between two bodies, got one on body %d only",
                                       field, e, s->el[e].bi);
}

static int check_vehicle(const Check *c, const KcVehicleModel *vm)
{
    const KcSystem *s = &vm->sys;
    char field[48];
    if (check_system(c, s) || index_in(c, vm->chassis, 0, s->nbody - 1, "chassis")) {
        return -1;
    }
    for (int k = 0; k < KC_NCORNER; k++) {
        const KcCorner *cn = &vm->corner[k];
        if (index_in(c, cn->carrier, 0, s->nbody - 1, "corner[%d].carrier", k)
            || index_in(c, cn->spring, 0, s->nel - 1, "corner[%d].spring", k)
            || index_in(c, cn->tyre, 0, s->nel - 1, "corner[%d].tyre", k)
            || index_in(c, cn->hub, 0, s->nel - 1, "corner[%d].hub", k)) {
            return -1;
        }
        snprintf(field, sizeof field, "corner[%d].top_mount", k);
        if (cn->top_mount != -1 && two_body_element(c, s, cn->top_mount, field)) {
            return -1;
        }
        for (int j = 0; j < 2; j++) {
            snprintf(field, sizeof field, "corner[%d].bushing[%d]", k, j);
            if (cn->bushing[j] != -1 && two_body_element(c, s, cn->bushing[j], field)) {
                return -1;
            }
        }
        if (index_in(c, cn->lower_links, 0, 2, "corner[%d].lower_links", k)
            || index_in(c, cn->axis_upper, 0, 1, "corner[%d].axis_upper", k)) {
            return -1;
        }
        for (int j = 0; j < cn->lower_links; j++) {
            snprintf(field, sizeof field, "corner[%d].lower_link[%d]", k, j);
            if (two_body_element(c, s, cn->lower_link[j], field)) {
                return -1;
            }
        }
    }
    const KcSteering *st = &vm->steering;
    if (index_in(c, st->rack, 0, s->nbody - 1, "steering.rack") || two_body_element(c, s, st->housing, "steering.housing")
        || two_body_element(c, s, st->drive, "steering.drive")) {
        return -1;
    }
    for (int j = 0; j < 2; j++) {
        if (two_body_element(c, s, st->tie_rod[j], "steering.tie_rod") || two_body_element(c, s, st->drop_link[j], "steering.drop_link")) {
            return -1;
        }
    }
    return 0;
}

/* The block inverses a solve reads while the factors are valid (nblock 0: none): blocks that partition
 * 0 .. n - 1 by increasing starts, members within it, values within those held. */
static int check_blocks(const Check *c, const KcBlockInverse *bl, const KcPackedLU *pk)
{
    if (index_in(c, bl->nblock, 0, pk->n, "solver.blocks.nblock")) return -1;
    if (bl->nblock == 0) return 0;
    if (index_in(c, bl->n, pk->n, pk->n, "solver.blocks.n") || index_in(c, bl->start[0], 0, 0, "solver.blocks.start[0]")
        || index_in(c, bl->start[bl->nblock], pk->n, pk->n, "solver.blocks.start[%d]", bl->nblock)) {
        return -1;
    }
    for (int k = 0; k < bl->nblock; k++) {
        if (index_in(c, bl->start[k + 1], bl->start[k] + 1, pk->n, "solver.blocks.start[%d]", k + 1)) return -1;
        int len = bl->start[k + 1] - bl->start[k];
        long long values = (long long)len * lu_block_stride(len); /* in long long: a damaged n must not overflow */
        if (values > pk->used) return fail(c, "solver.blocks: block %d of %d rows needs %lld values, %d held", k, len,
                                           values, pk->used);
        if (index_in(c, bl->vptr[k], 0, pk->used - (int)values, "solver.blocks.vptr[%d]", k)) return -1;
    }
    for (int i = 0; i < pk->n; i++)
        if (index_in(c, bl->order[i], 0, pk->n - 1, "solver.blocks.order[%d]", i)) return -1;
    return 0;
}

static int check_solver(const Check *c, const KcSolver *sv)
{
    const KcPackedLU *pk = &sv->packed;
    /* The packed values a state holds are v[0 .. used - 1] (kc_solver_state_size): every column must lie
     * within them. */
    const int cap = pk->used;
    if (index_in(c, pk->used, 0, (int)(sv->value_room < INT_MAX ? sv->value_room : INT_MAX), "solver.packed.used")
        || index_in(c, sv->n, 0, sv->room, "solver.n") || flag(c, sv->lu_valid, "solver.lu_valid")
        || index_in(c, sv->have_prev, 0, 3, "solver.have_prev") || flag(c, sv->predicted, "solver.predicted")
        || index_in(c, sv->order, 0, KC_PREDICT_SMOOTH, "solver.order") || index_in(c, pk->n, 0, sv->room, "solver.packed.n")) {
        return -1;
    }
    /* Counters only grow; half their range leaves room for any run without a signed overflow. */
    if (sv->iterations < 0 || sv->total_iterations < 0 || sv->total_iterations > LONG_MAX / 2 || sv->factorisations < 0
        || sv->factorisations > LONG_MAX / 2 || sv->solves < 0 || sv->solves > LONG_MAX / 2) {
        return fail(c, "solver counters (%d, %ld, %ld, %ld): expected counts in 0..%ld", sv->iterations,
                    sv->total_iterations, sv->factorisations, sv->solves, LONG_MAX / 2);
    }
    for (int j = 0; j < pk->n; j++) {
        if (index_in(c, sv->piv[j], 0, pk->n - 1, "solver.piv[%d]", j)
            || index_in(c, pk->llen[j], 0, pk->n - 1 - j, "solver.packed.llen[%d]", j)
            || index_in(c, pk->lptr[j], 0, cap - pk->llen[j], "solver.packed.lptr[%d]", j)
            || index_in(c, pk->ustart[j], 0, j, "solver.packed.ustart[%d]", j)
            || index_in(c, pk->uptr[j], 0, cap - (j - pk->ustart[j]), "solver.packed.uptr[%d]", j)) {
            return -1;
        }
    }
    return sv->lu_valid ? check_blocks(c, &sv->blocks, pk) : 0;
}

static int check_rig(const Check *c, const KcRig *rig)
{
    for (int k = 0; k < 3; k++) {
        if (index_in(c, rig->mode[k], KC_TABLE_RELEASED, KC_TABLE_CONTROLLED, "rig.mode[%d]", k)) {
            return -1;
        }
    }
    if (index_in(c, rig->ctrl_kind, KC_CTRL_PI, KC_CTRL_IDEAL, "rig.ctrl_kind")
        || flag(c, rig->ctrl_ref_prev, "rig.ctrl_ref_prev") || flag(c, rig->locked, "rig.locked")
        || flag(c, rig->coord_prev, "rig.coord_prev")) {
        return -1;
    }
    return 0;
}

int kc_model_check_state(const KcModel *m, char *msg, size_t len)
{
    Check c = {msg, len};
    if (flag(&c, m->initialized, "initialized")) {
        return -1;
    }
    if (!isfinite(m->time) || !isfinite(m->last_step)) {
        return fail(&c, "time = %g, last_step = %g: expected finite numbers", m->time, m->last_step);
    }
    for (int i = 0; i < KC_N_REAL; i++) {
        if (kc_real_vars[i].causality == KC_CAUSALITY_INPUT && !isfinite(m->prev_real[i])) {
            return fail(&c, "prev_real[%d] (input '%s') = %g: expected a finite number", i, kc_real_vars[i].name,
                        m->prev_real[i]);
        }
    }
    /* The counts must give a layout (kc_model_state_size has then matched the bytes held to it); an
     * initialised model has its arrays. */
    const KcStorageRoom *r = &m->room;
    int none = r->nbody == 0 && r->nel == 0 && r->ncurve == 0 && r->ndof == 0;
    KcStorageLayout lay;
    char why[160];
    if (!none && kc_storage_layout(r, KC_MODEL_HEADER, &lay, why, sizeof why)) {
        return fail(&c, "room: %s", why);
    }
    /* Before initialisation nothing below is read: fmi2ExitInitializationMode builds it anew. */
    if (!m->initialized) {
        return 0;
    }
    if (none) {
        return fail(&c, "room: no arrays (0 bodies, elements, tables and unknowns): expected those of an initialised "
                    "model");
    }
    /* Views of the header's structures on the state's own bytes (read only). */
    KcVehicleModel veh = m->veh;
    KcSolver sv = m->solver;
    KcSolverWork work;
    kc_storage_attach((unsigned char *)(uintptr_t)m, &lay, r, &veh.sys, &sv, &work);
    return (check_vehicle(&c, &veh) || check_solver(&c, &sv) || check_rig(&c, &m->rig)) ? -1 : 0;
}
