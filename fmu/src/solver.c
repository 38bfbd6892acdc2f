/* solver.c -- modified Newton on the equilibrium equations, warm-started with a predictor.
 *
 * The LU factors of the tangent are kept across communication points and refreshed only when the
 * residual stops contracting fast; on a smooth sweep one factorisation serves many points, which
 * is where the speed is. Ideal joints are exact constraints with multipliers, so a stale tangent
 * stays a good one: its error is the small change of the geometry since it was built. */
#include "solver.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "linalg.h"

static double max_abs(const double *r, int n, int *where)
{
    double m = 0.0;
    int w = 0;
    for (int i = 0; i < n; i++) {
        double a = fabs(r[i]);
        if (!(a <= m)) { m = a; w = i; } /* also catches NaN */
    }
    if (where) *where = w;
    return m;
}

/* Factor that scales dx so that no body coordinate moves more than 20 mm or 0.05 rad. */
static double step_limit(const KcSystem *s, const double *dx)
{
    double scale = 1.0;
    for (int i = 0; i < s->ndof; i++) {
        if (s->dof_body[i] < 0) continue;
        const KcBody *b = &s->body[s->dof_body[i]];
        int k = s->dof_coord[i];
        int is_rot = (b->kind == KC_BODY_FREE) ? (k >= 3) : (k >= 1);
        double cap = is_rot ? 0.05 : 0.02;
        double a = fabs(dx[i]);
        if (a * scale > cap) scale = cap / a;
    }
    return scale;
}

size_t kc_solver_used_values(const KcSolver *sv)
{
    /* Factors that are not valid are never read (a solve refactors first): their values need no copy. */
    size_t used = sv->lu_valid && sv->packed.used > 0 ? (size_t)sv->packed.used : 0;
    size_t room = sv->value_room > 0 ? (size_t)sv->value_room : 0;
    return used > room ? room : used;
}

void kc_solver_clear(KcSolver *sv)
{
    KcSolver t = *sv;
    memset(sv, 0, sizeof *sv);
    sv->room = t.room;
    sv->value_room = t.value_room;
    int *ints[] = {sv->piv = t.piv, sv->packed.lptr = t.packed.lptr, sv->packed.llen = t.packed.llen,
                   sv->packed.uptr = t.packed.uptr, sv->packed.ustart = t.packed.ustart,
                   sv->blocks.order = t.blocks.order, sv->blocks.vptr = t.blocks.vptr};
    double *reals[] = {sv->r = t.r, sv->dx = t.dx, sv->step_dx = t.step_dx, sv->prev_dx = t.prev_dx,
                       sv->prev2_dx = t.prev2_dx, sv->prev3_dx = t.prev3_dx, sv->corr = t.corr,
                       sv->packed.inv_diag = t.packed.inv_diag};
    sv->blocks.start = t.blocks.start;
    sv->packed.v = t.packed.v;
    const size_t room = sv->room > 0 ? (size_t)sv->room : 0;
    for (size_t k = 0; k < sizeof ints / sizeof ints[0]; k++)
        if (ints[k]) memset(ints[k], 0, sizeof(int) * room);
    for (size_t k = 0; k < sizeof reals / sizeof reals[0]; k++)
        if (reals[k]) memset(reals[k], 0, sizeof(double) * room);
    if (sv->blocks.start) memset(sv->blocks.start, 0, sizeof(int) * (room + 1));
}

void kc_solver_invalidate(KcSolver *sv)
{
    sv->lu_valid = 0;
    sv->have_prev = 0;
    sv->predicted = 0;
    memset(sv->corr, 0, sizeof(double) * (size_t)sv->room);
}

void kc_solver_forget_motion(KcSolver *sv)
{
    sv->have_prev = 0;
    memset(sv->corr, 0, sizeof(double) * (size_t)sv->room);
}

/* Whether a stale tangent that just took the residual from rn to rn_new (< rn) would still need more than
 * KC_STALE_STEPS_LEFT iterations to reach tol at that rate. Asked of a tangent built in the same solve:
 * its contraction can stay just below the refresh threshold yet be poor (built far from the answer of a
 * jump in the inputs, where the steering assist's curve bends: 0.15 a step), and the steps that follow
 * would reuse it at that rate; a tangent refreshed now, near the answer, converges at once here and
 * serves them too. (A tangent kept from earlier steps is not asked: on smooth sweeps it serves on, and
 * refreshing it on the first iterations of a step made the kinematic bounce iterate more, not less.) */
