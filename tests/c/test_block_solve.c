/* test_block_solve.c -- the solver's blocks (lu_blocks, lu_invert_blocks, lu_solve_blocks) against a plain dense
 * Gaussian elimination coded here, on the real vehicle's tangents.
 *
 * - a small matrix with interleaved blocks ({0, 2, 4} and {1, 3}) whose inverse is known;
 * - the compliant and the kinematic example's tangents (kc_sys_tangent after the set-up), with the table held,
 *   released, and with the anti-roll bar's drop links and the tie rods disconnected: the blocks are the
 *   connected components of the pattern (a flood fill coded here gives the same partition; no nonzero entry
 *   joins two blocks); the front corners share one block while the bar or the rack joins them, and split into a
 *   block per corner only when both are disconnected; a released table couples everything into one block;
 *   the block solve agrees with the dense reference on several right-hand sides;
 * - a block structure assumed where it does not hold (each front corner on its own, while the bar and the rack
 *   couple them): inverting those "blocks" gives a solve far from the reference, so agreement above is not
 *   vacuous;
 * - a singular block: lu_invert_blocks names its first vanishing column.
 *   test_block_solve RESOURCE_DIR
 * Prints one line per failed check and "blocks: N checks, 0 failed"; returns 0 when none failed. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "checks.h"
#include "model_harness.h"


/* Dense Gaussian elimination with partial pivoting on a copy of a (n x n, rows n apart): x = A^-1 b. */
static int dense_solve(const double *a_in, int n, const double *b, double *x)
{
    double *a = malloc(sizeof(double) * (size_t)n * (size_t)n), *y = malloc(sizeof(double) * (size_t)n);
    memcpy(a, a_in, sizeof(double) * (size_t)n * (size_t)n);
    memcpy(y, b, sizeof(double) * (size_t)n);
    int ok = 1;
    for (int k = 0; k < n && ok; k++) {
        int p = k;
        for (int i = k + 1; i < n; i++)
            if (fabs(a[i * n + k]) > fabs(a[p * n + k])) p = i;
        if (a[p * n + k] == 0.0) { ok = 0; break; }
        for (int j = 0; j < n; j++) { double t = a[k * n + j]; a[k * n + j] = a[p * n + j]; a[p * n + j] = t; }
        double t = y[k]; y[k] = y[p]; y[p] = t;
        for (int i = k + 1; i < n; i++) {
            double l = a[i * n + k] / a[k * n + k];
            for (int j = k; j < n; j++) a[i * n + j] -= l * a[k * n + j];
            y[i] -= l * y[k];
        }
    }
    for (int i = n - 1; i >= 0 && ok; i--) {
        double s = y[i];
        for (int j = i + 1; j < n; j++) s -= a[i * n + j] * x[j];
        x[i] = s / a[i * n + i];
    }
    free(a);
    free(y);
    return ok;
}

/* Component of every unknown by flood fill over the entries (i ~ j when a_ij or a_ji is nonzero). */
static int flood_fill(const double *a, int n, int *comp)
{
    int nc = 0, *stack = malloc(sizeof(int) * (size_t)n);
    for (int i = 0; i < n; i++) comp[i] = -1;
    for (int s = 0; s < n; s++) {
        if (comp[s] >= 0) continue;
        int top = 0;
        stack[top++] = s;
        comp[s] = nc;
        while (top > 0) {
            int i = stack[--top];
            for (int j = 0; j < n; j++)
                if (comp[j] < 0 && (a[i * n + j] != 0.0 || a[j * n + i] != 0.0)) { comp[j] = nc; stack[top++] = j; }
        }
        nc++;
    }
    free(stack);
    return nc;
}

