/* system.c -- assembly of the equilibrium residual and its tangent.
 *
 * Unknowns x = (body coordinates, scaled multipliers mu); lambda = KC_CONSTRAINT_SCALE * mu.
 * Residual r = (generalised forces f(x) + G^T lambda, KC_CONSTRAINT_SCALE * g(x)). The tangent is
 * symmetric in structure: [A, c G^T; c G, 0] with A = d(f + G^T lambda)/dx. */
#include "system.h"

#include <stdio.h>
#include <string.h>

#include "linalg.h"

int kc_sys_grow(const KcSystem *s, void **table, int *room, int need, size_t size)
{
    if (need <= *room) return 0;
    if (!s->grow) return -1;
    int grown = *room < 16 ? 16 : 2 * *room;
    if (grown < need || grown > (1 << 24)) return -1; /* a count an int index and the layout hold */
    void *t = s->grow->alloc((size_t)grown, size);
    if (!t) return -1;
    if (*table) {
        memcpy(t, *table, size * (size_t)*room);
        s->grow->release(*table);
    }
    *table = t;
    *room = grown;
    return 0;
}

int kc_sys_add_body(KcSystem *s, const char *name, int kind, const double p[3])
{
    void *t = s->body;
    if (kc_sys_grow(s, &t, &s->body_room, s->nbody + 1, sizeof(KcBody))) return -1;
    s->body = (KcBody *)t;
    KcBody *b = &s->body[s->nbody];
    memset(b, 0, sizeof(*b));
    strncpy(b->name, name, KC_NAME_LEN - 1);
    b->kind = kind;
    v3_copy(b->p, p);
    v3_copy(b->centre, p);
    m3_identity(b->R);
    for (int k = 0; k < 6; k++) b->dof[k] = -1;
    return s->nbody++;
}

int kc_sys_add_element(KcSystem *s, const KcElement *e)
{
    void *t = s->el;
    if (kc_sys_grow(s, &t, &s->el_room, s->nel + 1, sizeof(KcElement))) return -1;
    s->el = (KcElement *)t;
    s->el[s->nel] = *e;
    s->el[s->nel].rows = kc_element_rows(e->kind);
    return s->nel++;
}

int kc_sys_add_curve(KcSystem *s, const double *x, const double *f, int n)
{
    void *t = s->curve;
    if (n < 2 || n > KC_CURVE_CAP || kc_sys_grow(s, &t, &s->curve_room, s->ncurve + 1, sizeof(KcCurve))) return -1;
    s->curve = (KcCurve *)t;
    kc_curve_init(&s->curve[s->ncurve], x, f, n);
    return s->ncurve++;
}

void kc_sys_release_growing(KcSystem *s)
{
    if (!s->grow) return;
    s->grow->release(s->body);
    s->grow->release(s->el);
    s->grow->release(s->curve);
    s->body = NULL;
    s->el = NULL;
    s->curve = NULL;
    s->body_room = s->el_room = s->curve_room = 0;
}

size_t kc_sys_order_work_ints(int nbody, int nel)
{
    return 8 * (size_t)nbody + 2 * (size_t)nel + 8;
}

static int coord_is_free(const KcBody *body, int b, int k, int table_body, int table_free_mask)
{
    return (body->kind == KC_BODY_FREE) || (b == table_body && (table_free_mask >> k) & 1);
}

int kc_sys_count_dofs(const KcSystem *s, int table_body, int table_free_mask)
{
    int n = 0;
    for (int b = 0; b < s->nbody; b++)
        for (int k = 0; k < kc_body_ncoord(&s->body[b]); k++)
            n += coord_is_free(&s->body[b], b, k, table_body, table_free_mask);
    for (int e = 0; e < s->nel; e++) n += s->el[e].rows;
    return n;
}

/* Order in which the bodies with unknowns are numbered: reverse Cuthill-McKee on the graph of the
 * bodies that elements connect, so that the equilibrium matrix is banded (a corner next to the bar and
 * the rack it couples to, not the couplers first and the corners far below them) and the envelope of its
 * LU factors, which every solve runs through, stays narrow. Returns the number of bodies ordered. */