#define KC_STALE_STEPS_LEFT 3.0
static int slow(double rn, double rn_new, double tol)
{
    if (!(rn_new > tol && rn_new < rn)) return 0;
    /* steps left = log(tol / rn_new) / log(rn_new / rn), both logs negative */
    return log(tol / rn_new) < KC_STALE_STEPS_LEFT * log(rn_new / rn);
}

/* The smoothed prediction of the next increment from the last three, d1 (latest), d2, d3: 0.4 times the quadratic
 * through the last three corrected states (2 d1 - d2, the second order) plus 0.6 times the least-squares quadratic
 * through the last four (1.25 d1 + 0.5 d2 - 0.75 d3). Both are exact for a quadratic motion, and so is the blend
 * (1.55 + -0.1 + -0.45 = 1, and 1.55 * 3 - 0.1 * 2 - 0.45 * 1 = 4 continues increments 1, 2, 3). What it is for:
 * the corrected states carry the error of a correction by a kept (stale) tangent, of the order of the tolerance,
 * and the exact quadratic passes it on amplified (the states' weights 3, -3, 1: a gain of 4.4), so that on a
 * smooth sweep every few steps start just above the tolerance and need an iteration; the blend's gain is 3.1
 * (weights 2.55, -1.65, -0.35, 0.45) for a cubic truncation error 1.45 times the exact quadratic's. Over the three
 * standard 45 s sweeps of the compliant car (bounce, roll, steer: fmu/tests/step_driver.c) the iterations fell from
 * 824, 873, 822 to 307, 235, 603 with it among the candidates (least-squares weight 0.5: 332, 275, 597; 1: 131,
 * 109, 1296, where the steering sweep's curvature makes the pure least-squares prediction lag). */
#define KC_SMOOTH_D1 1.55
#define KC_SMOOTH_D2 (-0.1)
#define KC_SMOOTH_D3 (-0.45)

/* Takes this solve's increment d = step_dx + c - corr (c: the correction in dx when have_c, else 0) as the latest
 * of the predictor's (prev_dx, shifting the older ones) and the correction as corr, and sums how well each
 * prediction would have foreseen d: e[0] the second order, e[1] the third, e[2] the smoothed one. The sums run in
 * two lanes, the even and the odd unknowns, added at the end: two at a time with SSE2 where it is there, else the
 * same operations one at a time (the same bits either way, no fused multiply-add); a loop of every step. */
static void record_increment(KcSolver *sv, int n, int have_c, double e[3])
{
    double lane[3][2] = {{0.0, 0.0}, {0.0, 0.0}, {0.0, 0.0}};
    /* The vectors' addresses once (the SSE2 stores may alias anything, the solver's pointers too). */
    const double *const dx = sv->dx, *const step_dx = sv->step_dx;
    double *const corr = sv->corr, *const prev_dx = sv->prev_dx, *const prev2_dx = sv->prev2_dx;
    double *const prev3_dx = sv->prev3_dx;
    int i = 0;
#if defined(__SSE2__)
    const __m128d keep = have_c ? _mm_castsi128_pd(_mm_set1_epi32(-1)) : _mm_setzero_pd(), two = _mm_set1_pd(2.0);
    const __m128d k1 = _mm_set1_pd(KC_SMOOTH_D1), k2 = _mm_set1_pd(KC_SMOOTH_D2), k3 = _mm_set1_pd(KC_SMOOTH_D3);
    __m128d s2 = _mm_setzero_pd(), s3 = _mm_setzero_pd(), ss = _mm_setzero_pd();
    for (; i + 2 <= n; i += 2) {
        __m128d c = _mm_and_pd(keep, _mm_loadu_pd(&dx[i]));
        __m128d d = _mm_sub_pd(_mm_add_pd(_mm_loadu_pd(&step_dx[i]), c), _mm_loadu_pd(&corr[i]));
        __m128d d1 = _mm_loadu_pd(&prev_dx[i]), d2 = _mm_loadu_pd(&prev2_dx[i]), d3 = _mm_loadu_pd(&prev3_dx[i]);
        __m128d p2 = _mm_add_pd(_mm_sub_pd(d, _mm_mul_pd(two, d1)), d2);
        __m128d p3 = _mm_sub_pd(p2, _mm_add_pd(_mm_sub_pd(d1, _mm_mul_pd(two, d2)), d3));
        __m128d ps = _mm_sub_pd(d, _mm_add_pd(_mm_add_pd(_mm_mul_pd(k1, d1), _mm_mul_pd(k2, d2)), _mm_mul_pd(k3, d3)));
        s2 = _mm_add_pd(s2, _mm_mul_pd(p2, p2));
        s3 = _mm_add_pd(s3, _mm_mul_pd(p3, p3));
        ss = _mm_add_pd(ss, _mm_mul_pd(ps, ps));
        _mm_storeu_pd(&prev3_dx[i], d2);
        _mm_storeu_pd(&prev2_dx[i], d1);
        _mm_storeu_pd(&prev_dx[i], d);
        _mm_storeu_pd(&corr[i], c);
    }
    _mm_storeu_pd(lane[0], s2);
    _mm_storeu_pd(lane[1], s3);
    _mm_storeu_pd(lane[2], ss);
#endif
    for (; i < n; i++) {
        double c = have_c ? dx[i] : 0.0;
        double d = step_dx[i] + c - corr[i];
        double p2 = d - 2.0 * prev_dx[i] + prev2_dx[i];
        double p3 = p2 - (prev_dx[i] - 2.0 * prev2_dx[i] + prev3_dx[i]);
        double ps = d - (KC_SMOOTH_D1 * prev_dx[i] + KC_SMOOTH_D2 * prev2_dx[i] + KC_SMOOTH_D3 * prev3_dx[i]);
        lane[0][i & 1] += p2 * p2;
        lane[1][i & 1] += p3 * p3;
        lane[2][i & 1] += ps * ps;
        prev3_dx[i] = prev2_dx[i];
        prev2_dx[i] = prev_dx[i];
        prev_dx[i] = d;
        corr[i] = c;
    }
    for (int k = 0; k < 3; k++) e[k] = lane[k][0] + lane[k][1];
}

