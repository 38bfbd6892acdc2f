/* test_step_kernels.c -- the shortcuts of the model's step against what they replace.
 *
 * - the bushing's deflection with the same axes in both bodies (psi = F^T log(R_i^T R_j)) against the
 *   definition computed here: d = (R_i F)^T (x_j - x_i), psi = log((R_i F)^T R_j F) by Rodrigues' formula with
 *   atan2; its wrench against the general path (axes that differ in the last bit);
 * - the memo of the axes R_i F: after body i turns, the wrench equals that of a fresh copy of the element, bit
 *   for bit, and an evaluation at the same pose repeats it bit for bit;
 * - kc_atan2 against atan2 (series, half angle) and kc_asin against asin, across their thresholds, signs and the
 *   fallbacks.
 * Prints one line per failed check and "kernels: N checks, 0 failed"; returns 0 when none failed. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bushing.h"
#include "checks.h"
#include "linalg.h"


/* Rotation vector of R by the textbook formula: angle acos-free (atan2 of |w| / 2 and (tr - 1) / 2). */
static void log_reference(const double R[9], double th[3])
{
    double w[3] = {R[7] - R[5], R[2] - R[6], R[3] - R[1]};
    double s = 0.5 * sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]), c = 0.5 * (R[0] + R[4] + R[8] - 1.0);
    double a = atan2(s, c), f = s > 0.0 ? 0.5 * a / s : 0.5;
    for (int k = 0; k < 3; k++) th[k] = f * w[k];
}

static void rotation(double R[9], double x, double y, double z)
{
    double th[3] = {x, y, z};
    m3_exp(R, th);
}

static KcElement bushing(void)
{
    KcElement e;
    memset(&e, 0, sizeof e);
    e.kind = KC_EL_BUSHING;
    e.bi = 0;
    e.bj = 1;
    v3_set(e.ri, 0.1, -0.2, 0.05);
    v3_set(e.rj, -0.03, 0.02, 0.01);
    rotation(e.frame_i, 0.3, -0.7, 1.1); /* right-handed axes, as kc_add_bushing builds them */
    memcpy(e.frame_j, e.frame_i, sizeof e.frame_j);
    const double rates[6] = {2e6, 1e6, 1.5e6, 300.0, 500.0, 700.0};
    memcpy(e.rate, rates, sizeof rates);
    return e;
}

static void bushing_axes(void)
{
    KcBody b[2];
    memset(b, 0, sizeof b);
    for (int k = 0; k < 2; k++) b[k].kind = KC_BODY_FREE;
    double worst_d = 0.0, worst_psi = 0.0, worst_w = 0.0;
    for (int t = 0; t < 40; t++) {
        double a = 0.001 * t * t; /* 0 .. 1.5 rad: across the log's series threshold */
        rotation(b[0].R, 0.2 * sin(t), 0.1 * cos(3.0 * t), -0.15);
        double dR[9], Ri[9];
        rotation(dR, a * cos(t), a * sin(t) * 0.5, a * 0.3);
        memcpy(Ri, b[0].R, sizeof Ri);
        m3_mul(b[1].R, dR, Ri);
        v3_set(b[0].p, 0.01 * t, 0.2, -0.1);
        v3_set(b[1].p, 0.01 * t + 0.003 * sin(t), 0.2 + 0.12, -0.1 + 0.002 * cos(t));
        KcElement e = bushing(), g = bushing();
        g.frame_j[8] = nextafter(g.frame_j[8], 2.0); /* axes that differ: the general path */
        double w[12] = {0}, wg[12] = {0};
        kc_bushing_eval(&e, &b[0], &b[1], NULL, w, 1);
        kc_bushing_eval(&g, &b[0], &b[1], NULL, wg, 1);
        /* the definition */
        double A[9], B[9], At[9], Rrel[9], xi[3], xj[3], dx[3], d[3], psi[3];
        m3_mul(A, b[0].R, e.frame_i);
        m3_mul(B, b[1].R, e.frame_j);
        kc_body_point(&b[0], e.ri, xi);
        kc_body_point(&b[1], e.rj, xj);
        v3_sub(dx, xj, xi);
        m3_tmul_vec(d, A, dx);
        m3_transpose(At, A);
        m3_mul(Rrel, At, B);
        log_reference(Rrel, psi);
        for (int k = 0; k < 3; k++) {
            worst_d = fmax(worst_d, fabs(e.q_eval[k] - d[k]));
            worst_psi = fmax(worst_psi, fabs(e.q_eval[3 + k] - psi[k]));
        }
        double scale = 0.0;
        for (int k = 0; k < 12; k++) scale = fmax(scale, fabs(wg[k]));
        for (int k = 0; k < 12; k++) worst_w = fmax(worst_w, fabs(w[k] - wg[k]) / scale);
    }
    char msg[160];
    snprintf(msg, sizeof msg, "same axes: translation as defined (worst %.3g m)", worst_d);
    check(worst_d < 1e-15, msg);
    snprintf(msg, sizeof msg, "same axes: F^T log(R_i^T R_j) = log((R_i F)^T R_j F) (worst %.3g rad)", worst_psi);
    check(worst_psi < 1e-14, msg);
    snprintf(msg, sizeof msg, "same axes: the wrench of the general path (worst %.3g relative)", worst_w);
    check(worst_w < 1e-12, msg);
}

