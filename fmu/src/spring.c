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
    double xi[3], xj[3], d[3], F[3], local[3];
    v3_add(local, e->ri, e->off); /* off: the rack travel moves a tie rod's inner joint */
    kc_body_point(bi, local, xi);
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