/* The test's own tables, for matrices of up to MAXN unknowns (the example vehicle has 107 at most). */
#define MAXN 256
static int bl_order[MAXN], bl_start[MAXN + 1], bl_vptr[MAXN], blb_vptr[MAXN];
static KcBlockInverse bl = {0, 0, bl_order, bl_start, bl_vptr};
static double values[MAXN * MAXN];
static double scratch[MAXN * (MAXN + 8)];
static int ipiv[MAXN];

/* Largest |x - x_ref| / max |x_ref| over a few right-hand sides, solving with the blocks in bl. */
static double block_error(const double *a, int n)
{
    double *b = malloc(sizeof(double) * (size_t)n), *x = malloc(sizeof(double) * (size_t)n);
    double *ref = malloc(sizeof(double) * (size_t)n), worst = 0.0;
    for (int t = 0; t < 4; t++) {
        for (int i = 0; i < n; i++) b[i] = sin(0.7 + 1.3 * i + 2.1 * t) * (i % 5 == 0 ? 1e3 : 1.0);
        if (!dense_solve(a, n, b, ref)) { worst = INFINITY; break; }
        memcpy(x, b, sizeof(double) * (size_t)n);
        lu_solve_blocks(&bl, values, x);
        double d = 0.0, m = 0.0;
        for (int i = 0; i < n; i++) { d = fmax(d, fabs(x[i] - ref[i])); m = fmax(m, fabs(ref[i])); }
        worst = fmax(worst, d / m);
    }
    free(b);
    free(x);
    free(ref);
    return worst;
}

/* The AVX builds of the factorisation, the block inverses and the block solve (where the processor has AVX) against
 * the plain ones on the tangent a: the same to the bit (element-wise updates and the same lanes and order of the
 * sums, no fused multiply-adds). Leaves bl's inverses in values as lu_invert_blocks made them. */
static double lu_a[MAXN * MAXN], lu_b[MAXN * MAXN], values_b[MAXN * MAXN];
static void same_paths(const double *a, int n, const char *what)
{
    if (!lu_have_avx()) {
        printf("note: %s: no AVX here, the AVX builds are not compared\n", what);
        return;
    }
    char msg[200];
    const double scale = lu_max_abs(a, n, n);
    int piv_a[MAXN], piv_b[MAXN];
    memcpy(lu_a, a, sizeof(double) * (size_t)n * (size_t)n);
    memcpy(lu_b, a, sizeof(double) * (size_t)n * (size_t)n);
    int ra = lu_factor_path(lu_a, n, n, piv_a, scale, 0), rb = lu_factor_path(lu_b, n, n, piv_b, scale, 1);
    snprintf(msg, sizeof msg, "%s: the AVX factorisation equals the plain one to the bit", what);
    check(ra == rb && memcmp(piv_a, piv_b, sizeof(int) * (size_t)n) == 0
          && memcmp(lu_a, lu_b, sizeof(double) * (size_t)n * (size_t)n) == 0, msg);
    KcBlockInverse blb = bl;
    blb.vptr = blb_vptr;
    ra = lu_invert_blocks_path(a, n, scale, &bl, values, scratch, ipiv, 0);
    rb = lu_invert_blocks_path(a, n, scale, &blb, values_b, scratch, ipiv, 1);
    int used = 0;
    for (int k = 0; k < bl.nblock; k++) used += (bl.start[k + 1] - bl.start[k]) * lu_block_stride(bl.start[k + 1] - bl.start[k]);
    snprintf(msg, sizeof msg, "%s: the AVX block inverses equal the plain ones to the bit", what);
    check(ra == -1 && rb == -1 && memcmp(values, values_b, sizeof(double) * (size_t)used) == 0, msg);
    double *x0 = malloc(sizeof(double) * (size_t)n), *x1 = malloc(sizeof(double) * (size_t)n);
    int same = 1;
    for (int t = 0; t < 4; t++) {
        for (int i = 0; i < n; i++) x0[i] = x1[i] = cos(0.3 + 0.9 * i + 1.7 * t) * (i % 3 == 0 ? 1e4 : 1.0);
        lu_solve_blocks_path(&bl, values, x0, 0);
        lu_solve_blocks_path(&bl, values, x1, 1);
        same &= memcmp(x0, x1, sizeof(double) * (size_t)n) == 0;
    }
    snprintf(msg, sizeof msg, "%s: the AVX block solve equals the SSE2 one to the bit", what);
    check(same, msg);
    free(x0);
    free(x1);
}

