/* spring.c -- axial and torsion springs. */
#include "spring.h"

#include <math.h>

#include "joint.h"
#include "linalg.h"

static double axial_tension(const KcElement *e, double L)
{
    switch (e->law) {
    case KC_LAW_BUMP: return -kc_stop_force(e->L0 - L, e->k, e->w);
    case KC_LAW_REBOUND: return kc_stop_force(L - e->L0, e->k, e->w);
    default: return e->k * (L - e->L0);
    }
}

void kc_spring_axial(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], int want_results)
{
    double xi[3], xj[3], d[3], F[3];
    kc_body_point(bi, e->ri, xi);
    kc_body_point(bj, e->rj, xj);
    v3_sub(d, xj, xi);
    double L = v3_norm(d);
    double T = axial_tension(e, L);
    if (L > 0.0) v3_scale(F, d, T / L); else v3_set(F, 0.0, 0.0, 0.0);
    kc_wrench_add(&w[0], bi->p, xi, F);
    v3_scale(F, F, -1.0);
    kc_wrench_add(&w[6], bj->p, xj, F);
    if (want_results) {
        e->force = T;
        e->length = L;
    }
}

void kc_spring_torsion(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], int want_results)
{
    double a[3], u[3], v[3], c[3], M[3];
    m3_mul_vec(a, bi->R, e->ai);
    m3_mul_vec(u, bi->R, e->ui);
    m3_mul_vec(v, bj->R, e->uj);
    v3_cross(c, u, v);
    double twist = atan2(v3_dot(a, c), v3_dot(u, v)); /* rotation of j relative to i about a */
    double tau = e->k * twist;
    v3_scale(M, a, tau);
    v3_axpy(&w[3], 1.0, M);
    v3_axpy(&w[9], -1.0, M);
    if (want_results) {
        e->force = tau;
        e->length = twist;
    }
}
