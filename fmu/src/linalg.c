/* linalg.c -- small dense kernels for the equilibrium solver. */
#include "linalg.h"

#include <string.h>

#include <math.h>

/* GCC and Clang on x86-64 build a function for AVX inside a plain binary (target attribute) and say at run time
 * whether the processor and the OS have it (__builtin_cpu_supports); other compilers keep the SSE2 path, and so
 * does Windows, where MinGW's GCC may spill 256-bit vectors to a stack aligned to 16 bytes only (GCC bug 54412). */
#if defined(__x86_64__) && defined(__SSE2__) && !defined(_WIN32) \
    && (defined(__clang__) || (defined(__GNUC__) && __GNUC__ >= 5))
#include <immintrin.h>
#define KC_AVX_PATH 1
#else
#define KC_AVX_PATH 0
#endif
/* The kernels below are written once (KC_KERNEL: inlined wherever called) and built twice where KC_AVX_PATH holds:
 * plain, and inside a function for AVX, where the compiler vectorises the same element-wise updates 4 wide. The
 * updates are a - l * b of single elements, with no fused multiply-add (AVX alone does not allow one, ISO C mode
 * does not contract): both builds give the same bits. */
#if defined(__GNUC__) || defined(__clang__)
#define KC_KERNEL static inline __attribute__((always_inline))
#else
#define KC_KERNEL static inline
#endif
int lu_have_avx(void)
{
#if KC_AVX_PATH
    return __builtin_cpu_supports("avx") ? 1 : 0;
#else
    return 0;
#endif
}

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
        a = kc_atan2(sina, cosa); /* up to 0.2 rad without the library's atan2 */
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

KC_KERNEL int factor(double *a, int n, int ld, int *piv, double scale)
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

#if KC_AVX_PATH
__attribute__((target("avx"))) static int factor_avx(double *a, int n, int ld, int *piv, double scale)
{
    return factor(a, n, ld, piv, scale);
}
#endif

int lu_factor_path(double *a, int n, int ld, int *piv, double scale, int wide)
{
#if KC_AVX_PATH
    if (wide) return factor_avx(a, n, ld, piv, scale);
#else
    (void)wide;
#endif
    return factor(a, n, ld, piv, scale);
}