/* Element contributing most to unknown i (for the failure message). */
static int worst_element(KcSystem *s, int i)
{
    if (s->dof_body[i] < 0) return s->dof_coord[i];
    int best = -1;
    double bestv = -1.0, w[12], g[5];
    int b = s->dof_body[i], k = s->dof_coord[i];
    for (int e = 0; e < s->nel; e++) {
        KcElement *el = &s->el[e];
        int side = (el->bi == b) ? 0 : (el->bj == b ? 1 : -1);
        if (side < 0) continue;
        double gf[6];
        kc_element_eval(el, s, w, g, 0);
        kc_body_genforce(&s->body[b], &w[6 * side], &w[6 * side + 3], gf);
        if (fabs(gf[k]) > bestv) { bestv = fabs(gf[k]); best = e; }
    }
    return best;
}

static void describe(KcSystem *s, int i, double value, const char *what, char *msg, size_t msglen)
{
    char name[96];
    kc_sys_dof_name(s, i, name, sizeof name);
    int e = worst_element(s, i);
    snprintf(msg, msglen, "%s: worst residual %.4g at %s (largest contribution from element '%s')", what, value,
             name, e >= 0 ? s->el[e].name : "none");
}

/* The tangent's decoupled blocks (lu_blocks: the pattern its elements give it, e.g. the front axle apart
 * from the rear when the table is held) are inverted when that pays: a solve with the inverses takes
 * about 2.3 instructions per value in independent rows, one with the packed factors about 6.6 per entry
 * in two chains of dependent sweeps (callgrind, the compliant example). They pay when they hold at most
 * twice the factors' entries and cost at most KC_INVERSE_WORK_MAX multiply-adds to build (a refresh then
 * costs at most about twice as much; the kinematic vehicle's 90-unknown front axle, or a released table
 * coupling everything, keep the factors). blocks_fit groups the unknowns and says whether the second
 * holds (and the scratch has room); the first is known once the factors are packed (build_inverse). */
#define KC_INVERSE_WORK_MAX 250000.0
static int blocks_fit(const double *a, int n, KcBlockInverse *bl)
{
    bl->nblock = 0;
    /* (the scratch holds the tangent, its copy and the largest block's factors: model_storage.c sizes it so) */
    (void)lu_blocks(a, n, n, bl);
    double work = 0.0;
    for (int k = 0; k < bl->nblock; k++) {
        double len = bl->start[k + 1] - bl->start[k];
        work += len * len * len;
    }
    if (work > KC_INVERSE_WORK_MAX) { bl->nblock = 0; return 0; }
    return 1;
}

/* The block inverses after the packed factors (their values follow the factors' in packed.v), from the
 * copy of the tangent in the scratch, when they pay. */
