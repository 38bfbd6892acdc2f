/* solver.c -- modified Newton on the equilibrium equations, warm-started with a predictor.
 *
 * The LU factors of the tangent are kept across communication points and refreshed only when the
 * residual stops contracting fast; on a smooth sweep one factorisation serves many points, which
 * is where the speed is. Ideal joints are exact constraints with multipliers, so a stale tangent
 * stays a good one: its error is the small change of the geometry since it was built. */
#include "solver.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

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

static double max_body_step(const KcSystem *s, const double *dx)
{
    double m = 0.0;
    for (int i = 0; i < s->ndof; i++)
        if (s->dof_body[i] >= 0 && fabs(dx[i]) > m) m = fabs(dx[i]);
    return m;
}

void kc_solver_invalidate(KcSolver *sv)
{
    sv->lu_valid = 0;
    sv->have_prev = 0;
    sv->predicted = 0;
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

int kc_solve(KcSystem *s, KcSolver *sv, const KcSolverOptions *opt, const KcSysSnapshot *restore_to, char *msg,
             size_t msglen)
{
    const int n = s->ndof;
    KcSysSnapshot own, before;
    const KcSysSnapshot *start = restore_to;
    if (!start) { kc_sys_snapshot(s, &own); start = &own; }
    if (sv->n != n) { sv->n = n; kc_solver_invalidate(sv); }
    if (!sv->predicted) for (int i = 0; i < n; i++) sv->step_dx[i] = 0.0;
    sv->predicted = 0;
    sv->solves++;

    kc_sys_residual(s, sv->r);
    int worst;
    double rn = max_abs(sv->r, n, &worst);
    int it = 0, fresh = 0, converged = rn <= opt->tol;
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
            kc_sys_tangent(s, sv->lu, KC_MAX_DOF);
            int sing = lu_factor(sv->lu, n, KC_MAX_DOF, sv->piv);
            sv->factorisations++;
            if (sing >= 0) {
                describe(s, sing, 0.0, "singular equilibrium equations (the linkage is not determinate)",
                         msg, msglen);
                kc_sys_restore(s, start);
                return -1;
            }
            lu_pack(sv->lu, n, KC_MAX_DOF, &sv->packed);
            sv->lu_valid = 1;
            fresh = 1;
        }
        for (int i = 0; i < n; i++) sv->dx[i] = -sv->r[i];
        lu_solve_packed(&sv->packed, sv->piv, sv->dx);
        if (fresh) kc_sys_snapshot(s, &before); /* only a fresh step may backtrack; a stale one undoes by -dx */
        double lam = step_limit(s, sv->dx);
        kc_sys_apply(s, sv->dx, lam);
        it++;
        int small = max_body_step(s, sv->dx) <= opt->step_tol;
        /* The residual after a step from factors measured to contract by rho is about rho times the
         * one before: far enough below the tolerance, it need not be evaluated (every 16th solve still
         * checks, which keeps rho current). */
        int predicted_ok = sv->rho * rn < 0.1 * opt->tol && (sv->solves & 15) != 0;
        if (lam == 1.0 && sv->contraction_ok && (small || predicted_ok)) {
            for (int i = 0; i < n; i++) sv->step_dx[i] += sv->dx[i];
            rn = small ? 0.0 : sv->rho * rn;
            converged = 1;
            break;
        }
        kc_sys_residual(s, sv->r);
        double rn_new = max_abs(sv->r, n, &worst);
        if (fresh) {
            /* A full Newton step from a fresh tangent is taken even if |r| grows (a large rotation
             * leaves second-order joint residuals that the next step removes); only a non-finite
             * residual makes it back off. */
            while (!isfinite(rn_new) && lam > 1e-6) {
                kc_sys_restore(s, &before);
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
                    kc_sys_restore(s, &before);
                    lam *= 0.5;
                    kc_sys_apply(s, sv->dx, lam);
                    kc_sys_residual(s, sv->r);
                    rn_new = max_abs(sv->r, n, &worst);
                    tries++;
                }
            }
            fresh = 0;
            sv->contraction_ok = 0;
            sv->rho = 1.0;
        } else if (rn_new < opt->contraction * rn) {
            sv->contraction_ok = 1;
            sv->rho = rn > 0.0 ? rn_new / rn : 1.0;
        } else if (rn_new <= opt->tol) {
            /* Converged: a poor ratio between residuals this small is round-off, not a stale tangent. */
        } else {
            /* The stale tangent contracts too slowly: refresh it; undo the step if it made things worse. */
            sv->lu_valid = 0;
            sv->contraction_ok = 0;
            sv->rho = 1.0;
            if (!(rn_new < rn)) {
                kc_sys_apply(s, sv->dx, -lam);
                kc_sys_residual(s, sv->r);
                rn_new = max_abs(sv->r, n, &worst);
                lam = 0.0;
            }
        }
        for (int i = 0; i < n; i++) sv->step_dx[i] += lam * sv->dx[i];
        rn = rn_new;
        converged = rn <= opt->tol;
    }
    sv->iterations = it;
    sv->residual = rn;
    sv->total_iterations += it;
    memcpy(sv->prev2_dx, sv->prev_dx, sizeof(double) * (size_t)n);
    memcpy(sv->prev_dx, sv->step_dx, sizeof(double) * (size_t)n);
    sv->have_prev = sv->have_prev < 2 ? sv->have_prev + 1 : 2;
    return 0;
}

void kc_solver_predict(KcSystem *s, KcSolver *sv, double scale)
{
    if (!sv->have_prev || sv->n != s->ndof) return;
    /* Second order when two increments are known: x + q d1 + q (q + 1) / 2 (d1 - d2), q the step
     * ratio; smooth sweeps then start Newton within round-off of the answer. */
    double c2 = sv->have_prev >= 2 ? 0.5 * scale * (scale + 1.0) : 0.0;
    for (int i = 0; i < sv->n; i++) sv->step_dx[i] = scale * sv->prev_dx[i] + c2 * (sv->prev_dx[i] - sv->prev2_dx[i]);
    kc_sys_apply(s, sv->step_dx, 1.0);
    /* The predicted move is part of this step's motion, so the next prediction includes it. */
    sv->predicted = 1;
}