/* Order in which the bodies with unknowns are numbered: reverse Cuthill-McKee on the graph of the
 * bodies that elements connect, so that the equilibrium matrix is banded (a corner next to the bar and
 * the rack it couples to, not the couplers first and the corners far below them) and the envelope of its
 * LU factors, which every solve runs through, stays narrow. Ties go to the body of least index. The graph
 * is held as neighbour lists in s->order_work (no fixed number of bodies). Returns the number of bodies
 * ordered. */
static int body_order(const KcSystem *s, int table_body, int table_free_mask, int *order)
{
    const int nb = s->nbody;
    int *w = s->order_work;
    int *has = w, *deg = w + nb, *seen = w + 2 * nb, *cm = w + 3 * nb, *fill = w + 4 * nb, *ptr = w + 5 * nb;
    int *adj = ptr + nb + 1; /* 2 nel entries at most */
    int n = 0, nodes = 0;
    for (int b = 0; b < nb; b++) {
        has[b] = 0;
        for (int k = 0; k < kc_body_ncoord(&s->body[b]); k++)
            has[b] |= coord_is_free(&s->body[b], b, k, table_body, table_free_mask);
        nodes += has[b];
        seen[b] = !has[b];
        fill[b] = 0;
    }
    for (int e = 0; e < s->nel; e++) {
        int i = s->el[e].bi, j = s->el[e].bj;
        if (i < 0 || j < 0 || i == j || !has[i] || !has[j]) continue;
        fill[i]++;
        fill[j]++;
    }
    ptr[0] = 0;
    for (int b = 0; b < nb; b++) { ptr[b + 1] = ptr[b] + fill[b]; fill[b] = ptr[b]; }
    for (int e = 0; e < s->nel; e++) {
        int i = s->el[e].bi, j = s->el[e].bj;
        if (i < 0 || j < 0 || i == j || !has[i] || !has[j]) continue;
        adj[fill[i]++] = j;
        adj[fill[j]++] = i;
    }
    for (int b = 0; b < nb; b++) { /* each list sorted, without repeats: its length is the degree */
        int *l = &adj[ptr[b]], len = ptr[b + 1] - ptr[b], u = 0;
        for (int x = 1; x < len; x++)
            for (int y = x; y > 0 && l[y - 1] > l[y]; y--) { int t = l[y]; l[y] = l[y - 1]; l[y - 1] = t; }
        for (int x = 0; x < len; x++)
            if (u == 0 || l[x] != l[u - 1]) l[u++] = l[x];
        deg[b] = u;
    }
    while (n < nodes) {
        int start = -1; /* each connected part from a body of least degree */
        for (int b = 0; b < nb; b++)
            if (!seen[b] && (start < 0 || deg[b] < deg[start])) start = b;
        seen[start] = 1;
        cm[n++] = start;
        for (int head = n - 1; head < n; head++) {
            const int *l = &adj[ptr[cm[head]]], len = deg[cm[head]];
            for (;;) { /* the unseen neighbours of cm[head], by increasing degree */
                int next = -1;
                for (int x = 0; x < len; x++) {
                    int b = l[x];
                    if (!seen[b] && (next < 0 || deg[b] < deg[next])) next = b; /* l ascending: ties to the least */
                }
                if (next < 0) break;
                seen[next] = 1;
                cm[n++] = next;
            }
        }
    }
    for (int k = 0; k < n; k++) order[k] = cm[n - 1 - k];
    return n;
}