static void build_inverse(KcSolver *sv, KcSolverWork *work, int n, double scale, int fit)
{
    KcPackedLU *pk = &sv->packed;
    int values = 0;
    for (int k = 0; k < sv->blocks.nblock; k++) {
        int len = sv->blocks.start[k + 1] - sv->blocks.start[k];
        values += len * lu_block_stride(len);
    }
    if (!fit || values > 2 * pk->used || pk->used + values > sv->value_room) { sv->blocks.nblock = 0; return; }
    const double *copy = &work->lu[n * n];
    if (lu_invert_blocks(copy, n, scale, &sv->blocks, &pk->v[pk->used], &work->lu[2 * n * n], work->ipiv) >= 0) {
        sv->blocks.nblock = 0; /* a pivot the whole matrix passed (it has the same ones): the factors serve */
        return;
    }
    for (int k = 0; k < sv->blocks.nblock; k++) sv->blocks.vptr[k] += pk->used;
    pk->used += values;
}

/* b <- A^-1 b with the block inverses when built, else the packed factors. */
static void solve(const KcSolver *sv, double *b)
{
    if (sv->blocks.nblock > 0) lu_solve_blocks(&sv->blocks, sv->packed.v, b);
    else lu_solve_packed(&sv->packed, sv->piv, b);
}

int kc_solve(KcSystem *s, KcSolver *sv, KcSolverWork *work, const KcSolverOptions *opt, const KcSysSnapshot *restore_to, char *msg,
             size_t msglen)
{
    const int n = s->ndof;
    KcSysSnapshot *own = &work->own, *before = &work->before;
    const KcSysSnapshot *start = restore_to;
    if (!start) { kc_sys_snapshot(s, own); start = own; }
    if (sv->n != n) { sv->n = n; kc_solver_invalidate(sv); }
    if (!sv->predicted) for (int i = 0; i < n; i++) sv->step_dx[i] = 0.0;
    sv->predicted = 0;
    sv->solves++;

    kc_sys_residual(s, sv->r);
    int worst;
    double rn = max_abs(sv->r, n, &worst);
    /* A residual cannot be driven below its round-off, at most that of a coordinate of 1 m known to
     * one unit of round-off in the stiffest entry of the tangent (sv->round_off): a tolerance set
     * below it is met where Newton stops making progress below that level. */
    const double tol = opt->tol;
    int it = 0, fresh = 0, refreshed = 0, converged = rn <= tol;
    while (!converged) {
        if (it >= opt->max_iterations || !isfinite(rn)) {
            char what[96];
            snprintf(what, sizeof what, "no equilibrium after %d iterations", it);
            describe(s, worst, rn, what, msg, msglen);
            kc_sys_restore(s, start);
            sv->lu_valid = 0;
            return 1;
        }
        if (!sv->lu_valid) {
            double *lu = work->lu;
            kc_sys_tangent(s, lu, n); /* packed n x n: rows n apart */
            double scale = lu_max_abs(lu, n, n); /* one pass serves the round-off bound and the pivot test */
            sv->round_off = DBL_EPSILON * scale * 1.0 /* m */;
            int fit = blocks_fit(lu, n, &sv->blocks);
            if (fit) memcpy(&lu[n * n], lu, sizeof(double) * (size_t)n * (size_t)n); /* the factors overwrite it */
            int sing = lu_factor_scaled(lu, n, n, sv->piv, scale);
            sv->factorisations++;
            if (sing >= 0) {
                describe(s, sing, 0.0, "singular equilibrium equations (the linkage is not determinate)",
                         msg, msglen);
                kc_sys_restore(s, start);
                return -1;
            }
            lu_pack(lu, n, n, &sv->packed);
            build_inverse(sv, work, n, scale, fit);
            sv->lu_valid = 1;
            fresh = refreshed = 1;
        }
        for (int i = 0; i < n; i++) sv->dx[i] = -sv->r[i];
        solve(sv, sv->dx);
        if (fresh) kc_sys_snapshot(s, before); /* only a fresh step may backtrack; a stale one undoes by -dx */
        double lam = step_limit(s, sv->dx);
        kc_sys_apply(s, sv->dx, lam);
        it++;
        /* Every step is followed by a residual evaluation: a step is accepted only on a residual
         * measured at its final iterate, which is also what solver.residual reports. */
        kc_sys_residual(s, sv->r);
        double rn_new = max_abs(sv->r, n, &worst);
        int stalled = !(rn_new < opt->contraction * rn);
        if (fresh) {
            /* A full Newton step from a fresh tangent is taken even if |r| grows (a large rotation
             * leaves second-order joint residuals that the next step removes); only a non-finite
             * residual makes it back off. */
            while (!isfinite(rn_new) && lam > 1e-6) {
                kc_sys_restore(s, before);
                lam *= 0.25;
                kc_sys_apply(s, sv->dx, lam);
                kc_sys_residual(s, sv->r);
                rn_new = max_abs(sv->r, n, &worst);
            }
            /* Far from equilibrium (a settle from the design position) a full step can overshoot a
             * soft mode and cycle: from the second fresh step of a solve on, backtrack while the
             * residual grows. */
            if (it > 2) {
                int tries = 0;
                while (!(rn_new < rn) && tries < 6) {
                    kc_sys_restore(s, before);
                    lam *= 0.5;
                    kc_sys_apply(s, sv->dx, lam);
                    kc_sys_residual(s, sv->r);
                    rn_new = max_abs(sv->r, n, &worst);
                    tries++;
                }
            }
            fresh = 0;
            stalled = !(rn_new < opt->contraction * rn);
        } else if ((stalled || (refreshed && slow(rn, rn_new, tol))) && !(rn_new <= fmax(tol, sv->round_off))) {
            /* The stale tangent contracts too slowly: refresh it; undo the step if it made things worse.
             * (A poor ratio between residuals at round-off level is round-off, not a stale tangent.) */
            sv->lu_valid = 0;
            if (!(rn_new < rn)) {
                kc_sys_apply(s, sv->dx, -lam);
                kc_sys_residual(s, sv->r);
                rn_new = max_abs(sv->r, n, &worst);
                lam = 0.0;
            }
        }
        for (int i = 0; i < n; i++) sv->step_dx[i] += lam * sv->dx[i];
        rn = rn_new;
        converged = rn <= tol || (stalled && rn <= sv->round_off);
    }
    sv->iterations = it;
    sv->residual = rn;
    sv->total_iterations += it;
    /* The accepted state stays the one measured; one more solve with the factors at hand gives the
     * Newton correction of its remaining residual, which the next predictor adds: the increments it
     * extrapolates are then those of the corrected states, whose error is about the contraction
     * times smaller, so the next step more often starts within the tolerance and needs no iteration. */
    for (int i = 0; i < n; i++) sv->dx[i] = -sv->r[i];
    if (sv->lu_valid) solve(sv, sv->dx);
    double e[3];
    record_increment(sv, n, sv->lu_valid, e);
    double e2 = e[0], e3 = e[1], es = e[2];
    /* Third order pays on smooth compliant sweeps (its truncation error is h times smaller); where the
     * increments carry more noise than curvature it amplifies the noise instead, and the smoothed prediction
     * amplifies it least: take the one that foresaw the last increment best. */
    sv->order = sv->have_prev >= 3 && e3 < e2 ? 3 : 2;
    if (sv->have_prev >= 3 && es < (sv->order == 3 ? e3 : e2)) sv->order = KC_PREDICT_SMOOTH;
    sv->have_prev = sv->have_prev < 3 ? sv->have_prev + 1 : 3;
    return 0;
}

