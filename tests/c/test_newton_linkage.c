/* test_newton_linkage.c -- the equilibrium solver (system.c, solver.c) on a four-bar linkage whose
 * answer is known in closed form.
 *
 * Crank-rocker in the x-z plane (Grashof: 0.1 + 0.3 <= 0.2 + 0.25): ground pivots O2 = (0, 0, 0) and
 * O4 = (0.3, 0, 0); the crank (0.1 m) is turned by hand, so its tip A(phi) = 0.1 (cos phi, 0, sin phi)
 * is a ground point; the coupler (0.25 m) is an ideal distance joint from A to the rocker's tip B;
 * the rocker (0.2 m) is a free body on an ideal revolute about y at O4, with a 100 N load down at B.
 * Closed form: B on both circles |B - O4| = 0.2, |B - A| = 0.25 gives the rocker angle
 * psi = alpha - acos(K / |D|) with D = O4 - A, alpha = atan2(D_z, D_x), K = (c^2 - |D|^2 - r^2) / (2 r)
 * (the branch the linkage is assembled in); the coupler force from the moment balance of the rocker
 * about O4, and the pivot force from its force balance.
 *
 * The crank turns a full revolution in 5 degree steps, each solved by kc_solve from the previous
 * equilibrium: once with the FMU's modified Newton (factors kept while they contract the residual
 * fivefold an iteration), once with fresh factors every iteration (full Newton, which must then
 * converge in a few iterations); and one 60 degree jump from the design. Checked at each: the rocker angle and the tip to 1e-10, the coupler and pivot forces to
 * 1e-7 N, the solver's reported residual equal to a fresh residual evaluation and below the tolerance.
 * Then the coupler removed and the load moved to the pivot: the rocker is free about y, and the solve
 * reports a singular tangent at the rocker's rotation. Prints "linkage: N checks, 0 failed". */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "linalg.h"
#include "model_storage.h"
#include "solver.h"
#include "system.h"

static int checks, failed;

static void check(int ok, const char *what, double got)
{
    checks++;
    if (!ok) {
        failed++;
        printf("FAILED: %s (got %.6g)\n", what, got);
    }
}

static const double O4[3] = {0.3, 0.0, 0.0};
static const double CRANK = 0.1, COUPLER = 0.25, ROCKER = 0.2, LOAD = 100.0;

static void crank_tip(double phi, double a[3]) { v3_set(a, CRANK * cos(phi), 0.0, CRANK * sin(phi)); }

/* Rocker angle (from +x, in the x-z plane) of the assembled branch for crank angle phi. */
static double rocker_angle(double phi)
{
    double a[3], d[3];
    crank_tip(phi, a);
    v3_sub(d, O4, a);
    double dd = sqrt(d[0] * d[0] + d[2] * d[2]);
    double k = (COUPLER * COUPLER - dd * dd - ROCKER * ROCKER) / (2.0 * ROCKER);
    return atan2(d[2], d[0]) - acos(k / dd);
}

typedef struct Linkage {
    KcSystem sys;
    KcSolver solver;
    KcSolverWork work;
    void *block; /* the storage of sys, solver and work (model_storage.h) */
    int rocker, coupler, pivot;
    double tip_local[3];
} Linkage;

static const KcMemory memory = {calloc, free};

static void build(Linkage *L, double phi0, int with_coupler)
{
    free(L->block);
    memset(L, 0, sizeof *L);
    KcSystem *s = &L->sys;
    s->grow = &memory; /* assembled into growing tables, then moved into storage sized from them */
    const double origin[3] = {0.0, 0.0, 0.0};
    int ground = kc_sys_add_body(s, "ground", KC_BODY_FIXED, origin);
    L->rocker = kc_sys_add_body(s, "rocker", KC_BODY_FREE, O4);
    double psi = rocker_angle(phi0);
    v3_set(L->tip_local, ROCKER * cos(psi), 0.0, ROCKER * sin(psi)); /* body axes = world at design */
    KcElement e;
    memset(&e, 0, sizeof e);
    snprintf(e.name, sizeof e.name, "rocker_pivot");
    e.kind = KC_EL_REVOLUTE;
    e.bi = ground;
    e.bj = L->rocker;
    v3_copy(e.ri, O4);
    v3_set(e.ai, 0.0, 1.0, 0.0);
    v3_set(e.e1, 1.0, 0.0, 0.0);
    v3_set(e.e2, 0.0, 0.0, 1.0);
    L->pivot = kc_sys_add_element(s, &e);
    L->coupler = -1;
    if (with_coupler) {
        memset(&e, 0, sizeof e);
        snprintf(e.name, sizeof e.name, "coupler");
        e.kind = KC_EL_DISTANCE;
        e.bi = ground;
        e.bj = L->rocker;
        crank_tip(phi0, e.ri);
        v3_copy(e.rj, L->tip_local);
        e.L0 = COUPLER;
        L->coupler = kc_sys_add_element(s, &e);
    }
    memset(&e, 0, sizeof e);
    snprintf(e.name, sizeof e.name, "load");
    e.kind = KC_EL_POINTLOAD;
    e.bi = L->rocker;
    e.bj = -1;
    if (with_coupler) v3_copy(e.ri, L->tip_local); /* else at the pivot: no moment about it, however it turns */
    v3_set(e.ai, 0.0, 0.0, -LOAD);
    kc_sys_add_element(s, &e);
    s->fd_step = 1e-7;
    char msg[200];
    L->block = kc_storage_create(s, &L->solver, &L->work, -1, &memory, msg, sizeof msg);
    if (!L->block) { printf("storage: %s\n", msg); exit(2); }
    if (kc_sys_number_dofs(s, -1, 0) != 0) { printf("numbering failed\n"); exit(2); }
}

