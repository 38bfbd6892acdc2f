/* curve.c -- force-deflection tables. */
#include "curve.h"

void kc_curve_init(KcCurve *c, const double *x, const double *f, int n)
{
    c->n = n;
    for (int k = 0; k < n; k++) {
        c->x[k] = x[k];
        c->f[k] = f[k];
    }
    /* Secants at the ends: the extrapolation continues the first and last segments. */
    c->m[0] = (f[1] - f[0]) / (x[1] - x[0]);
    c->m[n - 1] = (f[n - 1] - f[n - 2]) / (x[n - 1] - x[n - 2]);
    for (int k = 1; k < n - 1; k++) {
        double h0 = x[k] - x[k - 1], h1 = x[k + 1] - x[k];
        double d0 = (f[k] - f[k - 1]) / h0, d1 = (f[k + 1] - f[k]) / h1;
        double w0 = 2.0 * h1 + h0, w1 = h1 + 2.0 * h0;
        c->m[k] = (w0 + w1) / (w0 / d0 + w1 / d1);
    }
}

double kc_curve_eval(const KcCurve *c, double x, double *rate)
{
    int n = c->n;
    if (x <= c->x[0]) {
        *rate = c->m[0];
        return c->f[0] + c->m[0] * (x - c->x[0]);
    }
    if (x >= c->x[n - 1]) {
        *rate = c->m[n - 1];
        return c->f[n - 1] + c->m[n - 1] * (x - c->x[n - 1]);
    }
    int lo = 0, hi = n - 1; /* x[lo] < x < x[hi] */
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (c->x[mid] <= x) lo = mid;
        else hi = mid;
    }
    double h = c->x[hi] - c->x[lo], t = (x - c->x[lo]) / h, t2 = t * t, t3 = t2 * t;
    double f0 = c->f[lo], f1 = c->f[hi], m0 = c->m[lo] * h, m1 = c->m[hi] * h;
    *rate = ((6.0 * t2 - 6.0 * t) * (f0 - f1) + (3.0 * t2 - 4.0 * t + 1.0) * m0 + (3.0 * t2 - 2.0 * t) * m1) / h;
    return (2.0 * t3 - 3.0 * t2 + 1.0) * f0 + (t3 - 2.0 * t2 + t) * m0 + (-2.0 * t3 + 3.0 * t2) * f1
           + (t3 - t2) * m1;
}
