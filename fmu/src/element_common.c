/* element_common.c -- the helpers beneath the element kinds (element_common.h). */
#include "element_common.h"

#include "linalg.h"

void kc_wrench_add(double w[6], const double p[3], const double x[3], const double F[3])
{
    double r[3], m[3];
    v3_sub(r, x, p);
    v3_cross(m, r, F);
    v3_axpy(&w[0], 1.0, F);
    v3_axpy(&w[3], 1.0, m);
}

double kc_stop_force(double d, double k, double w)
{
    if (d <= 0.0) return 0.0;
    if (d < w) return 0.5 * k * d * d / w;
    return k * (d - 0.5 * w);
}

double kc_element_slide(const KcElement *e, const KcBody *bi, const KcBody *bj, double a[3], double xj[3])
{
    double xi[3], d[3];
    kc_body_point(bi, e->ri, xi);
    kc_body_point(bj, e->rj, xj);
    m3_mul_vec(a, bi->R, e->ai);
    v3_sub(d, xj, xi);
    return v3_dot(d, a);
}
