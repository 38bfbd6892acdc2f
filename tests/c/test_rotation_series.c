/* test_rotation_series.c -- the rotation helpers against their closed forms across the series thresholds.
 *
 * m3_exp and m3_log_sc use series below an angle (no sin, cos, atan2 on the step's hot path). Here, for
 * angles from 1e-9 to 1 rad about several axes (either side of KC_SMALL_ANGLE and KC_ASIN_SERIES_MAX):
 * m3_exp against Rodrigues' formula written out with sin and cos; m3_log_sc's angle, sine and cosine
 * against atan2 of the matrix's own sine and cosine; the rotation vector back from the matrix; and
 * kc_asin_ratio against asin(s) / s. Prints "rotation series: N checks, F failed". */
#include <math.h>
#include <stdio.h>

#include "linalg.h"

static int checks, failed;

static void check(int ok, const char *what, double angle, double err)
{
    checks++;
    if (!ok) {
        failed++;
        printf("FAIL %s at angle %.3g: error %.3g\n", what, angle, err);
    }
}

int main(void)
{
    const double axes[4][3] = {{1, 0, 0}, {0.3, -0.5, 0.81}, {-0.7, 0.1, 0.2}, {0.01, 0.02, -1}};
    for (int a = 0; a < 4; a++) {
        double u[3];
        v3_normalize(u, axes[a]);
        for (double ang = 1e-9; ang < 1.0; ang *= 1.37) {
            double th[3], R[9], ref[9];
            v3_scale(th, u, ang);
            m3_exp(R, th);
            /* Rodrigues: R = cos I + sin [u]x + (1 - cos) u u^T. */
            double c = cos(ang), s = sin(ang), e = 0.0;
            const double K[9] = {0, -u[2], u[1], u[2], 0, -u[0], -u[1], u[0], 0};
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) {
                    ref[3 * i + j] = (i == j ? c : 0.0) + s * K[3 * i + j] + (1.0 - c) * u[i] * u[j];
                    e = fmax(e, fabs(R[3 * i + j] - ref[3 * i + j]));
                }
            check(e <= 4e-16, "m3_exp against Rodrigues", ang, e);
            /* The log of the closed-form matrix: its angle as atan2 of the matrix's sine and cosine. */
            double back[3], sa, ca;
            double got = m3_log_sc(back, ref, &sa, &ca);
            double w[3] = {ref[7] - ref[5], ref[2] - ref[6], ref[3] - ref[1]};
            double want = atan2(0.5 * v3_norm(w), 0.5 * (ref[0] + ref[4] + ref[8] - 1.0));
            check(fabs(got - want) <= 4.5e-16 * want, "m3_log_sc angle against atan2", ang, fabs(got - want) / want);
            check(fabs(sa - sin(ang)) <= 4e-16 && fabs(ca - cos(ang)) <= 4e-16, "m3_log_sc sine and cosine", ang,
                  fmax(fabs(sa - sin(ang)), fabs(ca - cos(ang))));
            double eb = v3_dist(back, th);
            check(eb <= 4e-16 * fmax(1.0, ang / 1e-2) + 1e-15 * ang, "rotation vector back", ang, eb);
            if (ang < KC_ASIN_SERIES_MAX) {
                double sn = sin(ang), r = kc_asin_ratio(sn), rw = asin(sn) / sn;
                check(fabs(r - rw) <= 2.5e-16, "kc_asin_ratio against asin(s)/s", ang, fabs(r - rw));
            }
        }
    }
    printf("rotation series: %d checks, %d failed\n", checks, failed);
    return failed != 0;
}