static void known_inverse(void)
{
    /* Unknowns {0, 2, 4}: [[2, 1, 0], [1, 2, 1], [0, 1, 2]], inverse [[3, -2, 1], [-2, 4, -2], [1, -2, 3]] / 4;
     * unknowns {1, 3}: [[0, 1], [1, 0]] (needs a row swap), its own inverse. */
    double a[25] = {0};
    const int p[3] = {0, 2, 4};
    const double m[9] = {2, 1, 0, 1, 2, 1, 0, 1, 2}, inv[9] = {3, -2, 1, -2, 4, -2, 1, -2, 3};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) a[p[i] * 5 + p[j]] = m[3 * i + j];
    a[1 * 5 + 3] = a[3 * 5 + 1] = 1.0;
    lu_blocks(a, 5, 5, &bl);
    check(bl.nblock == 2 && bl.start[1] == 3 && bl.order[0] == 0 && bl.order[1] == 2 && bl.order[2] == 4
          && bl.order[3] == 1 && bl.order[4] == 3, "interleaved blocks {0, 2, 4} and {1, 3}");
    check(lu_invert_blocks(a, 5, 2.0, &bl, values, scratch, ipiv) == -1, "interleaved blocks invert");
    double err = 0.0;
    const int st = lu_block_stride(3);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) err = fmax(err, fabs(values[bl.vptr[0] + i * st + j] - inv[3 * i + j] / 4.0));
    check(err < 1e-15, "3 x 3 block: the known inverse");
    check(values[bl.vptr[1]] == 0.0 && values[bl.vptr[1] + 1] == 1.0, "swapped 2 x 2 block: its own inverse");
    double b[5] = {1, 2, 3, 4, 5};
    lu_solve_blocks(&bl, values, b);
    /* x_{0,2,4} = inv (1, 3, 5) / 4 = (3 - 6 + 5, -2 + 12 - 10, 1 - 6 + 15) / 4; x_1 = b_3, x_3 = b_1 */
    check(fabs(b[0] - 0.5) < 1e-15 && fabs(b[2]) < 1e-15 && fabs(b[4] - 2.5) < 1e-15 && b[1] == 4.0 && b[3] == 2.0,
          "solve with interleaved blocks");
    /* The {0, 2, 4} block made singular in its last column: [[1, 1, 1], [1, 1, 1], [1, 2, 3]] (the second row
     * vanishes after the first pivot, the third is then the pivot of the second column, none is left). */
    const double sm[9] = {1, 1, 1, 1, 1, 1, 1, 2, 3};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) a[p[i] * 5 + p[j]] = sm[3 * i + j];
    lu_blocks(a, 5, 5, &bl);
    int sing = lu_invert_blocks(a, 5, 2.0, &bl, values, scratch, ipiv);
    check(sing == 4 && bl.nblock == 0, "a singular block: its vanishing column named, nothing usable");
}

/* Block of the unknowns of body b (its first coordinate's). */
static int block_of_body(const KcSystem *s, int b)
{
    int dof = s->body[b].dof[0];
    for (int k = 0; k < bl.nblock; k++)
        for (int i = bl.start[k]; i < bl.start[k + 1]; i++)
            if (bl.order[i] == dof) return k;
    return -1;
}

static int body_named(const KcSystem *s, const char *name)
{
    for (int b = 0; b < s->nbody; b++)
        if (strcmp(s->body[b].name, name) == 0) return b;
    return -1;
}

static double tangent[MAXN * MAXN];