int kc_sys_number_dofs(KcSystem *s, int table_body, int table_free_mask)
{
    /* Counted first, so that a model too large is refused before any index is written. */
    if (!s->order_work || kc_sys_count_dofs(s, table_body, table_free_mask) > s->dof_room) return -1;
    /* Each joint's multipliers follow the coordinates of the later of its two bodies in the order, so
     * that the equilibrium matrix stays banded and its LU factors sparse (corners couple only through
     * the body, the bar, the rack and the beam). */
    int n = 0, nb = 0, *order = s->order_work + 6 * s->nbody + 1 + 2 * s->nel;
    int *rank = order + s->nbody; /* both past body_order's scratch (kc_sys_order_work_ints) */
    int nordered = body_order(s, table_body, table_free_mask, order);
    for (int b = 0; b < s->nbody; b++) rank[b] = -1; /* bodies without unknowns come first */
    for (int k = 0; k < nordered; k++) rank[order[k]] = k;
    for (int e = 0; e < s->nel; e++) s->el[e].row0 = -1;
    for (int b = 0; b < s->nbody; b++)
        for (int k = 0; k < 6; k++) s->body[b].dof[k] = -1;
    /* Joints between bodies without unknowns (rank -1) come before all: there are none in a model that
     * settles, but their rows must still be numbered. */
    for (int e = 0; e < s->nel; e++) {
        KcElement *el = &s->el[e];
        int ri = rank[el->bi], rj = el->bj >= 0 ? rank[el->bj] : -1;
        if (el->rows == 0 || (ri > rj ? ri : rj) >= 0) continue;
        el->row0 = n;
        for (int k = 0; k < el->rows; k++) {
            s->dof_body[n] = -1;
            s->dof_coord[n] = e;
            n++;
        }
    }
    for (int q = 0; q < nordered; q++) {
        int b = order[q];
        KcBody *body = &s->body[b];
        int nc = kc_body_ncoord(body);
        for (int k = 0; k < nc; k++) {
            if (!coord_is_free(body, b, k, table_body, table_free_mask)) continue;
            body->dof[k] = n;
            s->dof_body[n] = b;
            s->dof_coord[n] = k;
            n++;
            nb++;
        }
        for (int e = 0; e < s->nel; e++) {
            KcElement *el = &s->el[e];
            int ri = rank[el->bi], rj = el->bj >= 0 ? rank[el->bj] : -1;
            if (el->rows == 0 || (ri > rj ? ri : rj) != q) continue;
            el->row0 = n;
            for (int k = 0; k < el->rows; k++) {
                s->dof_body[n] = -1;
                s->dof_coord[n] = e;
                n++;
            }
        }
    }
    s->nbdof = nb;
    s->ndof = n;
    s->njoint = 0;
    for (int e = 0; e < s->nel; e++)
        if (s->el[e].rows > 0) s->joint[s->njoint++] = e;
    return 0;
}

void kc_sys_dof_name(const KcSystem *s, int i, char *out, unsigned long len)
{
    if (i < 0 || i >= s->ndof) { snprintf(out, len, "?"); return; }
    if (s->dof_body[i] >= 0) {
        const KcBody *b = &s->body[s->dof_body[i]];
        snprintf(out, len, "%s %s", b->name, kc_body_coord_name(b, s->dof_coord[i]));
    } else {
        const KcElement *e = &s->el[s->dof_coord[i]];
        snprintf(out, len, "%s constraint %d", e->name, i - e->row0 + 1);
    }
}

static inline void scatter(const KcBody *b, const double w[6], double *r)
{
    if (b->kind == KC_BODY_FREE) { /* the wrench is its generalised force: no copy (the hot path) */
        const int d0 = b->dof[0];
        if (d0 >= 0 && b->dof[5] == d0 + 5) { /* numbered together (kc_sys_number_dofs): one block of six */
            double *restrict q = &r[d0];
            for (int k = 0; k < 6; k++) q[k] += w[k];
            return;
        }
        for (int k = 0; k < 6; k++)
            if (b->dof[k] >= 0) r[b->dof[k]] += w[k];
        return;
    }
    if (b->dof[0] < 0 && b->dof[1] < 0 && b->dof[2] < 0) return; /* held table, ground: no unknowns */
    double g[6];
    kc_body_genforce(b, &w[0], &w[3], g);
    for (int k = 0; k < 6; k++)
        if (b->dof[k] >= 0) r[b->dof[k]] += g[k];
}

