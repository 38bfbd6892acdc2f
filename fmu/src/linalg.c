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
    double s, c; /* sin(a)/a and (1-cos(a))/a^2, by series near zero for accuracy */
    if (a < 1e-4) {
        s = 1.0 - a2 / 6.0 + a2 * a2 / 120.0;
        c = 0.5 - a2 / 24.0 + a2 * a2 / 720.0;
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
    double a = atan2(sina, cosa);
    double f = (a < 1e-6) ? 0.5 * (1.0 + a * a / 6.0) : 0.5 * a / sina;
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

int lu_factor(double *a, int n, int ld, int *piv)
{
    double scale = 0.0;
    for (int i = 0; i < n * ld; i++) {
        double v = fabs(a[i]);
        if (v > scale) scale = v;
    }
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
        const double *rk = &a[k * ld];
        for (int i = k + 1; i < n; i++) {
            double *ri = &a[i * ld];
            double l = ri[k];
            if (l == 0.0) continue; /* block sparsity: corners couple only through a few bodies */
            l *= inv;
            ri[k] = l;
            for (int j = k + 1; j < n; j++) ri[j] -= l * rk[j];
        }
    }
    return -1;
}

void lu_pack(double *lu, int n, int ld, int *lstart, int *uend, int *rowptr)
{
    int off = 0;
    for (int i = 0; i < n; i++) {
        const double *ri = &lu[i * ld];
        int j = 0;
        while (j < i && ri[j] == 0.0) j++;
        int e = n;
        while (e > i + 1 && ri[e - 1] == 0.0) e--;
        lstart[i] = j;
        uend[i] = e;
        /* Row i moves to off <= i * ld + j: never over a row not yet packed. */
        memmove(&lu[off], &ri[j], sizeof(double) * (size_t)(e - j));
        rowptr[i] = off;
        off += e - j;
    }
}

/* sum_k a[k] b[k], k < len, in four interleaved partial sums: a plain loop is one chain of dependent
 * multiply-adds (the compiler may not reorder a floating-point sum) and waits on each add. */
static double dot_n(const double *a, const double *b, int len)
{
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    int k = 0;
    for (; k + 4 <= len; k += 4) {
        s0 += a[k] * b[k];
        s1 += a[k + 1] * b[k + 1];
        s2 += a[k + 2] * b[k + 2];
        s3 += a[k + 3] * b[k + 3];
    }
    for (; k < len; k++) s0 += a[k] * b[k];
    return (s0 + s1) + (s2 + s3);
}

void lu_solve_packed(const double *pk, int n, const int *piv, const int *lstart, const int *uend, const int *rowptr,
                     double *b)
{
    for (int k = 0; k < n; k++) {
        int p = piv[k];
        if (p != k) { double t = b[k]; b[k] = b[p]; b[p] = t; }
    }
    for (int i = 1; i < n; i++) b[i] -= dot_n(&pk[rowptr[i]], &b[lstart[i]], i - lstart[i]);
    for (int i = n - 1; i >= 0; i--) {
        const double *diag = &pk[rowptr[i] + i - lstart[i]];
        b[i] = (b[i] - dot_n(diag + 1, &b[i + 1], uend[i] - i - 1)) / diag[0];
    }
}