/* Checks the blocks of the model's tangent now; returns their number. */
static int check_tangent(KcModel *m, const char *what)
{
    KcSystem *s = &m->veh.sys;
    const int n = s->ndof;
    char msg[200];
    kc_sys_tangent(s, tangent, n);
    int values_needed = lu_blocks(tangent, n, n, &bl);
    int comp[MAXN], nc = flood_fill(tangent, n, comp), same = nc == bl.nblock;
    for (int k = 0; k < bl.nblock && same; k++)
        for (int i = bl.start[k]; i < bl.start[k + 1]; i++) same &= comp[bl.order[i]] == comp[bl.order[bl.start[k]]];
    snprintf(msg, sizeof msg, "%s: %d blocks, the flood fill's %d components", what, bl.nblock, nc);
    check(same, msg);
    int seen[MAXN] = {0}, perm = 1;
    for (int i = 0; i < n; i++) perm &= bl.order[i] >= 0 && bl.order[i] < n && !seen[bl.order[i]]++;
    snprintf(msg, sizeof msg, "%s: the blocks hold every unknown once", what);
    check(perm, msg);
    check(values_needed <= MAXN * MAXN, "values fit");
    check(lu_invert_blocks(tangent, n, lu_max_abs(tangent, n, n), &bl, values, scratch, ipiv) == -1, "blocks invert");
    double err = block_error(tangent, n);
    snprintf(msg, sizeof msg, "%s: block solve against the dense reference, relative error %.3g", what, err);
    check(err < 1e-9, msg);
    same_paths(tangent, n, what);
    return bl.nblock;
}

/* Each front corner (its arm and upright, with the multipliers of the joints on them) assumed a block of its own,
 * the rest another: the structure "corners couple only through the body" would give, which does not hold while
 * the bar and the rack couple the corners. Each assumed block is invertible (bushings hold every body), and the
 * solve with those inverses must be far from the reference. */
static void wrong_blocks(KcModel *m)
{
    KcSystem *s = &m->veh.sys;
    const int n = s->ndof;
    const int fl[2] = {body_named(s, "lca_FL"), body_named(s, "upright_FL")};
    const int fr[2] = {body_named(s, "lca_FR"), body_named(s, "upright_FR")};
    int side[MAXN], group_of_body[MAXN];
    for (int b = 0; b < s->nbody; b++) group_of_body[b] = 0;
    for (int k = 0; k < 2; k++) { group_of_body[fl[k]] = 1; group_of_body[fr[k]] = 2; }
    for (int i = 0; i < n; i++) {
        if (s->dof_body[i] >= 0) { side[i] = group_of_body[s->dof_body[i]]; continue; }
        const KcElement *e = &s->el[s->dof_coord[i]];
        side[i] = group_of_body[e->bi] ? group_of_body[e->bi] : (e->bj >= 0 ? group_of_body[e->bj] : 0);
    }
    kc_sys_tangent(s, tangent, n);
    int q = 0;
    bl.n = n;
    bl.nblock = 3;
    bl.start[0] = 0;
    for (int g = 0; g < 3; g++) {
        for (int i = 0; i < n; i++)
            if (side[i] == g) bl.order[q++] = i;
        bl.start[g + 1] = q;
    }
    int inv = lu_invert_blocks(tangent, n, lu_max_abs(tangent, n, n), &bl, values, scratch, ipiv);
    check(inv == -1, "the assumed per-corner blocks are invertible");
    double err = inv == -1 ? block_error(tangent, n) : 0.0;
    char msg[160];
    snprintf(msg, sizeof msg, "front corners assumed apart while coupled: relative error %.3g (expected > 1e-3)", err);
    check(err > 1e-3, msg);
}