/* Ideal-controlled table DOFs: their equation is the control target, not their force balance
 * (the table actuator supplies whatever force that takes). */
static int any_ideal(const KcSystem *s)
{
    const KcBody *t = &s->body[s->table];
    for (int k = 0; k < 3; k++)
        if (s->ctrl.ideal[k] && t->dof[k] >= 0) return 1;
    return 0;
}

static void control_rows(KcSystem *s, double *r)
{
    if (!any_ideal(s)) return;
    double e[3];
    kc_control_dof_errors(&s->ctrl, s, e);
    const KcBody *t = &s->body[s->table];
    for (int k = 0; k < 3; k++)
        if (s->ctrl.ideal[k] && t->dof[k] >= 0) r[t->dof[k]] = KC_CTRL_ROW_SCALE * e[k];
}

/* Rows of the ideal control equations in the tangent, by central differences over all body
 * coordinates (the errors depend on the wheel carriers and the table only; the rest give zeros). */
static void control_tangent(KcSystem *s, double *A, int ld)
{
    if (!any_ideal(s)) return;
    const double h = s->fd_step > 0.0 ? s->fd_step : 1e-6;
    int rows[3], nr = 0, which[3];
    const KcBody *t = &s->body[s->table];
    for (int k = 0; k < 3; k++)
        if (s->ctrl.ideal[k] && t->dof[k] >= 0) { rows[nr] = t->dof[k]; which[nr] = k; nr++; }
    for (int q = 0; q < nr; q++) memset(&A[rows[q] * ld], 0, sizeof(double) * (size_t)s->ndof);
    for (int col = 0; col < s->ndof; col++) {
        int b = s->dof_body[col];
        if (b < 0) continue;
        KcBody *body = &s->body[b];
        KcBody saved = *body;
        double ep[3], em[3];
        kc_body_move(body, s->dof_coord[col], h);
        kc_control_dof_errors(&s->ctrl, s, ep);
        *body = saved;
        kc_body_move(body, s->dof_coord[col], -h);
        kc_control_dof_errors(&s->ctrl, s, em);
        *body = saved;
        for (int q = 0; q < nr; q++)
            A[rows[q] * ld + col] = KC_CTRL_ROW_SCALE * (ep[which[q]] - em[which[q]]) / (2.0 * h);
    }
}

/* Where a body's wrench goes in the residual (kc_sys_residual): the first of its six unknowns when they are
 * numbered together (a free body: the wrench is its generalised force, added as it is), -1 when it has no unknowns
 * (ground, a held table: nothing is added), -2 otherwise (scatter, coordinate by coordinate). */
static int residual_slot(const KcBody *b)
{
    if (b->kind == KC_BODY_FREE && b->dof[0] >= 0 && b->dof[5] == b->dof[0] + 5) return b->dof[0];
    for (int k = 0; k < 6; k++)
        if (b->dof[k] >= 0) return -2;
    return -1;
}

static inline void add_wrench(const KcBody *b, int slot, const double w[6], double *r)
{
    if (slot >= 0) {
        double *restrict q = &r[slot];
        for (int k = 0; k < 6; k++) q[k] += w[k];
    } else if (slot == -2) {
        scatter(b, w, r);
    }
}

