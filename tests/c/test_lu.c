/* test_lu.c -- the dense LU of linalg.c against known answers.
 *
 * - a 3 x 3 matrix whose partial pivoting swaps no rows: the factors L and U worked out by hand;
 * - a matrix with a zero leading pivot (a row swap is needed): the solution of a system with a
 *   known answer, through lu_pack and lu_solve_packed;
 * - banded, arrow and dense matrices up to MAXN (256, beyond the example vehicle's 107 unknowns) with known solutions x (b = A x computed
 *   here), which exercise the packed envelopes;
 * - singular matrices: the index of the column whose pivot vanishes, exactly.
 * Prints one line per failed check and "lu: N checks, 0 failed" at the end; returns 0 when none failed. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "linalg.h"

static int checks, failed;

static void check(int ok, const char *what)
{
    checks++;
    if (!ok) {
        failed++;
        printf("FAILED: %s\n", what);
    }
}

#define MAXN 256
static int lptr[MAXN], llen[MAXN], uptr[MAXN], ustart[MAXN];
static double inv_diag[MAXN], packed_values[MAXN * MAXN];
static KcPackedLU packed = {0, 0, lptr, llen, uptr, ustart, inv_diag, packed_values};

/* Solves A x = b for a matrix whose solution x_true is known; returns the largest error of x. */
static double solve_error(const double *a_in, int n, const double *x_true)
{
    double *a = malloc(sizeof(double) * (size_t)n * (size_t)n), *b = malloc(sizeof(double) * (size_t)n);
    int *piv = malloc(sizeof(int) * (size_t)n);
    memcpy(a, a_in, sizeof(double) * (size_t)n * (size_t)n);
    for (int i = 0; i < n; i++) {
        b[i] = 0.0;
        for (int j = 0; j < n; j++) b[i] += a_in[i * n + j] * x_true[j];
    }
    double err = INFINITY;
    if (lu_factor(a, n, n, piv) < 0) {
        lu_pack(a, n, n, &packed);
        lu_solve_packed(&packed, piv, b);
        err = 0.0;
        for (int i = 0; i < n; i++) err = fmax(err, fabs(b[i] - x_true[i]));
    }
    free(a);
    free(b);
    free(piv);
    return err;
}

static void known_factors(void)
{
    /* Column 0: |4| is the largest, no swap; l10 = 1/2; row 1 becomes (0, 4.5, 1); column 1: 4.5 > 1,
     * no swap; l21 = 1/4.5 = 2/9; u22 = 3 - 2/9 = 25/9. */
    double a[9] = {4, 1, 0, 2, 5, 1, 0, 1, 3};
    const double lu[9] = {4, 1, 0, 0.5, 4.5, 1, 0, 2.0 / 9.0, 25.0 / 9.0};
    int piv[3];
    check(lu_factor(a, 3, 3, piv) == -1, "3x3: factorised");
    check(piv[0] == 0 && piv[1] == 1 && piv[2] == 2, "3x3: no row swaps");
    double err = 0.0;
    for (int i = 0; i < 9; i++) err = fmax(err, fabs(a[i] - lu[i]));
    check(err < 1e-15, "3x3: L and U as worked out by hand");
}

static void known_solution_with_swaps(void)
{
    /* Zero leading pivot: partial pivoting must swap. A x = b with x = (1, -2, 3, 0.5). */
    const double a[16] = {0, 2, 1, 1, 3, 0, 1, 2, 1, 1, 0, 4, 2, 1, 3, 0};
    const double x[4] = {1, -2, 3, 0.5};
    check(solve_error(a, 4, x) < 1e-14, "4x4 with a zero leading pivot: known solution");
    /* The classic: rows (2 1 1), (4 3 3), (8 7 9), x = (1, -1, 2) gives b = (3, 7, 19). */
    const double c[9] = {2, 1, 1, 4, 3, 3, 8, 7, 9};
    const double xc[3] = {1, -1, 2};
    check(solve_error(c, 3, xc) < 1e-14, "3x3 classic: known solution");
}

