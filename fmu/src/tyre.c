/* tyre.c -- stand-still tyre, vertical component. */
#include "tyre.h"

#include <math.h>

#include "joint.h"
#include "linalg.h"

void kc_tyre_vertical(KcElement *e, const KcBody *bi, double w[12], int want_results)
{
    double c[3], a[3], d[3], x[3], F[3];
    kc_body_point(bi, e->ri, c);
    m3_mul_vec(a, bi->R, e->ai);
    /* Direction from the centre to the lowest point of the wheel plane. */
    v3_set(d, 0.0, 0.0, -1.0);
    v3_axpy(d, a[2], a);
    if (v3_normalize(d, d) != 0) v3_set(d, 0.0, 0.0, -1.0);
    v3_copy(x, c);
    v3_axpy(x, e->L0, d);
    double pen = e->w - x[2];
    double fz = 0.5 * e->k * (pen + sqrt(pen * pen + e->eps * e->eps));
    v3_set(F, 0.0, 0.0, fz);
    x[2] = e->w; /* the load acts on the pad surface; a vertical force has the same moment anywhere on its line */
    kc_wrench_add(&w[0], bi->p, x, F);
    if (want_results) {
        e->force = fz;
        e->length = pen;
        v3_copy(e->point, x);
    }
}