static KcModel *settled(const char *resources, int kinematic, KcLog *log)
{
    KcModel *m = new_model();
    KcValues *v = start_values(m);
    v->boolean[VR_KINEMATIC] = kinematic;
    if (kc_model_initialize(&m, 0.0, resources, log, &test_memory) != KC_OK) {
        printf("FAILED: initialisation: %s\n", last);
        free(m);
        return NULL;
    }
    return m;
}

static void hold(KcModel *m, KcLog *log, double *t)
{
    KcValues *v = kc_model_values(m);
    v->boolean[VR_COORD_SYSTEM_SET] = 1;
    check(kc_model_do_step(m, *t += 0.01, log) == KC_OK, "set-up step");
    v->integer[VR_TABLE_Z_MODE] = v->integer[VR_TABLE_ROLL_MODE] = v->integer[VR_TABLE_PITCH_MODE] = 1;
    for (int k = 1; k <= 20; k++) {
        v->real[VR_TABLE_Z] = 0.001 * k;
        v->real[VR_HANDWHEEL_ANGLE] = 0.02 * k;
        check(kc_model_do_step(m, *t += 0.01, log) == KC_OK, "held step");
    }
}

static void vehicle(const char *resources, int kinematic)
{
    KcLog log = {emit, NULL};
    KcModel *m = settled(resources, kinematic, &log);
    if (!m) { failed++; return; }
    KcSystem *s = &m->veh.sys;
    check(s->dof_room <= MAXN, "the example vehicle fits the test's tables");
    KcValues *v = kc_model_values(m);
    char what[80];
    double t = 0.0;
    snprintf(what, sizeof what, "%s, table released", kinematic ? "kinematic" : "compliant");
    check(check_tangent(m, what) == 1, "a released table couples every unknown into one block");
    hold(m, &log, &t);
    snprintf(what, sizeof what, "%s, table held", kinematic ? "kinematic" : "compliant");
    int nb = check_tangent(m, what);
    int fl = block_of_body(s, body_named(s, "upright_FL")), fr = block_of_body(s, body_named(s, "upright_FR"));
    int rl = block_of_body(s, body_named(s, "trailing_arm_RL")), rr = block_of_body(s, body_named(s, "trailing_arm_RR"));
    check(nb == 2 && fl == fr && rl == rr && fl != rl, "table held: the front axle one block, the rear another");
    if (!kinematic) wrong_blocks(m);
    /* Without the bar's drop links the rack still joins the front corners. */
    v->boolean[VR_ARB_CONNECTED_F] = 0;
    check(kc_model_do_step(m, t += 0.01, &log) == KC_OK, "step with the drop links disconnected");
    snprintf(what, sizeof what, "%s, drop links off", kinematic ? "kinematic" : "compliant");
    check_tangent(m, what);
    fl = block_of_body(s, body_named(s, "upright_FL"));
    fr = block_of_body(s, body_named(s, "upright_FR"));
    check(fl == fr, "drop links off: the rack still couples the front corners");
    /* Without the tie rods too, each front corner is its own block. */
    v->boolean[VR_FL_TIE_ROD_CONNECTED] = v->boolean[VR_FR_TIE_ROD_CONNECTED] = 0;
    check(kc_model_do_step(m, t += 0.01, &log) == KC_OK, "step with the tie rods disconnected");
    snprintf(what, sizeof what, "%s, drop links and tie rods off", kinematic ? "kinematic" : "compliant");
    nb = check_tangent(m, what);
    fl = block_of_body(s, body_named(s, "upright_FL"));
    fr = block_of_body(s, body_named(s, "upright_FR"));
    check(fl != fr && fl == block_of_body(s, body_named(s, "lca_FL")) && nb > 2,
          "drop links and tie rods off: a block per front corner");
    free(m);
}

int main(int argc, char **argv)
{
    if (argc != 2) return 2;
    known_inverse();
    vehicle(argv[1], 0);
    vehicle(argv[1], 1);
    printf("blocks: %d checks, %d failed\n", checks, failed);
    return failed == 0 ? 0 : 1;
}