static void structured(void)
{
    static double a[MAXN * MAXN];
    static double x[MAXN];
    const int sizes[4] = {1, 7, 65, MAXN};
    for (int s = 0; s < 4; s++) {
        int n = sizes[s];
        for (int i = 0; i < n; i++) x[i] = sin(1.0 + i) + 0.1 * i;
        /* Tridiagonal, not diagonally dominant (pivoting swaps rows): the envelopes are one wide. */
        memset(a, 0, sizeof(double) * (size_t)n * (size_t)n);
        for (int i = 0; i < n; i++) {
            a[i * n + i] = 0.5 + 0.01 * i;
            if (i > 0) a[i * n + i - 1] = 1.0;
            if (i + 1 < n) a[i * n + i + 1] = -1.0;
        }
        char what[96];
        snprintf(what, sizeof what, "tridiagonal %d x %d: known solution", n, n);
        check(solve_error(a, n, x) < 1e-12, what);
        /* Arrow: a full last row and column (the table body coupling every corner). */
        for (int i = 0; i < n; i++) {
            a[i * n + n - 1] = 0.3 * sin(0.7 * i);
            a[(n - 1) * n + i] = 0.3 * cos(0.3 * i);
        }
        a[(n - 1) * n + n - 1] = 4.0;
        snprintf(what, sizeof what, "arrow %d x %d: known solution", n, n);
        check(solve_error(a, n, x) < 1e-12, what);
        /* Dense, pseudo-random entries in [-1, 1]. */
        unsigned long r = 12345;
        for (int i = 0; i < n * n; i++) {
            r = r * 6364136223846793005UL + 1442695040888963407UL;
            a[i] = (double)(r >> 11) / 9007199254740992.0 * 2.0 - 1.0;
        }
        snprintf(what, sizeof what, "dense %d x %d: known solution", n, n);
        check(solve_error(a, n, x) < 1e-9, what);
    }
}

static void singular(void)
{
    int piv[4];
    /* Column 2 = column 0 + column 1; the elimination is exact in binary, so pivot 2 is exactly 0. */
    double a[16] = {1, 0, 1, 0, 0, 1, 1, 0, 2, 3, 5, 1, 1, 1, 2, 4};
    check(lu_factor(a, 4, 4, piv) == 2, "column 2 = column 0 + column 1: singular at pivot 2");
    /* A zero column. */
    double b[9] = {1, 0, 2, 3, 0, 1, 4, 0, 5};
    check(lu_factor(b, 3, 3, piv) == 1, "zero column 1: singular at pivot 1");
    /* The zero matrix. */
    double z[4] = {0, 0, 0, 0};
    check(lu_factor(z, 2, 2, piv) == 0, "zero matrix: singular at pivot 0");
    /* Negligible, not zero: a pivot of two units of round-off of the largest entry counts as vanished,
     * one of ten units does not. */
    double t[4] = {1, 1, 1, 1 + 2 * 2.220446049250313e-16};
    check(lu_factor(t, 2, 2, piv) == 1, "pivot 4.4e-16 of the largest entry: singular at pivot 1");
    double u[4] = {1, 1, 1, 1 + 10 * 2.220446049250313e-16};
    check(lu_factor(u, 2, 2, piv) == -1, "pivot 2.2e-15 of the largest entry: regular");
    /* A leading dimension larger than n: only the n x n block counts. */
    double w[12] = {2, 0, 99, 99, 0, 3, 99, 99, 0, 0, 0, 0};
    check(lu_factor(w, 2, 4, piv) == -1 && w[0] == 2 && w[5] == 3, "2x2 inside a leading dimension of 4");
}

int main(void)
{
    known_factors();
    known_solution_with_swaps();
    structured();
    singular();
    printf("lu: %d checks, %d failed\n", checks, failed);
    return failed == 0 ? 0 : 1;
}