KC_FLATTEN void kc_sys_residual(KcSystem *s, double *r)
{
    double w[12], g[5];
    /* The tables' addresses once: the loop's stores (an element's results, a memo copied bytewise) may alias a
     * pointer member of s for the compiler, which would load them again for every element. */
    KcBody *const body = s->body;
    KcElement *const els = s->el;
    const KcCurve *const curves = s->curve;
    const int nel = s->nel;
    /* Each body's slot, looked up once per evaluation instead of once per element; in the numbering's scratch,
     * which holds more than one int per body and is not in use during an evaluation. */
    int *const slot = s->order_work;
    for (int b = 0; b < s->nbody; b++) slot[b] = residual_slot(&body[b]);
    for (int i = 0; i < s->ndof; i++) r[i] = 0.0;
    for (int e = 0; e < nel; e++) {
        KcElement *el = &els[e];
        int si = slot[el->bi], sj = el->bj >= 0 ? slot[el->bj] : -1;
        /* A load keeps no results, and adds nothing when its body has no unknowns (gravity on a held table) or it is
         * zero (a hub clamp's outside a compliance test). Tested here, not in a helper: with one, GCC 12 did not
         * flatten this loop (KC_FLATTEN), 6 % more instructions a step (callgrind). */
        if (el->kind == KC_EL_POINTLOAD || el->kind == KC_EL_HUBLOAD) {
            int zero = el->ai[0] == 0.0 && el->ai[1] == 0.0 && el->ai[2] == 0.0;
            if (el->kind == KC_EL_HUBLOAD) zero = zero && el->off[0] == 0.0 && el->off[1] == 0.0 && el->off[2] == 0.0;
            if (si == -1 || zero) continue;
        }
        kc_element_eval_on(el, body, curves, w, g, 1); /* results too: the last residual is the accepted state's */
        add_wrench(&body[el->bi], si, &w[0], r);
        if (sj != -1) add_wrench(&body[el->bj], sj, &w[6], r);
        for (int k = 0; k < el->rows; k++) r[el->row0 + k] = KC_CONSTRAINT_SCALE * g[k];
    }
    control_rows(s, r);
}

/* Generalised forces of element el on the coordinates of its two bodies, packed [i, j], and its
 * constraint values. */
static void element_genforce(KcSystem *s, KcElement *el, double gf[12], double g[5])
{
    double w[12];
    kc_element_eval(el, s, w, g, 0);
    kc_body_genforce(&s->body[el->bi], &w[0], &w[3], &gf[0]);
    if (el->bj >= 0) kc_body_genforce(&s->body[el->bj], &w[6], &w[9], &gf[6]);
    else for (int k = 6; k < 12; k++) gf[k] = 0.0;
}

void kc_sys_tangent(KcSystem *s, double *A, int ld)
{
    /* Forward differences: the factors only steer Newton (the residual decides convergence), and a
     * relative error of the order of the step (1e-6) costs nothing in contraction while halving the
     * evaluations of a central difference. */
    const double h = s->fd_step > 0.0 ? s->fd_step : 1e-6;
    const double c = KC_CONSTRAINT_SCALE;
    for (int i = 0; i < s->ndof; i++) memset(&A[i * ld], 0, sizeof(double) * (size_t)s->ndof);
    for (int e = 0; e < s->nel; e++) {
        KcElement *el = &s->el[e];
        int bodies[2] = {el->bi, el->bj};
        double g0[12], c0[5];
        element_genforce(s, el, g0, c0);
        for (int side = 0; side < 2; side++) {
            if (bodies[side] < 0) continue;
            KcBody *b = &s->body[bodies[side]];
            for (int k = 0; k < 6; k++) {
                int col = b->dof[k];
                if (col < 0) continue;
                KcBody saved = *b;
                double gp[12], cp[5];
                kc_body_move(b, k, h);
                element_genforce(s, el, gp, cp);
                *b = saved;
                for (int t = 0; t < 2; t++) {
                    if (bodies[t] < 0) continue;
                    const KcBody *bt = &s->body[bodies[t]];
                    for (int m = 0; m < 6; m++) {
                        int row = bt->dof[m];
                        if (row >= 0) A[row * ld + col] += (gp[6 * t + m] - g0[6 * t + m]) / h;
                    }
                }
                for (int q = 0; q < el->rows; q++) {
                    double dg = (cp[q] - c0[q]) / h;
                    A[(el->row0 + q) * ld + col] += c * dg;  /* c G */
                    A[col * ld + el->row0 + q] += c * dg;    /* d(G^T lambda)/dmu = c G^T */
                }
            }
        }
    }
    /* Disconnected joints: each row is 1e-10 lambda, a unit diagonal in the scaled unknowns. */
    for (int e = 0; e < s->nel; e++) {
        KcElement *el = &s->el[e];
        if (!el->inactive) continue;
        for (int q = 0; q < el->rows; q++) A[(el->row0 + q) * ld + el->row0 + q] = 1e-10 * c * c;
    }
    control_tangent(s, A, ld);
}