static void check_at(Linkage *L, double phi, const char *when)
{
    char what[160];
    KcSystem *s = &L->sys;
    const KcBody *b = &s->body[L->rocker];
    double tip[3], a[3], rel[3], dba[3];
    kc_body_point(b, L->tip_local, tip);
    crank_tip(phi, a);
    double psi = rocker_angle(phi);
    double expect_tip[3] = {O4[0] + ROCKER * cos(psi), 0.0, O4[2] + ROCKER * sin(psi)};
    double tip_err = v3_dist(tip, expect_tip);
    snprintf(what, sizeof what, "%s: rocker tip on the closed form", when);
    check(tip_err < 1e-10, what, tip_err);
    /* Coupler force on the rocker: lambda (B - A) / c (distance joint); the rocker's moment balance
     * about O4 (y component): ((B - O4) x (lambda (B - A) / c + F))_y = 0. */
    v3_sub(rel, expect_tip, O4);
    v3_sub(dba, expect_tip, a);
    double F[3] = {0.0, 0.0, -LOAD}, m_load[3], m_unit[3];
    v3_cross(m_load, rel, F);
    v3_cross(m_unit, rel, dba);
    double lambda = -COUPLER * m_load[1] / m_unit[1];
    double got = s->el[L->coupler].lambda[0];
    snprintf(what, sizeof what, "%s: coupler force on the closed form", when);
    check(fabs(got - lambda) < 1e-7, what, got - lambda);
    /* Pivot: the revolute's force on the rocker balances coupler and load. */
    double pivot_expect[3], pivot_err = 0.0;
    for (int k = 0; k < 3; k++) {
        pivot_expect[k] = -(lambda * dba[k] / COUPLER + F[k]);
        pivot_err = fmax(pivot_err, fabs(s->el[L->pivot].lambda[k] - pivot_expect[k]));
    }
    snprintf(what, sizeof what, "%s: pivot force balances coupler and load", when);
    check(pivot_err < 1e-7, what, pivot_err);
    /* The reported residual is the one at this state, and within the tolerance. */
    double r[16], rn = 0.0; /* a linkage of 6 coordinates and 6 multipliers */
    kc_sys_residual(s, r);
    for (int i = 0; i < s->ndof; i++) rn = fmax(rn, fabs(r[i]));
    snprintf(what, sizeof what, "%s: reported residual is the measured one", when);
    check(L->solver.residual == rn, what, L->solver.residual - rn);
    snprintf(what, sizeof what, "%s: residual within the tolerance", when);
    check(rn <= 1e-8, what, rn);
}

static int solve_at(Linkage *L, double phi, double contraction, char *msg, size_t len)
{
    const KcSolverOptions opt = {1e-8, 50, contraction};
    crank_tip(phi, L->sys.el[L->coupler].ri);
    return kc_solve(&L->sys, &L->solver, &L->work, &opt, NULL, msg, len);
}

/* A full crank revolution in 5 degree steps; returns the most iterations a step took. */
static int revolution(Linkage *L, double phi0, double contraction, const char *how)
{
    char msg[512], what[128];
    int most = 0;
    for (int k = 1; k <= 72; k++) {
        double phi = phi0 + k * (2.0 * KC_PI / 72.0);
        int rc = solve_at(L, phi, contraction, msg, sizeof msg);
        snprintf(what, sizeof what, "%s, crank at %.0f deg: solved", how, phi * 180.0 / KC_PI);
        check(rc == 0, what, rc);
        if (rc != 0) { printf("  %s\n", msg); return 1000; }
        check_at(L, phi, what);
        if (L->solver.iterations > most) most = L->solver.iterations;
    }
    return most;
}

int main(void)
{
    static Linkage L;
    char msg[512];
    const double phi0 = 1.0;
    build(&L, phi0, 1);
    int rc = solve_at(&L, phi0, 0.2, msg, sizeof msg);
    check(rc == 0, "design pose: loaded equilibrium found", rc);
    check_at(&L, phi0, "design pose");
    /* As in the FMU: factors kept while each iteration contracts the residual 5 times. */
    int most = revolution(&L, phi0, 0.2, "modified Newton");
    check(most <= 20, "modified Newton: at most 20 iterations a step", most);
    /* Fresh factors at every iteration (a contraction no step achieves): Newton's quadratic
     * convergence takes a 5 degree step in a few iterations. */
    build(&L, phi0, 1);
    most = revolution(&L, phi0, 1e-30, "full Newton");
    check(most <= 4, "full Newton: at most 4 iterations a 5 degree step", most);
    /* A 60 degree jump from the design pose, with fresh factors. */
    build(&L, phi0, 1);
    rc = solve_at(&L, phi0 + KC_PI / 3.0, 0.2, msg, sizeof msg);
    check(rc == 0, "60 degree jump: solved", rc);
    if (rc == 0) check_at(&L, phi0 + KC_PI / 3.0, "60 degree jump");
    /* Without the coupler, and the load at the pivot, nothing holds the rocker's turn about y: the
     * tangent is singular there, and the message names that unknown. */
    build(&L, phi0, 0);
    const KcSolverOptions opt = {1e-8, 50, 0.2};
    rc = kc_solve(&L.sys, &L.solver, &L.work, &opt, NULL, msg, sizeof msg);
    check(rc < 0, "no coupler: singular tangent reported", rc);
    check(strstr(msg, "singular") != NULL && strstr(msg, "rocker moment y") != NULL,
          "no coupler: the message names the rocker's rotation about y", 0);
    if (rc >= 0 || !strstr(msg, "rocker moment y")) printf("  message: %s\n", msg);
    free(L.block);
    printf("linkage: %d checks, %d failed\n", checks, failed);
    return failed == 0 ? 0 : 1;
}
