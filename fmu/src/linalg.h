/* linalg.h -- 3-vectors, 3x3 rotations and a dense LU solver that allocates nothing. */
#ifndef KC_LINALG_H
#define KC_LINALG_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#define KC_PI 3.14159265358979323846
/* On the functions of every step that call many small ones (the residual's loop over the elements and their
 * evaluations, the pose update, the commit, the outputs): every call inside is inlined into them (GCC, Clang), so
 * that an element's evaluation costs no call frame, argument spills and register saves of its own. */
#if defined(__GNUC__)
#define KC_FLATTEN __attribute__((flatten))
#else
#define KC_FLATTEN
#endif

/* Row-major 3x3 matrices: m[3*i + j]. */
/* Small vector kernels, inline: they sit in every element's inner loop. */
static inline void m3_transpose(double out[9], const double m[9])
{
    double t[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) t[3 * i + j] = m[3 * j + i];
    for (int i = 0; i < 9; i++) out[i] = t[i];
}
static inline void m3_mul(double out[9], const double a[9], const double b[9])
{
    double t[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            t[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
    for (int i = 0; i < 9; i++) out[i] = t[i];
}
/* out = a b^T: the products and sums of m3_mul(out, a, transpose of b), in its order (the same bits). */
static inline void m3_mul_t(double out[9], const double a[9], const double b[9])
{
    double t[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            t[3 * i + j] = a[3 * i] * b[3 * j] + a[3 * i + 1] * b[3 * j + 1] + a[3 * i + 2] * b[3 * j + 2];
    for (int i = 0; i < 9; i++) out[i] = t[i];
}
/* Whether two 3 x 3 matrices are the same bit for bit (a memo's key: -0 differs from 0, a NaN may equal itself). */
static inline int m3_same_bits(const double a[9], const double b[9])
{
    uint64_t diff = 0;
    for (int i = 0; i < 9; i++) {
        uint64_t x, y;
        memcpy(&x, &a[i], sizeof x);
        memcpy(&y, &b[i], sizeof y);
        diff |= x ^ y;
    }
    return diff == 0;
}
/* out = a^T b. */
static inline void m3_tmul(double out[9], const double a[9], const double b[9])
{
    double t[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) t[3 * i + j] = a[i] * b[j] + a[3 + i] * b[3 + j] + a[6 + i] * b[6 + j];
    for (int i = 0; i < 9; i++) out[i] = t[i];
}
static inline void v3_set(double out[3], double x, double y, double z) { out[0] = x; out[1] = y; out[2] = z; }
static inline void v3_copy(double out[3], const double a[3]) { out[0] = a[0]; out[1] = a[1]; out[2] = a[2]; }
static inline void v3_add(double out[3], const double a[3], const double b[3])
{
    out[0] = a[0] + b[0]; out[1] = a[1] + b[1]; out[2] = a[2] + b[2];
}
static inline void v3_sub(double out[3], const double a[3], const double b[3])
{
    out[0] = a[0] - b[0]; out[1] = a[1] - b[1]; out[2] = a[2] - b[2];
}
static inline void v3_scale(double out[3], const double a[3], double s) { out[0] = s * a[0]; out[1] = s * a[1]; out[2] = s * a[2]; }
static inline void v3_axpy(double out[3], double s, const double a[3]) { out[0] += s * a[0]; out[1] += s * a[1]; out[2] += s * a[2]; }
static inline double v3_dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static inline void v3_cross(double out[3], const double a[3], const double b[3])
{
    double x = a[1] * b[2] - a[2] * b[1];
    double y = a[2] * b[0] - a[0] * b[2];
    double z = a[0] * b[1] - a[1] * b[0];
    out[0] = x; out[1] = y; out[2] = z;
}
static inline double v3_norm(const double a[3]) { return sqrt(v3_dot(a, a)); }
static inline double v3_dist(const double a[3], const double b[3])
{
    double d[3];
    v3_sub(d, a, b);
    return v3_norm(d);
}
static inline int v3_normalize(double out[3], const double a[3])
{
    double n = v3_norm(a);
    if (!(n > 0.0)) { out[0] = out[1] = out[2] = 0.0; return -1; }
    v3_scale(out, a, 1.0 / n);
    return 0;
}

static inline void m3_mul_vec(double out[3], const double m[9], const double v[3])
{
    double x = m[0] * v[0] + m[1] * v[1] + m[2] * v[2];
    double y = m[3] * v[0] + m[4] * v[1] + m[5] * v[2];
    double z = m[6] * v[0] + m[7] * v[1] + m[8] * v[2];
    out[0] = x; out[1] = y; out[2] = z;
}
static inline void m3_tmul_vec(double out[3], const double m[9], const double v[3])
{
    double x = m[0] * v[0] + m[3] * v[1] + m[6] * v[2];
    double y = m[1] * v[0] + m[4] * v[1] + m[7] * v[2];
    double z = m[2] * v[0] + m[5] * v[1] + m[8] * v[2];
    out[0] = x; out[1] = y; out[2] = z;
}

/* Below this angle (rad) the rotation helpers use series instead of sin, cos and atan2 (their truncation
 * error is below 1e-19 relative there). */
#define KC_SMALL_ANGLE 0.02
/* asin(s) / s for 0 <= s < KC_ASIN_SERIES_MAX by its series to s^16 (relative error below 1e-20): the angle
 * of a rotation from its sine without atan2, for the bushings and springs on every step (a pivot bushing
 * twists by a few hundredths of a radian as its arm swings). */
#define KC_ASIN_SERIES_MAX 0.1
static inline double kc_asin_ratio(double s)
{
    /* Estrin's scheme in s^2: four independent pairs, so the chain of dependent multiply-adds is three
     * long instead of the eight of Horner's (this sits in every bushing's evaluation). */
    double x = s * s, x2 = x * x, x4 = x2 * x2;
    double p01 = 1.0 + x * (1.0 / 6.0), p23 = 3.0 / 40.0 + x * (5.0 / 112.0);
    double p45 = 35.0 / 1152.0 + x * (63.0 / 2816.0), p67 = 231.0 / 13312.0 + x * (143.0 / 10240.0);
    return (p01 + x2 * p23) + x4 * ((p45 + x2 * p67) + x4 * (6435.0 / 557056.0));
}

/* asin(s) for |s| <= 1 (clamped beyond): by kc_asin_ratio below KC_ASIN_SERIES_MAX (a wheel's lean, camber). */
static inline double kc_asin(double s)
{
    if (fabs(s) < KC_ASIN_SERIES_MAX) return s * kc_asin_ratio(fabs(s));
    return asin(s > 1.0 ? 1.0 : (s < -1.0 ? -1.0 : s));
}
/* atan(t) by its series to t^19 for |t| <= KC_ATAN_SERIES_MAX (truncation error below 1e-21 relative). Estrin's
 * scheme in t^2, as kc_asin_ratio. */
#define KC_ATAN_SERIES_MAX 0.1
static inline double kc_atan_series(double t)
{
    double u = t * t, u2 = u * u, u4 = u2 * u2, u8 = u4 * u4;
    double p01 = 1.0 - u * (1.0 / 3.0), p23 = 1.0 / 5.0 - u * (1.0 / 7.0), p45 = 1.0 / 9.0 - u * (1.0 / 11.0);
    double p67 = 1.0 / 13.0 - u * (1.0 / 15.0), p89 = 1.0 / 17.0 - u * (1.0 / 19.0);
    return t * (((p01 + u2 * p23) + u4 * (p45 + u2 * p67)) + u8 * p89);
}
/* atan2(y, x) without the library's general atan2 for the small and moderate angles of every step (a tyre's
 * yaw against its pad, toe, caster, KPI, a bushing's twist): the series where 0 <= |y| <= KC_ATAN_SERIES_MAX x,
 * and up to |y| <= KC_ATAN_HALF_MAX x (about 11.3 deg) twice the series of the half angle's tangent,
 * y / (x + hypot(x, y)) <= 0.099 (within 3 ulp of atan2; x kept where x^2 neither overflows nor underflows);
 * else atan2. */
#define KC_ATAN_HALF_MAX 0.2
static inline double kc_atan2(double y, double x)
{
    if (x > 0.0 && fabs(y) <= KC_ATAN_SERIES_MAX * x) return kc_atan_series(y / x);
    if (x > 1e-150 && x < 1e150 && fabs(y) <= KC_ATAN_HALF_MAX * x)
        return 2.0 * kc_atan_series(y / (x + sqrt(x * x + y * y)));
    return atan2(y, x);
}

void m3_identity(double m[9]);
void m3_rot_x(double m[9], double angle);
void m3_rot_y(double m[9], double angle);
/* Rotation matrix of a rotation vector (Rodrigues). */
void m3_exp(double m[9], const double theta[3]);
/* Rotation vector of a rotation matrix (inverse of m3_exp for angles below pi). */
void m3_log(double theta[3], const double m[9]);
/* The same, also giving the angle (returned) and its sine and cosine. */
double m3_log_sc(double theta[3], const double m[9], double *sin_a, double *cos_a);
/* Re-orthonormalise a rotation matrix that has drifted (Gram-Schmidt on rows). */
void m3_orthonormalize(double m[9]);

/* Whether lu_solve_blocks, lu_factor_scaled and lu_invert_blocks take their AVX builds here (1: built for x86-64 by
 * GCC or Clang, not for Windows, and the processor has AVX). */
int lu_have_avx(void);
/* Largest |a_ij| of the n x n matrix a (row-major, leading dimension ld). */
double lu_max_abs(const double *a, int n, int ld);
/* Dense LU with partial pivoting, in place, row-major n x n with leading dimension ld.
 * Returns -1 on success or the 0-based column of the first pivot below 1e-15 lu_max_abs(a). */
int lu_factor(double *a, int n, int ld, int *piv);
/* The same with lu_max_abs(a) given, for a caller that has it already (the solver's round-off bound). */
int lu_factor_scaled(double *a, int n, int ld, int *piv, double scale);
/* lu_factor_scaled by the path asked for: wide 1 built for AVX (only where lu_have_avx() says 1), 0 plain;
 * the same bits either way (the tests compare them). */
int lu_factor_path(double *a, int n, int ld, int *piv, double scale, int wide);
/* The factors of lu_factor packed by columns along their envelopes: column j of L (below the unit
 * diagonal) holds rows j + 1 .. j + llen[j] from v[lptr[j]], column j of U above the diagonal rows
 * ustart[j] .. j - 1 from v[uptr[j]]; the diagonal of U as reciprocals. A solve then reads one short
 * contiguous array instead of rows ld apart. */
typedef struct KcPackedLU {
    int n;
    int used;                              /* entries of v the factors fill: v[0 .. used - 1] */
    int *lptr, *llen, *uptr, *ustart;      /* n entries each (the caller gives them room) */
    double *inv_diag;
    double *v;                             /* room for the envelope: n (n - 1) values at most */
} KcPackedLU;
void lu_pack(const double *lu, int n, int ld, KcPackedLU *pk);
/* Solves A x = b in place (b becomes x) with the row pivots of lu_factor and the packed factors. */
void lu_solve_packed(const KcPackedLU *pk, const int *piv, double *b);

/* The inverse of a matrix whose unknowns fall into blocks that do not couple: the connected components
 * of the graph with an edge i - j wherever a_ij or a_ji is nonzero. The matrix is block diagonal in that
 * grouping, so its inverse is too; each block's inverse is dense and held row by row (rows `stride`
 * apart, stride the block's size rounded up to a multiple of 4, the padding zero), so that a solve is a
 * product of independent rows instead of two chains of dependent triangular sweeps. */
#define KC_BLOCK_PAD 4
typedef struct KcBlockInverse {
    int n;                                 /* size of the matrix */
    int nblock;                            /* 0: not built (solve with the packed factors) */
    int *order;                            /* unknowns by block: block k is order[start[k] .. start[k + 1] - 1] */
    int *start;                            /* n + 1 entries */
    int *vptr;                             /* block k's inverse at values[vptr[k]], stride-padded rows */
} KcBlockInverse;
/* Rows of block k apart in the values: its size rounded up to a multiple of KC_BLOCK_PAD. */
static inline int lu_block_stride(int len) { return (len + KC_BLOCK_PAD - 1) / KC_BLOCK_PAD * KC_BLOCK_PAD; }
/* Groups the unknowns of the n x n matrix a (leading dimension ld) into the blocks of its pattern (sets
 * bl->n, nblock, order and start; vptr is left); block members in increasing order, blocks ordered by
 * their first member. Returns the number of values their inverses take (sum of size x stride). */
int lu_blocks(const double *a, int n, int ld, KcBlockInverse *bl);
/* Inverts each block of a (the matrix lu_blocks grouped, unchanged since) into values[0 ..), setting vptr.
 * scratch holds at least stride x stride + 2 x stride doubles of the largest block and ipiv its size.
 * Returns -1, or the unknown (index in a) of the first column whose pivot falls below 1e-15 scale (then
 * nothing is usable). */
int lu_invert_blocks(const double *a, int ld, double scale, KcBlockInverse *bl, double *values, double *scratch,
                     int *ipiv);
/* lu_invert_blocks by the path asked for, as lu_factor_path. */
int lu_invert_blocks_path(const double *a, int ld, double scale, KcBlockInverse *bl, double *values, double *scratch,
                          int *ipiv, int wide);
/* Solves A x = b in place with the block inverses (b becomes x). */
void lu_solve_blocks(const KcBlockInverse *bl, const double *values, double *b);
/* lu_solve_blocks by the path asked for: wide 1 the AVX path (only where lu_have_avx() says 1), 0 the
 * SSE2 or plain C one; both give the same result to the bit (the tests compare them). */
void lu_solve_blocks_path(const KcBlockInverse *bl, const double *values, double *b, int wide);

#endif