KC_FLATTEN void kc_sys_apply(KcSystem *s, const double *dx, double scale)
{
    for (int b = 0; b < s->nbody; b++) {
        KcBody *body = &s->body[b];
        if (body->kind == KC_BODY_FREE) {
            double th[3] = {0.0, 0.0, 0.0}, e[9];
            int any = 0;
            for (int k = 0; k < 3; k++) {
                if (body->dof[k] >= 0) body->p[k] += scale * dx[body->dof[k]];
                if (body->dof[3 + k] >= 0) { th[k] = scale * dx[body->dof[3 + k]]; any = 1; }
            }
            if (any) {
                m3_exp(e, th);
                m3_mul(body->R, e, body->R);
            }
        } else if (body->kind == KC_BODY_TABLE) {
            int any = 0;
            for (int k = 0; k < 3; k++)
                if (body->dof[k] >= 0) { body->q[k] += scale * dx[body->dof[k]]; any = 1; }
            if (any) kc_body_table_pose(body);
        }
    }
    for (int q = 0; q < s->njoint; q++) {
        KcElement *el = &s->el[s->joint[q]];
        for (int k = 0; k < el->rows; k++) el->lambda[k] += scale * KC_CONSTRAINT_SCALE * dx[el->row0 + k];
    }
}

void kc_sys_snapshot(const KcSystem *s, KcSysSnapshot *snap)
{
    memcpy(snap->body, s->body, sizeof(KcBody) * (size_t)s->nbody);
    const KcElement *const el = s->el; /* the addresses once: the stores below may alias them for the compiler */
    const int *const joint = s->joint;
    double *const lambda = snap->lambda;
    int n = 0;
    for (int q = 0; q < s->njoint; q++)
        for (int k = 0; k < el[joint[q]].rows; k++) lambda[n++] = el[joint[q]].lambda[k];
}

void kc_sys_restore(KcSystem *s, const KcSysSnapshot *snap)
{
    memcpy(s->body, snap->body, sizeof(KcBody) * (size_t)s->nbody);
    KcElement *const el = s->el;
    const int *const joint = s->joint;
    const double *const lambda = snap->lambda;
    int n = 0;
    for (int q = 0; q < s->njoint; q++)
        for (int k = 0; k < el[joint[q]].rows; k++) el[joint[q]].lambda[k] = lambda[n++];
}

void kc_sys_save_history(const KcSystem *s, KcSysHistory *h)
{
    for (int e = 0; e < s->nel; e++) {
        memcpy(h->hist[e], s->el[e].hist, sizeof h->hist[e]);
        memcpy(h->fric_n[e], s->el[e].fric_n, sizeof h->fric_n[e]);
        h->slide_n[e] = s->el[e].slide_n;
        h->force_n[e] = s->el[e].force_n;
    }
}

void kc_sys_restore_history(KcSystem *s, const KcSysHistory *h)
{
    for (int e = 0; e < s->nel; e++) {
        memcpy(s->el[e].hist, h->hist[e], sizeof h->hist[e]);
        memcpy(s->el[e].fric_n, h->fric_n[e], sizeof h->fric_n[e]);
        s->el[e].slide_n = h->slide_n[e];
        s->el[e].force_n = h->force_n[e];
    }
}

KC_FLATTEN void kc_sys_commit(KcSystem *s)
{
    /* Products of rotations drift from orthonormal by round-off; once per accepted step is enough. */
    for (int b = 0; b < s->nbody; b++)
        if (s->body[b].kind == KC_BODY_FREE) m3_orthonormalize(s->body[b].R);
    for (int e = 0; e < s->nel; e++) kc_element_commit(&s->el[e]);
}

void kc_sys_set_step(KcSystem *s, double h)
{
    for (int e = 0; e < s->nel; e++) s->el[e].step = h;
}