int lu_factor_scaled(double *a, int n, int ld, int *piv, double scale)
{
    return lu_factor_path(a, n, ld, piv, scale, lu_have_avx());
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

static int uf_root(int *parent, int i)
{
    while (parent[i] != i) {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    return i;
}

int lu_blocks(const double *a, int n, int ld, KcBlockInverse *bl)
{
    int parent[n > 0 ? n : 1], block_of_root[n > 0 ? n : 1], fill[n > 0 ? n : 1];
    for (int i = 0; i < n; i++) parent[i] = i;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {
            if (j == i || a[i * ld + j] == 0.0) continue; /* NaN couples too */
            int ri = uf_root(parent, i), rj = uf_root(parent, j);
            if (ri < rj) parent[rj] = ri; else if (rj < ri) parent[ri] = rj; /* the least member is the root */
        }
    int nb = 0;
    for (int i = 0; i < n; i++) {
        int r = uf_root(parent, i);
        if (r == i) { block_of_root[i] = nb; bl->start[nb + 1] = 0; nb++; }
        bl->start[block_of_root[r] + 1]++;
    }
    bl->start[0] = 0;
    for (int k = 0; k < nb; k++) { bl->start[k + 1] += bl->start[k]; fill[k] = bl->start[k]; }
    int values = 0;
    for (int i = 0; i < n; i++) bl->order[fill[block_of_root[uf_root(parent, i)]]++] = i;
    for (int k = 0; k < nb; k++) {
        int len = bl->start[k + 1] - bl->start[k];
        values += len * lu_block_stride(len);
    }
    bl->n = n;
    bl->nblock = nb;
    return values;
}

KC_KERNEL int invert_blocks(const double *a, int ld, double scale, KcBlockInverse *bl, double *values,
                           double *scratch, int *ipiv)
{
    int off = 0;
    for (int k = 0; k < bl->nblock; k++) {
        const int s = bl->start[k], len = bl->start[k + 1] - s, st = lu_block_stride(len);
        const int *idx = &bl->order[s];
        double *m = scratch; /* the block, then its factors: len x len, rows st apart */
        for (int i = 0; i < len; i++)
            for (int j = 0; j < len; j++) m[i * st + j] = a[idx[i] * ld + idx[j]];
        int sing = factor(m, len, st, ipiv, scale);
        if (sing >= 0) {
            bl->nblock = 0;
            return idx[sing];
        }
        /* X = A^-1 by rows: X = P I, then L X' = X, then U X = X' (every update a whole row, contiguous) */
        double *x = &values[off];
        bl->vptr[k] = off;
        for (int i = 0; i < len * st; i++) x[i] = 0.0;
        for (int i = 0; i < len; i++) x[i * st + i] = 1.0;
        for (int i = 0; i < len; i++) {
            int p = ipiv[i];
            if (p == i) continue;
            double *restrict ri = &x[i * st], *restrict rp = &x[p * st];
            for (int j = 0; j < st; j++) { double t = ri[j]; ri[j] = rp[j]; rp[j] = t; }
        }
        for (int c = 0; c < len; c++) {
            const double *restrict xc = &x[c * st];
            for (int i = c + 1; i < len; i++) {
                double l = m[i * st + c];
                if (l == 0.0) continue;
                double *restrict xi = &x[i * st];
                for (int j = 0; j < st; j++) xi[j] -= l * xc[j];
            }
        }
        for (int c = len - 1; c >= 0; c--) {
            double *restrict xc = &x[c * st];
            const double inv = 1.0 / m[c * st + c];
            for (int j = 0; j < st; j++) xc[j] *= inv;
            for (int i = 0; i < c; i++) {
                double u = m[i * st + c];
                if (u == 0.0) continue;
                double *restrict xi = &x[i * st];
                for (int j = 0; j < st; j++) xi[j] -= u * xc[j];
            }
        }
        off += len * st;
    }
    return -1;
}

#if KC_AVX_PATH
__attribute__((target("avx"))) static int invert_blocks_avx(const double *a, int ld, double scale, KcBlockInverse *bl,
                                                             double *values, double *scratch, int *ipiv)
{
    return invert_blocks(a, ld, scale, bl, values, scratch, ipiv);
}
#endif

int lu_invert_blocks_path(const double *a, int ld, double scale, KcBlockInverse *bl, double *values, double *scratch,
                          int *ipiv, int wide)
{
#if KC_AVX_PATH
    if (wide) return invert_blocks_avx(a, ld, scale, bl, values, scratch, ipiv);
#else
    (void)wide;
#endif
    return invert_blocks(a, ld, scale, bl, values, scratch, ipiv);
}

int lu_invert_blocks(const double *a, int ld, double scale, KcBlockInverse *bl, double *values, double *scratch,
                     int *ipiv)
{
    return lu_invert_blocks_path(a, ld, scale, bl, values, scratch, ipiv, lu_have_avx());
}

/* Row r (st entries, st a multiple of 4) times x: four partial sums, lanes j mod 4, added as
 * (s0 + s2) + (s1 + s3); the SSE2 pairs below give the same result to the bit. */
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__SSE2__)
static inline void dot2(const double *r0, const double *r1, const double *x, int st, double *y0, double *y1)
{
    __m128d a0 = _mm_setzero_pd(), b0 = _mm_setzero_pd(), a1 = _mm_setzero_pd(), b1 = _mm_setzero_pd();
    for (int j = 0; j < st; j += 4) {
        const __m128d xa = _mm_loadu_pd(&x[j]), xb = _mm_loadu_pd(&x[j + 2]);
        a0 = _mm_add_pd(a0, _mm_mul_pd(_mm_loadu_pd(&r0[j]), xa));
        b0 = _mm_add_pd(b0, _mm_mul_pd(_mm_loadu_pd(&r0[j + 2]), xb));
        a1 = _mm_add_pd(a1, _mm_mul_pd(_mm_loadu_pd(&r1[j]), xa));
        b1 = _mm_add_pd(b1, _mm_mul_pd(_mm_loadu_pd(&r1[j + 2]), xb));
    }
    const __m128d t0 = _mm_add_pd(a0, b0), t1 = _mm_add_pd(a1, b1);
    *y0 = _mm_cvtsd_f64(t0) + _mm_cvtsd_f64(_mm_unpackhi_pd(t0, t0));
    *y1 = _mm_cvtsd_f64(t1) + _mm_cvtsd_f64(_mm_unpackhi_pd(t1, t1));
}
#else
static inline double dot1(const double *r, const double *x, int st)
{
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    for (int j = 0; j < st; j += 4) {
        s0 += r[j] * x[j];
        s1 += r[j + 1] * x[j + 1];
        s2 += r[j + 2] * x[j + 2];
        s3 += r[j + 3] * x[j + 3];
    }
    return (s0 + s2) + (s1 + s3);
}
static inline void dot2(const double *r0, const double *r1, const double *x, int st, double *y0, double *y1)
{
    *y0 = dot1(r0, x, st);
    *y1 = dot1(r1, x, st);
}
#endif

/* The same products four rows at a time with 256-bit AVX vectors, where the processor has them (chosen at run time:
 * the binary stays plain x86-64). One vector holds the four lanes j mod 4 of a row, added in the same order and
 * reduced as (s0 + s2) + (s1 + s3), without fused multiply-adds: the result is the SSE2 path's to the bit, with
 * about a third of its instructions (one load of x serves four rows). */
#if KC_AVX_PATH
__attribute__((target("avx"), always_inline)) static inline double lanes_sum(__m256d acc)
{
    const __m128d t = _mm_add_pd(_mm256_castpd256_pd128(acc), _mm256_extractf128_pd(acc, 1));
    return _mm_cvtsd_f64(t) + _mm_cvtsd_f64(_mm_unpackhi_pd(t, t));
}
__attribute__((target("avx"))) static void solve_block_avx(const double *v, const double *x, int len, int st,
                                                            const int *idx, double *b)
{
    int i = 0;
    for (; i + 3 < len; i += 4) {
        const double *r0 = &v[i * st], *r1 = r0 + st, *r2 = r1 + st, *r3 = r2 + st;
        __m256d a0 = _mm256_setzero_pd(), a1 = _mm256_setzero_pd(), a2 = _mm256_setzero_pd(), a3 = _mm256_setzero_pd();
        for (int j = 0; j < st; j += 4) {
            const __m256d xj = _mm256_loadu_pd(&x[j]);
            a0 = _mm256_add_pd(a0, _mm256_mul_pd(_mm256_loadu_pd(&r0[j]), xj));
            a1 = _mm256_add_pd(a1, _mm256_mul_pd(_mm256_loadu_pd(&r1[j]), xj));
            a2 = _mm256_add_pd(a2, _mm256_mul_pd(_mm256_loadu_pd(&r2[j]), xj));
            a3 = _mm256_add_pd(a3, _mm256_mul_pd(_mm256_loadu_pd(&r3[j]), xj));
        }
        b[idx[i]] = lanes_sum(a0);
        b[idx[i + 1]] = lanes_sum(a1);
        b[idx[i + 2]] = lanes_sum(a2);
        b[idx[i + 3]] = lanes_sum(a3);
    }
    for (; i < len; i++) {
        const double *r0 = &v[i * st];
        __m256d a0 = _mm256_setzero_pd();
        for (int j = 0; j < st; j += 4) a0 = _mm256_add_pd(a0, _mm256_mul_pd(_mm256_loadu_pd(&r0[j]), _mm256_loadu_pd(&x[j])));
        b[idx[i]] = lanes_sum(a0);
    }
}
#endif

void lu_solve_blocks_path(const KcBlockInverse *bl, const double *values, double *b, int wide)
{
    double x[bl->n + KC_BLOCK_PAD]; /* the largest block's padded row */
    for (int k = 0; k < bl->nblock; k++) {
        const int s = bl->start[k], len = bl->start[k + 1] - s, st = lu_block_stride(len);
        const int *idx = &bl->order[s];
        const double *v = &values[bl->vptr[k]];
        for (int t = 0; t < len; t++) x[t] = b[idx[t]];
        for (int t = len; t < st; t++) x[t] = 0.0;
#if KC_AVX_PATH
        if (wide) { solve_block_avx(v, x, len, st, idx, b); continue; }
#else
        (void)wide;
#endif
        int i = 0;
        for (; i + 1 < len; i += 2) dot2(&v[i * st], &v[(i + 1) * st], x, st, &b[idx[i]], &b[idx[i + 1]]);
        if (i < len) {
            double unused;
            dot2(&v[i * st], &v[i * st], x, st, &b[idx[i]], &unused);
        }
    }
}

void lu_solve_blocks(const KcBlockInverse *bl, const double *values, double *b)
{
    lu_solve_blocks_path(bl, values, b, lu_have_avx());
}