static void axes_memo(void)
{
    KcBody b[2];
    memset(b, 0, sizeof b);
    for (int k = 0; k < 2; k++) b[k].kind = KC_BODY_FREE;
    rotation(b[0].R, 0.01, 0.02, -0.03);
    rotation(b[1].R, 0.015, 0.01, -0.02);
    v3_set(b[1].p, 0.001, 0.12, 0.002);
    KcElement e = bushing();
    double w1[12] = {0}, w2[12] = {0}, wf[12] = {0};
    kc_bushing_eval(&e, &b[0], &b[1], NULL, w1, 0);
    kc_bushing_eval(&e, &b[0], &b[1], NULL, w2, 0);
    check(memcmp(w1, w2, sizeof w1) == 0, "memo: the same pose gives the same wrench, bit for bit");
    double turn[9], R0[9];
    rotation(turn, 1e-9, 0.0, 0.0);
    memcpy(R0, b[0].R, sizeof R0);
    m3_mul(b[0].R, turn, R0);
    memset(w2, 0, sizeof w2);
    kc_bushing_eval(&e, &b[0], &b[1], NULL, w2, 0);
    KcElement fresh = bushing();
    kc_bushing_eval(&fresh, &b[0], &b[1], NULL, wf, 0);
    check(memcmp(w2, wf, sizeof w2) == 0, "memo: after body i turns, the wrench of a fresh element, bit for bit");
    check(memcmp(w1, w2, sizeof w1) != 0, "memo: a turn by 1e-9 rad changes the wrench");
    /* A sign of zero is a different key: -0 in place of 0 recomputes (the same value here). */
    KcBody z = b[0];
    m3_identity(z.R);
    z.R[1] = -0.0;
    memset(w1, 0, sizeof w1);
    memset(wf, 0, sizeof wf);
    kc_bushing_eval(&e, &z, &b[1], NULL, w1, 0);
    KcElement fresh2 = bushing();
    kc_bushing_eval(&fresh2, &z, &b[1], NULL, wf, 0);
    check(memcmp(w1, wf, sizeof w1) == 0, "memo: -0 in R_i: the wrench of a fresh element");
}

static double ulps(double a, double b)
{
    if (a == b) return 0.0;
    return fabs(a - b) / (nextafter(fabs(b), INFINITY) - fabs(b));
}

static void angle_series(void)
{
    double worst = 0.0, worst_half = 0.0, worst_asin = 0.0;
    int same_fallback = 1;
    for (int i = -3000; i <= 3000; i++) {
        double t = i * (0.3 / 3000.0); /* ratios across +-KC_ATAN_SERIES_MAX and +-KC_ATAN_HALF_MAX */
        const double xs[3] = {1.0, 3.7e-3, 250.0};
        for (int k = 0; k < 3; k++) {
            double x = xs[k], y = t * x;
            double got = kc_atan2(y, x), want = atan2(y, x);
            if (fabs(y) <= KC_ATAN_SERIES_MAX * x) worst = fmax(worst, ulps(got, want));
            else if (fabs(y) <= KC_ATAN_HALF_MAX * x) worst_half = fmax(worst_half, ulps(got, want));
            else same_fallback &= got == want;
            same_fallback &= kc_atan2(y, -x) == atan2(y, -x); /* x < 0: atan2 */
        }
        double s = t, a = kc_asin(s);
        if (fabs(s) < KC_ASIN_SERIES_MAX) worst_asin = fmax(worst_asin, ulps(a, asin(s)));
        else same_fallback &= a == asin(s);
    }
    char msg[120];
    snprintf(msg, sizeof msg, "kc_atan2 against atan2 within 4 ulp below the threshold (worst %.2f ulp)", worst);
    check(worst <= 4.0, msg);
    snprintf(msg, sizeof msg, "kc_atan2 against atan2 within 3 ulp by the half angle (worst %.2f ulp)", worst_half);
    check(worst_half <= 3.0 && worst_half > 0.0, msg); /* > 0: the half-angle range was reached, not atan2's */
    {
        /* Far outside the half angle's scale guard: atan2 itself (x^2 would overflow or underflow). */
        double big = 1e200, tiny = 1e-200;
        check(kc_atan2(0.15 * big, big) == atan2(0.15 * big, big) && kc_atan2(0.15 * tiny, tiny) == atan2(0.15 * tiny, tiny),
              "kc_atan2 beyond the half angle's scale guard: the library's atan2");
    }
    snprintf(msg, sizeof msg, "kc_asin against asin within 4 ulp below the threshold (worst %.2f ulp)", worst_asin);
    check(worst_asin <= 4.0, msg);
    check(same_fallback, "above the thresholds and for x <= 0: the library's atan2 and asin, exactly");
    check(kc_atan2(0.0, 1.0) == 0.0 && signbit(kc_atan2(-0.0, 1.0)), "kc_atan2 keeps the sign of zero");
    check(isnan(kc_atan2(NAN, 1.0)) && isnan(kc_atan2(1.0, NAN)), "kc_atan2 of NaN is NaN");
    check(kc_asin(1.5) == asin(1.0) && kc_asin(-1.5) == asin(-1.0), "kc_asin clamps beyond +-1");
}

int main(void)
{
    bushing_axes();
    axes_memo();
    angle_series();
    printf("kernels: %d checks, %d failed\n", checks, failed);
    return failed == 0 ? 0 : 1;
}
