/* spring.c -- axial and torsion springs. */
#include "spring.h"

#include <math.h>

#include "element_common.h"
#include "linalg.h"

static double stop_tension(const KcElement *e, double L)
{
    double t = 0.0;
    if (e->bump.rate > 0.0) t -= kc_stop_force(e->bump.length - L, e->bump.rate, e->bump.onset);
    if (e->rebound.rate > 0.0) t += kc_stop_force(L - e->rebound.length, e->rebound.rate, e->rebound.onset);
    return t;
}

void kc_spring_axial(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], int want_results)
{
    double xi[3], xj[3], d[3], F[3], local[3];
    v3_add(local, e->ri, e->off); /* off: the rack travel moves a tie rod's inner joint */
    kc_body_point(bi, local, xi);
    kc_body_point(bj, e->rj, xj);
    v3_sub(d, xj, xi);
    double L = v3_norm(d);
    double Ts = e->k * (L - e->L0), Tstop = stop_tension(e, L), T = Ts + Tstop;
    if (L > 0.0) v3_scale(F, d, T / L); else v3_set(F, 0.0, 0.0, 0.0);
    kc_wrench_add(&w[0], bi->p, xi, F);
    v3_scale(F, F, -1.0);
    kc_wrench_add(&w[6], bj->p, xj, F);
    if (want_results) {
        e->force = Ts;
        e->stop_force = Tstop;
        e->length = L;
    }
}
