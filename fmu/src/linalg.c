/* linalg.c -- small dense kernels for the equilibrium solver. */
#include "linalg.h"

#include <string.h>

#include <math.h>

void m3_identity(double m[9])
{
    for (int i = 0; i < 9; i++) m[i] = (i % 4 == 0) ? 1.0 : 0.0;
}
void m3_rot_x(double m[9], double a)
{
    double c = cos(a), s = sin(a);
    m[0] = 1; m[1] = 0; m[2] = 0;
    m[3] = 0; m[4] = c; m[5] = -s;
    m[6] = 0; m[7] = s; m[8] = c;
}
void m3_rot_y(double m[9], double a)
{
    double c = cos(a), s = sin(a);
    m[0] = c; m[1] = 0; m[2] = s;
    m[3] = 0; m[4] = 1; m[5] = 0;
    m[6] = -s; m[7] = 0; m[8] = c;
}
void m3_exp(double m[9], const double th[3])
{
    double a2 = v3_dot(th, th);
    double a = sqrt(a2);
    double s, c; /* sin(a)/a and (1-cos(a))/a^2, by series near zero (accurate and without sin, cos: a
                  * Newton step or a predictor turns a body by far less than KC_SMALL_ANGLE) */
    if (a < KC_SMALL_ANGLE) {
        s = 1.0 - a2 * (1.0 / 6.0 - a2 * (1.0 / 120.0 - a2 / 5040.0));
        c = 0.5 - a2 * (1.0 / 24.0 - a2 * (1.0 / 720.0 - a2 / 40320.0));
    } else {
        s = sin(a) / a;
        c = (1.0 - cos(a)) / a2;
    }
    double x = th[0], y = th[1], z = th[2];
    m[0] = 1.0 - c * (y * y + z * z);
    m[1] = -s * z + c * x * y;
    m[2] = s * y + c * x * z;
    m[3] = s * z + c * x * y;
    m[4] = 1.0 - c * (x * x + z * z);
    m[5] = -s * x + c * y * z;
    m[6] = -s * y + c * x * z;
    m[7] = s * x + c * y * z;
    m[8] = 1.0 - c * (x * x + y * y);
}
double m3_log_sc(double th[3], const double m[9], double *sin_a, double *cos_a)
{
    double tr = m[0] + m[4] + m[8];
    double cosa = 0.5 * (tr - 1.0);
    if (cosa > 1.0) cosa = 1.0;
    if (cosa < -1.0) cosa = -1.0;
    double w[3] = {m[7] - m[5], m[2] - m[6], m[3] - m[1]}; /* 2 sin(a) * axis */
    double sina = 0.5 * v3_norm(w);
    double a, f;
    if (sina < KC_ASIN_SERIES_MAX && cosa > 0.0) {
        double q = kc_asin_ratio(sina); /* a / sin(a) */
        a = sina * q;
        f = 0.5 * q;
    } else {
        a = atan2(sina, cosa);
        f = (a < 1e-6) ? 0.5 * (1.0 + a * a / 6.0) : 0.5 * a / sina;
    }
    v3_scale(th, w, f);
    if (sin_a) *sin_a = sina;
    if (cos_a) *cos_a = cosa;
    return a;
}

void m3_log(double th[3], const double m[9]) { (void)m3_log_sc(th, m, 0, 0); }
void m3_orthonormalize(double m[9])
{
    double *r0 = &m[0], *r1 = &m[3], *r2 = &m[6];
    v3_normalize(r0, r0);
    double d = v3_dot(r0, r1);
    v3_axpy(r1, -d, r0);
    v3_normalize(r1, r1);
    v3_cross(r2, r0, r1);
}

double lu_max_abs(const double *a, int n, int ld)
{
    double scale = 0.0;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            double v = fabs(a[i * ld + j]);
            if (v > scale) scale = v;
        }
    return scale;
}

int lu_factor(double *a, int n, int ld, int *piv)
{
    return lu_factor_scaled(a, n, ld, piv, lu_max_abs(a, n, ld));
}

int lu_factor_scaled(double *a, int n, int ld, int *piv, double scale)
{
    double tiny = scale * 1e-15;
    for (int k = 0; k < n; k++) {
        int p = k;
        double best = fabs(a[k * ld + k]);
        for (int i = k + 1; i < n; i++) {
            double v = fabs(a[i * ld + k]);
            if (v > best) { best = v; p = i; }
        }
        piv[k] = p;
        if (!(best > tiny)) return k;
        if (p != k) {
            double *rk = &a[k * ld], *rp = &a[p * ld];
            for (int j = 0; j < n; j++) { double t = rk[j]; rk[j] = rp[j]; rp[j] = t; }
        }
        double inv = 1.0 / a[k * ld + k];
        const double *restrict rk = &a[k * ld];
        int end = n; /* the pivot row's last nonzero + 1: the matrix is banded (system.c numbers it so) */
        while (end > k + 1 && rk[end - 1] == 0.0) end--;
        for (int i = k + 1; i < n; i++) {
            double *restrict ri = &a[i * ld];
            double l = ri[k];
            if (l == 0.0) continue; /* block sparsity: corners couple only through a few bodies */
            l *= inv;
            ri[k] = l;
            for (int j = k + 1; j < end; j++) ri[j] -= l * rk[j];
        }
    }
    return -1;
}

void lu_pack(const double *lu, int n, int ld, KcPackedLU *pk)
{
    int off = 0;
    pk->n = n;
    for (int j = 0; j < n; j++) {
        int end = n;
        while (end > j + 1 && lu[(end - 1) * ld + j] == 0.0) end--;
        pk->lptr[j] = off;
        pk->llen[j] = end - j - 1;
        for (int i = j + 1; i < end; i++) pk->v[off++] = lu[i * ld + j];
    }
    for (int j = 0; j < n; j++) {
        int start = 0;
        while (start < j && lu[start * ld + j] == 0.0) start++;
        pk->uptr[j] = off;
        pk->ustart[j] = start;
        for (int i = start; i < j; i++) pk->v[off++] = lu[i * ld + j];
        pk->inv_diag[j] = 1.0 / lu[j * ld + j];
    }
    pk->used = off;
}

void lu_solve_packed(const KcPackedLU *pk, const int *piv, double *b)
{
    const int n = pk->n;
    for (int k = 0; k < n; k++) {
        int p = piv[k];
        if (p != k) { double t = b[k]; b[k] = b[p]; b[p] = t; }
    }
    /* By columns: once b[j] is known it updates the rows below (above) it, independent updates the
     * compiler can vectorise, where a row-by-row solve is a chain of dependent sums. */
    for (int j = 0; j < n; j++) {
        const double bj = b[j], *restrict c = &pk->v[pk->lptr[j]];
        double *restrict x = &b[j + 1];
        const int len = pk->llen[j];
        if (bj != 0.0)
            for (int k = 0; k < len; k++) x[k] -= c[k] * bj;
    }
    for (int j = n - 1; j >= 0; j--) {
        const double bj = (b[j] *= pk->inv_diag[j]), *restrict c = &pk->v[pk->uptr[j]];
        double *restrict x = &b[pk->ustart[j]];
        const int len = j - pk->ustart[j];
        if (bj != 0.0)
            for (int k = 0; k < len; k++) x[k] -= c[k] * bj;
    }
}