void kc_solver_predict(KcSystem *s, KcSolver *sv, double scale)
{
    if (!sv->have_prev || sv->n != s->ndof) return;
    /* From the corrected last state x + c: second order when two increments are known,
     * q d1 + q (q + 1) / 2 (d1 - d2) with q the step ratio, third order (+ d1 - 2 d2 + d3) or the smoothed
     * prediction (KC_SMOOTH_D1..3) when that foresaw the last increment best and the steps are equal;
     * smooth sweeps then start Newton within the tolerance of the answer. */
    double c2 = sv->have_prev >= 2 ? 0.5 * scale * (scale + 1.0) : 0.0;
    int equal = fabs(scale - 1.0) < 1e-9;
    double c3 = sv->order == 3 && equal ? 1.0 : 0.0; /* equal steps only */
    if (sv->order == KC_PREDICT_SMOOTH && equal && sv->have_prev >= 3)
        for (int i = 0; i < sv->n; i++)
            sv->step_dx[i] = sv->corr[i] + KC_SMOOTH_D1 * sv->prev_dx[i] + KC_SMOOTH_D2 * sv->prev2_dx[i]
                             + KC_SMOOTH_D3 * sv->prev3_dx[i];
    else
        for (int i = 0; i < sv->n; i++)
            sv->step_dx[i] = sv->corr[i] + scale * sv->prev_dx[i] + c2 * (sv->prev_dx[i] - sv->prev2_dx[i])
                             + c3 * (sv->prev_dx[i] - 2.0 * sv->prev2_dx[i] + sv->prev3_dx[i]);
    kc_sys_apply(s, sv->step_dx, 1.0);
    /* The predicted move is part of this step's motion, so the next prediction includes it. */
    sv->predicted = 1;
}
